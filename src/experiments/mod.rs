//! The thesis's experiments reproduced on the simulator: system identification of endpoint
//! stiffness, damping and inertia (Ch. 4), and the report that sets them beside the hardware.

pub mod fit;
pub mod linear;
pub mod plots;
pub mod report;
pub mod singularity;
pub mod sysid;
pub mod thesis;
