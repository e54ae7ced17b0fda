//! Runtime: the fixed-rate tick loop that reads state, advances the schedule, computes torques and writes them to a backend.

pub mod backend;
pub mod bridge_stats;
pub mod columns;
mod feedback;
pub mod host;
pub mod input_plan;
pub mod input_tally;
pub mod live;
pub mod plots;
pub mod record;
pub mod rt;
pub mod run;
pub mod safety;
pub mod sequencer;
pub mod summary;
pub mod trace;
