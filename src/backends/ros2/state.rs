//! Maps incoming `sensor_msgs/JointState` messages, joints in any order, onto the model's joint
//! order, and turns malformed messages into diagnostics instead of crashes.

use super::msg::JointState;
use crate::diagnostics::Diagnostic;
use std::fmt;

/// The diagnostic code of every malformed incoming joint state.
pub const BAD_JOINT_STATE: &str = "imp::ros2-bad-joint-state";

/// What is wrong with an incoming joint state.
#[derive(Clone, Debug, PartialEq)]
pub enum JointStateError {
    /// A name on the wire that the model does not have (and is not in the ignore list).
    UnknownJoint { name: String },
    /// A model joint that the message does not carry.
    MissingJoint { name: String },
    /// The same joint twice in one message.
    DuplicateJoint { name: String },
    /// `field` has `len` entries but `name` has `num_names` (velocity and effort may be empty;
    /// velocity is required by the bridge).
    LengthMismatch {
        field: &'static str,
        len: usize,
        num_names: usize,
    },
    /// A NaN or infinite value.
    NonFinite {
        field: &'static str,
        joint: String,
        value: f64,
    },
}

impl fmt::Display for JointStateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            JointStateError::UnknownJoint { name } => {
                write!(f, "joint state names unknown joint `{name}`")
            }
            JointStateError::MissingJoint { name } => {
                write!(f, "joint state lacks joint `{name}`")
            }
            JointStateError::DuplicateJoint { name } => {
                write!(f, "joint state names joint `{name}` twice")
            }
            JointStateError::LengthMismatch {
                field,
                len,
                num_names,
            } => write!(
                f,
                "joint state has {len} {field} values for {num_names} joint names"
            ),
            JointStateError::NonFinite {
                field,
                joint,
                value,
            } => write!(f, "joint state {field} of `{joint}` is {value}"),
        }
    }
}

impl std::error::Error for JointStateError {}

impl JointStateError {
    pub fn help(&self) -> &'static str {
        match self {
            JointStateError::UnknownJoint { .. } => {
                "the robot publishes a joint no arm drives: the bridge skips such joints unless it was configured to reject them; check that the URDF matches the robot"
            }
            JointStateError::MissingJoint { .. } => {
                "every joint of the script's arms must be in each JointState: check the state topic, the robot's joint_state_broadcaster and that the script's URDF names the robot's joints"
            }
            JointStateError::DuplicateJoint { .. } => {
                "each joint name may appear once per JointState message"
            }
            JointStateError::LengthMismatch { .. } => {
                "position and velocity must have one entry per name; effort may be empty"
            }
            JointStateError::NonFinite { .. } => {
                "the robot sent a NaN or infinite reading: check its encoders and drivers before running again"
            }
        }
    }

    /// The shared diagnostic, code `imp::ros2-bad-joint-state`, with a help line.
    pub fn to_diagnostic(&self, topic: &str) -> Diagnostic {
        Diagnostic::error(BAD_JOINT_STATE, format!("{self} (on `{topic}`)")).with_help(self.help())
    }
}

/// One joint state in model order, preallocated once.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSample {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// Measured effort, zeros when the message carries none.
    pub effort: Vec<f64>,
    /// Header stamp, nanoseconds since the Unix epoch.
    pub stamp_ns: i64,
    /// Position and velocity of each observed (not driven) joint, NaN when this state lacks it.
    pub observed: Vec<(f64, f64)>,
}

impl JointSample {
    pub fn zeros(num_joints: usize) -> JointSample {
        JointSample::with_observed(num_joints, 0)
    }

    /// A sample of `num_joints` driven joints and `num_observed` observed ones.
    pub fn with_observed(num_joints: usize, num_observed: usize) -> JointSample {
        JointSample {
            q: vec![0.0; num_joints],
            qd: vec![0.0; num_joints],
            effort: vec![0.0; num_joints],
            stamp_ns: 0,
            observed: vec![(f64::NAN, f64::NAN); num_observed],
        }
    }
}

/// Maps wire names onto model indices.
#[derive(Clone, Debug)]
pub struct JointStateMapper {
    joint_names: Vec<String>,
    ignored: Vec<String>,
    seen: Vec<bool>,
    /// Skip every name that is not driven (a robot publishes fingers, mimic joints, a head).
    ignore_unknown: bool,
    /// Distinct names skipped so far (grows only when a new name shows up).
    skipped: Vec<String>,
    /// Joint values skipped so far, over all messages.
    num_skipped_values: u64,
    /// Joints not driven whose values are read into [`JointSample::observed`].
    observed: Vec<String>,
}

impl JointStateMapper {
    /// `joint_names` is the model's joint order; names in `ignored` may appear on the wire and
    /// are skipped (grippers, head pan, …).
    pub fn new(joint_names: Vec<String>, ignored: Vec<String>) -> JointStateMapper {
        let n = joint_names.len();
        JointStateMapper {
            joint_names,
            ignored,
            seen: vec![false; n],
            ignore_unknown: false,
            skipped: Vec::new(),
            num_skipped_values: 0,
            observed: Vec::new(),
        }
    }

