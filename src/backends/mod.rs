//! Backends: the robots a schedule can drive, the Rapier simulator and the ROS 2 bridge.

#[cfg(feature = "ros2")]
pub mod ros2;
#[cfg(feature = "ros2")]
pub mod ros2_backend;
#[cfg(feature = "sim")]
pub mod sim;
#[cfg(feature = "sim")]
pub mod sim_backend;
#[cfg(all(feature = "sim", feature = "ros2"))]
pub mod sim_serve;
