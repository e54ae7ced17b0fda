//! Task-space analysis at one pose (what `imp analyze` prints): pose, Jacobian, condition
//! number, joint mass matrix, net endpoint stiffness and damping (thesis Eqns 2.10/4.2, 4.4) and
//! endpoint inertia without and with reflected motor inertias (Eqns 4.5, 4.7).
//!
//! Conventions: the configuration is zero except for the listed joints; the Jacobian is the
//! tip's motion relative to the base frame, in base axes, at the tip origin (LOCAL_WORLD_ALIGNED
//! when the base is the root), one column per listed joint, always 6 rows. The task-space
//! matrices use the rows picked by the task axes. `cond_jacobian` is the 2-norm condition number
//! of those task rows. Absent gains are zero: without `kq` the joint-stiffness term
//! `(J Kq⁻¹ Jᵀ)⁻¹` is zero (no joint spring), likewise for damping, and without reflected
//! inertias `m_x_total` equals `m_x`.
//!
//! Also the rough, configuration-free inertia estimates the checker's stability lint uses
//! ([`estimate_endpoint_inertia`], [`estimate_joint_inertias`]), from the URDF's link masses.

use super::linalg::{SingularError, TaskWorkspace, calc_condition_number, calc_task_inverse};
use super::{
    Data, Model, ReferenceFrame, calc_forward_kinematics, calc_frame_jacobian, calc_mass_matrix,
};
use crate::diagnostics::Diagnostic;
use nalgebra::{DMatrix, Isometry3, IsometryMatrix3, Point3, UnitQuaternion};
use std::collections::HashMap;

/// One operational-space coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TaskAxis {
    X,
    Y,
    Z,
    Rx,
    Ry,
    Rz,
}

impl TaskAxis {
    pub const ALL: [TaskAxis; 6] = [
        TaskAxis::X,
        TaskAxis::Y,
        TaskAxis::Z,
        TaskAxis::Rx,
        TaskAxis::Ry,
        TaskAxis::Rz,
    ];

    /// Row of the 6-D Jacobian `[linear; angular]`.
    pub fn row(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        ["x", "y", "z", "rx", "ry", "rz"][self as usize]
    }

    pub fn parse(s: &str) -> Option<TaskAxis> {
        TaskAxis::ALL.into_iter().find(|a| a.name() == s)
    }

    /// Parses a comma-separated subset such as `x,y,rz` (order kept, no repeats).
    pub fn parse_list(s: &str) -> Result<Vec<TaskAxis>, Diagnostic> {
        let mut out = Vec::new();
        for tok in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
            let Some(a) = TaskAxis::parse(tok) else {
                return Err(Diagnostic::error(
                    "imp::analyze-bad-task",
                    format!("unknown task axis `{tok}`"),
                )
                .with_help("task axes are a comma-separated subset of x,y,z,rx,ry,rz"));
            };
            if out.contains(&a) {
                return Err(Diagnostic::error(
                    "imp::analyze-bad-task",
                    format!("task axis `{tok}` is given twice"),
                )
                .with_help("list each axis once"));
            }
            out.push(a);
        }
        if out.is_empty() {
            return Err(
                Diagnostic::error("imp::analyze-bad-task", "the task has no axes")
                    .with_help("give a subset of x,y,z,rx,ry,rz"),
            );
        }
        Ok(out)
    }
}

/// What to analyse. Gains are diagonal: one value per task axis (`kx`, `bx`) or per listed joint.
#[derive(Clone, Debug, Default)]
pub struct AnalysisRequest {
    pub tip: String,
    /// The frame the pose and Jacobian are relative to; the root link when `None`.
    pub base: Option<String>,
    pub joints: Vec<String>,
    pub q: Vec<f64>,
    pub kx: Option<Vec<f64>>,
    pub bx: Option<Vec<f64>>,
    pub kq: Option<Vec<f64>>,
    pub bq: Option<Vec<f64>>,
    /// Add the URDF `<dynamics damping>` of the listed joints to `bq` (B_f, Eqn 4.3).
    pub joint_friction_from_urdf: bool,
    pub reflected_inertia: Option<Vec<f64>>,
    /// Task axes; all six when empty.
    pub task: Vec<TaskAxis>,
}

