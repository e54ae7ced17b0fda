//! The checked program: every name resolved to an index, every quantity evaluated to SI `f64`
//! (nalgebra vectors and matrices), and a span kept on every item for later diagnostics.

pub use super::elements::{
    CartesianSpring, ElementKind, Field, FrameRef, FrameSpring, InertiaShaping, JointSpring,
    NullspaceMethod, NullspaceSpring, Wall,
};
use crate::span::{Span, Spanned};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};
use std::path::PathBuf;

/// Index into [`Robot::arms`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ArmId(pub usize);
/// Index into [`Program::elements`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ElementId(pub usize);
/// Index into [`Program::objects`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ObjectId(pub usize);
/// Index into [`Program::probes`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ProbeId(pub usize);
/// Index into [`Task::captures`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CaptureId(pub usize);

/// `capture NAME = SOURCE`: a value measured at run time, when a phase ends or starts.
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureDef {
    pub name: Spanned<String>,
    pub source: CaptureSource,
    pub span: Span,
}

/// What a capture measures.
#[derive(Clone, Debug, PartialEq)]
pub enum CaptureSource {
    /// `tip_pose(ARM)`: the tip's position and orientation, base frame.
    Pose { arm: ArmId },
    /// `tip_position(ARM)`: the tip's position, base frame, m.
    Position { arm: ArmId },
    /// A scalar probe (`tip_force(hand).z`, a named probe), SI in `dim`.
    Probe {
        probe: ProbeId,
        dim: crate::check::units::Dim,
    },
}

/// Reading a capture as a number: the scalar itself (`axis` `None`), or one component of a
/// captured position (`Some(0..3)` for `.x .y .z`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CaptureRead {
    pub capture: CaptureId,
    pub axis: Option<usize>,
}

/// A whole checked script.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    pub robot: Robot,
    pub objects: Vec<SceneObject>,
    pub elements: Vec<Element>,
    pub probes: Vec<Probe>,
    pub task: Task,
    /// The script's `param`s, in the order written, with the values the program was built with.
    pub params: Vec<Param>,
    /// The script's `input`s, in the order written.
    pub inputs: Vec<InputDef>,
}

/// Index into [`Program::inputs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct InputId(pub usize);

/// What an input carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum InputKind {
    /// `std_msgs/Bool`: a condition.
    Bool,
    /// `std_msgs/Float64`: a plain number.
    Float,
    /// `geometry_msgs/PoseStamped`: a pose in the robot's base frame.
    Pose,
}

impl InputKind {
    /// The word the script writes (`bool`, `float`, `pose`).
    pub fn word(self) -> &'static str {
        match self {
            InputKind::Bool => "bool",
            InputKind::Float => "float",
            InputKind::Pose => "pose",
        }
    }

    /// The ROS 2 message type it is read from.
    pub fn ros2_type(self) -> &'static str {
        match self {
            InputKind::Bool => "std_msgs/msg/Bool",
            InputKind::Float => "std_msgs/msg/Float64",
            InputKind::Pose => "geometry_msgs/msg/PoseStamped",
        }
    }
}

/// `input NAME = ros2 KIND "TOPIC" [max_age T]`: a value from outside the robot, read each tick.
#[derive(Clone, Debug, PartialEq)]
pub struct InputDef {
    pub name: Spanned<String>,
    pub kind: InputKind,
    pub topic: Spanned<String>,
    /// `max_age`, s: older than this, the input is stale (`None`: stale only before the first).
    pub max_age: Option<f64>,
    pub span: Span,
}

/// One `--input NAME=VALUE@TIME`: the value input `input` takes from time `t` (s) on.
#[derive(Clone, Debug, PartialEq)]
pub struct InputSample {
    pub input: InputId,
    pub t: f64,
    pub value: InputValue,
}

/// A value an input takes: a bool (1 or 0) or float, or a position (m, base frame; the
/// orientation of such a pose is the base frame's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InputValue {
    Number(f64),
    Position(Vector3<f64>),
}

/// Reading an input as a number: a float input (`axis` `None`), or one coordinate of a pose
/// input's position (`Some(0..3)` for `.x .y .z`), m.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InputRead {
    pub input: InputId,
    pub axis: Option<usize>,
}

