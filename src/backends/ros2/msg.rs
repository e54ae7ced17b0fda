//! ROS 2 message types the bridge exchanges, with serde layouts that match the ROS 2 IDL field
//! by field, so that CDR encodes them exactly as rmw implementations do.

use ros2_client::dds::rustdds::RepresentationIdentifier;
use ros2_client::dds::rustdds::serialization::{
    deserialize_from_cdr_with_rep_id, to_writer_with_rep_id,
};
use ros2_client::{Message, MessageTypeName};
use serde::{Deserialize, Serialize};

/// A ROS 2 message type with its package and type name (`pkg/msg/Type`).
pub trait RosMessage: Message {
    const PACKAGE: &'static str;
    const TYPE: &'static str;

    /// The name ros2-client uses to create topics of this type.
    fn type_name() -> MessageTypeName {
        MessageTypeName::new(Self::PACKAGE, Self::TYPE)
    }

    /// The DDS type name, such as `sensor_msgs::msg::dds_::JointState_`.
    fn dds_type_name() -> String {
        format!("{}::msg::dds_::{}_", Self::PACKAGE, Self::TYPE)
    }
}

/// `builtin_interfaces/msg/Time`: `int32 sec`, `uint32 nanosec`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// The time `nanos` nanoseconds after the Unix epoch (saturating at the `int32` range).
    pub fn from_nanos(nanos: i64) -> Time {
        let sec = nanos.div_euclid(1_000_000_000);
        let nanosec = nanos.rem_euclid(1_000_000_000) as u32;
        Time {
            sec: sec.clamp(i32::MIN as i64, i32::MAX as i64) as i32,
            nanosec,
        }
    }

    /// Nanoseconds since the Unix epoch.
    pub fn to_nanos(self) -> i64 {
        self.sec as i64 * 1_000_000_000 + self.nanosec as i64
    }

    /// The current system (wall-clock) time, the clock ROS 2 stamps headers with.
    pub fn now() -> Time {
        Time::from_nanos(system_now_nanos())
    }
}

/// Nanoseconds since the Unix epoch on the system clock (0 if the clock is before 1970).
pub fn system_now_nanos() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos().min(i64::MAX as u128) as i64)
        .unwrap_or(0)
}

impl Message for Time {}
impl RosMessage for Time {
    const PACKAGE: &'static str = "builtin_interfaces";
    const TYPE: &'static str = "Time";
}

/// `std_msgs/msg/Header`: `builtin_interfaces/Time stamp`, `string frame_id`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

impl Message for Header {}
impl RosMessage for Header {
    const PACKAGE: &'static str = "std_msgs";
    const TYPE: &'static str = "Header";
}

/// `sensor_msgs/msg/JointState`: names with positions (rad or m), velocities and efforts;
/// velocity and effort may be empty.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    pub header: Header,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

impl Message for JointState {}
impl RosMessage for JointState {
    const PACKAGE: &'static str = "sensor_msgs";
    const TYPE: &'static str = "JointState";
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Message for Vector3 {}
impl RosMessage for Vector3 {
    const PACKAGE: &'static str = "geometry_msgs";
    const TYPE: &'static str = "Vector3";
}

/// `geometry_msgs/msg/Wrench`: force (N) and torque (N·m).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Wrench {
    pub force: Vector3,
    pub torque: Vector3,
}

impl Message for Wrench {}
impl RosMessage for Wrench {
    const PACKAGE: &'static str = "geometry_msgs";
    const TYPE: &'static str = "Wrench";
}

/// `geometry_msgs/msg/WrenchStamped`: a force/torque sensor's reading in `header.frame_id`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WrenchStamped {
    pub header: Header,
    pub wrench: Wrench,
}

impl Message for WrenchStamped {}
impl RosMessage for WrenchStamped {
    const PACKAGE: &'static str = "geometry_msgs";
    const TYPE: &'static str = "WrenchStamped";
}

/// `std_msgs/msg/MultiArrayDimension`: `string label`, `uint32 size`, `uint32 stride`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    pub label: String,
    pub size: u32,
    pub stride: u32,
}

