//! A spring-damper along the line between two frame origins, possibly on two chains.

use super::{CartesianParams, ElementLaw, ElementOutcome, JointReference, Layout, Tick};
use crate::control::error::{ControlError, check_nonneg};
use crate::control::saturation::Clamp3;
use nalgebra::{DMatrix, Matrix6, Vector3};

/// A spring-damper along the line between two frame origins, possibly on two chains:
/// `f_a = (k(‖d‖ − L) + b·d̂·(v_b − v_a))·d̂` with `d = p_b − p_a`, and `f_b = −f_a`.
/// Each chain gets `J_linᵀ f` of its own frame. With frames closer than 1e-12 m the direction
/// is undefined and the force is zero.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TwoFrameSpring {
    /// Saturation of the force magnitude (or per axis).
    pub limit: Option<Clamp3>,
}

/// Per-tick parameters of a [`TwoFrameSpring`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoFrameParams {
    /// N/m.
    pub stiffness: f64,
    /// N·s/m, acting on the rate of change of the distance.
    pub damping: f64,
    /// Rest length L (m): stretched beyond it the spring pulls the frames together, compressed it pushes them apart.
    pub rest_length: f64,
}

impl TwoFrameParams {
    /// Rejects negative or non-finite values.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_nonneg("two-frame stiffness", self.stiffness)?;
        check_nonneg("two-frame damping", self.damping)?;
        check_nonneg("two-frame rest length", self.rest_length)
    }
}

impl TwoFrameSpring {
    /// The force on frame a (frame b gets the negative) and whether the limit clamped.
    pub fn calc_force(
        &self,
        p: &TwoFrameParams,
        pos_a: &Vector3<f64>,
        vel_a: &Vector3<f64>,
        pos_b: &Vector3<f64>,
        vel_b: &Vector3<f64>,
    ) -> (Vector3<f64>, bool) {
        let d = pos_b - pos_a;
        let len = d.norm();
        if len < 1e-12 {
            return (Vector3::zeros(), false);
        }
        let dir = d / len;
        let rate = dir.dot(&(vel_b - vel_a));
        let mut f = dir * (p.stiffness * (len - p.rest_length) + p.damping * rate);
        let clamped = self.limit.as_ref().is_some_and(|l| l.apply(&mut f));
        (f, clamped)
    }
}

impl ElementLaw for TwoFrameSpring {
    const NAME: &'static str = "two-frame";
    type At = (usize, usize);
    type Params = TwoFrameParams;
    const FORCE_FEEDBACK: bool = false;

    fn validate(&self, (a, b): (usize, usize), layout: &Layout<'_>) -> Result<(), ControlError> {
        layout.frame_dofs(a)?;
        layout.frame_dofs(b)?;
        if let Some(l) = &self.limit {
            l.validate("two-frame force limit")?;
        }
        Ok(())
    }

    fn check_params(
        &self,
        _: (usize, usize),
        _: &Layout<'_>,
        p: &TwoFrameParams,
    ) -> Result<(), ControlError> {
        p.validate()
    }

    fn check_sizes(
        &self,
        _: (usize, usize),
        _: &Layout<'_>,
        _: &TwoFrameParams,
    ) -> Result<(), ControlError> {
        Ok(())
    }

    fn apply(
        &self,
        (a, b): (usize, usize),
        p: &TwoFrameParams,
        tick: &mut Tick<'_>,
    ) -> ElementOutcome {
        let (ta, tb) = (tick.input.frame_twist(a), tick.input.frame_twist(b));
        let pa = tick.input.frames[a].pose.translation.vector;
        let pb = tick.input.frames[b].pose.translation.vector;
        let va = ta.fixed_rows::<3>(0).into_owned();
        let vb = tb.fixed_rows::<3>(0).into_owned();
        let (f, clamped) = self.calc_force(p, &pa, &va, &pb, &vb);
        tick.add_force(a, &f);
        tick.add_force(b, &-f);
        ElementOutcome {
            clamped,
            degenerate: false,
        }
    }

    fn pose_impedance(_: &TwoFrameParams) -> Option<&CartesianParams> {
        None
    }

    fn pose_impedance_mut(_: &mut TwoFrameParams) -> Option<&mut CartesianParams> {
        None
    }

    fn joint_reference_mut(_: &mut TwoFrameParams) -> Option<JointReference<'_>> {
        None
    }

    fn task_stiffness(_: &TwoFrameParams) -> Option<&Matrix6<f64>> {
        None
    }

    fn reflected_task_stiffness_mut(_: &mut TwoFrameParams) -> Option<&mut Matrix6<f64>> {
        None
    }

    fn force_tracking_mut(_: &mut TwoFrameParams) -> Option<&mut super::ForceTrackingParams> {
        None
    }
}

impl_gains!(scalar TwoFrameParams: stiffness, damping);
