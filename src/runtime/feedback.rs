//! Force feedback for the kinds that read it (`ElementLaw::FORCE_FEEDBACK`: inertia shaping, Eqn 1.27): each tick, J̇q̇ of the frames, the chain dynamics of the plant (without gravity, with the script's armature) and the measured tip wrenches.

use super::backend::{Backend, BackendFault};
use crate::compile::schedule::Schedule;
use crate::control::{BindingScratch, ControlData, ControlError};
use crate::model::{Data, Model};

/// Buffers of the feedback step, allocated once before the first tick.
pub(super) struct Feedback {
    scratch: BindingScratch,
    /// The script's armature per model degree of freedom (kg·m²).
    armature: Vec<f64>,
    wrench: [f64; 6],
}

impl Feedback {
    /// `Some` when an element of `schedule` feeds back measured forces.
    pub(super) fn new(schedule: &Schedule, model: &Model) -> Option<Feedback> {
        let needed = schedule
            .elements
            .iter()
            .any(|e| e.initial.needs_force_feedback());
        if !needed {
            return None;
        }
        let armature = model
            .dof_names()
            .iter()
            .map(|j| {
                schedule
                    .robot
                    .armature
                    .iter()
                    .find(|(n, _)| n == j)
                    .map_or(0.0, |x| x.1)
            })
            .collect();
        Some(Feedback {
            scratch: schedule.binding.make_scratch(model),
            armature,
            wrench: [0.0; 6],
        })
    }

    /// Before the frames are computed: J̇q̇ (it runs the kinematics at perturbed configurations;
    /// the frames step then recomputes them at q).
    pub(super) fn calc_before_frames(
        &mut self,
        schedule: &Schedule,
        model: &Model,
        mdata: &mut Data,
        cdata: &mut ControlData,
    ) -> Result<(), ControlError> {
        schedule
            .binding
            .calc_jdot_qdot(model, mdata, cdata, &mut self.scratch)
    }

    /// After the frames: the chain dynamics and each arm's measured tip wrench.
    pub(super) fn calc_after_frames(
        &mut self,
        schedule: &Schedule,
        model: &Model,
        mdata: &mut Data,
        cdata: &mut ControlData,
        backend: &mut dyn Backend,
    ) -> Result<(), BackendFault> {
        schedule
            .binding
            .calc_plant_dynamics(model, mdata, cdata, false, &self.armature)
            .map_err(|e| BackendFault::new("imp::feedback", format!("dynamics: {e}")))?;
        for (a, arm) in schedule.arms.iter().enumerate() {
            if !backend.read_tip_wrench(a, &mut self.wrench)? {
                return Err(BackendFault::new(
                    "imp::no-force-sensor",
                    format!(
                        "the `{}` backend has no force/torque sensor at arm `{}`'s tip, which inertia shaping needs",
                        backend.name(),
                        arm.name
                    ),
                ));
            }
            if let Some(fs) = cdata.frames.get_mut(arm.tip_slot) {
                for (k, w) in self.wrench.iter().enumerate() {
                    fs.wrench_ext[k] = *w;
                }
            }
        }
        Ok(())
    }
}
