//! Captured values at tick time: taking a phase's captures when it starts (`at start`) or
//! ends, and reading them in references and conditions.

use super::ScheduleData;
use crate::check::program::{Action, CaptureRead, CaptureSource};
use crate::compile::schedule::Schedule;
use crate::control::ControlData;
use nalgebra::{UnitQuaternion, Vector3};

/// One capture's value, once taken: a pose (position and orientation, base frame) or a
/// number (SI). Overwritten each time its statement runs again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CaptureSlot {
    pub set: bool,
    /// When it was taken, s since the start of the run.
    pub t: f64,
    /// The phase that took it.
    pub phase: usize,
    pub position: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    pub value: f64,
}

impl CaptureSlot {
    pub const EMPTY: CaptureSlot = CaptureSlot {
        set: false,
        t: f64::NAN,
        phase: 0,
        position: Vector3::new(f64::NAN, f64::NAN, f64::NAN),
        orientation: UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0)),
        value: f64::NAN,
    };
}

impl Schedule {
    /// Takes the captures of phase `k` that are due now (`at_start`: those written `at start`,
    /// else the others), from the tip frames and the probes; each one taken is listed in
    /// `sd.captured_now`. Allocates nothing.
    pub(super) fn take_captures(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        probes: &[f64],
        k: usize,
        at_start: bool,
        t: f64,
    ) {
        let Some(phase) = self.phases.get(k) else {
            return;
        };
        for a in &phase.actions {
            let Action::Capture {
                capture,
                at_start: s,
            } = a.node
            else {
                continue;
            };
            if s != at_start {
                continue;
            }
            let (Some(def), Some(slot)) =
                (self.captures.get(capture.0), sd.captures.get_mut(capture.0))
            else {
                continue;
            };
            let tip = |arm: usize| {
                self.arms
                    .get(arm)
                    .map(|a| cdata.frames[a.tip_slot].pose)
                    .unwrap_or_else(nalgebra::Isometry3::identity)
            };
            match &def.source {
                CaptureSource::Pose { arm } | CaptureSource::Position { arm } => {
                    let p = tip(arm.0);
                    slot.position = p.translation.vector;
                    slot.orientation = p.rotation;
                    slot.value = f64::NAN;
                }
                CaptureSource::Probe { probe, .. } => {
                    slot.value = probes.get(probe.0).copied().unwrap_or(f64::NAN);
                }
            }
            slot.set = true;
            slot.t = t;
            slot.phase = k;
            if sd.captured_now.len() < sd.captured_now.capacity() {
                sd.captured_now.push(capture.0);
            }
        }
    }

    /// A capture read as a number (NaN before it is taken).
    pub(super) fn capture_number(&self, sd: &ScheduleData, read: &CaptureRead) -> f64 {
        match sd.captures.get(read.capture.0) {
            Some(s) if s.set => match read.axis {
                None => s.value,
                Some(i) => s.position[i],
            },
            _ => f64::NAN,
        }
    }
}