/// A `param NAME = DEFAULT [in [LOW, HIGH]]`: a constant whose default `--set NAME=VALUE`
/// may replace. Values are in SI, one entry for a number.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub name: Spanned<String>,
    /// The default as written.
    pub default: Vec<f64>,
    /// The value the program was built with: the `--set` value, else the default.
    pub value: Vec<f64>,
    /// Whether the value is a vector (else one number).
    pub vector: bool,
    /// The dimension of every entry.
    pub dim: crate::check::units::Dim,
    /// Whether a `--set` gave the value.
    pub set: bool,
    /// `in [LOW, HIGH]`: the lowest and highest value of every entry.
    pub bounds: Option<[f64; 2]>,
    /// The whole `param` item.
    pub span: Span,
}

/// A number for a message, without float noise (`0.12`, not `0.12000000000000001`).
pub fn num(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-4 {
        return format!("{x:e}");
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// SI values in `dim` for a message: `0.1 m`, `[0.45, 0.02] m`, `0.5`.
pub fn show(values: &[f64], vector: bool, dim: crate::check::units::Dim) -> String {
    let unit = if dim.is_none() {
        String::new()
    } else {
        format!(" {dim}")
    };
    if vector {
        let entries: Vec<String> = values.iter().map(|v| num(*v)).collect();
        format!("[{}]{unit}", entries.join(", "))
    } else {
        format!(
            "{}{unit}",
            values.first().map_or_else(String::new, |v| num(*v))
        )
    }
}

impl Param {
    /// `table_z = 0.12 m (default 0.1 m)`, or `table_z = 0.1 m` when no `--set` gave it.
    pub fn describe(&self) -> String {
        let value = show(&self.value, self.vector, self.dim);
        if self.set {
            let default = show(&self.default, self.vector, self.dim);
            format!("{} = {value} (set; default {default})", self.name.node)
        } else {
            format!("{} = {value}", self.name.node)
        }
    }

    /// `{"name", "unit", "default", "value", "set", "bounds"}`: values in SI in `unit` (`null`
    /// for a plain number), a number or an array like the script's value.
    pub fn to_json(&self) -> serde_json::Value {
        let v = |x: &[f64]| {
            if self.vector {
                serde_json::json!(x)
            } else {
                serde_json::json!(x.first().copied().unwrap_or(0.0))
            }
        };
        serde_json::json!({
            "name": self.name.node,
            "unit": (!self.dim.is_none()).then(|| self.dim.to_string()),
            "default": v(&self.default),
            "value": v(&self.value),
            "set": self.set,
            "bounds": self.bounds,
        })
    }
}

impl Program {
    /// The element called `name`.
    pub fn element_id(&self, name: &str) -> Option<ElementId> {
        self.elements
            .iter()
            .position(|e| e.name.node == name)
            .map(ElementId)
    }

    /// The arm called `name`.
    pub fn arm_id(&self, name: &str) -> Option<ArmId> {
        self.robot
            .arms
            .iter()
            .position(|a| a.name.node == name)
            .map(ArmId)
    }

    /// The scene object called `name`.
    pub fn object_id(&self, name: &str) -> Option<ObjectId> {
        self.objects
            .iter()
            .position(|o| o.name.node == name)
            .map(ObjectId)
    }

    /// The probe called `name`.
    pub fn probe_id(&self, name: &str) -> Option<ProbeId> {
        self.probes
            .iter()
            .position(|p| p.name.node == name)
            .map(ProbeId)
    }
}

/// The robot: where its URDF is, its arms and the control rate.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    pub name: Spanned<String>,
    /// Candidate URDF URIs in the order written; the first that resolves is used.
    pub urdf_candidates: Vec<Spanned<String>>,
    /// The file that was loaded while checking, if any candidate resolved (or `--urdf` was given).
    pub urdf_path: Option<PathBuf>,
    pub arms: Vec<Arm>,
    /// Control rate in Hz.
    pub rate_hz: f64,
    pub rate_span: Span,
    /// `compensate gravity`: the controller adds g(q) from the model, and the simulator
    /// simulates the robot's links under gravity (where it was written).
    pub compensate_gravity: Option<Span>,
    /// `self_collision on`: the robot's links collide with each other in the simulator.
    pub self_collision: bool,
    /// `bridge ros2 { ... }`: the ROS 2 connection as the script gives it.
    pub bridge: Option<BridgeSettings>,
    pub span: Span,
}

/// The checked settings of a `bridge ros2 { ... }` block; each `None` or empty when not
/// written (the bridge's default, or a command-line flag, then applies).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BridgeSettings {
    /// `domain 7`: the DDS domain (0..=232).
    pub domain: Option<u16>,
    /// `commands effort` or `commands baxter`.
    pub commands: Option<String>,
    /// `clock sim` or `clock wall`.
    pub clock: Option<String>,
    /// `hold_controller "NAME"`: the robot's own hold controller the final stop switches to.
    pub hold_controller: Option<String>,
    /// `switch_timeout 500 ms`, s.
    pub switch_timeout_s: Option<f64>,
    /// `state_topic "/joint_states"`.
    pub state_topic: Option<String>,
    /// `effort_topic "/topic"`: one forward effort controller for the whole robot.
    pub effort_topic: Option<String>,
    /// `effort_topic ARM = "/topic"`: one controller per arm, `(arm, topic)` in the order written.
    pub arm_effort_topics: Vec<(String, String)>,
    /// `effort_joints ["j1", ...]`: the single effort command's joint order.
    pub effort_joints: Option<Vec<String>>,
    /// `wrench_topic ARM = "/topic"`: `(arm, topic)` of each force/torque sensor.
    pub wrench_topics: Vec<(String, String)>,
    /// `watchdog 20 ms`, in seconds.
    pub watchdog_s: Option<f64>,
    /// `max_state_age 20 ms`, in seconds (0 disables the check).
    pub max_state_age_s: Option<f64>,
    /// `start_tolerance 0.1 rad`.
    pub start_tolerance: Option<f64>,
    /// `require_joint "name"`: joints the first state must carry besides the driven ones.
    pub require_joints: Vec<String>,
    /// `keystore "DIR"`: the SROS2 keystore for DDS Security.
    pub keystore: Option<String>,
    /// `enclave "/imp"`: the keystore's enclave.
    pub enclave: Option<String>,
    /// `gripper_action ARM = "/action"` (control_msgs GripperCommand) and `grasp_action ARM =
    /// "/action"` (franka_msgs Grasp): `(arm, action, is_grasp)` of each arm's gripper.
    pub gripper_actions: Vec<(String, String, bool)>,
    /// `gripper_timeout 2 s`: how long a gripper goal may go unanswered, in seconds.
    pub gripper_timeout_s: Option<f64>,
    /// `grasp_epsilon 5 mm`: the Grasp goal's inner and outer epsilon, m.
    pub grasp_epsilon: Option<f64>,
    /// `gripper_position width` or `gripper_position half_width`: what GripperCommand's
    /// `position` carries.
    pub gripper_position: Option<String>,
    /// `rmw cyclonedds` or `rmw fastrtps`: how action requests and replies are framed.
    pub rmw: Option<String>,
    pub span: Span,
}

