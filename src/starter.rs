//! A starter script for a robot the user brings (`imp new`): a chain, a start pose, gains sized
//! for the control rate, a table under the tip and a task that presses on it and lifts.
//!
//! The library writes the text; the CLI only prints it or writes the file. The script checks
//! clean: its gains come from the same rough inertias the `imp::near-unstable` lint uses
//! (`model::analysis`), its start pose from `model::survey::suggest_start`, and its table is put
//! below every collision shape near the tip, as the simulator builds them.

use crate::backends::sim::link_bounds;
use crate::diagnostics::Diagnostic;
use crate::model::analysis::{
    estimate_endpoint_inertia, estimate_joint_inertias, sampled_stability_margin,
};
use crate::model::resolve::PackagePath;
use crate::model::survey::{StartPose, full_q, suggest_start};
use crate::model::{Data, Model, calc_forward_kinematics, calc_frame_placement};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use std::fmt::Write as _;
use std::path::Path;

/// What `imp new` was asked for.
#[derive(Clone, Debug)]
pub struct StarterRequest {
    /// The description as the script names it (`package://…`, or a path from the script's folder).
    pub urdf_source: String,
    /// The file it was read from (for its collision meshes).
    pub urdf_path: std::path::PathBuf,
    /// `name:=value` arguments, for a `.xacro` description.
    pub xacro_args: Vec<String>,
    /// The chain's base link (`None`: the root link).
    pub base: Option<String>,
    pub tip: String,
    /// The control rate, Hz.
    pub rate_hz: f64,
    pub packages: PackagePath,
}

/// A written starter script and what it was built from.
#[derive(Clone, Debug)]
pub struct Starter {
    pub text: String,
    pub start: StartPose,
    /// The base link used.
    pub base: String,
    /// The top of the table, root frame z (m).
    pub table_top: f64,
    /// Problems met along the way (collision meshes that did not load), as warnings.
    pub warnings: Vec<Diagnostic>,
}

/// The stiffness and damping of a mass `m` at natural frequency `hz` with damping ratio `zeta`,
/// lowered until the sampled loop at period `dt` uses at most a quarter of its stability margin
/// (the `imp::near-unstable` lint warns above half).
fn gains_for(m: f64, hz: f64, zeta: f64, dt: f64) -> (f64, f64) {
    let mut w = 2.0 * std::f64::consts::PI * hz;
    loop {
        let k = round2(m * w * w);
        let b = round2(2.0 * zeta * (k * m).sqrt());
        if sampled_stability_margin(k, b, m, dt) <= 0.25 || w < 1e-3 {
            return (k, b);
        }
        w *= 0.8;
    }
}

/// The rotational stiffness and damping for rotational inertia `i`: about 3 Hz, but at least
/// `k · lever²` so that a push on what hangs `lever` below the tip frame (a tool, a gripper's
/// jaws) tilts the tip no more than it moves it, and never more than a quarter of the stability
/// margin at period `dt`.
fn rotation_gains(i: f64, k: f64, lever: f64, dt: f64) -> (f64, f64) {
    let (k3, _) = gains_for(i, 3.0, 0.7, dt);
    let lever = lever.max(0.05);
    let mut kr = round2(k3.max(k * lever * lever));
    loop {
        let br = round2(2.0 * 0.7 * (kr * i).sqrt());
        if sampled_stability_margin(kr, br, i, dt) <= 0.25 || kr < 1e-6 {
            return (kr, br);
        }
        kr = round2(kr * 0.8);
    }
}

/// `v` with two significant digits.
fn round2(v: f64) -> f64 {
    if v <= 0.0 || !v.is_finite() {
        return 0.0;
    }
    let scale = 10f64.powf(v.log10().floor() - 1.0);
    (v / scale).round() * scale
}

/// A number as a script writes it: up to `digits` decimals, no trailing zeros.
fn num(v: f64, digits: usize) -> String {
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

fn iso(p: &nalgebra::IsometryMatrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        p.translation,
        UnitQuaternion::from_rotation_matrix(&p.rotation),
    )
}

/// A script name made of the robot's name: letters, digits and `_`, not starting with a digit.
fn ident(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert_str(0, "robot_");
    }
    s
}