/// The result; a matrix that needed a singular inverse is `None` with a warning saying why.
#[derive(Clone, Debug)]
pub struct Analysis {
    pub x: [f64; 3],
    pub quat_xyzw: [f64; 4],
    /// 6×n, rows `[linear; angular]`.
    pub jacobian: DMatrix<f64>,
    pub cond_jacobian: Option<f64>,
    pub mass_matrix_joint: DMatrix<f64>,
    pub k_net: Option<DMatrix<f64>>,
    pub b_net: Option<DMatrix<f64>>,
    pub m_x: Option<DMatrix<f64>>,
    pub m_x_total: Option<DMatrix<f64>>,
    pub task: Vec<TaskAxis>,
    pub joints: Vec<String>,
    pub warnings: Vec<Diagnostic>,
}

fn count_error(what: &str, got: usize, want: usize, per: &str) -> Diagnostic {
    Diagnostic::error(
        "imp::analyze-count",
        format!("{what} has {got} values but there are {want} {per}"),
    )
    .with_help(format!(
        "give exactly one value per {}",
        per.trim_end_matches('s')
    ))
}

fn check_len(what: &str, v: &Option<Vec<f64>>, want: usize, per: &str) -> Result<(), Diagnostic> {
    match v {
        Some(v) if v.len() != want => Err(count_error(what, v.len(), want, per)),
        _ => Ok(()),
    }
}

/// A diagonal matrix with `v` on its diagonal.
pub fn diag(v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(v))
}

/// The pose of `tip` relative to `base` and the 6×num_dofs relative Jacobian in base axes at the
/// tip origin, after forward kinematics.
pub fn relative_jacobian(
    model: &Model,
    data: &Data,
    base: super::FrameId,
    tip: super::FrameId,
) -> (IsometryMatrix3<f64>, DMatrix<f64>) {
    let nd = model.num_dofs();
    let mut jt = DMatrix::zeros(6, nd);
    let mut jb = DMatrix::zeros(6, nd);
    calc_frame_jacobian(model, data, tip, ReferenceFrame::LocalWorldAligned, &mut jt);
    calc_frame_jacobian(
        model,
        data,
        base,
        ReferenceFrame::LocalWorldAligned,
        &mut jb,
    );
    let pb = data.frame_placement(base);
    let pt = data.frame_placement(tip);
    let rbt = pb.rotation.matrix().transpose();
    let d = pt.translation.vector - pb.translation.vector;
    let mut out = DMatrix::zeros(6, nd);
    for c in 0..nd {
        let vb = jb.fixed_view::<3, 1>(0, c).into_owned();
        let wb = jb.fixed_view::<3, 1>(3, c).into_owned();
        let vt = jt.fixed_view::<3, 1>(0, c).into_owned();
        let wt = jt.fixed_view::<3, 1>(3, c).into_owned();
        let lin = rbt * (vt - vb - wb.cross(&d));
        let ang = rbt * (wt - wb);
        out.fixed_view_mut::<3, 1>(0, c).copy_from(&lin);
        out.fixed_view_mut::<3, 1>(3, c).copy_from(&ang);
    }
    (pb.inv_mul(pt), out)
}

/// Quaternion `[x, y, z, w]` of a rotation, with `w ≥ 0`.
pub fn quat_xyzw(r: &nalgebra::Rotation3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(r);
    let c = q.coords;
    let s = if c.w < 0.0 { -1.0 } else { 1.0 };
    [s * c.x, s * c.y, s * c.z, s * c.w]
}