/// A kinematic chain of the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Arm {
    pub name: Spanned<String>,
    /// Base frame: the first alternative found in the URDF (or the first written, without a model).
    pub base: Spanned<String>,
    /// Tip frame, chosen the same way.
    pub tip: Spanned<String>,
    /// Every alternative written for the tip, in order (runtime may re-pick on another URDF).
    pub tip_alternatives: Vec<String>,
    /// Movable joints from base to tip, from the URDF; empty when no model was loaded.
    pub joints: Vec<String>,
    /// Degrees of freedom: `joints.len()`; without a model, the length of the first joint-space
    /// vector written for this arm (0 if there is none).
    pub num_dof: usize,
    /// `start ARM = [..] rad`: the configuration the task starts from, one value per joint.
    pub start: Option<Spanned<Vec<f64>>>,
    /// Whether the script writes a `start` for this arm (even one rejected for its length).
    pub start_written: bool,
    /// `armature ARM = [..] kg*m^2`: the reflected motor inertia per joint (Eqn 4.6).
    pub armature: Option<Spanned<Vec<f64>>>,
    pub span: Span,
}

/// An object of the simulated scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObject {
    pub name: Spanned<String>,
    pub kind: ObjectKind,
    /// `robot_contact off`: the robot's links pass through this object (its other contacts
    /// stay). On by default.
    pub robot_contact: bool,
    pub span: Span,
}

