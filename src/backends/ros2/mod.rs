//! The ROS 2 bridge: drives a torque-controlled robot over DDS (ros2-client), with joint-state
//! mapping, torque and rate limits, a latched watchdog and run statistics.
//!
//! The pure parts ([`limits`], [`watchdog`], [`state`], [`stats`], [`msg`]) have no DDS in
//! them; [`bridge::Bridge`] puts them on a node, and [`robot::RobotEndpoint`] is the robot's
//! side of the same configuration (for serving a simulator as a ROS 2 robot).

pub mod bridge;
pub mod config;
pub mod limits;
pub mod msg;
pub mod robot;
pub mod state;
pub mod stats;
pub mod watchdog;

pub use bridge::{Bridge, SendReport, StateRead};
pub use config::{BaxterLimb, BridgeConfig, CommandMapping};
pub use limits::{LimitReport, TorqueLimits, calc_limited_torque};
pub use robot::RobotEndpoint;
pub use state::{JointSample, JointStateError, JointStateMapper};
pub use stats::{BridgeStats, DurationHistogram};
pub use watchdog::{
    SafeMode, TripCause, Watchdog, WatchdogConfig, WatchdogStatus, calc_safe_torque,
};