/// Runs the analysis. Errors (unknown frame or joint, wrong counts) are `Err`; singular
/// matrices are `None` fields with a warning each.
/// The request's frames, joints and task axes, after checking every count and number.
fn validate_request(
    model: &Model,
    req: &AnalysisRequest,
) -> Result<(super::FrameId, super::FrameId, Vec<usize>, Vec<TaskAxis>), Diagnostic> {
    let tip = model.find_frame(&req.tip)?;
    let base = match &req.base {
        Some(b) => model.find_frame(b)?,
        None => super::FrameId(0),
    };
    if req.joints.is_empty() {
        return Err(Diagnostic::error("imp::analyze-count", "no joints given")
            .with_help("list the chain's joints with --joints j1,...,jn"));
    }
    let mut dofs = Vec::with_capacity(req.joints.len());
    for j in &req.joints {
        let d = model.find_dof(j)?;
        if dofs.contains(&d) {
            return Err(Diagnostic::error(
                "imp::analyze-duplicate-joint",
                format!("joint `{j}` is listed twice"),
            )
            .with_help("list each joint once"));
        }
        dofs.push(d);
    }
    let task = if req.task.is_empty() {
        TaskAxis::ALL.to_vec()
    } else {
        req.task.clone()
    };
    let (n, m) = (dofs.len(), task.len());
    if req.q.len() != n {
        return Err(count_error("--q", req.q.len(), n, "joints"));
    }
    check_len("--kx", &req.kx, m, "task axes")?;
    check_len("--bx", &req.bx, m, "task axes")?;
    check_len("--kq", &req.kq, n, "joints")?;
    check_len("--bq", &req.bq, n, "joints")?;
    check_len("--reflected-inertia", &req.reflected_inertia, n, "joints")?;
    for (name, v) in [
        ("--q", Some(&req.q)),
        ("--kx", req.kx.as_ref()),
        ("--bx", req.bx.as_ref()),
        ("--kq", req.kq.as_ref()),
        ("--bq", req.bq.as_ref()),
        ("--reflected-inertia", req.reflected_inertia.as_ref()),
    ] {
        if let Some(v) = v
            && v.iter().any(|x| !x.is_finite())
        {
            return Err(Diagnostic::error(
                "imp::analyze-bad-number",
                format!("{name} has a value that is not a finite number"),
            )
            .with_help("give plain decimal numbers"));
        }
    }

    Ok((tip, base, dofs, task))
}

pub fn analyze(model: &Model, req: &AnalysisRequest) -> Result<Analysis, Diagnostic> {
    let (tip, base, dofs, task) = validate_request(model, req)?;
    let (n, m) = (dofs.len(), task.len());

    let mut data = Data::new(model);
    let mut q = vec![0.0; model.num_dofs()];
    for (&d, &v) in dofs.iter().zip(&req.q) {
        q[d] = v;
    }
    calc_forward_kinematics(model, &mut data, &q);
    let (pose, jfull) = relative_jacobian(model, &data, base, tip);
    let jacobian = DMatrix::from_fn(6, n, |r, c| jfull[(r, dofs[c])]);
    let jtask = DMatrix::from_fn(m, n, |r, c| jacobian[(task[r].row(), c)]);
    calc_mass_matrix(model, &mut data);
    let mass = DMatrix::from_fn(n, n, |r, c| data.mass_matrix[(dofs[r], dofs[c])]);

    let mut warnings = Vec::new();
    let mut warn = |field: &str, why: String| {
        warnings.push(
            Diagnostic::warning("imp::analyze-singular", format!("`{field}` is null: {why}"))
                .with_help(
                    "move away from the singular pose, pick fewer --task axes, or check the gains",
                ),
        );
    };
    let cond = calc_condition_number(&jtask);
    let cond_jacobian = if cond.is_finite() {
        Some(cond)
    } else {
        warn(
            "cond_jacobian",
            "the task Jacobian loses rank at this pose (a singular value is zero)".into(),
        );
        None
    };

    let mut ws = TaskWorkspace::new(n, m);
    let mut reflected =
        |a: &DMatrix<f64>, add: Option<&[f64]>| -> Result<DMatrix<f64>, SingularError> {
            let mut out = DMatrix::zeros(m, m);
            calc_task_inverse(a, add, &jtask, &mut ws, &mut out)?;
            Ok(out)
        };
    let why = |e: SingularError, what: &str| format!("{what}: {e}");

    let kx = diag(&req.kx.clone().unwrap_or_else(|| vec![0.0; m]));
    let k_net = match &req.kq {
        None => Some(kx.clone()),
        Some(kq) => match reflected(&diag(kq), None) {
            Ok(t) => Some(&kx + t),
            Err(e) => {
                warn(
                    "k_net",
                    why(e, "(J Kq⁻¹ Jᵀ)⁻¹ needs Kq and J Kq⁻¹ Jᵀ invertible"),
                );
                None
            }
        },
    };
    let bx = diag(&req.bx.clone().unwrap_or_else(|| vec![0.0; m]));
    let bf: Vec<f64> = if req.joint_friction_from_urdf {
        dofs.iter().map(|&d| model.dof_limits(d).damping).collect()
    } else {
        vec![0.0; n]
    };
    let b_net = if req.bq.is_none() && !req.joint_friction_from_urdf {
        Some(bx.clone())
    } else {
        let bq = req.bq.clone().unwrap_or_else(|| vec![0.0; n]);
        let total: Vec<f64> = bq.iter().zip(&bf).map(|(a, b)| a + b).collect();
        match reflected(&diag(&total), None) {
            Ok(t) => Some(&bx + t),
            Err(e) => {
                warn(
                    "b_net",
                    why(
                        e,
                        "(J (Bq + Bf)⁻¹ Jᵀ)⁻¹ needs Bq + Bf and J (Bq + Bf)⁻¹ Jᵀ invertible",
                    ),
                );
                None
            }
        }
    };
    let m_x = match reflected(&mass, None) {
        Ok(t) => Some(t),
        Err(e) => {
            warn("m_x", why(e, "(J M⁻¹ Jᵀ)⁻¹ needs J M⁻¹ Jᵀ invertible"));
            None
        }
    };
    let m_x_total = match reflected(&mass, req.reflected_inertia.as_deref()) {
        Ok(t) => Some(t),
        Err(e) => {
            warn(
                "m_x_total",
                why(e, "(J (M + I_r)⁻¹ Jᵀ)⁻¹ needs J (M + I_r)⁻¹ Jᵀ invertible"),
            );
            None
        }
    };
    let t = pose.translation.vector;
    Ok(Analysis {
        x: [t.x, t.y, t.z],
        quat_xyzw: quat_xyzw(&pose.rotation),
        jacobian,
        cond_jacobian,
        mass_matrix_joint: mass,
        k_net,
        b_net,
        m_x,
        m_x_total,
        task,
        joints: req.joints.clone(),
        warnings,
    })
}

