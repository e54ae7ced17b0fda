//! What lowering an element to the controller needs and returns: the compiler's view of arms
//! and frames ([`LowerCx`]), the lowered element ([`Lowered`]), and the saturation conversions
//! the kinds share.

use crate::check::program::{ArmId, DampingMode, JointRef, LimitValue, PoseRef, Saturation};
use crate::control::{
    Clamp3, DampingRef, ElementKind, ElementParams, FieldParams, FieldShape, TorqueClamp,
    UnilateralField, WrenchLimit,
};

use super::FrameRef;

/// How an element's reference is produced each tick.
#[derive(Clone, Debug, PartialEq)]
pub enum RefPlan {
    /// A Cartesian reference, set when the element is switched on.
    Pose(PoseRef),
    /// A joint reference.
    Joint(JointRef),
    /// The element has no reference of its own (springs between frames, walls, fields).
    None,
}

/// One element lowered for the controller: where it acts and its law, its initial parameters
/// (references are filled in when it is switched on), its reference plan and its arm.
#[derive(Clone, Debug)]
pub struct Lowered {
    pub kind: ElementKind,
    pub params: ElementParams,
    pub reference: RefPlan,
    pub arm: Option<usize>,
}

/// The compiler's side of lowering: the controller's slots for arms and frames.
pub trait LowerCx {
    /// The frame slot of the arm's tip.
    fn tip_slot(&self, arm: ArmId) -> usize;
    /// The controller chain of the arm.
    fn chain(&self, arm: ArmId) -> usize;
    /// The arm's joint count.
    fn num_dof(&self, arm: ArmId) -> usize;
    /// The frame slot of a tip or named frame, adding a chain for a new named frame; `None`
    /// (reported) when the robot has no such frame.
    fn frame_slot(&mut self, f: &FrameRef) -> Option<usize>;
    /// Reports a problem with the element that does not stop it from being lowered.
    fn report(&mut self, message: String);
}

pub fn clamp3(v: &LimitValue, what: &str) -> Result<Clamp3, String> {
    match v {
        LimitValue::Norm(n) => Ok(Clamp3::Norm(*n)),
        LimitValue::PerAxis(a) if a.len() == 3 => Ok(Clamp3::PerAxis([a[0], a[1], a[2]])),
        LimitValue::PerAxis(a) => Err(format!(
            "a per-axis {what} limit needs 3 values, got {}",
            a.len()
        )),
    }
}

pub fn torque_clamp(v: &LimitValue, n: usize) -> Result<TorqueClamp, String> {
    match v {
        LimitValue::Norm(m) => Ok(TorqueClamp::Norm(*m)),
        LimitValue::PerAxis(a) if a.len() == n => {
            Ok(TorqueClamp::PerAxis(a.iter().copied().collect()))
        }
        LimitValue::PerAxis(a) => Err(format!(
            "a per-joint torque limit needs {n} values, got {}",
            a.len()
        )),
    }
}

pub fn wrench_limit(s: &Saturation) -> Result<Option<WrenchLimit>, String> {
    if s.force.is_none() && s.torque.is_none() {
        return Ok(None);
    }
    Ok(Some(WrenchLimit {
        force: s.force.as_ref().map(|v| clamp3(v, "force")).transpose()?,
        torque: s.torque.as_ref().map(|v| clamp3(v, "torque")).transpose()?,
    }))
}

pub fn damping_ref(m: DampingMode) -> DampingRef {
    match m {
        DampingMode::Ground => DampingRef::Ground,
        DampingMode::Reference => DampingRef::Reference,
    }
}

/// Walls and fields are one unilateral law with a plane or a sphere.
pub(super) fn lower_field(
    arm: ArmId,
    shape: FieldShape,
    stiffness: f64,
    damping: f64,
    sat: &Saturation,
    cx: &mut dyn LowerCx,
) -> Result<Lowered, String> {
    let limit = sat.force.as_ref().map(|v| clamp3(v, "force")).transpose()?;
    Ok(Lowered {
        kind: ElementKind::Field {
            frame: cx.tip_slot(arm),
            element: UnilateralField { limit },
        },
        params: ElementParams::Field(FieldParams {
            shape,
            stiffness,
            damping,
        }),
        reference: RefPlan::None,
        arm: Some(arm.0),
    })
}
