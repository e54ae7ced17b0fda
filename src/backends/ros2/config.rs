//! Configuration of the ROS 2 bridge: DDS domain, topics, command mapping, safety limits.

use super::security::Security;
use super::watchdog::{SafeMode, WatchdogConfig};
use crate::control::saturation::TorqueLimits;
use crate::diagnostics::Diagnostic;
use std::time::Duration;

/// Diagnostic code for a bridge configuration that cannot work.
pub const BAD_CONFIG: &str = "imp::ros2-bad-config";
/// The forward effort controller's topic when none is given.
pub const DEFAULT_EFFORT_TOPIC: &str = "/effort_controller/commands";

/// One ros2_control forward effort controller: a `std_msgs/Float64MultiArray` on `topic` with
/// the torques of `joint_order` (driven joint names), in that order (the controller's `joints`).
#[derive(Clone, Debug, PartialEq)]
pub struct EffortController {
    pub topic: String,
    pub joint_order: Vec<String>,
}

/// How joint torques leave the bridge.
#[derive(Clone, Debug, PartialEq)]
pub enum CommandMapping {
    /// ros2_control forward effort controllers: one for the whole robot, or one per arm.
    Effort { controllers: Vec<EffortController> },
    /// Baxter through ros1_bridge: one `baxter_core_msgs/JointCommand` (mode 3, TORQUE_MODE)
    /// per limb.
    Baxter { limbs: Vec<BaxterLimb> },
}

impl CommandMapping {
    /// The forward effort controller on `/effort_controller/commands`.
    pub fn effort_controller(joint_order: Vec<String>) -> CommandMapping {
        CommandMapping::Effort {
            controllers: vec![EffortController {
                topic: DEFAULT_EFFORT_TOPIC.into(),
                joint_order,
            }],
        }
    }

    /// Every command topic with the joints it carries, in message order.
    pub fn topics(&self) -> Vec<(String, Vec<String>)> {
        match self {
            CommandMapping::Effort { controllers } => controllers
                .iter()
                .map(|c| (c.topic.clone(), c.joint_order.clone()))
                .collect(),
            CommandMapping::Baxter { limbs } => limbs
                .iter()
                .map(|l| (l.topic.clone(), l.joints.clone()))
                .collect(),
        }
    }

    /// Baxter limbs from joint names: joints named `left_*` go to the left limb and `right_*`
    /// to the right one, in the given order; others (head_pan, …) get no command. Limbs with
    /// no joint are left out.
    pub fn baxter_from_joint_names(joint_names: &[String]) -> CommandMapping {
        let limbs = ["left", "right"]
            .into_iter()
            .map(|side| {
                let prefix = format!("{side}_");
                let joints: Vec<String> = joint_names
                    .iter()
                    .filter(|n| n.starts_with(&prefix))
                    .cloned()
                    .collect();
                (side.to_string(), joints)
            })
            .filter(|(_, joints)| !joints.is_empty())
            .collect();
        CommandMapping::baxter(limbs)
    }

    /// Baxter limbs `(side, joints)`, each on `/robot/limb/<side>/joint_command`.
    pub fn baxter(limbs: Vec<(String, Vec<String>)>) -> CommandMapping {
        CommandMapping::Baxter {
            limbs: limbs
                .into_iter()
                .map(|(side, joints)| BaxterLimb::new(side, joints))
                .collect(),
        }
    }
}

/// One Baxter limb: its side (`left`/`right`), command topic and joint names.
#[derive(Clone, Debug, PartialEq)]
pub struct BaxterLimb {
    pub side: String,
    pub topic: String,
    pub joints: Vec<String>,
}

impl BaxterLimb {
    pub fn new(side: impl Into<String>, joints: Vec<String>) -> BaxterLimb {
        let side = side.into();
        BaxterLimb {
            topic: format!("/robot/limb/{side}/joint_command"),
            side,
            joints,
        }
    }
}