fn rows(m: &DMatrix<f64>) -> serde_json::Value {
    serde_json::Value::Array(
        (0..m.nrows())
            .map(|r| serde_json::json!((0..m.ncols()).map(|c| m[(r, c)]).collect::<Vec<_>>()))
            .collect(),
    )
}

impl Analysis {
    /// The JSON object of `imp analyze --format json`: exactly the documented fields, matrices
    /// as arrays of rows, `null` where singular.
    pub fn to_json(&self) -> serde_json::Value {
        let opt = |m: &Option<DMatrix<f64>>| m.as_ref().map_or(serde_json::Value::Null, rows);
        serde_json::json!({
            "x": self.x,
            "quat_xyzw": self.quat_xyzw,
            "jacobian": rows(&self.jacobian),
            "cond_jacobian": self.cond_jacobian,
            "mass_matrix_joint": rows(&self.mass_matrix_joint),
            "k_net": opt(&self.k_net),
            "b_net": opt(&self.b_net),
            "m_x": opt(&self.m_x),
            "m_x_total": opt(&self.m_x_total),
        })
    }
}

/// The stability margin `(k dt² + 2 b dt) / (4 m)` of a mass `m` on a spring `k` and damper `b`
/// sampled at period `dt` with semi-implicit Euler: stable below 1 (`imp::near-unstable` warns
/// above 0.5; `imp new` sizes its gains to stay below 0.25).
pub fn sampled_stability_margin(k: f64, b: f64, m: f64, dt: f64) -> f64 {
    (k * dt * dt + 2.0 * b * dt) / (4.0 * m)
}

/// A rough endpoint inertia of an arm, from [`estimate_endpoint_inertia`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EndpointInertia {
    /// Apparent translational mass at the tip, kg.
    pub mass: f64,
    /// Apparent rotational inertia at the tip, kg·m².
    pub rot_inertia: f64,
}

