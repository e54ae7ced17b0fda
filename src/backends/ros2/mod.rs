//! The ROS 2 bridge: drives a torque-controlled robot over DDS (ros2-client), with joint-state
//! mapping, torque and rate limits, a latched watchdog and run statistics.
//!
//! The pure parts ([`limits`], [`watchdog`], [`state`], [`stats`], [`msg`]) have no DDS in
//! them; [`bridge::Bridge`] puts them on a node, and [`robot::RobotEndpoint`] is the robot's
//! side of the same configuration (for serving a simulator as a ROS 2 robot).
//!
//! One control tick, for a run loop:
//!
//! ```no_run
//! use imp::backends::ros2::{Bridge, BridgeConfig};
//! use std::time::{Duration, Instant};
//!
//! let joints: Vec<String> = (1..=7).map(|i| format!("left_j{i}")).collect();
//! let mut config = BridgeConfig::new(joints);
//! config.loopback_only = true;
//! let mut bridge = Bridge::new(config).map_err(|d| d.render(100))?;
//! bridge.wait_for_peers(Duration::from_secs(10));
//! bridge.wait_for_first_state(Duration::from_secs(10)).map_err(|d| d.render(100))?;
//! let mut tau = vec![0.0; bridge.num_joints()];
//! let start = Instant::now();
//! for k in 1..=1000u32 {
//!     let read = bridge.read_state().map_err(|d| d.render(100))?;
//!     if let Some(state) = bridge.state() {
//!         // The controller writes `tau` from `state.q` and `state.qd` here.
//!         tau.iter_mut().zip(&state.qd).for_each(|(t, v)| *t = -2.0 * v);
//!     }
//!     // While the watchdog is latched this sends the safe torque instead of `tau`.
//!     bridge.send_torque(&tau).map_err(|d| d.render(100))?;
//!     if read.watchdog_tripped() {
//!         break; // stop the run with a clear message and a non-zero exit
//!     }
//!     let next = start + Duration::from_millis(k.into());
//!     match next.checked_duration_since(Instant::now()) {
//!         Some(wait) => std::thread::sleep(wait),
//!         None => bridge.record_overrun(),
//!     }
//! }
//! println!("{}", bridge.stats().summary_lines().join("\n"));
//! # Ok::<(), String>(())
//! ```

pub mod bridge;
pub mod config;
pub mod driven;
pub mod fault;
pub mod final_stop;
pub mod gripper_action;
pub mod handover;
pub mod inputs;
pub mod msg;
pub mod predict;
pub mod robot;
pub mod script_settings;
pub mod security;
pub mod sim_clock;
pub mod state;
pub mod watchdog;
pub mod wrench;

pub use crate::control::saturation::{LimitReport, TorqueLimits, calc_limited_torque};
pub use crate::runtime::bridge_stats::{BridgeStats, DurationHistogram};
pub use bridge::{Bridge, SendReport, StateRead};
pub use config::{BaxterLimb, BridgeConfig, CommandMapping, EffortController};
pub use driven::Driven;
pub use robot::RobotEndpoint;
pub use security::Security;
pub use state::{JointSample, JointStateError, JointStateMapper};
pub use watchdog::{
    SafeMode, TripCause, Watchdog, WatchdogConfig, WatchdogStatus, calc_safe_torque,
};