/// Everything the bridge needs to come up.
#[derive(Clone, Debug)]
pub struct BridgeConfig {
    /// DDS domain; `None` takes `ROS_DOMAIN_ID` (or 0 when unset).
    pub domain_id: Option<u16>,
    /// Bind DDS to 127.0.0.1 only (discovery, multicast and advertised locators).
    pub loopback_only: bool,
    /// DDS Security (SROS2 enclave); `None`: unsecured.
    pub security: Option<Security>,
    /// The node's name, in namespace `/`.
    pub node_name: String,
    /// The driven joints (the script's arms'), in the order states are delivered to and
    /// torques taken from the controller.
    pub joint_names: Vec<String>,
    /// Joints that may appear in a JointState and are skipped.
    pub ignored_joints: Vec<String>,
    /// Skip (and count) every other joint on the wire too: fingers, mimic joints, a head.
    pub ignore_other_joints: bool,
    /// Joints of the model that are not driven but whose position and velocity are read when
    /// a state carries them (fingers): they reach the trace, never a command.
    pub observed_joints: Vec<String>,
    /// `sensor_msgs/JointState` topic.
    pub state_topic: String,
    pub commands: CommandMapping,
    /// Gripper command topics (`std_msgs/Float64MultiArray` with one position value each),
    /// indexed by gripper number.
    pub gripper_topics: Vec<String>,
    /// `geometry_msgs/WrenchStamped` topic of each arm's force/torque sensor (script arm order;
    /// `None`: no sensor).
    pub wrench_topics: Vec<Option<String>>,
    /// States that arrived longer ago than this are rejected; `None` disables.
    pub max_state_age: Option<Duration>,
    pub watchdog: WatchdogConfig,
    pub safe_mode: SafeMode,
    /// Limits in `joint_names` order.
    pub limits: TorqueLimits,
    /// The control period, used as `dt` of the torque-rate limit.
    pub control_period: Duration,
    /// KeepLast depth of the state reader and the command writers.
    pub history_depth: usize,
    /// Simulation time: `/clock` is the clock of the watchdog and the state age (`None`: the
    /// wall clock).
    pub sim_clock: Option<super::sim_clock::SimClockConfig>,
}

impl BridgeConfig {
    /// Defaults for `joint_names` driven by the forward effort controller at 1 kHz: topics
    /// `/joint_states` and `/effort_controller/commands`, 20 ms watchdog, zero-torque safe
    /// state, no torque limits, states older than 20 ms rejected, DDS on all interfaces.
    pub fn new(joint_names: Vec<String>) -> BridgeConfig {
        let n = joint_names.len();
        BridgeConfig {
            domain_id: None,
            loopback_only: false,
            security: None,
            node_name: "imp_bridge".into(),
            commands: CommandMapping::effort_controller(joint_names.clone()),
            joint_names,
            ignored_joints: Vec::new(),
            ignore_other_joints: true,
            observed_joints: Vec::new(),
            state_topic: "/joint_states".into(),
            gripper_topics: Vec::new(),
            wrench_topics: Vec::new(),
            max_state_age: Some(Duration::from_millis(20)),
            watchdog: WatchdogConfig::default(),
            safe_mode: SafeMode::Zero,
            limits: TorqueLimits::unlimited(n),
            control_period: Duration::from_millis(1),
            history_depth: 10,
            sim_clock: None,
        }
    }

    /// The domain to join: the configured one, else `ROS_DOMAIN_ID`, else 0.
    pub fn resolve_domain_id(&self) -> Result<u16, Diagnostic> {
        calc_domain_id(
            self.domain_id,
            std::env::var("ROS_DOMAIN_ID").ok().as_deref(),
        )
    }

