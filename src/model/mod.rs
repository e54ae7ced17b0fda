//! Robot model: URDF loading, kinematics and dynamics over an immutable `Model` and a per-tick `Data`.
//!
//! The model is a kinematic tree of *bodies*. Body 0 is the root link; every movable URDF joint
//! (revolute, continuous, prismatic) starts a new body, and links attached by fixed joints are
//! merged into the body they hang from (their inertia is added to it) while each keeps a named
//! [`Frame`]. Bodies are stored in depth-first order, so a parent always precedes its children.
//!
//! Coordinates: `q`, `v`, `a` and torques have one entry per *independent* degree of freedom
//! (`model.num_dofs()`). A URDF `<mimic>` joint is a dependent coordinate: its position is
//! `multiplier * q[master] + offset` and it adds `multiplier` times its motion to the master's
//! Jacobian column, mass-matrix entries and torque (the same as Pinocchio's mimic joints, which
//! the tests check). Continuous joints are revolute joints without
//! limits (one coordinate, unlike Pinocchio's cos/sin pair).
//!
//! Per-tick computations take `&Model` and `&mut Data` and allocate nothing once `Data::new`
//! has run: call [`calc_forward_kinematics`] first in every tick; [`calc_frame_jacobian`],
//! [`calc_mass_matrix`], [`calc_gravity`] and the chain helpers read the placements it stored.
//! Jacobians are 6×n with rows `[linear; angular]`.

pub mod analysis;
mod chain;
mod data;
mod dynamics;
pub mod fingers;
mod kinematics;
pub mod linalg;
pub mod resolve;
mod spatial;
pub mod survey;
mod tree;
mod urdf;
pub mod xacro;

pub use chain::{Chain, ChainColumn};
pub use data::Data;
pub use dynamics::{calc_coriolis, calc_gravity, calc_mass_matrix, calc_rnea};
pub use kinematics::{
    calc_chain_jacobian, calc_chain_placement, calc_chain_pose, calc_forward_kinematics,
    calc_frame_jacobian, calc_frame_placement, calc_joint_kinematics,
};
pub use spatial::Inertia;
pub use tree::{LinkMass, LinkTree, TreeJoint, urdf_pose, urdf_pose_matrix};
pub use urdf::{LoadOptions, find_element_span, resolve_description};

use nalgebra::{IsometryMatrix3, Vector3};

/// Index of a frame in [`Model::frames`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FrameId(pub usize);

/// Index of a body in the kinematic tree (0 is the root link's body).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BodyId(pub usize);

/// Which axes a Jacobian is expressed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// Axes of the base (world, or the chain's base frame), reference point at the frame origin
    /// (Pinocchio's LOCAL_WORLD_ALIGNED).
    LocalWorldAligned,
    /// Axes of the frame itself, reference point at its origin (Pinocchio's LOCAL, the body Jacobian).
    Local,
}

/// The motion a movable joint allows, along or about a unit axis in its body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    Revolute { axis: Vector3<f64> },
    Prismatic { axis: Vector3<f64> },
}

/// Limits and friction of one joint as the URDF gives them (infinite where absent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    pub lower: f64,
    pub upper: f64,
    /// Absolute torque (or force) limit; infinite when the URDF gives none or zero.
    pub effort: f64,
    pub velocity: f64,
    /// Viscous damping from `<dynamics damping>` [N·m·s/rad or N·s/m].
    pub damping: f64,
    /// Coulomb friction from `<dynamics friction>`.
    pub friction: f64,
}

/// How a dependent (mimic) joint follows its master.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mimic {
    /// The independent degree of freedom it follows.
    pub dof: usize,
    pub multiplier: f64,
    pub offset: f64,
}

/// One movable joint, i.e. one non-root body of the tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Parent body.
    pub parent: BodyId,
    /// Placement of the joint frame (at zero motion) in the parent body frame, with any fixed
    /// joints between them folded in.
    pub placement: IsometryMatrix3<f64>,
    /// The independent degree of freedom this joint is driven by.
    pub dof: usize,
    /// `Some` for a mimic joint; then `dof` is the master's.
    pub mimic: Option<Mimic>,
    pub limits: JointLimits,
}

