//! Control: the impedance element library, composed by superposition (thesis Eqn 2.3), with saturation and nullspace terms.
//!
//! Elements compute joint torques from a frame pose, its 6×n LOCAL_WORLD_ALIGNED Jacobian
//! (rows `[v; ω]`, columns = the chain's joints) and the chain's q, q̇. Their configuration is
//! fixed when the [`Controller`] is built; their parameters live in [`ControlData::params`] and
//! may change every tick (interpolation is the caller's job).
//!
//! A tick with a robot model: set `ControlData::q`/`qdot`, then
//! [`RobotBinding::calc_jdot_qdot`] (only if inertia shaping uses J̇q̇),
//! [`RobotBinding::calc_frames`], [`RobotBinding::calc_dynamics`] (only for inertia shaping),
//! then [`Controller::calc_torques`], which writes `ControlData::tau` and counts saturation
//! events in `ControlData::counts`. None of these allocate. The nullspace and inertia-shaping
//! elements decompose padded fixed-size matrices, so they handle chains of at most
//! [`MAX_FIXED_DOF`] joints (checked when the controller is built).

pub mod controller;
pub mod elements;
pub mod error;
pub mod fixed;
pub mod robot;
pub mod saturation;

pub use controller::{
    ChainDynamics, ChainSpec, ControlData, Controller, ControllerSpec, ElementKind, ElementParams,
    ElementSpec, FrameSpec, FrameState, SaturationCounts, TickReport,
};
pub use elements::{
    CartesianParams, CartesianSpringDamper, DampingRef, ElementLaw, ElementOutcome, FieldParams,
    FieldShape, Gains, ImpedanceNullspace, ImpedanceNullspaceParams, InertiaInputs, InertiaShaping,
    InertiaShapingParams, JointParams, JointReference, JointSpringDamper, KIND_NAMES,
    NullspaceDecomposition, NullspaceProjection, PinvThreshold, SingularFill, TaskAxes,
    TwoFrameParams, TwoFrameSpring, UnilateralField, calc_orientation_error, calc_pose_error,
};
pub use error::ControlError;
pub use fixed::MAX_FIXED_DOF;
pub use robot::{BindingScratch, RobotBinding, chain_spec};
pub use saturation::{Clamp3, RateLimit, TorqueClamp, WrenchLimit};
