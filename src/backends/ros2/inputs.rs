//! Script inputs over ROS 2: one subscription per `input` (`std_msgs/Bool`, `std_msgs/Float64`,
//! `geometry_msgs/PoseStamped`), taken without blocking each tick, poses put in the base frame.
//!
//! The frame rule of a pose: `header.frame_id` naming the model's root link (the base frame the
//! references and the trace use; a leading `/` is ignored) is taken as it is; naming another
//! link of the model, it is carried into the base frame by the forward kinematics at the newest
//! joint state (so a camera on the wrist works, through a fixed joint in the URDF); empty or
//! naming no link, it is an error and the run makes a safe stop. An empty frame is refused
//! rather than read as the base: it says nothing about where the pose is, and a wrong guess
//! would send the arm to the wrong place.

use super::bridge::create_subscription;
use super::msg::{Bool, Float64, PoseStamped};
use crate::check::program::{InputDef, InputKind};
use crate::diagnostics::Diagnostic;
use crate::model::{Data, Model, calc_frame_placement, calc_joint_kinematics};
use crate::runtime::sequencer::InputSlot;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use ros2_client::{Node, Subscription};

/// Diagnostic code of an input message that cannot be used (undecodable, NaN, a zero quaternion).
pub const BAD_INPUT: &str = "imp::ros2-bad-input";
/// Diagnostic code of a pose input whose `header.frame_id` is not a link of the model.
pub const INPUT_FRAME: &str = "imp::ros2-input-frame";

/// The reader of one input, by message type.
enum Reader {
    Bool(Subscription<Bool>),
    Float(Subscription<Float64>),
    Pose(Subscription<PoseStamped>),
}

/// One input's subscription.
struct InputIn {
    name: String,
    topic: String,
    reader: Reader,
}

/// The model and the newest joint state (model order), for poses given in a link's frame.
/// `done` says whether `data` already holds the kinematics of `q`; it is set when they are
/// computed here.
pub struct Kinematics<'a> {
    pub model: &'a Model,
    pub data: &'a mut Data,
    pub q: &'a [f64],
    pub done: &'a mut bool,
}

/// The subscriptions of a schedule's inputs, in `Schedule::inputs` order.
#[derive(Default)]
pub struct Inputs {
    ins: Vec<InputIn>,
}

impl Inputs {
    /// Subscribes to each input's topic on `node` (Reliable, KeepLast `depth`, volatile).
    pub fn new(node: &mut Node, inputs: &[InputDef], depth: usize) -> Result<Inputs, Diagnostic> {
        let mut ins = Vec::with_capacity(inputs.len());
        for d in inputs {
            let topic = d.topic.node.as_str();
            let reader = match d.kind {
                InputKind::Bool => Reader::Bool(create_subscription(node, topic, depth)?),
                InputKind::Float => Reader::Float(create_subscription(node, topic, depth)?),
                InputKind::Pose => Reader::Pose(create_subscription(node, topic, depth)?),
            };
            ins.push(InputIn {
                name: d.name.node.clone(),
                topic: topic.to_string(),
                reader,
            });
        }
        Ok(Inputs { ins })
    }

    pub fn len(&self) -> usize {
        self.ins.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ins.is_empty()
    }

    /// Takes every message that arrived on each input and writes the newest into its slot,
    /// arrived at `t` (s on the run clock). Does not block. Without messages it allocates
    /// nothing of its own: ros2-client's `Subscription::take` allocates once per call (its
    /// `try_take_one`), as for the bridge's state and wrench readers, so one per input per tick
    /// (tests/ros2_inputs.rs measures it). A pose in another link's frame needs `kin`.
    pub fn poll(
        &mut self,
        t: f64,
        mut kin: Option<Kinematics<'_>>,
        slots: &mut [InputSlot],
    ) -> Result<(), Diagnostic> {
        for (input, slot) in self.ins.iter_mut().zip(slots.iter_mut()) {
            input.take(t, kin.as_mut(), slot)?;
        }
        Ok(())
    }
}

