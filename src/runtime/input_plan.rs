//! Playing `--input NAME=VALUE@TIME` values into the input slots at tick time: each sample
//! arrives once its time has come, as a message would, and stays the newest until the next.

use crate::check::program::{InputSample, InputValue};
use crate::runtime::sequencer::InputSlot;
use nalgebra::UnitQuaternion;

/// The samples of a run, in time order, and how many have arrived.
#[derive(Clone, Debug, Default)]
pub struct InputPlayer {
    samples: Vec<InputSample>,
    next: usize,
}

impl InputPlayer {
    /// A player for `samples` (sorted here by time; samples at one time keep their order, so
    /// the last written wins).
    pub fn new(mut samples: Vec<InputSample>) -> InputPlayer {
        samples.sort_by(|a, b| a.t.total_cmp(&b.t));
        InputPlayer { samples, next: 0 }
    }

    /// Writes into `slots` every sample due at time `t` (s since the start of the run), with
    /// its own time as the arrival. Allocates nothing.
    pub fn play(&mut self, t: f64, slots: &mut [InputSlot]) {
        while let Some(s) = self.samples.get(self.next) {
            if s.t > t + 1e-9 {
                break;
            }
            if let Some(slot) = slots.get_mut(s.input.0) {
                *slot = match s.value {
                    InputValue::Number(v) => InputSlot::number(v, s.t),
                    InputValue::Position(p) => InputSlot::pose(p, UnitQuaternion::identity(), s.t),
                };
            }
            self.next += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::program::InputId;

    #[test]
    fn samples_arrive_in_time_order() {
        let s = |t: f64, v: f64| InputSample {
            input: InputId(0),
            t,
            value: InputValue::Number(v),
        };
        let mut p = InputPlayer::new(vec![s(2.0, 0.0), s(1.0, 1.0)]);
        let mut slots = [InputSlot::EMPTY];
        p.play(0.5, &mut slots);
        assert!(!slots[0].received);
        p.play(1.0, &mut slots);
        assert_eq!((slots[0].value, slots[0].stamp), (1.0, 1.0));
        p.play(2.5, &mut slots);
        assert_eq!((slots[0].value, slots[0].stamp), (0.0, 2.0));
    }
}