    /// Checks that the mapping and limits fit the joints.
    pub fn validate(&self) -> Result<(), Diagnostic> {
        let n = self.joint_names.len();
        let bad = |msg: String, help: &str| Err(Diagnostic::error(BAD_CONFIG, msg).with_help(help));
        if n == 0 {
            return bad(
                "the ROS 2 bridge has no joints to drive".into(),
                "give the model's joint names",
            );
        }
        if self.limits.max_torque.len() != n || self.limits.max_rate.len() != n {
            return bad(
                format!(
                    "torque limits are given for {} / {} joints but the model has {n}",
                    self.limits.max_torque.len(),
                    self.limits.max_rate.len()
                ),
                "give one torque limit and one rate limit per joint",
            );
        }
        if let SafeMode::Damping(b) = &self.safe_mode
            && b.len() != n
        {
            return bad(
                format!("the damping hold has {} gains for {n} joints", b.len()),
                "give one damping gain per joint",
            );
        }
        if self.watchdog.timeout.is_zero() {
            return bad(
                "the watchdog timeout is zero".into(),
                "use a timeout of a few control periods, e.g. 20 ms at 1 kHz",
            );
        }
        let wrenches: Vec<&String> = self.wrench_topics.iter().flatten().collect();
        for (k, t) in wrenches.iter().enumerate() {
            if wrenches[..k].contains(t) || *t == &self.state_topic {
                return bad(
                    format!("wrench topic `{t}` is claimed twice"),
                    "give each arm's force/torque sensor its own topic",
                );
            }
        }
        let check_joints = |names: &[String], what: &str| -> Result<(), Diagnostic> {
            for name in names {
                if !self.joint_names.contains(name) {
                    return Err(Diagnostic::error(
                        BAD_CONFIG,
                        format!("{what} names joint `{name}`, which the model does not have"),
                    )
                    .with_help("command mappings may only name the model's joints"));
                }
            }
            Ok(())
        };
        match &self.commands {
            CommandMapping::Effort { controllers } => {
                if controllers.is_empty() {
                    return bad(
                        "no effort command topic is configured".into(),
                        "give --effort-topic TOPIC, or --effort-topic ARM=TOPIC once per arm",
                    );
                }
                for (k, c) in controllers.iter().enumerate() {
                    check_joints(
                        &c.joint_order,
                        &format!("the effort command on `{}`", c.topic),
                    )?;
                    if let Some(other) = controllers[..k].iter().find(|o| o.topic == c.topic) {
                        return bad(
                            format!(
                                "two effort commands claim topic `{}` ({} and {} joints)",
                                c.topic,
                                other.joint_order.len(),
                                c.joint_order.len()
                            ),
                            "give each arm its own controller topic, or one topic for the whole robot",
                        );
                    }
                }
                let all: Vec<&String> = controllers.iter().flat_map(|c| &c.joint_order).collect();
                for (k, j) in all.iter().enumerate() {
                    if all[..k].contains(j) {
                        return bad(
                            format!("joint `{j}` is commanded twice by the effort commands"),
                            "each driven joint goes to exactly one controller, once",
                        );
                    }
                }
            }
            CommandMapping::Baxter { limbs } => {
                for limb in limbs {
                    check_joints(&limb.joints, &format!("Baxter limb `{}`", limb.side))?;
                }
            }
        }
        Ok(())
    }
}

impl BridgeConfig {
    /// [`BridgeConfig::validate`], and every joint the bridge drives is commanded (a robot's
    /// side may command fewer joints than it publishes, the bridge may not).
    pub fn validate_driven(&self) -> Result<(), Diagnostic> {
        self.validate()?;
        if let CommandMapping::Effort { controllers } = &self.commands
            && let Some(j) = self
                .joint_names
                .iter()
                .find(|j| !controllers.iter().any(|c| c.joint_order.contains(j)))
        {
            return Err(Diagnostic::error(
                BAD_CONFIG,
                format!("driven joint `{j}` is in no effort command"),
            )
            .with_help("the effort joint order must list every joint of the script's arms"));
        }
        Ok(())
    }
}

