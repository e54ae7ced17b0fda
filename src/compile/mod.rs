//! Compiling: a checked script becomes an immutable schedule of phases, elements and actions that keeps its spans.

pub mod bridge;
mod json;
mod json_parts;
pub mod robot;
pub mod schedule;
pub mod trajectory;