/// Where the table goes: its top (root frame z) and the tip side's lowest point.
struct Placement {
    tip_xy: (f64, f64),
    /// The tip frame's height (root frame z).
    tip_z: f64,
    table_top: f64,
    lowest_tip: f64,
}

const TABLE_HALF: f64 = 0.15;

/// Puts the table 3 cm below every collision shape within its footprint under the tip.
fn place_table(
    model: &Model,
    req: &StarterRequest,
    data: &Data,
    tip_body: crate::model::BodyId,
    warnings: &mut Vec<Diagnostic>,
) -> Placement {
    let tip = calc_frame_placement(model, data, model.frame_id(&req.tip).expect("tip checked"));
    let p = tip.translation.vector;
    let pose_of = |link: &str| {
        Some(iso(&calc_frame_placement(
            model,
            data,
            model.frame_id(link)?,
        )))
    };
    let (bounds, w) = link_bounds(model.urdf(), pose_of, &req.urdf_path, &req.packages);
    warnings.extend(w);
    let tip_side = |link: &str| {
        model
            .frame_id(link)
            .is_some_and(|f| model.support(model.frame(f).body).contains(&tip_body))
    };
    let mut lowest_tip = p.z;
    let mut lowest_near = p.z;
    for b in &bounds {
        let over = b.mins.x < p.x + TABLE_HALF
            && b.maxs.x > p.x - TABLE_HALF
            && b.mins.y < p.y + TABLE_HALF
            && b.maxs.y > p.y - TABLE_HALF;
        if tip_side(&b.link) {
            lowest_tip = lowest_tip.min(b.mins.z);
        }
        if over {
            lowest_near = lowest_near.min(b.mins.z);
        }
    }
    Placement {
        tip_xy: (p.x, p.y),
        tip_z: p.z,
        table_top: lowest_near.min(lowest_tip) - 0.03,
        lowest_tip,
    }
}

/// Writes the starter script for `req` on `model`.
pub fn starter(model: &Model, req: &StarterRequest) -> Result<Starter, Diagnostic> {
    let base = req
        .base
        .clone()
        .unwrap_or_else(|| model.frames()[0].name.clone());
    let chain = model.chain(&base, &req.tip)?;
    let no_dofs = || {
        Diagnostic::error(
            "imp::chain-without-joints",
            format!("the chain `{base} -> {}` has no movable joint", req.tip),
        )
        .with_help("pick a tip further from the base; `imp urdf` lists the chains")
    };
    let start = suggest_start(model, &chain).ok_or_else(no_dofs)?;
    let inertia = estimate_endpoint_inertia(model, &base, &req.tip).ok_or_else(no_dofs)?;
    let dt = 1.0 / req.rate_hz;
    let n = chain.num_dofs();
    let mut data = Data::new(model);
    calc_forward_kinematics(model, &mut data, &full_q(model, &chain, &start.q));
    let tip_body = model.frame(chain.tip()).body;
    let mut warnings = Vec::new();
    let place = place_table(model, req, &data, tip_body, &mut warnings);
    let (k, b) = gains_for(inertia.mass, 3.0, 0.7, dt);
    let (kr, br) = if n >= 6 {
        rotation_gains(inertia.rot_inertia, k, place.tip_z - place.lowest_tip, dt)
    } else {
        (0.0, 0.0)
    };
    // The world's down, in the chain's base frame (moves are written in the base frame).
    let base_rot = calc_frame_placement(model, &data, chain.base()).rotation;
    let down = base_rot.inverse() * Vector3::new(0.0, 0.0, -1.0);
    let aligned = down.z < -0.999;
    let approach = (place.lowest_tip - place.table_top - 0.01).max(0.005);
    // Through the 1 cm gap, then twice the spring travel that presses with 3 N.
    let press = 0.015 + (6.0 / k.max(1.0)).max(0.01);
    let press_time = (press / 0.01).clamp(2.0, 12.0).ceil();
    let posture = if n > 6 {
        let joints = estimate_joint_inertias(model, &base, &req.tip).unwrap_or_default();
        let mut inertias: Vec<f64> = joints.iter().map(|(_, i)| *i).collect();
        inertias.sort_by(f64::total_cmp);
        let median = inertias.get(inertias.len() / 2).copied().unwrap_or(0.01);
        let smallest = inertias.first().copied().unwrap_or(0.01);
        let (mut kn, mut bn) = gains_for(median, 1.0, 0.7, dt);
        while sampled_stability_margin(kn, bn, smallest, dt) > 0.25 && kn > 1e-6 {
            kn = round2(kn * 0.7);
            bn = round2(bn * 0.7);
        }
        Some((kn, bn))
    } else {
        None
    };
    let text = Text {
        model,
        req,
        base: &base,
        start: &start,
        gains: [k, b, kr, br],
        posture,
        place: &place,
        down: (down, aligned),
        moves: [approach, press, press_time],
    }
    .write();
    Ok(Starter {
        text,
        start,
        base,
        table_top: place.table_top,
        warnings,
    })
}