/// A named frame rigidly attached to a body: every URDF link becomes one.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub name: String,
    pub body: BodyId,
    /// Placement of the frame in its body's frame.
    pub placement: IsometryMatrix3<f64>,
}

/// An immutable robot model. Build it with [`Model::from_urdf_str`], [`Model::from_urdf_file`]
/// or [`Model::from_uri`]; per-tick state lives in [`Data`].
#[derive(Clone, Debug)]
pub struct Model {
    pub(crate) name: String,
    /// Bodies 1.. are the movable joints; `joints[b - 1]` belongs to body `b`.
    pub(crate) joints: Vec<Joint>,
    /// Inertia of each body (index 0 is the root), merged over its fixed links, in the body frame.
    pub(crate) inertias: Vec<Inertia>,
    pub(crate) frames: Vec<Frame>,
    /// Name of each independent degree of freedom, in `q` order.
    pub(crate) dof_names: Vec<String>,
    /// The body (joint) that owns each independent degree of freedom.
    pub(crate) dof_bodies: Vec<BodyId>,
    pub(crate) gravity: Vector3<f64>,
    /// For each body, its ancestors including itself, from the root's first child down.
    pub(crate) supports: Vec<Vec<BodyId>>,
    pub(crate) has_mimic: bool,
    /// The URDF's links and joints as written (fixed links not merged).
    pub(crate) tree: LinkTree,
    /// The parsed URDF itself, which the simulator builds its multibody from, so that a
    /// script's URDF is read and parsed once per command.
    pub(crate) urdf: std::sync::Arc<urdf_rs::Robot>,
    /// The URDF text it was built from (a xacro file's expansion), for `/robot_description`.
    pub(crate) text: std::sync::Arc<str>,
}

impl Model {
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The URDF as parsed (links and joints as written, fixed links not merged).
    pub fn urdf(&self) -> &urdf_rs::Robot {
        &self.urdf
    }

    /// The URDF text the model was built from (after xacro expansion).
    pub fn urdf_text(&self) -> &std::sync::Arc<str> {
        &self.text
    }

    /// Number of independent degrees of freedom (length of `q`, `v` and torques).
    pub fn num_dofs(&self) -> usize {
        self.dof_names.len()
    }

    /// Number of bodies including the root.
    pub fn num_bodies(&self) -> usize {
        self.joints.len() + 1
    }