    /// Reads the joints of `names` (not driven) into [`JointSample::observed`] when a state
    /// carries them; they are skipped as any other joint not driven.
    pub fn with_observed(mut self, names: Vec<String>) -> JointStateMapper {
        self.observed = names;
        self
    }

    /// With `on`, a name on the wire that is not driven is skipped and counted instead of being
    /// an [`JointStateError::UnknownJoint`].
    pub fn with_ignore_unknown(mut self, on: bool) -> JointStateMapper {
        self.ignore_unknown = on;
        self
    }

    /// The distinct non-driven joint names skipped so far, in the order they first appeared.
    pub fn skipped_joints(&self) -> &[String] {
        &self.skipped
    }

    /// How many joint values were skipped so far (one per skipped name per message).
    pub fn num_skipped_values(&self) -> u64 {
        self.num_skipped_values
    }

    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    pub fn num_joints(&self) -> usize {
        self.joint_names.len()
    }

    /// Decodes `msg` into `out` (model order). On error `out` may be partly written and must
    /// not be used; the caller keeps its previous sample.
    pub fn calc_sample(
        &mut self,
        msg: &JointState,
        out: &mut JointSample,
    ) -> Result<(), JointStateError> {
        let num_names = msg.name.len();
        if msg.position.len() != num_names {
            return Err(JointStateError::LengthMismatch {
                field: "position",
                len: msg.position.len(),
                num_names,
            });
        }
        if msg.velocity.len() != num_names {
            return Err(JointStateError::LengthMismatch {
                field: "velocity",
                len: msg.velocity.len(),
                num_names,
            });
        }
        let has_effort = !msg.effort.is_empty();
        if has_effort && msg.effort.len() != num_names {
            return Err(JointStateError::LengthMismatch {
                field: "effort",
                len: msg.effort.len(),
                num_names,
            });
        }
        self.seen.iter_mut().for_each(|s| *s = false);
        out.observed.fill((f64::NAN, f64::NAN));
        for (k, name) in msg.name.iter().enumerate() {
            let Some(i) = self.joint_names.iter().position(|j| j == name) else {
                let observed = self.observed.iter().position(|j| j == name);
                if let Some(slot) = observed.and_then(|o| out.observed.get_mut(o)) {
                    // A finger's value that is not finite is left out, not an error.
                    let (q, qd) = (msg.position[k], msg.velocity[k]);
                    *slot = (q, if q.is_finite() { qd } else { f64::NAN });
                }
                if observed.is_some()
                    || self.ignore_unknown
                    || self.ignored.iter().any(|j| j == name)
                {
                    self.num_skipped_values += 1;
                    if !self.skipped.iter().any(|j| j == name) {
                        self.skipped.push(name.clone());
                    }
                    continue;
                }
                return Err(JointStateError::UnknownJoint { name: name.clone() });
            };
            if self.seen[i] {
                return Err(JointStateError::DuplicateJoint { name: name.clone() });
            }
            self.seen[i] = true;
            let check = |field: &'static str, value: f64| {
                if value.is_finite() {
                    Ok(value)
                } else {
                    Err(JointStateError::NonFinite {
                        field,
                        joint: name.clone(),
                        value,
                    })
                }
            };
            out.q[i] = check("position", msg.position[k])?;
            out.qd[i] = check("velocity", msg.velocity[k])?;
            out.effort[i] = if has_effort {
                check("effort", msg.effort[k])?
            } else {
                0.0
            };
        }
        if let Some(i) = self.seen.iter().position(|s| !s) {
            return Err(JointStateError::MissingJoint {
                name: self.joint_names[i].clone(),
            });
        }
        out.stamp_ns = msg.header.stamp.to_nanos();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backends::ros2::msg::{Header, Time};

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    fn msg(n: &[&str], q: &[f64], qd: &[f64], e: &[f64]) -> JointState {
        JointState {
            header: Header {
                stamp: Time { sec: 2, nanosec: 5 },
                frame_id: String::new(),
            },
            name: names(n),
            position: q.to_vec(),
            velocity: qd.to_vec(),
            effort: e.to_vec(),
        }
    }

    #[test]
    fn maps_by_name_in_any_order_and_skips_ignored() {
        let mut m = JointStateMapper::new(names(&["a", "b", "c"]), names(&["head_pan"]));
        let mut s = JointSample::zeros(3);
        m.calc_sample(
            &msg(
                &["c", "head_pan", "a", "b"],
                &[3.0, 9.0, 1.0, 2.0],
                &[30.0, 9.0, 10.0, 20.0],
                &[],
            ),
            &mut s,
        )
        .expect("valid");
        assert_eq!(s.q, [1.0, 2.0, 3.0]);
        assert_eq!(s.qd, [10.0, 20.0, 30.0]);
        assert_eq!(s.effort, [0.0; 3]);
        assert_eq!(s.stamp_ns, 2_000_000_005);
        assert_eq!(m.skipped_joints(), ["head_pan"]);
        assert_eq!(m.num_skipped_values(), 1);
    }

