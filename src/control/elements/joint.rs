//! The joint spring-damper on a chain, `τ = K_q(q₀ − q) − B_q q̇` (Eqn 2.4).

use super::{
    CartesianParams, DampingRef, ElementLaw, ElementOutcome, Gains, JointReference, Layout, Tick,
    lerp_into,
};
use crate::control::error::{ControlError, check_len};
use crate::control::saturation::TorqueClamp;
use nalgebra::{DMatrix, DVector, Matrix6};

/// A joint-space spring-damper `τ = K_q(q₀ − q) − B_q q̇` (Eqn 2.4), or `B_q(q̇₀ − q̇)` against the reference.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointSpringDamper {
    pub damping: DampingRef,
    /// Saturation of this element's own torque vector.
    pub limit: Option<TorqueClamp>,
}

/// Per-tick parameters of a joint spring-damper (also the inner impedance of a nullspace projection).
#[derive(Clone, Debug, PartialEq)]
pub struct JointParams {
    /// n×n stiffness K_q (N·m/rad).
    pub stiffness: DMatrix<f64>,
    /// n×n damping B_q (N·m·s/rad).
    pub damping: DMatrix<f64>,
    /// Reference joint positions q₀.
    pub reference: DVector<f64>,
    /// Reference joint velocities q̇₀, used only with [`DampingRef::Reference`].
    pub reference_velocity: DVector<f64>,
}

impl JointParams {
    /// Diagonal gains about `q0`, zero reference velocity.
    pub fn diagonal(k: &[f64], b: &[f64], q0: &[f64]) -> Self {
        JointParams {
            stiffness: DMatrix::from_diagonal(&DVector::from_column_slice(k)),
            damping: DMatrix::from_diagonal(&DVector::from_column_slice(b)),
            reference: DVector::from_column_slice(q0),
            reference_velocity: DVector::zeros(q0.len()),
        }
    }

    /// Its reference positions and velocities, where the sequencer writes them.
    pub fn joint_reference(&mut self) -> JointReference<'_> {
        JointReference {
            position: &mut self.reference,
            velocity: Some(&mut self.reference_velocity),
        }
    }

    /// Checks every size against a chain of `n` joints and that the values are finite.
    pub fn validate(&self, n: usize) -> Result<(), ControlError> {
        self.check_sizes(n)?;
        let all = self
            .stiffness
            .iter()
            .chain(self.damping.iter())
            .chain(self.reference.iter())
            .chain(self.reference_velocity.iter());
        for x in all {
            if !x.is_finite() {
                return Err(ControlError::BadValue {
                    what: "joint impedance parameter".into(),
                    value: *x,
                });
            }
        }
        Ok(())
    }

    /// Writes `K(q₀ − q) − B q̇` (or `B(q̇₀ − q̇)`) into `out`. Sizes must already be checked.
    pub fn calc_torques(&self, damping: DampingRef, q: &[f64], qdot: &[f64], out: &mut [f64]) {
        let n = out.len();
        for (r, o) in out.iter_mut().enumerate() {
            let mut t = 0.0;
            for c in 0..n {
                let dq = self.reference[c] - q[c];
                let dv = match damping {
                    DampingRef::Ground => -qdot[c],
                    DampingRef::Reference => self.reference_velocity[c] - qdot[c],
                };
                t += self.stiffness[(r, c)] * dq + self.damping[(r, c)] * dv;
            }
            *o = t;
        }
    }
}

impl JointSpringDamper {
    /// Writes this element's joint torques into `out` (length n) after its own limit; returns whether it clamped.
    pub fn calc_torques(&self, p: &JointParams, q: &[f64], qdot: &[f64], out: &mut [f64]) -> bool {
        p.calc_torques(self.damping, q, qdot, out);
        self.limit.as_ref().is_some_and(|l| l.apply(out))
    }
}

impl JointParams {
    /// Checks every size against a chain of `n` joints (no value checks, allocation-free on success).
    pub fn check_sizes(&self, n: usize) -> Result<(), ControlError> {
        check_len("joint stiffness rows", n, self.stiffness.nrows())?;
        check_len("joint stiffness columns", n, self.stiffness.ncols())?;
        check_len("joint damping rows", n, self.damping.nrows())?;
        check_len("joint damping columns", n, self.damping.ncols())?;
        check_len("joint reference", n, self.reference.len())?;
        check_len("joint reference velocity", n, self.reference_velocity.len())
    }
}

impl ElementLaw for JointSpringDamper {
    const NAME: &'static str = "joint";
    type At = usize;
    type Params = JointParams;
    const FORCE_FEEDBACK: bool = false;

    fn validate(&self, chain: usize, layout: &Layout<'_>) -> Result<(), ControlError> {
        let n = layout.chain_dofs(chain)?;
        if let Some(l) = &self.limit {
            l.validate("joint element torque limit", n)?;
        }
        Ok(())
    }

    fn check_params(
        &self,
        chain: usize,
        layout: &Layout<'_>,
        p: &JointParams,
    ) -> Result<(), ControlError> {
        p.validate(layout.chain_dofs(chain)?)
    }

    fn check_sizes(
        &self,
        chain: usize,
        layout: &Layout<'_>,
        p: &JointParams,
    ) -> Result<(), ControlError> {
        p.check_sizes(layout.chain_dofs(chain)?)
    }

    fn apply(&self, chain: usize, p: &JointParams, tick: &mut Tick<'_>) -> ElementOutcome {
        let n = tick.input.layout.chains[chain].dofs.len();
        tick.add_chain_torques(chain, n, |input, out| ElementOutcome {
            clamped: self.calc_torques(
                p,
                input.chain_q[chain].as_slice(),
                input.chain_qdot[chain].as_slice(),
                out,
            ),
            degenerate: false,
        })
    }

    fn pose_impedance(_: &JointParams) -> Option<&CartesianParams> {
        None
    }

    fn pose_impedance_mut(_: &mut JointParams) -> Option<&mut CartesianParams> {
        None
    }

    fn joint_reference_mut(p: &mut JointParams) -> Option<JointReference<'_>> {
        Some(p.joint_reference())
    }

    fn task_stiffness(_: &JointParams) -> Option<&Matrix6<f64>> {
        None
    }

    fn reflected_task_stiffness_mut(_: &mut JointParams) -> Option<&mut Matrix6<f64>> {
        None
    }

    fn force_tracking_mut(_: &mut JointParams) -> Option<&mut super::ForceTrackingParams> {
        None
    }
}

impl Gains for JointParams {
    fn gains(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        (self.stiffness.clone(), self.damping.clone())
    }

    fn read_gains_into(&self, k: &mut DMatrix<f64>, b: &mut DMatrix<f64>) {
        k.copy_from(&self.stiffness);
        b.copy_from(&self.damping);
    }

    fn write_interpolated(
        &mut self,
        from: (&DMatrix<f64>, &DMatrix<f64>),
        to: (&DMatrix<f64>, &DMatrix<f64>),
        s: f64,
    ) {
        lerp_into(self.stiffness.iter_mut(), from.0, to.0, s);
        lerp_into(self.damping.iter_mut(), from.1, to.1, s);
    }
}