/// What a scene object is. Positions are in the robot base frame, in metres.
#[derive(Clone, Debug, PartialEq)]
pub enum ObjectKind {
    /// A fixed box: centre `position`, full `size`.
    Table {
        position: Vector3<f64>,
        size: Vector3<f64>,
    },
    /// A shoe-like shape resting on `on` (if given) at `position`.
    Shoe {
        on: Option<ObjectId>,
        position: Vector3<f64>,
        length: f64,
        width: f64,
        height: f64,
    },
    /// A cloth of `size` (width along y, depth along x) simulated as a `grid` of particles.
    Cloth {
        position: Vector3<f64>,
        size: [f64; 2],
        grid: [usize; 2],
        mass: f64,
    },
    /// A box: centre `position`, full `size`; it moves when it has a `mass`, else it is fixed.
    Box {
        position: Vector3<f64>,
        size: Vector3<f64>,
        mass: Option<f64>,
        friction: f64,
    },
    /// An upright cylinder (axis along z): centre `position`; dynamic with a `mass`.
    Cylinder {
        position: Vector3<f64>,
        radius: f64,
        height: f64,
        mass: Option<f64>,
        friction: f64,
    },
    /// A fixed plate (centre `position`, full `size`) with a round through-hole of `radius`
    /// at `hole` (x, y from the plate's centre), for peg-in-hole.
    Plate {
        position: Vector3<f64>,
        size: Vector3<f64>,
        hole: [f64; 2],
        radius: f64,
        friction: f64,
    },
    /// A loose upright peg (a cylinder of `radius` and `length`, centre `position`) that a
    /// gripper can hold.
    Peg {
        position: Vector3<f64>,
        radius: f64,
        length: f64,
        /// The bevel of its bottom edge (m; 0: a sharp edge).
        chamfer: f64,
        mass: f64,
        friction: f64,
    },
    /// A rigid bar bolting the tips of two arms together, from the start of phase
    /// `attach_phase` on (index into [`Task::phases`]; `None`: from the start of the task).
    Bar {
        between: [ArmId; 2],
        mass: f64,
        length: f64,
        attach_phase: Option<usize>,
    },
}

/// A named impedance element.
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    pub name: Spanned<String>,
    pub kind: ElementKind,
    /// Output limits of this element alone.
    pub saturation: Saturation,
    pub span: Span,
}

impl Element {
    /// The arm the element acts on (the first one for a two-frame spring).
    pub fn arm(&self) -> Option<ArmId> {
        self.kind.arm()
    }
}

/// What damping acts against (Eqn 1.6: ground, velocity `ẋ`; Eqn 1.9: the reference, `ẋ − ẋ0`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DampingMode {
    Ground,
    Reference,
}

/// Force and torque limits. `None` means unlimited.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Saturation {
    pub force: Option<LimitValue>,
    pub torque: Option<LimitValue>,
}

/// A limit on a vector: on its norm, or per axis.
#[derive(Clone, Debug, PartialEq)]
pub enum LimitValue {
    Norm(f64),
    PerAxis(DVector<f64>),
}

impl LimitValue {
    /// The smallest bound it puts on any one axis.
    pub fn min_bound(&self) -> f64 {
        match self {
            LimitValue::Norm(v) => *v,
            LimitValue::PerAxis(v) => v.min(),
        }
    }
}

/// A Cartesian pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    pub position: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
}

/// Where a Cartesian reference starts from.
#[derive(Clone, Debug, PartialEq)]
pub enum RefBase {
    /// A fixed pose.
    Fixed(Pose),
    /// The tip pose when the element is added.
    Start,
    /// Another element's (moving) reference.
    Element(ElementId),
    /// A point of a scene object, such as `cloth.corner(0)`, keeping the start orientation.
    ObjectPoint { object: ObjectId, index: usize },
    /// A captured pose (`touched`), or only its position (`touched.position`, a captured
    /// `tip_position`), which keeps the reference's orientation.
    Capture {
        capture: CaptureId,
        position_only: bool,
    },
    /// A pose input as it is when the move starts (`target`), or only its position
    /// (`target.position`).
    Input { input: InputId, position_only: bool },
}

/// A Cartesian reference: a base plus a translation offset (m, base frame).
#[derive(Clone, Debug, PartialEq)]
pub struct PoseRef {
    pub base: RefBase,
    pub offset: Vector3<f64>,
}

/// A joint-space reference.
#[derive(Clone, Debug, PartialEq)]
pub enum JointRef {
    /// Joint angles (rad), one per DOF.
    Fixed(DVector<f64>),
    /// The joint angles when the element is added.
    Start,
}

/// A named signal to record.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    pub name: Spanned<String>,
    pub kind: ProbeKind,
    pub span: Span,
}