    #[test]
    fn issue_13_undriven_joints_are_skipped_and_counted_and_a_missing_one_is_named() {
        let mut m = JointStateMapper::new(names(&["a", "b"]), vec![]).with_ignore_unknown(true);
        let mut s = JointSample::zeros(2);
        let wire = msg(
            &["finger1", "b", "finger2", "a"],
            &[0.01, 2.0, 0.01, 1.0],
            &[0.0, 20.0, 0.0, 10.0],
            &[],
        );
        m.calc_sample(&wire, &mut s).expect("fingers are skipped");
        m.calc_sample(&wire, &mut s).expect("again");
        assert_eq!(s.q, [1.0, 2.0]);
        assert_eq!(m.skipped_joints(), ["finger1", "finger2"]);
        assert_eq!(m.num_skipped_values(), 4);
        let err = m
            .calc_sample(
                &msg(&["a", "finger1"], &[1.0, 0.0], &[0.0, 0.0], &[]),
                &mut s,
            )
            .expect_err("b is driven and missing");
        assert_eq!(err, JointStateError::MissingJoint { name: "b".into() });
        let d = err.to_diagnostic("/robot/joint_states");
        assert!(d.message.contains("`b`") && d.message.contains("`/robot/joint_states`"));
    }

    #[test]
    fn observed_joints_are_read_and_are_nan_when_a_state_lacks_them() {
        // Not even with unknown names refused: an observed joint is the model's.
        let mut m = JointStateMapper::new(names(&["a"]), vec![])
            .with_ignore_unknown(false)
            .with_observed(names(&["finger1", "finger2"]));
        let mut s = JointSample::with_observed(1, 2);
        let wire = msg(
            &["finger2", "a", "finger1"],
            &[0.03, 1.0, 0.02],
            &[0.1, 0.0, -0.1],
            &[],
        );
        m.calc_sample(&wire, &mut s).expect("fingers are read");
        assert_eq!(s.q, [1.0]);
        assert_eq!(s.observed, [(0.02, -0.1), (0.03, 0.1)]);
        assert_eq!(m.skipped_joints(), ["finger2", "finger1"]);
        // A state without finger2, and a finger1 that is not a number.
        let wire = msg(&["a", "finger1"], &[1.5, f64::NAN], &[0.0, 0.2], &[]);
        m.calc_sample(&wire, &mut s)
            .expect("a finger's NaN is no error");
        assert_eq!(s.q, [1.5]);
        assert!(s.observed.iter().all(|(q, qd)| q.is_nan() && qd.is_nan()));
        // Another joint not driven is still refused.
        let wire = msg(&["a", "head"], &[1.0, 0.0], &[0.0, 0.0], &[]);
        let err = m.calc_sample(&wire, &mut s).expect_err("head is unknown");
        assert_eq!(
            err,
            JointStateError::UnknownJoint {
                name: "head".into()
            }
        );
    }

    #[test]
    fn bad_messages_are_error_values_with_the_code() {
        let mut m = JointStateMapper::new(names(&["a", "b"]), vec![]);
        let mut s = JointSample::zeros(2);
        let cases = [
            (
                msg(&["a", "x"], &[0.0, 0.0], &[0.0, 0.0], &[]),
                JointStateError::UnknownJoint { name: "x".into() },
            ),
            (
                msg(&["a"], &[0.0], &[0.0], &[]),
                JointStateError::MissingJoint { name: "b".into() },
            ),
            (
                msg(&["a", "a"], &[0.0, 0.0], &[0.0, 0.0], &[]),
                JointStateError::DuplicateJoint { name: "a".into() },
            ),
            (
                msg(&["a", "b"], &[0.0], &[0.0, 0.0], &[]),
                JointStateError::LengthMismatch {
                    field: "position",
                    len: 1,
                    num_names: 2,
                },
            ),
            (
                msg(&["a", "b"], &[0.0, 0.0], &[0.0, 0.0], &[1.0]),
                JointStateError::LengthMismatch {
                    field: "effort",
                    len: 1,
                    num_names: 2,
                },
            ),
        ];
        for (m_in, want) in cases {
            assert_eq!(m.calc_sample(&m_in, &mut s), Err(want));
        }
        let err = m
            .calc_sample(
                &msg(&["a", "b"], &[0.0, f64::NAN], &[0.0, 0.0], &[]),
                &mut s,
            )
            .expect_err("NaN must be rejected");
        assert!(matches!(
            err,
            JointStateError::NonFinite {
                field: "position",
                ..
            }
        ));
        let d = err.to_diagnostic("/joint_states");
        assert_eq!(d.code, BAD_JOINT_STATE);
        assert!(d.message.contains("`b`"), "{}", d.message);
        assert!(d.help.is_some());
    }
}
