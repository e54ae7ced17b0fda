//! A constant wrench at a frame: a feedforward force and torque, `τ = Jᵀ [f; m]`.

use super::{CartesianParams, ElementLaw, ElementOutcome, JointReference, Layout, Tick};
use crate::control::error::ControlError;
use crate::control::saturation::WrenchLimit;
use nalgebra::{DMatrix, Matrix6, Vector6};

/// A wrench `[f; m]` (N, N·m, base frame) applied at a frame whatever its pose or motion.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ConstantWrench {
    /// Saturation of this element's own wrench.
    pub limit: Option<WrenchLimit>,
}

/// Per-tick parameters of a [`ConstantWrench`].
#[derive(Clone, Debug, PartialEq)]
pub struct WrenchParams {
    /// `[fx, fy, fz, mx, my, mz]` in N and N·m, LOCAL_WORLD_ALIGNED.
    pub wrench: Vector6<f64>,
}

impl ElementLaw for ConstantWrench {
    const NAME: &'static str = "wrench";
    type At = usize;
    type Params = WrenchParams;
    const FORCE_FEEDBACK: bool = false;

    fn validate(&self, frame: usize, layout: &Layout<'_>) -> Result<(), ControlError> {
        layout.frame_dofs(frame)?;
        if let Some(l) = &self.limit {
            l.validate()?;
        }
        Ok(())
    }

    fn check_params(&self, _: usize, _: &Layout<'_>, p: &WrenchParams) -> Result<(), ControlError> {
        match p.wrench.iter().find(|x| !x.is_finite()) {
            Some(x) => Err(ControlError::BadValue {
                what: "wrench".into(),
                value: *x,
            }),
            None => Ok(()),
        }
    }

    fn check_sizes(&self, _: usize, _: &Layout<'_>, _: &WrenchParams) -> Result<(), ControlError> {
        Ok(())
    }

    fn apply(&self, frame: usize, p: &WrenchParams, tick: &mut Tick<'_>) -> ElementOutcome {
        let mut w = p.wrench;
        let clamped = self.limit.as_ref().is_some_and(|l| l.apply(&mut w));
        tick.add_wrench(frame, &w);
        ElementOutcome {
            clamped,
            degenerate: false,
        }
    }

    fn pose_impedance(_: &WrenchParams) -> Option<&CartesianParams> {
        None
    }

    fn pose_impedance_mut(_: &mut WrenchParams) -> Option<&mut CartesianParams> {
        None
    }

    fn joint_reference_mut(_: &mut WrenchParams) -> Option<JointReference<'_>> {
        None
    }

    fn task_stiffness(_: &WrenchParams) -> Option<&Matrix6<f64>> {
        None
    }

    fn reflected_task_stiffness_mut(_: &mut WrenchParams) -> Option<&mut Matrix6<f64>> {
        None
    }

    fn force_tracking_mut(_: &mut WrenchParams) -> Option<&mut super::ForceTrackingParams> {
        None
    }
}

/// A constant wrench has no stiffness or damping: its gains are empty (0×0) and a phase change
/// blends nothing.
impl super::Gains for WrenchParams {
    fn gains(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0))
    }

    fn read_gains_into(&self, _: &mut DMatrix<f64>, _: &mut DMatrix<f64>) {}

    fn write_interpolated(
        &mut self,
        _: (&DMatrix<f64>, &DMatrix<f64>),
        _: (&DMatrix<f64>, &DMatrix<f64>),
        _: f64,
    ) {
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::elements::{TickInputs, add_jacobian_transpose};
    use crate::control::{ChainSpec, FrameSpec, FrameState};
    use nalgebra::{DVector, Isometry3};

    #[test]
    fn adds_its_wrench_to_the_frame_sum_whatever_the_motion() {
        let chains = [ChainSpec {
            name: "arm".into(),
            dofs: vec![0, 1],
        }];
        let frames = [FrameSpec {
            name: "tip".into(),
            chain: 0,
            limit: None,
            force_step: None,
        }];
        let states = [FrameState {
            pose: Isometry3::translation(0.3, 0.0, 0.2),
            jacobian: DMatrix::from_element(6, 2, 1.0),
            jdot_qdot: Vector6::zeros(),
            wrench_ext: Vector6::zeros(),
        }];
        let q = [DVector::from_element(2, 0.4)];
        let mut frame_wrench = [Vector6::zeros()];
        let mut chain_tau = [DVector::zeros(2)];
        let mut scratch = DVector::zeros(2);
        let mut tick = Tick {
            input: TickInputs {
                layout: Layout {
                    chains: &chains,
                    frames: &frames,
                },
                frames: &states,
                dynamics: &[],
                chain_q: &q,
                chain_qdot: &q,
            },
            frame_wrench: &mut frame_wrench,
            chain_tau: &mut chain_tau,
            scratch: &mut scratch,
        };
        let p = WrenchParams {
            wrench: Vector6::new(0.0, 0.0, -10.0, 0.0, 0.5, 0.0),
        };
        let o = ConstantWrench::default().apply(0, &p, &mut tick);
        assert_eq!(o, ElementOutcome::default());
        assert_eq!(frame_wrench[0], p.wrench);
        let limited = ConstantWrench {
            limit: Some(WrenchLimit::force_norm(4.0)),
        };
        let mut w = p.wrench;
        assert!(limited.limit.as_ref().unwrap().apply(&mut w));
        let mut tau = [0.0; 2];
        add_jacobian_transpose(&states[0].jacobian.fixed_rows::<6>(0), &w, &mut tau);
        assert!((tau[0] - (-4.0 + 0.5)).abs() < 1e-12);
    }
}