    /// The movable joints, body `b` being `joints()[b - 1]`; includes mimic joints.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    pub fn frame(&self, id: FrameId) -> &Frame {
        &self.frames[id.0]
    }

    /// Names of the independent degrees of freedom in `q` order.
    pub fn dof_names(&self) -> &[String] {
        &self.dof_names
    }

    /// The joint driven by degree of freedom `dof` (its own, not a mimic).
    pub fn dof_joint(&self, dof: usize) -> &Joint {
        &self.joints[self.dof_bodies[dof].0 - 1]
    }

    /// Gravity acceleration in the root frame (default `[0, 0, -9.81]`).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Inertia of body `b` in its own frame, merged over the links fixed to it.
    pub fn body_inertia(&self, b: BodyId) -> &Inertia {
        &self.inertias[b.0]
    }

    /// The frame with this name (a URDF link name).
    pub fn frame_id(&self, name: &str) -> Option<FrameId> {
        self.frames.iter().position(|f| f.name == name).map(FrameId)
    }

    /// Like [`Model::frame_id`], with an `imp::unknown-frame` diagnostic suggesting near names.
    pub fn find_frame(&self, name: &str) -> Result<FrameId, crate::diagnostics::Diagnostic> {
        self.frame_id(name).ok_or_else(|| {
            let names: Vec<&str> = self.frames.iter().map(|f| f.name.as_str()).collect();
            crate::diagnostics::Diagnostic::error(
                "imp::unknown-frame",
                format!("robot `{}` has no frame (link) named `{name}`", self.name),
            )
            .with_help(suggest(name, &names, "frames"))
        })
    }

    /// The independent degree of freedom driven by the joint with this name.
    pub fn dof_index(&self, joint: &str) -> Option<usize> {
        self.dof_names.iter().position(|n| n == joint)
    }

    /// Like [`Model::dof_index`], with an `imp::unknown-joint` diagnostic (also for fixed or mimic joints).
    pub fn find_dof(&self, joint: &str) -> Result<usize, crate::diagnostics::Diagnostic> {
        self.dof_index(joint).ok_or_else(|| {
            let why = match self.joints.iter().find(|j| j.name == joint) {
                Some(j) if j.mimic.is_some() => format!(
                    "joint `{joint}` is a mimic joint following `{}`; it has no coordinate of its own",
                    self.dof_names[j.dof]
                ),
                _ => format!(
                    "robot `{}` has no movable joint named `{joint}`",
                    self.name
                ),
            };
            let names: Vec<&str> = self.dof_names.iter().map(String::as_str).collect();
            crate::diagnostics::Diagnostic::error("imp::unknown-joint", why)
                .with_help(suggest(joint, &names, "movable joints"))
        })
    }

    /// Position, velocity, effort limits and friction of each degree of freedom, in `q` order.
    pub fn dof_limits(&self, dof: usize) -> &JointLimits {
        &self.dof_joint(dof).limits
    }

    /// Viscous damping of every degree of freedom from the URDF (`<dynamics damping>`), in `q` order.
    pub fn damping(&self) -> Vec<f64> {
        (0..self.num_dofs())
            .map(|d| self.dof_limits(d).damping)
            .collect()
    }

    /// Effort limits of every degree of freedom (infinite where the URDF gives none).
    pub fn effort_limits(&self) -> Vec<f64> {
        (0..self.num_dofs())
            .map(|d| self.dof_limits(d).effort)
            .collect()
    }

    /// The ancestors of body `b` that are joints, including `b`, root side first.
    pub fn support(&self, b: BodyId) -> &[BodyId] {
        &self.supports[b.0]
    }

    /// The parent body of `b` (`None` for the root).
    pub fn parent(&self, b: BodyId) -> Option<BodyId> {
        (b.0 > 0).then(|| self.joints[b.0 - 1].parent)
    }

    /// The chain of joints from frame `base` down to frame `tip`; `base` must be an ancestor of `tip`.
    pub fn chain(&self, base: &str, tip: &str) -> Result<Chain, crate::diagnostics::Diagnostic> {
        Chain::new(self, base, tip)
    }

    /// The chain from the root link to `tip`.
    pub fn chain_from_root(&self, tip: &str) -> Result<Chain, crate::diagnostics::Diagnostic> {
        let root = self.frames[0].name.clone();
        Chain::new(self, &root, tip)
    }

    /// Whether any joint is a mimic (dependent) joint.
    pub fn has_mimic(&self) -> bool {
        self.has_mimic
    }

    /// The URDF's links and joints as written, before fixed links are merged into bodies.
    pub fn tree(&self) -> &LinkTree {
        &self.tree
    }

    /// Whether the URDF has a link (frame) of this name.
    pub fn has_frame(&self, name: &str) -> bool {
        self.tree.has_link(name)
    }

    /// Whether the URDF has a joint of this name, fixed joints included.
    pub fn has_joint(&self, name: &str) -> bool {
        self.tree.has_joint(name)
    }

    /// Names of the URDF's movable joints from link `base` down to link `tip` (mimic joints
    /// included), or `None` when `tip` does not hang below `base`.
    pub fn chain_joints(&self, base: &str, tip: &str) -> Option<Vec<String>> {
        self.tree.chain_joints(base, tip)
    }

    /// The names of the URDF's links (in no particular order).
    pub fn link_names(&self) -> impl Iterator<Item = &str> {
        self.tree.links.keys().map(String::as_str)
    }

    /// A zero configuration vector.
    pub fn neutral(&self) -> nalgebra::DVector<f64> {
        nalgebra::DVector::zeros(self.num_dofs())
    }
}

/// A help line listing the names closest to `name`.
pub(crate) fn suggest(name: &str, names: &[&str], what: &str) -> String {
    let mut scored: Vec<(usize, &str)> =
        names.iter().map(|n| (edit_distance(name, n), *n)).collect();
    scored.sort();
    let close: Vec<String> = scored
        .iter()
        .take(4)
        .map(|(_, n)| format!("`{n}`"))
        .collect();
    if close.is_empty() {
        format!("the robot has no {what}")
    } else {
        format!(
            "closest {what}: {} ({} in all)",
            close.join(", "),
            names.len()
        )
    }
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}
