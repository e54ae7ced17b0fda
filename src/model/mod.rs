//! Robot model: URDF loading, kinematics and dynamics over an immutable `Model` and a per-tick `Data`.

pub mod resolve;