/// What a probe measures.
#[derive(Clone, Debug, PartialEq)]
pub enum ProbeKind {
    /// Contact force between two scene objects or robot links (simulator), N.
    ContactForce {
        a: Contactor,
        b: Contactor,
        component: ForceComponent,
    },
    /// Tension in a cloth (simulator): mean stretch force of its springs, N.
    ClothTension { cloth: ObjectId },
    /// Tip displacement along the direction of the arm's active oscillation, m.
    Stroke { arm: ArmId },
    /// What a 6-axis force/torque sensor at the arm's tip reads: the force that contacts, held
    /// objects and pushes exert on the tip link and the links beyond it, base frame, N.
    TipForce {
        arm: ArmId,
        component: ForceComponent,
    },
    /// The torque part of the same sensor, about the tip frame's origin, base axes, Nm.
    TipTorque {
        arm: ArmId,
        component: ForceComponent,
    },
    /// The force of what the arm's gripper holds (cloth particles, a peg), base frame, N.
    GripForce {
        arm: ArmId,
        component: ForceComponent,
    },
    /// Tip position in the base frame (`.x .y .z`; its distance from the base by default), m.
    TipPosition {
        arm: ArmId,
        component: ForceComponent,
    },
    /// Joint torques commanded on an arm, Nm.
    JointTorque { arm: ArmId },
    /// The width between the fingers of the arm's parallel gripper, m.
    GripperWidth { arm: ArmId },
    /// 1 while the arm's gripper holds something (its fingers stalled short of the commanded
    /// width with the commanded force reached), else 0.
    Grasped { arm: ArmId },
    /// Why the arm's newest gripper goal failed: 0 while none did, 1 rejected, 2 aborted,
    /// 3 cancelled, 4 no answer within the bridge's `gripper_timeout` (ROS 2 gripper actions;
    /// the simulator's grippers do not fail).
    GripFailed { arm: ArmId },
    /// The position of one joint of an arm (rad, or m for a prismatic joint). `dof` is the
    /// model's coordinate, filled in by the compiler (`None` in a checked program).
    JointPosition {
        arm: ArmId,
        joint: String,
        dof: Option<usize>,
    },
}

/// One side of a `contact_force`: a scene object or a robot link (by URDF link name).
#[derive(Clone, Debug, PartialEq)]
pub enum Contactor {
    Object(ObjectId),
    Link(String),
}

/// Which part of a vector a probe reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceComponent {
    /// Base-frame axes.
    X,
    Y,
    Z,
    /// Along the contact normal (world z for tip and grip forces).
    Normal,
    /// Tangential magnitude.
    Tangential,
    /// Full magnitude.
    Norm,
}

impl ForceComponent {
    /// The component of a base-frame vector `v`; `normal` is z, `tangential` the x-y part.
    pub fn of(self, v: &nalgebra::Vector3<f64>) -> f64 {
        match self {
            ForceComponent::X => v.x,
            ForceComponent::Y => v.y,
            ForceComponent::Z | ForceComponent::Normal => v.z,
            ForceComponent::Tangential => v.x.hypot(v.y),
            ForceComponent::Norm => v.norm(),
        }
    }
}

impl ProbeKind {
    /// Whether this probe reports a force (so it can end a phase with `until PROBE > F`).
    pub fn is_force(&self) -> bool {
        matches!(
            self,
            ProbeKind::ContactForce { .. }
                | ProbeKind::ClothTension { .. }
                | ProbeKind::TipForce { .. }
                | ProbeKind::GripForce { .. }
        )
    }
}

/// The task: limits that hold throughout, and phases run in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    pub name: Spanned<String>,
    pub limits: Vec<Spanned<Limit>>,
    pub phases: Vec<Phase>,
    /// Every `capture` of the task, in the order first written.
    pub captures: Vec<CaptureDef>,
    /// The `parallel` blocks, in order; their phases are runs of [`Task::phases`].
    pub blocks: Vec<ParallelBlock>,
    /// Task-wide `when COND OUTCOME` guards, checked every tick in every phase and branch.
    pub guards: Vec<Reaction>,
}

/// `parallel [race] { branch NAME { ... } ... }`: branches whose phases run side by side.
#[derive(Clone, Debug, PartialEq)]
pub struct ParallelBlock {
    /// `race`: the block ends when its first branch ends (else when every branch has).
    pub race: bool,
    pub branches: Vec<Branch>,
    /// The whole block.
    pub span: Span,
}

