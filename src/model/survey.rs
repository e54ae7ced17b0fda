//! A survey of a robot description for a user meeting it: its tree, joints, links, chains and a
//! start pose per chain that is inside the limits and well-conditioned (`imp urdf`, `imp new`,
//! and the start-pose lint).

use super::{
    Chain, Data, JointKind, Model, ReferenceFrame, calc_chain_jacobian, calc_forward_kinematics,
};
use nalgebra::{DMatrix, IsometryMatrix3, Vector3};

/// One joint of the URDF as written (fixed joints included).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct JointInfo {
    pub name: String,
    /// `revolute`, `continuous`, `prismatic`, `fixed`, `floating` or `planar`.
    #[serde(rename = "type")]
    pub kind: String,
    pub parent: String,
    pub child: String,
    /// Position limits (rad or m); `None` where the joint has none (continuous, fixed).
    pub lower: Option<f64>,
    pub upper: Option<f64>,
    /// Effort (N·m or N) and velocity (rad/s or m/s) limits as the URDF gives them.
    pub effort: f64,
    pub velocity: f64,
    /// The joint this one follows (`<mimic>`), if any.
    pub mimic: Option<String>,
}

/// One link: its mass and its collision shapes.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LinkInfo {
    pub name: String,
    /// kg.
    pub mass: f64,
    /// Each collision shape, as `box 0.1 x 0.2 x 0.3 m`, `sphere r 0.05 m`, `mesh FILE`.
    pub collision: Vec<String>,
}

/// A start pose for a chain, from [`suggest_start`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StartPose {
    /// One value per chain coordinate, in chain order (rad, or m for prismatic joints).
    pub q: Vec<f64>,
    /// The tip's position in the chain's base frame, m.
    pub tip_position: [f64; 3],
    /// The tip's orientation in the chain's base frame as roll, pitch, yaw (rad).
    pub tip_rpy: [f64; 3],
    /// The condition number of the tip's Jacobian there (see [`StartQuality`]).
    pub condition: f64,
    /// The smallest distance to a joint limit, as a share of that joint's range (0.5 is mid-range).
    pub limit_margin: f64,
    /// Whether the tip's z axis points down (within 30°), as for working on a table.
    pub tip_down: bool,
}

/// A root-to-leaf chain of the tree.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ChainInfo {
    pub base: String,
    pub tip: String,
    /// Its movable joints, root side first (mimic joints included).
    pub joints: Vec<String>,
    /// Independent degrees of freedom.
    pub dofs: usize,
    /// `None` for a chain without degrees of freedom.
    pub start: Option<StartPose>,
}

/// Everything [`survey`] found.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Survey {
    pub name: String,
    pub root: String,
    pub joints: Vec<JointInfo>,
    pub links: Vec<LinkInfo>,
    pub chains: Vec<ChainInfo>,
    /// Sum of the links' masses, kg.
    pub total_mass: f64,
}

/// Surveys the model: joints and links as the URDF writes them, and each chain from the root to
/// a leaf link with a suggested start pose.
pub fn survey(model: &Model) -> Survey {
    let urdf = model.urdf();
    let joints = urdf.joints.iter().map(joint_info).collect();
    let links: Vec<LinkInfo> = urdf
        .links
        .iter()
        .map(|l| LinkInfo {
            name: l.name.clone(),
            mass: l.inertial.mass.value,
            collision: l.collision.iter().map(|c| shape(&c.geometry)).collect(),
        })
        .collect();
    let root = model.frames()[0].name.clone();
    let tree = model.tree();
    let mut leaves: Vec<&str> = urdf
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| tree.child_joints(l).next().is_none() && *l != root)
        .collect();
    leaves.sort_unstable();
    let chains = leaves
        .into_iter()
        .filter_map(|leaf| {
            let chain = model.chain(&root, leaf).ok()?;
            let joints = model.chain_joints(&root, leaf)?;
            Some(ChainInfo {
                base: root.clone(),
                tip: leaf.to_string(),
                joints,
                dofs: chain.num_dofs(),
                start: suggest_start(model, &chain),
            })
        })
        .collect();
    Survey {
        name: model.name().to_string(),
        root,
        joints,
        total_mass: links.iter().map(|l| l.mass).sum(),
        links,
        chains,
    }
}

fn joint_info(j: &urdf_rs::Joint) -> JointInfo {
    use urdf_rs::JointType as T;
    let kind = match j.joint_type {
        T::Revolute => "revolute",
        T::Continuous => "continuous",
        T::Prismatic => "prismatic",
        T::Fixed => "fixed",
        T::Floating => "floating",
        T::Planar => "planar",
        T::Spherical => "spherical",
    };
    let limited = matches!(j.joint_type, T::Revolute | T::Prismatic);
    JointInfo {
        name: j.name.clone(),
        kind: kind.to_string(),
        parent: j.parent.link.clone(),
        child: j.child.link.clone(),
        lower: limited.then_some(j.limit.lower),
        upper: limited.then_some(j.limit.upper),
        effort: j.limit.effort,
        velocity: j.limit.velocity,
        mimic: j.mimic.as_ref().map(|m| m.joint.clone()),
    }
}

