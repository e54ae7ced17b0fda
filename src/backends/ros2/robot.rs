//! The robot's side of the bridge, for serving a simulator as a ROS 2 robot: publishes
//! `sensor_msgs/JointState` and applies torque commands from either mapping, checked by name.

use super::bridge::{create_node, create_publisher, create_secure_context, create_subscription};
use super::config::{BridgeConfig, CommandMapping};
use super::msg::{Float64MultiArray, Header, JointCommand, JointState, Time};
use crate::diagnostics::Diagnostic;
use ros2_client::{Context, Node, Publisher, Subscription, WriteError};

/// Diagnostic code for a torque command the robot cannot apply.
pub const BAD_TORQUE_COMMAND: &str = "imp::ros2-bad-torque-command";

/// One effort controller's input: its topic, reader and the joint index of each array slot.
struct EffortIn {
    topic: String,
    subscription: Subscription<Float64MultiArray>,
    indices: Vec<usize>,
}

enum CommandIn {
    Effort(Vec<EffortIn>),
    Baxter(Vec<(String, Subscription<JointCommand>)>),
}

/// A ROS 2 robot on DDS: the counterpart of [`super::Bridge`] for the same configuration.
pub struct RobotEndpoint {
    node: Node,
    _context: Context,
    joint_names: Vec<String>,
    state_topic: String,
    states: Publisher<JointState>,
    commands: CommandIn,
    /// The torque to apply, model order; holds the newest command per topic.
    torque: Vec<f64>,
    num_commands: u64,
    num_state_would_block: u64,
}

impl RobotEndpoint {
    /// Joins the DDS domain of `config` as node `config.node_name`, publishing states on
    /// `config.state_topic` and reading commands as `config.commands` maps them.
    pub fn new(config: &BridgeConfig) -> Result<RobotEndpoint, Diagnostic> {
        config.validate()?;
        let context = create_secure_context(
            config.resolve_domain_id()?,
            config.loopback_only,
            config.security.as_ref(),
        )?;
        let mut node = create_node(&context, &config.node_name)?;
        let depth = config.history_depth;
        let states = create_publisher(&mut node, &config.state_topic, depth)?;
        let commands = match &config.commands {
            CommandMapping::Effort { controllers } => {
                let mut ins = Vec::with_capacity(controllers.len());
                for c in controllers {
                    ins.push(EffortIn {
                        topic: c.topic.clone(),
                        subscription: create_subscription(&mut node, &c.topic, depth)?,
                        indices: c
                            .joint_order
                            .iter()
                            .filter_map(|n| config.joint_names.iter().position(|j| j == n))
                            .collect(),
                    });
                }
                CommandIn::Effort(ins)
            }
            CommandMapping::Baxter { limbs } => {
                let mut subs = Vec::with_capacity(limbs.len());
                for limb in limbs {
                    subs.push((
                        limb.topic.clone(),
                        create_subscription(&mut node, &limb.topic, depth)?,
                    ));
                }
                CommandIn::Baxter(subs)
            }
        };
        Ok(RobotEndpoint {
            torque: vec![0.0; config.joint_names.len()],
            joint_names: config.joint_names.clone(),
            state_topic: config.state_topic.clone(),
            node,
            _context: context,
            states,
            commands,
            num_commands: 0,
            num_state_would_block: 0,
        })
    }

    /// Whether a bridge subscribes to the states and publishes on every command topic.
    pub fn peers_matched(&self) -> bool {
        let has_pub = |topic: &str| self.node.publisher_count(topic) > 0;
        self.node.subscription_count(&self.state_topic) > 0
            && match &self.commands {
                CommandIn::Effort(ins) => ins.iter().all(|c| has_pub(&c.topic)),
                CommandIn::Baxter(subs) => subs.iter().all(|(t, _)| has_pub(t)),
            }
    }

    /// Publishes the joint state (model order) stamped `stamp`; `effort` may be empty.
    /// Returns `false` when the send window was full (nothing waits).
    pub fn publish_state(
        &mut self,
        stamp: Time,
        q: &[f64],
        qd: &[f64],
        effort: &[f64],
    ) -> Result<bool, Diagnostic> {
        let msg = JointState {
            header: Header {
                stamp,
                frame_id: String::new(),
            },
            name: self.joint_names.clone(),
            position: q.to_vec(),
            velocity: qd.to_vec(),
            effort: effort.to_vec(),
        };
        match self.states.publish(msg) {
            Ok(()) => Ok(true),
            Err(WriteError::WouldBlock { .. }) => {
                self.num_state_would_block += 1;
                Ok(false)
            }
            Err(e) => Err(Diagnostic::error(
                super::bridge::PUBLISH_FAILED,
                format!("cannot publish on `{}`: {e}", self.state_topic),
            )),
        }
    }

