//! Inputs at tick time: one slot per `input`, which the backend writes before each tick (the
//! newest message, and when it arrived), and the readings conditions, references and retunes
//! take from it.

use super::ScheduleData;
use crate::check::program::{InputId, InputRead};
use crate::compile::schedule::Schedule;
use nalgebra::{UnitQuaternion, Vector3};

/// An input's newest value: a bool (1 or 0) or float in `value`, a pose in `position` and
/// `orientation` (base frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputSlot {
    /// Whether any message has arrived.
    pub received: bool,
    /// When the newest arrived, s since the start of the run.
    pub stamp: f64,
    pub value: f64,
    pub position: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
}

impl InputSlot {
    pub const EMPTY: InputSlot = InputSlot {
        received: false,
        stamp: f64::NAN,
        value: f64::NAN,
        position: Vector3::new(f64::NAN, f64::NAN, f64::NAN),
        orientation: UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0)),
    };

    /// A bool or float that arrived at `stamp`.
    pub fn number(value: f64, stamp: f64) -> InputSlot {
        InputSlot {
            received: true,
            stamp,
            value,
            ..InputSlot::EMPTY
        }
    }

    /// A pose that arrived at `stamp`.
    pub fn pose(position: Vector3<f64>, orientation: UnitQuaternion<f64>, stamp: f64) -> InputSlot {
        InputSlot {
            received: true,
            stamp,
            value: f64::NAN,
            position,
            orientation,
        }
    }
}

/// One recorded reading of an input: its name (`go`, or `target.x` for a coordinate of a
/// pose), the input and the axis.
#[derive(Clone, Debug)]
pub struct InputChannel {
    pub name: String,
    pub input: usize,
    pub axis: Option<usize>,
}

/// The readings the trace and the recording keep of the schedule's inputs: a bool or float
/// input's value, a pose input's x, y and z.
pub fn input_channels(schedule: &Schedule) -> Vec<InputChannel> {
    let mut out = Vec::new();
    for (input, d) in schedule.inputs.iter().enumerate() {
        let name = &d.name.node;
        if d.kind == crate::check::program::InputKind::Pose {
            for (axis, ax) in ["x", "y", "z"].iter().enumerate() {
                out.push(InputChannel {
                    name: format!("{name}.{ax}"),
                    input,
                    axis: Some(axis),
                });
            }
        } else {
            out.push(InputChannel {
                name: name.clone(),
                input,
                axis: None,
            });
        }
    }
    out
}

impl ScheduleData {
    /// A reading of input `input` (`axis` of a pose's position), NaN before its first value.
    pub fn input_reading(&self, input: usize, axis: Option<usize>) -> f64 {
        match self.inputs.get(input) {
            Some(s) if s.received => axis.map_or(s.value, |a| s.position[a]),
            _ => f64::NAN,
        }
    }
}

impl Schedule {
    /// An input read as a number (NaN before the first message).
    pub(super) fn input_number(&self, sd: &ScheduleData, read: &InputRead) -> f64 {
        sd.input_reading(read.input.0, read.axis)
    }

    /// Whether a bool input holds at this tick (false before its first message).
    pub(super) fn input_true(&self, sd: &ScheduleData, i: InputId) -> bool {
        sd.inputs
            .get(i.0)
            .is_some_and(|s| s.received && s.value > 0.5)
    }

    /// `stale(NAME)` at time `t`: never received, or older than the input's `max_age`.
    pub fn input_stale(&self, sd: &ScheduleData, i: InputId, t: f64) -> bool {
        let Some(s) = sd.inputs.get(i.0).filter(|s| s.received) else {
            return true;
        };
        let max_age = self.inputs.get(i.0).and_then(|d| d.max_age);
        max_age.is_some_and(|a| t - s.stamp > a + 1e-9)
    }

    /// A retuned gain's scale: the float input's value when the retune starts (1 without one;
    /// NaN before its first message, which the caller refuses).
    pub(super) fn gain_scale(&self, sd: &ScheduleData, scale: Option<InputId>) -> f64 {
        match scale {
            None => 1.0,
            Some(input) => self.input_number(sd, &InputRead { input, axis: None }),
        }
    }
}