impl InputIn {
    fn take(
        &mut self,
        t: f64,
        kin: Option<&mut Kinematics<'_>>,
        slot: &mut InputSlot,
    ) -> Result<(), Diagnostic> {
        let decode = |e: String, ty: &str| {
            Diagnostic::error(
                BAD_INPUT,
                format!(
                    "cannot decode a {ty} on `{}` (input `{}`): {e}",
                    self.topic, self.name
                ),
            )
            .with_help(format!("the publisher's message type must be {ty}"))
        };
        match &self.reader {
            Reader::Bool(sub) => {
                if let Some(m) = newest(sub).map_err(|e| decode(e, "std_msgs/msg/Bool"))? {
                    *slot = InputSlot::number(if m.data { 1.0 } else { 0.0 }, t);
                }
            }
            Reader::Float(sub) => {
                if let Some(m) = newest(sub).map_err(|e| decode(e, "std_msgs/msg/Float64"))? {
                    if !m.data.is_finite() {
                        return Err(self.non_finite(&m.data));
                    }
                    *slot = InputSlot::number(m.data, t);
                }
            }
            Reader::Pose(sub) => {
                let ty = "geometry_msgs/msg/PoseStamped";
                if let Some(m) = newest(sub).map_err(|e| decode(e, ty))? {
                    let (p, o) = self.pose_in_base(&m, kin)?;
                    *slot = InputSlot::pose(p, o, t);
                }
            }
        }
        Ok(())
    }

    fn non_finite(&self, v: &dyn std::fmt::Display) -> Diagnostic {
        Diagnostic::error(
            BAD_INPUT,
            format!(
                "input `{}` on `{}` holds {v}, which is not a finite number",
                self.name, self.topic
            ),
        )
        .with_help("the publisher sent a NaN or infinite value: check the node that publishes it")
    }

    /// The message's pose in the base frame (see the module's frame rule).
    fn pose_in_base(
        &self,
        m: &PoseStamped,
        kin: Option<&mut Kinematics<'_>>,
    ) -> Result<(Vector3<f64>, UnitQuaternion<f64>), Diagnostic> {
        let (p, o) = (&m.pose.position, &m.pose.orientation);
        let position = Vector3::new(p.x, p.y, p.z);
        let q = Quaternion::new(o.w, o.x, o.y, o.z);
        if let Some(v) = position
            .iter()
            .chain(q.coords.iter())
            .find(|v| !v.is_finite())
        {
            return Err(self.non_finite(v));
        }
        if q.norm() < 1e-6 {
            return Err(Diagnostic::error(
                BAD_INPUT,
                format!(
                    "input `{}` on `{}` has a zero orientation quaternion",
                    self.name, self.topic
                ),
            )
            .with_help("a PoseStamped's orientation must be a unit quaternion; (0, 0, 0, 1) is no rotation"));
        }
        let orientation = UnitQuaternion::from_quaternion(q);
        let Some(kin) = kin else {
            return Err(Diagnostic::error(
                INPUT_FRAME,
                format!(
                    "input `{}` on `{}`: a pose cannot be placed without the script's model",
                    self.name, self.topic
                ),
            )
            .with_help("give the ROS 2 backend the model (Ros2Backend::with_model)"));
        };
        place_in_base(kin, &m.header.frame_id, position, orientation).map_err(|e| {
            let base = kin.model.frames().first().map_or("", |f| f.name.as_str());
            let what = match e {
                FrameError::Empty => "has an empty header.frame_id".to_string(),
                FrameError::Unknown => format!(
                    "is in frame `{}`, which is not a link of the model",
                    m.header.frame_id
                ),
                FrameError::NoState => format!(
                    "is in frame `{}`, and no joint state places that link yet",
                    m.header.frame_id
                ),
            };
            Diagnostic::error(
                INPUT_FRAME,
                format!("a PoseStamped of input `{}` on `{}` {what}", self.name, self.topic),
            )
            .with_help(format!(
                "publish the pose in the robot's base frame (header.frame_id `{base}`) or in a link of the script's URDF (a camera needs a fixed joint to a link)"
            ))
        })
    }
}

