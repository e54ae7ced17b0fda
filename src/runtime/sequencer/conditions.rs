//! When a phase is over: its duration, its `until` condition and its timeout.

use super::{ScheduleData, Signals};
use crate::check::program::Condition;
use crate::compile::schedule::Schedule;
use crate::control::ControlData;
use nalgebra::Vector3;

impl Schedule {
    /// `Some(timed_out)` when the current phase is over at time `t`.
    pub(super) fn phase_done(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        signals: &Signals,
        t: f64,
    ) -> Option<bool> {
        let phase = &self.phases[sd.phase];
        let tp = t - sd.phase_start;
        let eps = 1e-9;
        if let Some(d) = phase.duration
            && tp + eps >= d
        {
            return Some(false);
        }
        if let Some(c) = &phase.until
            && self.condition_holds(sd, cdata, signals, &c.node, tp, t)
        {
            return Some(false);
        }
        if let Some(to) = phase.timeout
            && tp + eps >= to
        {
            return Some(true);
        }
        None
    }

    pub(super) fn condition_holds(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        signals: &Signals,
        c: &Condition,
        tp: f64,
        t: f64,
    ) -> bool {
        match c {
            Condition::Any(cs) => cs
                .iter()
                .any(|c| self.condition_holds(sd, cdata, signals, &c.node, tp, t)),
            Condition::All(cs) => cs
                .iter()
                .all(|c| self.condition_holds(sd, cdata, signals, &c.node, tp, t)),
            Condition::Not(c) => !self.condition_holds(sd, cdata, signals, &c.node, tp, t),
            Condition::Time(d) => tp + 1e-9 >= *d,
            Condition::Elapsed(d) => t - sd.task_start + 1e-9 >= *d,
            Condition::Probe {
                probe,
                above,
                threshold,
            } => {
                let v = signals.probes.get(probe.0).copied().unwrap_or(f64::NAN);
                v.is_finite()
                    && if *above {
                        v > *threshold
                    } else {
                        v < *threshold
                    }
            }
            Condition::Distance { element, within } => self
                .distance(sd, cdata, element.0)
                .is_some_and(|d| d <= *within),
            Condition::Settled {
                element,
                within,
                speed,
            } => {
                let e = element.0;
                let close = self.distance(sd, cdata, e).is_some_and(|d| d <= *within);
                let slow = self.elements[e].arm.is_some_and(|a| {
                    let slot = self.arms[a].tip_slot;
                    let j = &cdata.frames[slot].jacobian;
                    let ch = &self.arms[a].chain;
                    let mut v = Vector3::<f64>::zeros();
                    for (c, &dof) in ch.dofs().iter().enumerate().take(j.ncols()) {
                        for r in 0..3 {
                            v[r] += j[(r, c)] * cdata.qdot[dof];
                        }
                    }
                    v.norm() <= *speed
                });
                if close && slow {
                    // Settled means it has stayed so for a tenth of a second.
                    let since = *sd.settle_since[e].get_or_insert(t);
                    t - since >= 0.1
                } else {
                    sd.settle_since[e] = None;
                    false
                }
            }
        }
    }
}
