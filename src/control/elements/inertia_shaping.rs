//! Inertia shaping with force feedback at a frame (Eqn 1.27).

use super::{
    CartesianParams, DampingRef, ElementLaw, ElementOutcome, JointReference, Layout, TaskAxes, Tick,
    add_jacobian_transpose, calc_pose_error, calc_twist,
};
use crate::control::error::ControlError;
use crate::control::fixed::{MAX_FIXED_DOF, MatN, calc_spd_inverse};
use crate::control::saturation::TorqueClamp;
use nalgebra::{DMatrix, Dyn, Isometry3, Matrix, Matrix6, Storage, U6, Vector6};

/// Cartesian impedance with a desired endpoint inertia M_x,d, using force feedback (Eqn 1.27):
/// `τ = Jᵀ M_x M_x,d⁻¹ [K e + B(ẋ₀ − ẋ)] + Jᵀ M_x [J M_q⁻¹ h − J̇q̇] + Jᵀ [M_x M_x,d⁻¹ − I] f_ext`
/// over the task axes, where `h = C q̇ + g`. The bias and `J̇q̇` terms are optional. Chains up to
/// [`MAX_FIXED_DOF`] joints (fixed-size decompositions, no allocation). If `J M_q⁻¹ Jᵀ` or
/// M_x,d cannot be inverted (a singular pose) it falls back to the plain impedance `Jᵀ f`
/// (M_x,d = M_x) and reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct InertiaShaping {
    pub task: TaskAxes,
    pub damping: DampingRef,
    /// Include `J M_q⁻¹ (C q̇ + g)` (needs the bias input).
    pub use_bias: bool,
    /// Include `−J̇ q̇` (needs that input).
    pub use_jdot: bool,
    pub limit: Option<TorqueClamp>,
}

/// Per-tick parameters of [`InertiaShaping`].
#[derive(Clone, Debug, PartialEq)]
pub struct InertiaShapingParams {
    pub impedance: CartesianParams,
    /// Desired endpoint inertia M_x,d (6×6, task block used), symmetric positive definite.
    pub desired_inertia: Matrix6<f64>,
}

/// Per-tick model quantities the inertia-shaping law needs.
#[derive(Clone, Copy, Debug)]
pub struct InertiaInputs<'a> {
    /// Joint-space mass matrix of the chain, n×n.
    pub mass_matrix: &'a DMatrix<f64>,
    /// `C q̇ + g` for the chain (RNEA), if `use_bias`.
    pub bias: Option<&'a [f64]>,
    /// `J̇ q̇` at the frame, if `use_jdot`.
    pub jdot_qdot: Option<Vector6<f64>>,
    /// Measured external wrench at the frame (force feedback).
    pub wrench_ext: Vector6<f64>,
}

impl InertiaShaping {
    /// Rejects chains longer than [`MAX_FIXED_DOF`].
    pub fn validate(&self, n: usize) -> Result<(), ControlError> {
        if n > MAX_FIXED_DOF {
            return Err(ControlError::TooManyDofs {
                what: "inertia shaping".into(),
                max: MAX_FIXED_DOF,
                got: n,
            });
        }
        if let Some(l) = &self.limit {
            l.validate("inertia-shaping torque limit", n)?;
        }
        Ok(())
    }