    /// Takes every command DDS has delivered and applies them in order to [`Self::torque`].
    /// Returns how many were taken. A malformed command is an error and is not applied.
    pub fn take_commands(&mut self) -> Result<usize, Diagnostic> {
        let mut n = 0;
        match &mut self.commands {
            CommandIn::Effort(ins) => {
                for c in ins.iter() {
                    loop {
                        match c.subscription.take() {
                            Ok(Some((m, _))) => {
                                n += 1;
                                calc_effort_torque(&m, &c.indices, &mut self.torque)
                                    .map_err(|d| on_topic(d, &c.topic))?;
                            }
                            Ok(None) => break,
                            Err(e) => return Err(read_error(&c.topic, e)),
                        }
                    }
                }
            }
            CommandIn::Baxter(subs) => {
                for (topic, sub) in subs.iter() {
                    loop {
                        match sub.take() {
                            Ok(Some((m, _))) => {
                                n += 1;
                                calc_baxter_torque(&m, topic, &self.joint_names, &mut self.torque)?;
                            }
                            Ok(None) => break,
                            Err(e) => return Err(read_error(topic, e)),
                        }
                    }
                }
            }
        }
        self.num_commands += n as u64;
        Ok(n)
    }

    /// The torque to apply, in model joint order (zeros until the first command).
    pub fn torque(&self) -> &[f64] {
        &self.torque
    }

    pub fn num_commands(&self) -> u64 {
        self.num_commands
    }

    pub fn num_state_would_block(&self) -> u64 {
        self.num_state_would_block
    }

    pub fn node(&self) -> &Node {
        &self.node
    }
}

fn on_topic(d: Diagnostic, topic: &str) -> Diagnostic {
    Diagnostic {
        message: format!("{} (on `{topic}`)", d.message),
        ..d
    }
}

fn read_error(what: &str, e: impl std::fmt::Display) -> Diagnostic {
    Diagnostic::error(BAD_TORQUE_COMMAND, format!("cannot decode {what}: {e}"))
}

fn bad(msg: String) -> Diagnostic {
    Diagnostic::error(BAD_TORQUE_COMMAND, msg)
        .with_help("commands must carry one finite torque per configured joint")
}

/// Applies a forward-effort-controller command: slot `s` drives model joint `indices[s]`.
pub fn calc_effort_torque(
    msg: &Float64MultiArray,
    indices: &[usize],
    torque: &mut [f64],
) -> Result<(), Diagnostic> {
    if msg.data.len() != indices.len() {
        return Err(bad(format!(
            "effort command has {} values for {} joints",
            msg.data.len(),
            indices.len()
        )));
    }
    if let Some(v) = msg.data.iter().find(|v| !v.is_finite()) {
        return Err(bad(format!("effort command holds {v}")));
    }
    for (&i, &v) in indices.iter().zip(&msg.data) {
        if let Some(t) = torque.get_mut(i) {
            *t = v;
        }
    }
    Ok(())
}

/// Applies a Baxter `JointCommand` by name; only TORQUE_MODE is accepted.
pub fn calc_baxter_torque(
    msg: &JointCommand,
    topic: &str,
    joint_names: &[String],
    torque: &mut [f64],
) -> Result<(), Diagnostic> {
    if msg.mode != JointCommand::TORQUE_MODE {
        return Err(bad(format!(
            "`{topic}` sent mode {} but only TORQUE_MODE (3) is served",
            msg.mode
        )));
    }
    if msg.names.len() != msg.command.len() {
        return Err(bad(format!(
            "`{topic}` sent {} commands for {} names",
            msg.command.len(),
            msg.names.len()
        )));
    }
    // Check everything before applying anything.
    for (name, v) in msg.names.iter().zip(&msg.command) {
        if !joint_names.contains(name) {
            return Err(bad(format!("`{topic}` commands unknown joint `{name}`")));
        }
        if !v.is_finite() {
            return Err(bad(format!("`{topic}` commands {v} on `{name}`")));
        }
    }
    for (name, &v) in msg.names.iter().zip(&msg.command) {
        if let Some(i) = joint_names.iter().position(|j| j == name) {
            torque[i] = v;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effort_command_maps_slots_and_rejects_bad_ones() {
        let mut tau = [0.0; 3];
        let mut m = Float64MultiArray {
            data: vec![1.0, 2.0, 3.0],
            ..Default::default()
        };
        calc_effort_torque(&m, &[2, 0, 1], &mut tau).expect("valid");
        assert_eq!(tau, [2.0, 3.0, 1.0]);
        m.data[1] = f64::NAN;
        assert!(calc_effort_torque(&m, &[2, 0, 1], &mut tau).is_err());
        m.data.pop();
        assert!(calc_effort_torque(&m, &[2, 0, 1], &mut tau).is_err());
        assert_eq!(tau, [2.0, 3.0, 1.0]);
    }

    #[test]
    fn baxter_command_by_name_torque_mode_only() {
        let names: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        let mut tau = [0.0; 3];
        let mut m = JointCommand {
            mode: JointCommand::TORQUE_MODE,
            command: vec![5.0, 6.0],
            names: vec!["c".into(), "a".into()],
        };
        calc_baxter_torque(&m, "/t", &names, &mut tau).expect("valid");
        assert_eq!(tau, [6.0, 0.0, 5.0]);
        m.mode = JointCommand::POSITION_MODE;
        let e = calc_baxter_torque(&m, "/t", &names, &mut tau).expect_err("position mode");
        assert_eq!(e.code, BAD_TORQUE_COMMAND);
        m.mode = JointCommand::TORQUE_MODE;
        m.names[0] = "zz".into();
        assert!(calc_baxter_torque(&m, "/t", &names, &mut tau).is_err());
        assert_eq!(tau, [6.0, 0.0, 5.0], "nothing applied from a bad command");
    }
}