/// The domain id from the configuration or the `ROS_DOMAIN_ID` value, checked to be a valid
/// DDS domain (0..=232).
pub fn calc_domain_id(configured: Option<u16>, env: Option<&str>) -> Result<u16, Diagnostic> {
    let (id, from) = match (configured, env.map(str::trim).filter(|s| !s.is_empty())) {
        (Some(id), _) => (id, "the configured domain id"),
        (None, Some(text)) => match text.parse::<u16>() {
            Ok(id) => (id, "ROS_DOMAIN_ID"),
            Err(_) => {
                return Err(Diagnostic::error(
                    BAD_CONFIG,
                    format!("ROS_DOMAIN_ID is `{text}`, not a number"),
                )
                .with_help("set ROS_DOMAIN_ID to a domain between 0 and 232, or unset it"));
            }
        },
        (None, None) => (0, "the default"),
    };
    if id > 232 {
        return Err(Diagnostic::error(
            BAD_CONFIG,
            format!("DDS domain {id} (from {from}) is above 232"),
        )
        .with_help("ROS 2 domain ids run from 0 to 232"));
    }
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domain_id_precedence_and_errors() {
        assert_eq!(calc_domain_id(Some(7), Some("3")).ok(), Some(7));
        assert_eq!(calc_domain_id(None, Some(" 3 ")).ok(), Some(3));
        assert_eq!(calc_domain_id(None, None).ok(), Some(0));
        assert_eq!(calc_domain_id(None, Some("")).ok(), Some(0));
        assert_eq!(
            calc_domain_id(None, Some("x")).map_err(|d| d.code),
            Err(BAD_CONFIG.into())
        );
        assert!(calc_domain_id(Some(300), None).is_err());
    }

    #[test]
    fn validate_catches_unknown_mapping_joints() {
        let names = vec!["a".to_string(), "b".to_string()];
        let mut cfg = BridgeConfig::new(names.clone());
        assert!(cfg.validate().is_ok());
        cfg.commands = CommandMapping::baxter(vec![("left".into(), vec!["a".into(), "z".into()])]);
        let d = cfg.validate().expect_err("z is unknown");
        assert!(d.message.contains("`z`"));
        cfg.commands = CommandMapping::effort_controller(names.clone());
        cfg.safe_mode = SafeMode::Damping(vec![1.0]);
        assert!(cfg.validate().is_err());
    }

    #[test]
    fn issue_13_effort_commands_cover_each_driven_joint_once_on_distinct_topics() {
        let names = vec!["a".to_string(), "b".to_string()];
        let mut cfg = BridgeConfig::new(names.clone());
        let ctl = |topic: &str, j: &[&str]| EffortController {
            topic: topic.into(),
            joint_order: j.iter().map(|s| s.to_string()).collect(),
        };
        cfg.commands = CommandMapping::Effort {
            controllers: vec![ctl("/l/commands", &["a"]), ctl("/r/commands", &["b"])],
        };
        assert!(cfg.validate().is_ok());
        assert_eq!(cfg.commands.topics()[1].0, "/r/commands");
        let err = |cfg: &BridgeConfig| cfg.validate().expect_err("bad").message;
        cfg.commands = CommandMapping::Effort {
            controllers: vec![ctl("/c", &["a"]), ctl("/c", &["b"])],
        };
        assert!(err(&cfg).contains("two effort commands claim topic `/c`"));
        cfg.commands = CommandMapping::Effort {
            controllers: vec![ctl("/c", &["a", "b", "a"])],
        };
        assert!(err(&cfg).contains("`a` is commanded twice"));
        cfg.commands = CommandMapping::Effort {
            controllers: vec![ctl("/c", &["b"])],
        };
        assert!(cfg.validate().is_ok(), "a robot may command fewer joints");
        let d = cfg.validate_driven().expect_err("the bridge may not");
        assert!(d.message.contains("`a` is in no effort command"));
    }

    #[test]
    fn baxter_topics() {
        let limb = BaxterLimb::new("right", vec![]);
        assert_eq!(limb.topic, "/robot/limb/right/joint_command");
    }

    #[test]
    fn baxter_limbs_from_joint_names() {
        let names: Vec<String> = ["head_pan", "right_s0", "left_s0", "right_w2", "left_e1"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let CommandMapping::Baxter { limbs } = CommandMapping::baxter_from_joint_names(&names)
        else {
            panic!("not a Baxter mapping");
        };
        assert_eq!(limbs.len(), 2);
        assert_eq!(limbs[0].side, "left");
        assert_eq!(limbs[0].joints, ["left_s0", "left_e1"]);
        assert_eq!(limbs[1].topic, "/robot/limb/right/joint_command");
        assert_eq!(limbs[1].joints, ["right_s0", "right_w2"]);
        let only_left = CommandMapping::baxter_from_joint_names(&names[2..3]);
        assert!(matches!(only_left, CommandMapping::Baxter { limbs } if limbs.len() == 1));
    }
}