/// One branch of a parallel block: the phases `first..end` of [`Task::phases`].
#[derive(Clone, Debug, PartialEq)]
pub struct Branch {
    pub name: Spanned<String>,
    pub first: usize,
    pub end: usize,
}

impl ParallelBlock {
    /// The first phase of the block (that of its first branch).
    pub fn first(&self) -> usize {
        self.branches.first().map_or(0, |b| b.first)
    }

    /// The phase after the block (the phase count: the task ends).
    pub fn end(&self) -> usize {
        self.branches.last().map_or(0, |b| b.end)
    }
}

impl Task {
    /// The block and branch (indices into [`Task::blocks`] and its branches) phase `k` is in.
    pub fn branch_of(&self, k: usize) -> Option<(usize, usize)> {
        self.blocks.iter().enumerate().find_map(|(bi, b)| {
            let j = b
                .branches
                .iter()
                .position(|br| (br.first..br.end).contains(&k))?;
            Some((bi, j))
        })
    }

    /// Where a phase that ends and goes on goes (`None`: the task ends). The last phase of a
    /// branch goes on to the phase after its block.
    pub fn next_phase(&self, k: usize) -> Option<usize> {
        let next = match self.branch_of(k) {
            Some((bi, j)) if self.blocks[bi].branches[j].end == k + 1 => self.blocks[bi].end(),
            _ => k + 1,
        };
        (next < self.phases.len()).then_some(next)
    }

    /// The phases that start together when phase `k` starts: all first phases of a block's
    /// branches when `k` is the block's first phase, else `k` alone.
    pub fn starting_with(&self, k: usize) -> Vec<usize> {
        match self.blocks.iter().find(|b| b.first() == k) {
            Some(b) => b.branches.iter().map(|br| br.first).collect(),
            None => vec![k],
        }
    }
}

/// A saturation on some output.
#[derive(Clone, Debug, PartialEq)]
pub struct Limit {
    pub kind: LimitKind,
    pub value: LimitValue,
    pub target: LimitTarget,
}

/// What is limited.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LimitKind {
    /// Cartesian force, N.
    Force,
    /// Cartesian torque, Nm.
    Torque,
    /// Joint torque, Nm (per joint, or norm).
    JointTorque,
    /// Rate of change of joint torque, Nm/s.
    JointTorqueRate,
    /// Rate of change of the Cartesian force, N/s.
    ForceRate,
}

/// Which output a limit applies to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LimitTarget {
    /// The sum of all Cartesian elements on an arm (`on sum(left)`).
    Sum(ArmId),
    /// One element (`on hold_l`).
    Element(ElementId),
    /// The arm's joint torque output (`on left`).
    Arm(ArmId),
}

/// One phase of the task.
#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    pub name: Spanned<String>,
    /// Fixed duration, s.
    pub duration: Option<f64>,
    /// End condition.
    pub until: Option<Spanned<Condition>>,
    /// Longest duration, s.
    pub timeout: Option<f64>,
    pub actions: Vec<Spanned<Action>>,
    /// `when`, `on timeout` and `on done` statements, in script order.
    pub reactions: Vec<Reaction>,
    /// `then OUTCOME` after the phase block.
    pub then: Option<Spanned<Outcome>>,
    /// The pass (from 1) of a phase inside `repeat N { ... }`; the block is unrolled, one
    /// phase per pass.
    pub pass: Option<usize>,
    /// The last phase of a pass of `repeat until COND max N` (but the last pass): when the
    /// phase ends and would go on to the next phase, and COND holds, the loop is left.
    pub loop_exit: Option<LoopExit>,
    /// The phase's branch of a parallel block, as written (block index, branch index in the
    /// task); [`Task::blocks`] holds the phase ranges.
    pub branch: Option<(usize, usize)>,
    pub span: Span,
}

/// The exit of a `repeat until COND max N` loop, checked at the end of each pass.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopExit {
    /// COND, as written after `until`.
    pub until: Spanned<Condition>,
    /// The phase after the block (index into [`Task::phases`]; their count: the task ends).
    pub to: usize,
}

/// What happens next, after a phase or a reaction.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Start this phase (index into [`Task::phases`]).
    Goto(usize),
    /// The task ends, succeeded.
    Succeed,
    /// The task ends, failed, with this message.
    Fail(String),
}