impl Message for MultiArrayDimension {}
impl RosMessage for MultiArrayDimension {
    const PACKAGE: &'static str = "std_msgs";
    const TYPE: &'static str = "MultiArrayDimension";
}

/// `std_msgs/msg/MultiArrayLayout`: `MultiArrayDimension[] dim`, `uint32 data_offset`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    pub dim: Vec<MultiArrayDimension>,
    pub data_offset: u32,
}

impl Message for MultiArrayLayout {}
impl RosMessage for MultiArrayLayout {
    const PACKAGE: &'static str = "std_msgs";
    const TYPE: &'static str = "MultiArrayLayout";
}

/// `std_msgs/msg/Float64MultiArray`: the command of ros2_control's forward effort controller.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64MultiArray {
    pub layout: MultiArrayLayout,
    pub data: Vec<f64>,
}

impl Message for Float64MultiArray {}
impl RosMessage for Float64MultiArray {
    const PACKAGE: &'static str = "std_msgs";
    const TYPE: &'static str = "Float64MultiArray";
}

/// `baxter_core_msgs/msg/JointCommand` as carried over ros1_bridge:
/// `int32 mode`, `float64[] command`, `string[] names`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointCommand {
    pub mode: i32,
    pub command: Vec<f64>,
    pub names: Vec<String>,
}

impl JointCommand {
    pub const POSITION_MODE: i32 = 1;
    pub const VELOCITY_MODE: i32 = 2;
    pub const TORQUE_MODE: i32 = 3;
    pub const RAW_POSITION_MODE: i32 = 4;
}

impl Message for JointCommand {}
impl RosMessage for JointCommand {
    const PACKAGE: &'static str = "baxter_core_msgs";
    const TYPE: &'static str = "JointCommand";
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Message for Quaternion {}
impl RosMessage for Quaternion {
    const PACKAGE: &'static str = "geometry_msgs";
    const TYPE: &'static str = "Quaternion";
}

/// `geometry_msgs/msg/Transform`: a child frame's pose in its parent frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

impl Message for Transform {}
impl RosMessage for Transform {
    const PACKAGE: &'static str = "geometry_msgs";
    const TYPE: &'static str = "Transform";
}

/// `geometry_msgs/msg/TransformStamped`: `header.frame_id` is the parent frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

impl Message for TransformStamped {}
impl RosMessage for TransformStamped {
    const PACKAGE: &'static str = "geometry_msgs";
    const TYPE: &'static str = "TransformStamped";
}

/// `tf2_msgs/msg/TFMessage`, what `/tf` and `/tf_static` carry.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TFMessage {
    pub transforms: Vec<TransformStamped>,
}

impl Message for TFMessage {}
impl RosMessage for TFMessage {
    const PACKAGE: &'static str = "tf2_msgs";
    const TYPE: &'static str = "TFMessage";
}

/// `std_msgs/msg/Float64`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64 {
    pub data: f64,
}

impl Message for Float64 {}
impl RosMessage for Float64 {
    const PACKAGE: &'static str = "std_msgs";
    const TYPE: &'static str = "Float64";
}

/// `std_msgs/msg/Bool`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Bool {
    pub data: bool,
}

impl Message for Bool {}
impl RosMessage for Bool {
    const PACKAGE: &'static str = "std_msgs";
    const TYPE: &'static str = "Bool";
}

/// `geometry_msgs/msg/Point`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Message for Point {}
impl RosMessage for Point {
    const PACKAGE: &'static str = "geometry_msgs";
    const TYPE: &'static str = "Point";
}

/// `geometry_msgs/msg/Pose`: `Point position`, `Quaternion orientation`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

impl Message for Pose {}
impl RosMessage for Pose {
    const PACKAGE: &'static str = "geometry_msgs";
    const TYPE: &'static str = "Pose";
}

/// `geometry_msgs/msg/PoseStamped`: the pose of something in `header.frame_id`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

impl Message for PoseStamped {}
impl RosMessage for PoseStamped {
    const PACKAGE: &'static str = "geometry_msgs";
    const TYPE: &'static str = "PoseStamped";
}