    /// Writes the chain torques into `out` (length n).
    #[allow(clippy::too_many_arguments)]
    pub fn calc_torques<S: Storage<f64, U6, Dyn>>(
        &self,
        p: &InertiaShapingParams,
        pose: &Isometry3<f64>,
        j: &Matrix<f64, U6, Dyn, S>,
        qdot: &[f64],
        inputs: &InertiaInputs<'_>,
        out: &mut [f64],
    ) -> ElementOutcome {
        let n = out.len();
        let mask = Vector6::from_fn(|r, _| if self.task.0[r] { 1.0 } else { 0.0 });
        let twist = calc_twist(j, qdot);
        let e = calc_pose_error(&p.impedance.reference, pose);
        let v = match self.damping {
            DampingRef::Ground => -twist,
            DampingRef::Reference => p.impedance.reference_twist - twist,
        };
        let f_imp = (p.impedance.stiffness * e + p.impedance.damping * v).component_mul(&mask);
        out.iter_mut().for_each(|t| *t = 0.0);
        let mut outcome = ElementOutcome::default();

        let shaped = (|| {
            let mut mq = MatN::zeros();
            for r in 0..n {
                for c in 0..n {
                    mq[(r, c)] = inputs.mass_matrix[(r, c)];
                }
            }
            let minv = calc_spd_inverse(&mq, n)?;
            // Task-masked Jacobian, 6×N.
            let mut jt = crate::control::fixed::Mat6xN::zeros();
            for r in 0..6 {
                if self.task.0[r] {
                    for c in 0..n {
                        jt[(r, c)] = j[(r, c)];
                    }
                }
            }
            let unused = Matrix6::from_diagonal(&mask.map(|m| 1.0 - m));
            let a = jt * minv * jt.transpose() + unused;
            let mx = a.try_inverse()? - unused;
            let mxd_inv = (p.desired_inertia.component_mul(&(mask * mask.transpose())) + unused)
                .try_inverse()?
                - unused;
            let ratio = mx * mxd_inv;
            let mut f = ratio * f_imp;
            if self.use_bias
                && let Some(h) = inputs.bias
            {
                let mut hv = nalgebra::SVector::<f64, MAX_FIXED_DOF>::zeros();
                for (k, x) in h.iter().enumerate().take(n) {
                    hv[k] = *x;
                }
                f += mx * (jt * (minv * hv));
            }
            if self.use_jdot
                && let Some(jd) = inputs.jdot_qdot
            {
                f -= mx * jd.component_mul(&mask);
            }
            let fext = inputs.wrench_ext.component_mul(&mask);
            f += ratio * fext - fext;
            Some(f)
        })();
        let f = match shaped {
            Some(f) if f.iter().all(|x| x.is_finite()) => f,
            _ => {
                outcome.degenerate = true;
                f_imp
            }
        };
        add_jacobian_transpose(j, &f, out);
        outcome.clamped = self.limit.as_ref().is_some_and(|l| l.apply(out));
        outcome
    }
}

impl ElementLaw for InertiaShaping {
    const NAME: &'static str = "inertia-shaping";
    type At = usize;
    type Params = InertiaShapingParams;
    const FORCE_FEEDBACK: bool = true;

    fn validate(&self, frame: usize, layout: &Layout<'_>) -> Result<(), ControlError> {
        InertiaShaping::validate(self, layout.frame_dofs(frame)?)
    }

    fn check_params(
        &self,
        _: usize,
        _: &Layout<'_>,
        p: &InertiaShapingParams,
    ) -> Result<(), ControlError> {
        p.impedance.validate()
    }

    fn check_sizes(
        &self,
        _: usize,
        _: &Layout<'_>,
        _: &InertiaShapingParams,
    ) -> Result<(), ControlError> {
        Ok(())
    }

    fn apply(&self, frame: usize, p: &InertiaShapingParams, tick: &mut Tick<'_>) -> ElementOutcome {
        let chain = tick.input.frame_chain(frame);
        let n = tick.input.layout.chains[chain].dofs.len();
        tick.add_chain_torques(chain, n, |input, out| {
            let fs = &input.frames[frame];
            let dynamics = &input.dynamics[chain];
            let inputs = InertiaInputs {
                mass_matrix: &dynamics.mass_matrix,
                bias: Some(dynamics.bias.as_slice()),
                jdot_qdot: Some(fs.jdot_qdot),
                wrench_ext: fs.wrench_ext,
            };
            self.calc_torques(
                p,
                &fs.pose,
                &fs.jacobian.fixed_rows::<6>(0),
                input.chain_qdot[chain].as_slice(),
                &inputs,
                out,
            )
        })
    }

    fn pose_impedance(p: &InertiaShapingParams) -> Option<&CartesianParams> {
        Some(&p.impedance)
    }

    fn pose_impedance_mut(p: &mut InertiaShapingParams) -> Option<&mut CartesianParams> {
        Some(&mut p.impedance)
    }

    fn joint_reference_mut(_: &mut InertiaShapingParams) -> Option<JointReference<'_>> {
        None
    }

    fn task_stiffness(_: &InertiaShapingParams) -> Option<&Matrix6<f64>> {
        None
    }

    fn reflected_task_stiffness_mut(_: &mut InertiaShapingParams) -> Option<&mut Matrix6<f64>> {
        None
    }

    fn force_tracking_mut(_: &mut InertiaShapingParams) -> Option<&mut super::ForceTrackingParams> {
        None
    }
}

impl_gains!(matrix InertiaShapingParams: impedance.stiffness, impedance.damping);
