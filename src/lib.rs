//! imp: a language and runtime for scripting compositional impedance behaviours on torque-controlled robots.
//!
//! The pipeline is laid out as folders: [`syntax`] (text → AST) → [`check`] (lints and
//! diagnostics) → [`compile`] (checked AST → immutable schedule) → [`control`] (impedance
//! elements composed by superposition) → [`runtime`] (the tick loop) → [`backends`] (the Rapier
//! simulator and the ROS 2 bridge). [`model`] holds the robot model shared by all of them, and [`pipeline`] runs check → model →
//! compile for the CLI, the experiments and the tests.

pub mod backends;
pub mod check;
pub mod cli;
pub mod compile;
pub mod control;
pub mod diagnostics;
/// The thesis's experiments need the simulator.
#[cfg(feature = "sim")]
pub mod experiments;
pub mod fmt;
mod kinds;
pub mod lsp;
pub mod model;
pub mod pipeline;
pub mod rules;
pub mod runtime;
pub mod span;
/// `imp new`'s starter scripts place their table with the simulator's collision shapes.
#[cfg(feature = "sim")]
pub mod starter;
#[cfg(feature = "sim")]
pub mod sweep;
pub mod syntax;