/// Takes every message that arrived on `sub`; returns the newest. Adds no allocation to
/// ros2-client's `take`.
fn newest<M: 'static + serde::de::DeserializeOwned>(
    sub: &Subscription<M>,
) -> Result<Option<M>, String> {
    let mut newest = None;
    loop {
        match sub.take() {
            Ok(Some((m, _))) => newest = Some(m),
            Ok(None) => return Ok(newest),
            Err(e) => return Err(e.to_string()),
        }
    }
}

/// Why a pose's frame cannot be used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// `header.frame_id` is empty.
    Empty,
    /// It names no link of the model.
    Unknown,
    /// It names a link, but no joint state of the model's length has come to place it.
    NoState,
}

/// A pose given in frame `frame` (a leading `/` ignored) put in the base frame, the model's root
/// link: as it is in the root link's frame, through the forward kinematics at `kin.q` in
/// another link's. Allocates nothing.
pub fn place_in_base(
    kin: &mut Kinematics<'_>,
    frame: &str,
    position: Vector3<f64>,
    orientation: UnitQuaternion<f64>,
) -> Result<(Vector3<f64>, UnitQuaternion<f64>), FrameError> {
    let frame = frame.trim_start_matches('/');
    if frame.is_empty() {
        return Err(FrameError::Empty);
    }
    if kin.model.frames().first().is_some_and(|f| f.name == frame) {
        return Ok((position, orientation));
    }
    let id = kin.model.frame_id(frame).ok_or(FrameError::Unknown)?;
    if !*kin.done {
        if kin.q.len() != kin.model.num_dofs() {
            return Err(FrameError::NoState);
        }
        calc_joint_kinematics(kin.model, kin.data, kin.q);
        *kin.done = true;
    }
    let link = calc_frame_placement(kin.model, kin.data, id);
    let r = UnitQuaternion::from_rotation_matrix(&link.rotation);
    let p = link * nalgebra::Point3::from(position);
    Ok((p.coords, r * orientation))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A base, a link turned about z by joint `j1` 0.5 m up, and a camera fixed 0.1 m along that
    /// link's x.
    const URDF: &str = r#"<robot name="r">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="camera"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <joint name="cam" type="fixed">
    <parent link="l1"/><child link="camera"/><origin xyz="0.1 0 0"/>
  </joint>
</robot>"#;

    fn place(
        q: f64,
        frame: &str,
        p: [f64; 3],
    ) -> Result<(Vector3<f64>, UnitQuaternion<f64>), FrameError> {
        let model = Model::from_urdf_str(URDF, "r.urdf").expect("model");
        let mut data = Data::new(&model);
        let mut done = false;
        let q = [q];
        let mut kin = Kinematics {
            model: &model,
            data: &mut data,
            q: &q,
            done: &mut done,
        };
        place_in_base(
            &mut kin,
            frame,
            Vector3::from(p),
            UnitQuaternion::identity(),
        )
    }

    #[test]
    fn a_pose_in_the_base_is_taken_as_it_is() {
        for frame in ["base", "/base"] {
            let (p, o) = place(1.0, frame, [0.3, 0.2, 0.1]).expect("base");
            assert_eq!(p, Vector3::new(0.3, 0.2, 0.1));
            assert_eq!(o, UnitQuaternion::identity());
        }
    }

    #[test]
    fn a_pose_in_a_link_is_carried_through_the_joint_state() {
        let half_pi = std::f64::consts::FRAC_PI_2;
        // The camera at q = 90°: at (0, 0.1, 0.5); its x axis along base y.
        let (p, o) = place(half_pi, "camera", [0.2, 0.0, 0.0]).expect("camera");
        assert!((p - Vector3::new(0.0, 0.3, 0.5)).norm() < 1e-12, "{p}");
        let x = o * Vector3::x();
        assert!((x - Vector3::y()).norm() < 1e-12, "{x}");
    }

    #[test]
    fn an_empty_or_unknown_frame_is_refused() {
        assert_eq!(place(0.0, "", [0.0; 3]), Err(FrameError::Empty));
        assert_eq!(place(0.0, "/", [0.0; 3]), Err(FrameError::Empty));
        assert_eq!(
            place(0.0, "camera_optical", [0.0; 3]),
            Err(FrameError::Unknown)
        );
    }
}