/// Everything the text is written from.
struct Text<'a> {
    model: &'a Model,
    req: &'a StarterRequest,
    base: &'a str,
    start: &'a StartPose,
    /// Translational stiffness and damping, rotational stiffness and damping.
    gains: [f64; 4],
    posture: Option<(f64, f64)>,
    place: &'a Placement,
    /// The world's down in the base frame, and whether it is the base's -z.
    down: (Vector3<f64>, bool),
    /// The approach distance, the press travel (m) and the press's duration (s).
    moves: [f64; 3],
}

impl Text<'_> {
    fn write(&self) -> String {
        let mut s = String::new();
        self.head(&mut s);
        self.robot(&mut s);
        self.scene_and_elements(&mut s);
        self.task(&mut s);
        s
    }

    fn head(&self, s: &mut String) {
        let st = self.start;
        let p = st.tip_position;
        let _ = writeln!(
            s,
            "# A starter task for `{}`, written by `imp new`: hold the tip, lower it onto a table\n\
             # until the tip force reads 3 N, and lift it again. Edit it freely.\n\
             #\n\
             # The start pose was chosen inside the joint limits ({:.0}% of a joint's range from the\n\
             # nearest limit) and away from singularities (Jacobian condition number {:.1}). There\n\
             # the tip is at [{}, {}, {}] m in `{}`{}.",
            self.model.name(),
            st.limit_margin * 100.0,
            st.condition,
            num(p[0], 3),
            num(p[1], 3),
            num(p[2], 3),
            self.base,
            if st.tip_down { ", pointing down" } else { "" },
        );
        let _ = writeln!(s);
    }

    fn robot(&self, s: &mut String) {
        let name = ident(self.model.name());
        let _ = writeln!(s, "robot {name} = urdf(\"{}\") {{", self.req.urdf_source);
        if !self.req.xacro_args.is_empty() {
            let _ = writeln!(s, "    xacro_args \"{}\"", self.req.xacro_args.join(" "));
        }
        let _ = writeln!(s, "    arm tool = chain({} -> {})", self.base, self.req.tip);
        let _ = writeln!(s, "    rate {} Hz", num(self.req.rate_hz, 3));
        let q: Vec<String> = self.start.q.iter().map(|v| num(*v, 3)).collect();
        let _ = writeln!(s, "    start tool = [{}] rad", q.join(", "));
        let _ = writeln!(
            s,
            "    # The simulator runs the links under gravity and the controller adds g(q) from the\n    \
             # model. Remove this line on a robot whose torque interface cancels gravity itself\n    \
             # (a Franka, a KUKA LBR, Baxter), or the weight is cancelled twice.\n    \
             compensate gravity\n}}\n"
        );
    }

    fn scene_and_elements(&self, s: &mut String) {
        let pl = self.place;
        let (x, y) = pl.tip_xy;
        let _ = writeln!(
            s,
            "scene {{\n    # Its top is 3 cm below every collision shape near the tip.\n    \
             table table {{ at [{}, {}, {}] m  size [{}, {}, 0.04] m }}\n}}\n",
            num(x, 3),
            num(y, 3),
            num(pl.table_top - 0.02, 3),
            num(2.0 * TABLE_HALF, 2),
            num(2.0 * TABLE_HALF, 2),
        );
        let [k, b, kr, br] = self.gains;
        let _ = writeln!(
            s,
            "# Gains from the arm's rough inertia (the estimate `imp::near-unstable` uses): about\n\
             # 3 Hz, damping ratio 0.7, well inside the stability limit at this rate. The rotation\n\
             # is at least as stiff as the translation at what hangs below the tip frame."
        );
        if kr == 0.0 {
            let _ = writeln!(
                s,
                "# The arm has fewer than 6 joints: it cannot hold every orientation, so only the\n\
                 # position is stiff."
            );
        }
        let _ = writeln!(
            s,
            "element hold = cartesian(tool) {{\n    \
             stiffness diag({k} N/m, {k} N/m, {k} N/m, {kr} Nm/rad, {kr} Nm/rad, {kr} Nm/rad)\n    \
             damping diag({b} Ns/m, {b} Ns/m, {b} Ns/m, {br} Nms/rad, {br} Nms/rad, {br} Nms/rad)\n    \
             reference start\n}}",
            k = num(k, 6),
            b = num(b, 6),
            kr = num(kr, 6),
            br = num(br, 6),
        );
        if let Some((kn, bn)) = self.posture {
            let _ = writeln!(
                s,
                "# The arm has more joints than the task needs: keep the extra motion near the start.\n\
                 element posture = nullspace(tool) {{ stiffness {} Nm/rad  damping {} Nms/rad  reference start }}",
                num(kn, 6),
                num(bn, 6)
            );
        }
        let axis = if self.down.1 { "z" } else { "norm" };
        let _ = writeln!(
            s,
            "\nprobe press = tip_force(tool).{axis}  # what a wrist force/torque sensor reads\n\
             probe height = tip_position(tool).z\n"
        );
    }

    /// How far the reference must be past the tip for the translational spring to push 3 N.
    fn spring_travel(&self) -> f64 {
        (3.0 / self.gains[0].max(1e-9) * 1e4).ceil() / 1e4
    }

    fn task(&self, s: &mut String) {
        let d = self.down.0;
        let by = |dist: f64| {
            format!(
                "[{}, {}, {}] cm",
                num(d.x * dist * 100.0, 1),
                num(d.y * dist * 100.0, 1),
                num(d.z * dist * 100.0, 1)
            )
        };
        let [approach, press, press_time] = self.moves;
        let adds = if self.posture.is_some() {
            "hold, posture"
        } else {
            "hold"
        };
        let _ = writeln!(
            s,
            "task starter {{\n    \
             phase settle for 1 s {{ add {adds} }}\n    \
             phase approach for 3 s {{\n        \
             # To 1 cm above the table.\n        \
             move hold.reference by {} over 2.5 s min_jerk\n    }}\n    \
             # Until the sensor reads 3 N and the spring is loaded to 3 N ({} mm of travel past\n    \
             # the tip): the first touch alone reads more for a few milliseconds.\n    \
             phase press until press > 3 N and distance(hold) > {} mm timeout {} s {{\n        \
             # On at 1 cm/s; the table stops the tip, and the spring presses it on.\n        \
             move hold.reference by {} over {} s\n        \
             on timeout fail \"the tip did not press on the table\"\n    }}\n    \
             phase lift for 2 s {{ move hold.reference by {} over 1.5 s min_jerk }} then succeed\n}}",
            by(approach),
            num(self.spring_travel() * 1000.0, 1),
            num(self.spring_travel() * 1000.0, 1),
            num(press_time + 2.0, 1),
            by(press),
            num(press_time, 1),
            by(-(press + 0.04)),
        );
    }
}

/// `target` as a script in `script_dir` names it: a `package://` URI as it is, a path relative
/// to the script's folder where both are on one tree, else absolute.
pub fn source_for(target: &str, resolved: &Path, script_dir: &Path) -> String {
    if target.starts_with("package://") {
        return target.to_string();
    }
    let (Ok(to), Ok(from)) = (resolved.canonicalize(), script_dir.canonicalize()) else {
        return resolved.display().to_string();
    };
    let a: Vec<_> = from.components().collect();
    let b: Vec<_> = to.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common <= 1 {
        return to.display().to_string();
    }
    let mut rel = std::path::PathBuf::new();
    for _ in common..a.len() {
        rel.push("..");
    }
    for c in &b[common..] {
        rel.push(c);
    }
    rel.display().to_string()
}