/// `rosgraph_msgs/msg/Clock`: `builtin_interfaces/Time clock`, the simulation time on `/clock`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}

impl Message for Clock {}
impl RosMessage for Clock {
    const PACKAGE: &'static str = "rosgraph_msgs";
    const TYPE: &'static str = "Clock";
}

/// `std_msgs/msg/String`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StringMsg {
    pub data: String,
}

impl Message for StringMsg {}
impl RosMessage for StringMsg {
    const PACKAGE: &'static str = "std_msgs";
    const TYPE: &'static str = "String";
}

/// Serializes `msg` as a DDS payload: the 4-byte encapsulation header (CDR little endian,
/// `00 01 00 00`) followed by the CDR body, exactly what goes on the wire.
pub fn to_cdr_bytes<T: Serialize>(msg: &T) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(64);
    write_cdr(&mut out, msg)?;
    Ok(out)
}

/// Like [`to_cdr_bytes`], into `out` (cleared first), so that a caller that encodes many
/// messages reuses one buffer.
pub fn write_cdr<T: Serialize>(out: &mut Vec<u8>, msg: &T) -> Result<(), String> {
    out.clear();
    out.extend_from_slice(&RepresentationIdentifier::CDR_LE.to_bytes());
    out.extend_from_slice(&[0, 0]);
    to_writer_with_rep_id(&mut *out, msg, RepresentationIdentifier::CDR_LE)
        .map_err(|e| e.to_string())
}

/// Decodes a DDS payload (encapsulation header and CDR body, either endianness).
pub fn from_cdr_bytes<T: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Result<T, String> {
    if bytes.len() < 4 {
        return Err(format!(
            "payload of {} bytes is shorter than the 4-byte encapsulation header",
            bytes.len()
        ));
    }
    let rep = RepresentationIdentifier::from_bytes(&bytes[0..2]).map_err(|e| e.to_string())?;
    if rep != RepresentationIdentifier::CDR_LE && rep != RepresentationIdentifier::CDR_BE {
        return Err(format!(
            "unsupported encapsulation {:02x}{:02x}",
            bytes[0], bytes[1]
        ));
    }
    deserialize_from_cdr_with_rep_id(&bytes[4..], rep)
        .map(|(v, _)| v)
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dds_type_names_follow_ros2_convention() {
        assert_eq!(
            JointState::dds_type_name(),
            "sensor_msgs::msg::dds_::JointState_"
        );
        assert_eq!(
            JointState::type_name().dds_msg_type(),
            JointState::dds_type_name()
        );
        assert_eq!(
            JointCommand::type_name().dds_msg_type(),
            "baxter_core_msgs::msg::dds_::JointCommand_"
        );
    }

    #[test]
    fn time_round_trips_through_nanos() {
        let t = Time::from_nanos(1_700_000_000_123_456_789);
        assert_eq!(t.sec, 1_700_000_000);
        assert_eq!(t.nanosec, 123_456_789);
        assert_eq!(t.to_nanos(), 1_700_000_000_123_456_789);
        assert_eq!(
            Time::from_nanos(-1),
            Time {
                sec: -1,
                nanosec: 999_999_999
            }
        );
    }

    #[test]
    fn cdr_round_trip_and_short_payload_error() {
        let js = JointState {
            header: Header {
                stamp: Time { sec: 3, nanosec: 4 },
                frame_id: "base".into(),
            },
            name: vec!["a".into(), "bc".into()],
            position: vec![1.0, -2.5],
            velocity: vec![0.5, 0.25],
            effort: vec![],
        };
        let bytes = to_cdr_bytes(&js).expect("serialize");
        assert_eq!(&bytes[0..4], &[0, 1, 0, 0]);
        let back: JointState = from_cdr_bytes(&bytes).expect("deserialize");
        assert_eq!(back, js);
        assert!(from_cdr_bytes::<JointState>(&bytes[0..2]).is_err());
        assert!(from_cdr_bytes::<JointState>(&bytes[0..12]).is_err());
    }
}