/// What a reaction reacts to.
#[derive(Clone, Debug, PartialEq)]
pub enum Trigger {
    /// `when COND`: checked every tick; the first that holds ends the phase at once.
    When(Spanned<Condition>),
    /// `on timeout`: the phase ran into its timeout.
    Timeout,
    /// `on done`: the phase ended by its duration or its `until`.
    Done,
}

/// `when COND OUTCOME`, `on timeout OUTCOME` or `on done OUTCOME`.
#[derive(Clone, Debug, PartialEq)]
pub struct Reaction {
    pub trigger: Trigger,
    pub outcome: Outcome,
    /// The whole statement.
    pub span: Span,
}

impl Action {
    /// The element this action acts on (adds, removes, retunes or moves), if any.
    pub fn element(&self) -> Option<usize> {
        match self {
            Action::Add(e) | Action::Remove(e) => Some(e.0),
            Action::Retune { element, .. }
            | Action::Move { element, .. }
            | Action::Oscillate { element, .. }
            | Action::Pattern { element, .. } => Some(element.0),
            _ => None,
        }
    }
}

impl Phase {
    /// Every condition checked while the phase runs: its `until`, then each `when`'s.
    pub fn conditions(&self) -> impl Iterator<Item = &Spanned<Condition>> {
        self.until
            .iter()
            .chain(self.reactions.iter().filter_map(|r| match &r.trigger {
                Trigger::When(c) => Some(c),
                _ => None,
            }))
    }

    /// The outcome when the phase ends by itself (`timed_out`: by its timeout): its `on timeout`
    /// or `on done`, else its `then`; `None` goes on to the next phase.
    pub fn end_outcome(&self, timed_out: bool) -> Option<(&Outcome, Span)> {
        end_outcome(&self.reactions, self.then.as_ref(), timed_out)
    }
}

/// The outcome of a phase with these `reactions` and `then` that ended by itself (see
/// [`Phase::end_outcome`]).
pub fn end_outcome<'a>(
    reactions: &'a [Reaction],
    then: Option<&'a Spanned<Outcome>>,
    timed_out: bool,
) -> Option<(&'a Outcome, Span)> {
    {
        reactions
            .iter()
            .find(|r| match r.trigger {
                Trigger::Timeout => timed_out,
                Trigger::Done => !timed_out,
                Trigger::When(_) => false,
            })
            .map(|r| (&r.outcome, r.span))
            .or_else(|| then.map(|t| (&t.node, t.span)))
    }
}

/// A phase-ending condition.
#[derive(Clone, Debug, PartialEq)]
pub enum Condition {
    /// Any of these holds (`or`).
    Any(Vec<Spanned<Condition>>),
    /// All of these hold (`and`).
    All(Vec<Spanned<Condition>>),
    /// `not C`.
    Not(Box<Spanned<Condition>>),
    /// Time since the phase started is at least this, s.
    Time(f64),
    /// Time since the task started is at least this, s (`elapsed > T`).
    Elapsed(f64),
    /// A probe crosses a threshold (SI): `threshold`, plus a captured value when `relative`.
    Probe {
        probe: ProbeId,
        above: bool,
        threshold: f64,
        relative: Option<CaptureRead>,
    },
    /// The tip is within `within` m of the element's reference (`distance(E) > D` is
    /// `not distance(E) <= D`).
    Distance { element: ElementId, within: f64 },
    /// The element's tip speed stayed below `speed` m/s and error below `within` m.
    Settled {
        element: ElementId,
        within: f64,
        speed: f64,
    },
    /// A bool input holds (`go`); false before its first message.
    InputTrue(InputId),
    /// A float input, or a pose input's coordinate, crosses a threshold (SI); false before
    /// the first message.
    InputCompare {
        read: InputRead,
        above: bool,
        threshold: f64,
    },
    /// `stale(NAME)`: the input has never arrived, or is older than its `max_age`.
    Stale(InputId),
}