/// A rough endpoint inertia of the chain from link `base` to link `tip`, or `None` when `tip`
/// does not hang below `base` or the chain has no movable joint.
///
/// This is an estimate from URDF link masses only, not the configuration-dependent
/// `M_x = (J M_q⁻¹ Jᵀ)⁻¹` of [`analyze`]: the links moved by the last half of the chain's movable
/// joints (forearm, wrist, hand and what hangs below) are taken as the mass the tip drags along,
/// and the mean principal inertia of the links below the last three joints as the rotational
/// inertia. For Baxter this gives a few kilograms, the same order as the thesis's
/// `m_x,URDF` = 4.40 kg. It works on the URDF's links as written ([`Model::tree`]).
pub fn estimate_endpoint_inertia(model: &Model, base: &str, tip: &str) -> Option<EndpointInertia> {
    let tree = model.tree();
    let chain = tree.chain(base, tip)?;
    let movable: Vec<usize> = chain
        .iter()
        .enumerate()
        .filter(|(_, j)| j.movable)
        .map(|(i, _)| i)
        .collect();
    if movable.is_empty() {
        return None;
    }
    let distal = |from_joint: usize| -> Vec<&str> {
        let mut out = Vec::new();
        let mut stack = vec![chain[from_joint].child.as_str()];
        while let Some(l) = stack.pop() {
            out.push(l);
            for j in tree.child_joints(l) {
                stack.push(&j.child);
            }
        }
        out
    };
    let half = movable[movable.len() / 2];
    let mass: f64 = distal(half)
        .iter()
        .filter_map(|l| tree.links.get(*l))
        .map(|m| m.mass)
        .sum();
    let wrist = movable[movable.len().saturating_sub(3)];
    let rot: f64 = distal(wrist)
        .iter()
        .filter_map(|l| tree.links.get(*l))
        .map(|m| m.mean_inertia)
        .sum();
    Some(EndpointInertia {
        mass: mass.max(0.1),
        rot_inertia: rot.max(1e-3),
    })
}

/// A rough inertia about each movable joint of the chain from link `base` to link `tip`,
/// kg·m², or `None` when `tip` does not hang below `base`.
///
/// Also an estimate, from URDF link masses only: the robot is taken at zero joint angles, and
/// every link below a joint (including branches such as gripper fingers) contributes its
/// inertia about the joint axis (parallel-axis theorem). Reflected motor inertia, which is large
/// on Baxter (Eqn 4.6), is not included, so real inertias are higher.
pub fn estimate_joint_inertias(model: &Model, base: &str, tip: &str) -> Option<Vec<(String, f64)>> {
    let tree = model.tree();
    let chain = tree.chain(base, tip)?;
    // Base-frame pose of every link below `base`.
    let mut pose: HashMap<&str, Isometry3<f64>> = HashMap::new();
    pose.insert(base, Isometry3::identity());
    let mut stack = vec![base];
    while let Some(l) = stack.pop() {
        let parent = pose.get(l).copied().unwrap_or_else(Isometry3::identity);
        for j in tree.child_joints(l) {
            if pose.contains_key(j.child.as_str()) {
                continue;
            }
            pose.insert(&j.child, parent * j.origin);
            stack.push(&j.child);
        }
    }
    let mut out = Vec::new();
    for j in chain.iter().filter(|j| j.movable) {
        let frame = pose.get(j.child.as_str())?;
        let axis = frame.rotation * j.axis.try_normalize(1e-12)?;
        let at = frame.translation.vector;
        let mut inertia = 0.0;
        let mut below = vec![j.child.as_str()];
        while let Some(l) = below.pop() {
            if let (Some(m), Some(p)) = (tree.links.get(l), pose.get(l)) {
                let com = p * Point3::from(m.com);
                let r = com.coords - at;
                let off_axis = r - axis * axis.dot(&r);
                let rot = p.rotation.to_rotation_matrix();
                let world_i = rot.matrix() * m.inertia * rot.matrix().transpose();
                inertia += m.mass * off_axis.norm_squared() + axis.dot(&(world_i * axis));
            }
            below.extend(tree.child_joints(l).map(|x| x.child.as_str()));
        }
        out.push((j.name.clone(), inertia.max(1e-4)));
    }
    Some(out)
}
