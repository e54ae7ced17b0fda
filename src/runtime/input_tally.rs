//! What `summary.json` says of each input: how many values the loop took, when the first and
//! the last arrived, and for what share of the ticks it was stale. Counted from the input
//! slots after the backend wrote them, so both backends are counted alike.

use crate::check::program::InputId;
use crate::compile::schedule::Schedule;
use crate::runtime::sequencer::ScheduleData;
use serde::Serialize;

/// One input in `summary.json`'s `inputs`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InputRecord {
    pub name: String,
    /// `bool`, `float` or `pose`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub topic: String,
    /// The input's `max_age`, s (absent without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_age_s: Option<f64>,
    /// Values the loop took (messages that arrived within one tick count once).
    pub values: u64,
    /// Arrival of the first and of the newest value, s since the start (absent: none came).
    pub first_s: Option<f64>,
    pub last_s: Option<f64>,
    /// Share of the ticks at which `stale(NAME)` held (never received, or older than `max_age`).
    pub stale_share: f64,
}

#[derive(Clone, Copy, Debug)]
struct Counts {
    values: u64,
    first: Option<f64>,
    last: Option<f64>,
    stale_ticks: u64,
}

/// The per-input counts of a run, allocated once before the loop.
#[derive(Clone, Debug)]
pub struct InputTally {
    per: Vec<Counts>,
    ticks: u64,
}

impl InputTally {
    pub fn new(schedule: &Schedule) -> InputTally {
        let zero = Counts {
            values: 0,
            first: None,
            last: None,
            stale_ticks: 0,
        };
        InputTally {
            per: vec![zero; schedule.inputs.len()],
            ticks: 0,
        }
    }

    /// Counts the tick at `t`, after the backend wrote the input slots. Allocates nothing.
    pub fn update(&mut self, schedule: &Schedule, sd: &ScheduleData, t: f64) {
        if self.per.is_empty() {
            return;
        }
        self.ticks += 1;
        for (i, (c, slot)) in self.per.iter_mut().zip(&sd.inputs).enumerate() {
            if slot.received && c.last.is_none_or(|l| l.to_bits() != slot.stamp.to_bits()) {
                c.values += 1;
                c.first.get_or_insert(slot.stamp);
                c.last = Some(slot.stamp);
            }
            if schedule.input_stale(sd, InputId(i), t) {
                c.stale_ticks += 1;
            }
        }
    }

    /// The summary's records, in script order.
    pub fn records(&self, schedule: &Schedule) -> Vec<InputRecord> {
        schedule
            .inputs
            .iter()
            .zip(&self.per)
            .map(|(d, c)| InputRecord {
                name: d.name.node.clone(),
                kind: d.kind.word(),
                topic: d.topic.node.clone(),
                max_age_s: d.max_age,
                values: c.values,
                first_s: c.first,
                last_s: c.last,
                stale_share: if self.ticks == 0 {
                    1.0
                } else {
                    c.stale_ticks as f64 / self.ticks as f64
                },
            })
            .collect()
    }
}
