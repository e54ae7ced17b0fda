//! Runtime: the fixed-rate tick loop that reads state, advances the schedule, computes torques and writes them to a backend.

pub mod plots;
pub mod safety;
pub mod summary;
pub mod trace;