/// A statement of a phase, evaluated.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    Add(ElementId),
    Remove(ElementId),
    Retune {
        element: ElementId,
        gains: Gains,
        /// Interpolation time, s; `None` means at once.
        over: Option<f64>,
    },
    Move {
        element: ElementId,
        motion: Motion,
    },
    Oscillate {
        element: ElementId,
        oscillation: Oscillation,
    },
    /// `spiral` or `lissajous`: a figure traced around the reference's position.
    Pattern {
        element: ElementId,
        pattern: Pattern,
    },
    Grip {
        arm: ArmId,
        close: bool,
        /// Delay from the phase start, s.
        after: f64,
    },
    /// `grip ARM width W speed V force F`: a parallel gripper driven to a width.
    GripWidth {
        arm: ArmId,
        command: GripCommand,
        /// Delay from the phase start, s.
        after: f64,
    },
    /// Simulator only: an external force on the arm's tip.
    Push {
        arm: ArmId,
        force: Vector3<f64>,
        duration: f64,
        after: f64,
    },
    /// Simulator only: the gripper lets go of the object.
    Release {
        object: ObjectId,
        arm: ArmId,
        after: f64,
    },
    /// Simulator only: the object disappears from the scene.
    RemoveObject {
        object: ObjectId,
        after: f64,
    },
    /// A limit that holds from this phase on.
    Limit(Limit),
    /// `capture NAME = ...`: taken when the phase ends, or when it starts (`at start`).
    Capture {
        capture: CaptureId,
        at_start: bool,
    },
}

/// What a parallel gripper is told: the width between its fingers (m), how fast they move
/// (m/s) and the most force they squeeze with (N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GripCommand {
    pub width: f64,
    pub speed: f64,
    pub force: f64,
}

/// New gains for a retune; `None` keeps the old value. Sizes match the element kind
/// (6×6 Cartesian, `num_dof²` joint/nullspace, 1×1 for springs, walls and fields).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Gains {
    pub stiffness: Option<DMatrix<f64>>,
    pub damping: Option<DMatrix<f64>>,
    /// A float input the new stiffness is scaled by (`stiffness knob * kx`), read when the
    /// retune starts.
    pub stiffness_scale: Option<InputId>,
    /// The same for the damping.
    pub damping_scale: Option<InputId>,
}

/// A reference move.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    pub target: MoveTarget,
    pub timing: Timing,
    pub profile: Profile,
}

/// Where a move goes.
#[derive(Clone, Debug, PartialEq)]
pub enum MoveTarget {
    /// To a reference (absolute pose, object point, offset from start...).
    To(PoseRef),
    /// To a position (m, base frame), keeping the reference's orientation.
    Position(Vector3<f64>),
    /// By a translation from where the reference is, m.
    By(Vector3<f64>),
    /// By a translation in the reference's own frame (`by OFFSET in tool`), m.
    ByTool(Vector3<f64>),
    /// By a rotation about the reference's own origin, in its own frame (`by rpy(...)`).
    Rotate(UnitQuaternion<f64>),
    /// Through absolute positions in order, m.
    Through(Vec<Vector3<f64>>),
    /// A joint reference to new angles, rad.
    Joints(DVector<f64>),
    /// A joint reference through these angles in order, rad: one cubic per leg, velocity
    /// continuous at each waypoint (at rest at the first and last).
    JointsThrough(Vec<DVector<f64>>),
}

/// How long a move takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Timing {
    /// Over a duration, s.
    Over(f64),
    /// At a speed, m/s (rad/s for joint moves).
    Speed(f64),
    /// Jump at once.
    Instant,
}

/// The shape of a move in time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Profile {
    Linear,
    MinJerk,
}

/// A figure a reference traces around its position (as KUKA Sunrise's spiral and Lissajous
/// patterns), in the plane of the base-frame axes `u` and `v`; it starts at the reference.
#[derive(Clone, Debug, PartialEq)]
pub enum Pattern {
    /// An Archimedean spiral out to `radius` (m) in `turns` turns over `duration` (s); it then
    /// stays at its end.
    Spiral {
        radius: f64,
        turns: f64,
        duration: f64,
        u: Vector3<f64>,
        v: Vector3<f64>,
    },
    /// `amplitude[0] · sin(2π frequency[0] t) · u + amplitude[1] · sin(2π frequency[1] t) · v`
    /// (m, Hz), for as long as the phase lasts.
    Lissajous {
        amplitude: [f64; 2],
        frequency: [f64; 2],
        u: Vector3<f64>,
        v: Vector3<f64>,
    },
}

/// An oscillation added to a reference: `a · sin(2π f t + φ) · dir`, amplitude ramped in.
#[derive(Clone, Debug, PartialEq)]
pub struct Oscillation {
    /// m.
    pub amplitude: f64,
    /// Hz.
    pub frequency: f64,
    /// Unit vector, base frame.
    pub direction: Vector3<f64>,
    /// rad.
    pub phase_offset: f64,
    /// s (0 = none).
    pub ramp: f64,
}
