//! The Cartesian 6-D spring-damper at a frame (quaternion orientation error), `τ = Jᵀ f`.

use super::{
    DampingRef, ElementLaw, ElementOutcome, JointReference, Layout, Tick, add_jacobian_transpose, calc_pose_error,
    calc_twist, check_matrix6,
};
use crate::control::error::ControlError;
use crate::control::saturation::WrenchLimit;
use nalgebra::{DMatrix, Dyn, Isometry3, Matrix, Matrix6, Storage, U6, Vector6};

/// A 6-D spring-damper at a frame: `f = K·e + B·(ẋ₀ − ẋ)` (or `−B·ẋ` against ground),
/// `τ = Jᵀ f` (Eqn 1.29), with the quaternion orientation error of [`calc_orientation_error`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CartesianSpringDamper {
    pub damping: DampingRef,
    /// Saturation of this element's own wrench.
    pub limit: Option<WrenchLimit>,
}

/// Per-tick parameters of a [`CartesianSpringDamper`].
#[derive(Clone, Debug, PartialEq)]
pub struct CartesianParams {
    /// Symmetric 6×6 stiffness, rows/columns `[x y z rx ry rz]` (N/m, N·m/rad, couplings allowed).
    pub stiffness: Matrix6<f64>,
    /// Symmetric 6×6 damping (N·s/m, N·m·s/rad).
    pub damping: Matrix6<f64>,
    /// Reference (virtual) pose x₀ in the base frame.
    pub reference: Isometry3<f64>,
    /// Reference twist ẋ₀ `[v; ω]`, used only with [`DampingRef::Reference`].
    pub reference_twist: Vector6<f64>,
}

impl CartesianParams {
    /// Diagonal gains about a reference pose, zero reference twist.
    pub fn diagonal(k: [f64; 6], b: [f64; 6], reference: Isometry3<f64>) -> Self {
        CartesianParams {
            stiffness: Matrix6::from_diagonal(&Vector6::from(k)),
            damping: Matrix6::from_diagonal(&Vector6::from(b)),
            reference,
            reference_twist: Vector6::zeros(),
        }
    }

    /// Rejects non-finite or non-symmetric gain matrices.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_matrix6("Cartesian stiffness", &self.stiffness)?;
        check_matrix6("Cartesian damping", &self.damping)?;
        Ok(())
    }
}

impl CartesianSpringDamper {
    /// The element's wrench at a frame with this pose and twist, before its own limit.
    pub fn calc_raw_wrench(
        &self,
        p: &CartesianParams,
        pose: &Isometry3<f64>,
        twist: &Vector6<f64>,
    ) -> Vector6<f64> {
        let e = calc_pose_error(&p.reference, pose);
        let v = match self.damping {
            DampingRef::Ground => -twist,
            DampingRef::Reference => p.reference_twist - twist,
        };
        p.stiffness * e + p.damping * v
    }

    /// The element's wrench after its own limit, and whether the limit clamped.
    pub fn calc_wrench(
        &self,
        p: &CartesianParams,
        pose: &Isometry3<f64>,
        twist: &Vector6<f64>,
    ) -> (Vector6<f64>, bool) {
        let mut w = self.calc_raw_wrench(p, pose, twist);
        let clamped = self.limit.as_ref().is_some_and(|l| l.apply(&mut w));
        (w, clamped)
    }

    /// Adds this element's joint torques `Jᵀ f` into `tau`; returns whether its limit clamped.
    pub fn add_torques<S: Storage<f64, U6, Dyn>>(
        &self,
        p: &CartesianParams,
        pose: &Isometry3<f64>,
        j: &Matrix<f64, U6, Dyn, S>,
        qdot: &[f64],
        tau: &mut [f64],
    ) -> bool {
        let twist = calc_twist(j, qdot);
        let (w, clamped) = self.calc_wrench(p, pose, &twist);
        add_jacobian_transpose(j, &w, tau);
        clamped
    }
}

impl ElementLaw for CartesianSpringDamper {
    const NAME: &'static str = "cartesian";
    type At = usize;
    type Params = CartesianParams;
    const FORCE_FEEDBACK: bool = false;

    fn validate(&self, frame: usize, layout: &Layout<'_>) -> Result<(), ControlError> {
        layout.frame_dofs(frame)?;
        if let Some(l) = &self.limit {
            l.validate()?;
        }
        Ok(())
    }

    fn check_params(
        &self,
        _: usize,
        _: &Layout<'_>,
        p: &CartesianParams,
    ) -> Result<(), ControlError> {
        p.validate()
    }

    fn check_sizes(
        &self,
        _: usize,
        _: &Layout<'_>,
        _: &CartesianParams,
    ) -> Result<(), ControlError> {
        Ok(())
    }

    fn apply(&self, frame: usize, p: &CartesianParams, tick: &mut Tick<'_>) -> ElementOutcome {
        let twist = tick.input.frame_twist(frame);
        let (w, clamped) = self.calc_wrench(p, &tick.input.frames[frame].pose, &twist);
        tick.add_wrench(frame, &w);
        ElementOutcome {
            clamped,
            degenerate: false,
        }
    }

    fn pose_impedance(p: &CartesianParams) -> Option<&CartesianParams> {
        Some(p)
    }

    fn pose_impedance_mut(p: &mut CartesianParams) -> Option<&mut CartesianParams> {
        Some(p)
    }

    fn joint_reference_mut(_: &mut CartesianParams) -> Option<JointReference<'_>> {
        None
    }

    fn task_stiffness(p: &CartesianParams) -> Option<&Matrix6<f64>> {
        Some(&p.stiffness)
    }

    fn reflected_task_stiffness_mut(_: &mut CartesianParams) -> Option<&mut Matrix6<f64>> {
        None
    }

    fn force_tracking_mut(_: &mut CartesianParams) -> Option<&mut super::ForceTrackingParams> {
        None
    }
}

impl_gains!(matrix CartesianParams: stiffness, damping);