fn shape(g: &urdf_rs::Geometry) -> String {
    use urdf_rs::Geometry as G;
    let n = |v: f64| {
        format!("{v:.4}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    };
    match g {
        G::Box { size } => format!("box {} x {} x {} m", n(size[0]), n(size[1]), n(size[2])),
        G::Cylinder { radius, length } => {
            format!("cylinder r {} m, length {} m", n(*radius), n(*length))
        }
        G::Capsule { radius, length } => {
            format!("capsule r {} m, length {} m", n(*radius), n(*length))
        }
        G::Sphere { radius } => format!("sphere r {} m", n(*radius)),
        G::Mesh { filename, .. } => format!("mesh {filename}"),
    }
}

/// How good a start pose is for a chain: its conditioning and its distance to the limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartQuality {
    /// The condition number σ_max/σ_min of the tip's Jacobian in the base frame, with the angular
    /// rows scaled by the chain's reach so that both halves are in metres (only the position rows
    /// for a chain of fewer than 6 degrees of freedom). Infinite at a singularity.
    pub condition: f64,
    /// The smallest distance to a limit over the chain's limited joints, as a share of the
    /// joint's range (negative outside the limits; 0.5 when no joint is limited).
    pub limit_margin: f64,
    /// Which chain coordinate has that smallest margin.
    pub closest_joint: Option<usize>,
}

/// The chain's reach: the summed lengths of the joint offsets along it, m (at least 5 cm).
fn reach(model: &Model, chain: &Chain) -> f64 {
    let tree = model.tree();
    let (base, tip) = (
        &model.frame(chain.base()).name,
        &model.frame(chain.tip()).name,
    );
    tree.chain(base, tip)
        .map_or(0.0, |js| {
            js.iter()
                .map(|j| j.origin.translation.vector.norm())
                .sum::<f64>()
        })
        .max(0.05)
}

/// The range `[lower, upper]` of chain coordinate `k`, or `None` for an unlimited joint.
fn range(model: &Model, chain: &Chain, k: usize) -> Option<(f64, f64)> {
    let l = model.dof_limits(chain.dofs()[k]);
    (l.lower.is_finite() && l.upper.is_finite() && l.upper > l.lower).then_some((l.lower, l.upper))
}

/// A full configuration with the chain's coordinates set to `qc` and every other one at 0.
pub fn full_q(model: &Model, chain: &Chain, qc: &[f64]) -> Vec<f64> {
    let mut q = vec![0.0; model.num_dofs()];
    for (k, &d) in chain.dofs().iter().enumerate() {
        q[d] = qc[k];
    }
    q
}

/// The conditioning and limit margin of chain coordinates `qc` (in chain order).
pub fn start_quality(model: &Model, chain: &Chain, qc: &[f64]) -> StartQuality {
    let mut data = Data::new(model);
    calc_forward_kinematics(model, &mut data, &full_q(model, chain, qc));
    quality_at(model, &data, chain, qc, reach(model, chain))
}

fn quality_at(model: &Model, data: &Data, chain: &Chain, qc: &[f64], reach: f64) -> StartQuality {
    let n = chain.num_dofs();
    let mut j = DMatrix::zeros(6, n);
    calc_chain_jacobian(
        model,
        data,
        chain,
        ReferenceFrame::LocalWorldAligned,
        &mut j,
    );
    let rows = if n >= 6 { 6 } else { 3 };
    let mut js = j.rows(0, rows).into_owned();
    for r in 3..rows {
        js.row_mut(r).scale_mut(reach);
    }
    let sv = js.singular_values();
    let (max, min) = (sv.max(), if n >= rows { sv.min() } else { 0.0 });
    let condition = if min > max * 1e-12 {
        max / min
    } else {
        f64::INFINITY
    };
    let mut limit_margin = 0.5;
    let mut closest_joint = None;
    for (k, &v) in qc.iter().enumerate() {
        if let Some((lo, hi)) = range(model, chain, k) {
            let m = ((v - lo).min(hi - v)) / (hi - lo);
            if m < limit_margin {
                limit_margin = m;
                closest_joint = Some(k);
            }
        }
    }
    StartQuality {
        condition,
        limit_margin,
        closest_joint,
    }
}

/// SplitMix64: a small deterministic generator, so that a suggestion is the same on every run.
struct Mix(u64);

impl Mix {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The score of a candidate pose (higher is better), and its quality.
struct Scored {
    score: f64,
    quality: StartQuality,
    tip: IsometryMatrix3<f64>,
}

/// Scores chain coordinates `qc`: well-conditioned, away from the limits, the tip pointing down
/// at about half the reach from the base and above its level, and below the chain's other joints (so that the tip is
/// what touches a table under it first).
fn score(model: &Model, data: &mut Data, chain: &Chain, qc: &[f64], reach: f64) -> Scored {
    calc_forward_kinematics(model, data, &full_q(model, chain, qc));
    let quality = quality_at(model, data, chain, qc, reach);
    let base = data.frame_placements[chain.base().0];
    let tip = base.inv_mul(&data.frame_placements[chain.tip().0]);
    let p = tip.translation.vector;
    let down = -(tip.rotation * Vector3::z()).z;
    let horizontal = (p.x * p.x + p.y * p.y).sqrt() / reach;
    let mut lowest_other = f64::INFINITY;
    for c in chain.columns() {
        let z = base
            .inv_mul(&data.body_placements[c.body.0])
            .translation
            .vector
            .z;
        lowest_other = lowest_other.min(z);
    }
    let clearance = ((lowest_other - p.z) / reach).min(0.15);
    let conditioning = if quality.condition.is_finite() {
        1.0 / quality.condition
    } else {
        0.0
    };
    // Above the base's level by a tenth of the reach, as for a table in front of a floor- or
    // table-mounted arm.
    let height = ((0.1 * reach - p.z) / reach).max(0.0);
    let score =
        3.0 * conditioning - 2.0 * height + 2.0 * quality.limit_margin.min(0.2) + 1.0 * down
            - 2.0 * (horizontal - 0.5).abs()
            + 2.0 * clearance;
    Scored {
        score,
        quality,
        tip,
    }
}

/// A start pose for `chain`: inside its joint limits (in the middle 70% of each range) and
/// well-conditioned, preferring the tip pointing down at about half the chain's reach from its
/// base. Deterministic: a fixed-seed search of 3000 samples, then a local refinement. `None`
/// for a chain without degrees of freedom.
pub fn suggest_start(model: &Model, chain: &Chain) -> Option<StartPose> {
    let n = chain.num_dofs();
    if n == 0 {
        return None;
    }
    let reach = reach(model, chain);
    let bounds: Vec<(f64, f64)> = (0..n)
        .map(|k| {
            match (
                range(model, chain, k),
                model.dof_joint(chain.dofs()[k]).kind,
            ) {
                (Some((lo, hi)), _) => (lo + 0.15 * (hi - lo), hi - 0.15 * (hi - lo)),
                (None, JointKind::Revolute { .. }) => {
                    (-0.85 * std::f64::consts::PI, 0.85 * std::f64::consts::PI)
                }
                (None, JointKind::Prismatic { .. }) => (-0.05, 0.05),
            }
        })
        .collect();
    let mut rng = Mix(0x1A2B_3C4D);
    let mut data = Data::new(model);
    let mut qc = vec![0.0; n];
    let mut best = (Vec::new(), f64::NEG_INFINITY);
    for _ in 0..3000 {
        for (k, (lo, hi)) in bounds.iter().enumerate() {
            qc[k] = lo + (hi - lo) * rng.unit();
        }
        let s = score(model, &mut data, chain, &qc, reach).score;
        if s > best.1 {
            best = (qc.clone(), s);
        }
    }
    let (mut q_best, mut s_best) = best;
    let mut step = 0.1;
    for _ in 0..600 {
        for (k, (lo, hi)) in bounds.iter().enumerate() {
            qc[k] = (q_best[k] + step * (hi - lo) * (rng.unit() - 0.5)).clamp(*lo, *hi);
        }
        let s = score(model, &mut data, chain, &qc, reach).score;
        if s > s_best {
            q_best.clone_from(&qc);
            s_best = s;
        } else {
            step = (step * 0.995).max(0.005);
        }
    }
    // Three decimals, as a script writes them: score the rounded pose itself.
    for v in &mut q_best {
        *v = (*v * 1000.0).round() / 1000.0;
    }
    let s = score(model, &mut data, chain, &q_best, reach);
    let p = s.tip.translation.vector;
    let (r, pi, y) = nalgebra::UnitQuaternion::from_rotation_matrix(&s.tip.rotation).euler_angles();
    Some(StartPose {
        tip_position: [p.x, p.y, p.z],
        tip_rpy: [r, pi, y],
        condition: s.quality.condition,
        limit_margin: s.quality.limit_margin,
        tip_down: -(s.tip.rotation * Vector3::z()).z > (30f64).to_radians().cos(),
        q: q_best,
    })
}
