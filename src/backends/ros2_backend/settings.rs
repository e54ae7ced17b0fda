//! The ROS 2 backend's settings: everything about the connection but the joints, and the
//! start-up checks of the robot's first state against them and the script.

use super::{MISSING_JOINT, START_MISMATCH};
use crate::backends::ros2::driven::effort_mapping;
use crate::backends::ros2::gripper_action::{GripperActionConfig, GripperOptions};
use crate::backends::ros2::security::resolve_security_from_env;
use crate::backends::ros2::{BridgeConfig, CommandMapping, Driven, SafeMode};
use crate::compile::schedule::Schedule;
use crate::control::saturation::TorqueLimits;
use crate::diagnostics::Diagnostic;
use crate::runtime::bridge_stats::BridgeStats;
use std::time::Duration;

/// Which command mapping the bridge publishes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CommandKind {
    /// ros2_control forward effort controllers, the arms' joints in script order by default.
    #[default]
    Effort,
    /// Baxter `JointCommand` per limb (`left_*` / `right_*` joints).
    Baxter,
}

/// Everything about the ROS 2 connection except the joints (those come from the model).
#[derive(Clone, Debug)]
pub struct Ros2Settings {
    /// DDS domain; `None` takes `ROS_DOMAIN_ID` (or 0).
    pub domain_id: Option<u16>,
    /// Bind DDS to 127.0.0.1 only.
    pub loopback_only: bool,
    pub state_topic: String,
    pub commands: CommandKind,
    /// Effort controller topics (used with [`CommandKind::Effort`]): empty for the default
    /// topic, one `TOPIC` for the whole robot, or `ARM=TOPIC` once per arm.
    pub effort_topics: Vec<String>,
    /// The single effort command's joint order (the controller's `joints`); `None`: the arms'
    /// joints in script order.
    pub effort_joints: Option<Vec<String>>,
    /// Largest distance, rad, between the script's `start` and the first measured state.
    pub start_tolerance: f64,
    /// `ARM=TOPIC` of each force/torque sensor (`geometry_msgs/WrenchStamped`).
    pub wrench_topics: Vec<String>,
    /// Gripper command topics, indexed by arm (the script's arm order).
    pub gripper_topics: Vec<String>,
    /// Arms whose gripper is a ROS 2 action, and the settings the actions share.
    pub gripper_actions: Vec<GripperActionConfig>,
    pub gripper_options: GripperOptions,
    pub watchdog: Duration,
    /// States older than this are rejected; `None` disables the check.
    pub max_state_age: Option<Duration>,
    /// Damping of the bridge's latched hold, N·m·s/rad per joint (0: zero torque).
    pub hold_damping: f64,
    /// How long `bind` waits for the robot to appear and send its first state.
    pub connect_timeout: Duration,
    pub node_name: String,
    /// Joints the first state must carry (besides the driven ones, which it always must).
    pub require_joints: Vec<String>,
    /// SROS2 keystore for DDS Security; `None`: `ROS_SECURITY_KEYSTORE` when
    /// `ROS_SECURITY_ENABLE=true`, else no security.
    pub keystore: Option<std::path::PathBuf>,
    /// The keystore's enclave; `None`: `ROS_SECURITY_ENCLAVE_OVERRIDE`, else `/imp`.
    pub enclave: Option<String>,
    /// Simulation time: `/clock` is the run's clock and the loop ticks once per new state.
    pub sim_time: bool,
    /// Under simulation time, the longest wall-clock silence of `/clock`.
    pub clock_timeout: Duration,
    /// The robot's own hold controller the final stop switches to after the damping.
    pub hold_controller: Option<String>,
    /// How long the final stop waits for the controller manager to answer that switch.
    pub switch_timeout: Duration,
}

impl Default for Ros2Settings {
    fn default() -> Self {
        Ros2Settings {
            domain_id: None,
            loopback_only: false,
            state_topic: "/joint_states".into(),
            commands: CommandKind::Effort,
            effort_topics: Vec::new(),
            effort_joints: None,
            start_tolerance: 0.1,
            wrench_topics: Vec::new(),
            gripper_topics: Vec::new(),
            gripper_actions: Vec::new(),
            gripper_options: GripperOptions::default(),
            watchdog: Duration::from_millis(20),
            max_state_age: Some(Duration::from_millis(20)),
            hold_damping: 5.0,
            connect_timeout: Duration::from_secs(10),
            node_name: "imp_bridge".into(),
            require_joints: Vec::new(),
            keystore: None,
            enclave: None,
            sim_time: false,
            clock_timeout: crate::backends::ros2::sim_clock::DEFAULT_CLOCK_TIMEOUT,
            hold_controller: None,
            switch_timeout: crate::backends::ros2::handover::DEFAULT_SWITCH_TIMEOUT,
        }
    }
}

impl Ros2Settings {
    /// The command mapping for `driven`.
    pub fn command_mapping(&self, driven: &Driven) -> Result<CommandMapping, Diagnostic> {
        match self.commands {
            CommandKind::Effort => {
                effort_mapping(driven, &self.effort_topics, self.effort_joints.as_deref())
            }
            CommandKind::Baxter => {
                if self.effort_joints.is_some() || !self.effort_topics.is_empty() {
                    return Err(Diagnostic::error(
                        crate::backends::ros2::config::BAD_CONFIG,
                        "--effort-joints and --effort-topic apply to `--commands effort` only",
                    )
                    .with_help("Baxter's limbs are commanded on /robot/limb/<side>/joint_command by joint name"));
                }
                Ok(CommandMapping::baxter_from_joint_names(&driven.names))
            }
        }
    }

    /// The bridge configuration for the `driven` joints at `period`.
    pub fn bridge_config(
        &self,
        driven: &Driven,
        period: Duration,
    ) -> Result<BridgeConfig, Diagnostic> {
        let joints = &driven.names;
        let mut c = BridgeConfig::new(joints.to_vec());
        self.fill_common(&mut c)?;
        c.commands = self.command_mapping(driven)?;
        c.wrench_topics = self.wrench_mapping(driven)?;
        c.safe_mode = if self.hold_damping > 0.0 {
            SafeMode::Damping(vec![self.hold_damping; joints.len()])
        } else {
            SafeMode::Zero
        };
        c.control_period = period;
        Ok(c)
    }

    /// The robot's side of the same configuration (`imp sim-serve`): it publishes every joint
    /// of `all` and applies the commands `driven` maps.
    pub fn robot_config(
        &self,
        all: &[String],
        driven: &Driven,
        period: Duration,
    ) -> Result<BridgeConfig, Diagnostic> {
        let mut c = BridgeConfig::new(all.to_vec());
        self.fill_common(&mut c)?;
        c.commands = self.command_mapping(driven)?;
        c.limits = TorqueLimits::unlimited(all.len());
        c.control_period = period;
        Ok(c)
    }

    /// The wrench topic of each of `driven`'s arms, from the `ARM=TOPIC` values.
    pub fn wrench_mapping(&self, driven: &Driven) -> Result<Vec<Option<String>>, Diagnostic> {
        let mut out = vec![None; driven.arms.len()];
        for item in &self.wrench_topics {
            let bad = |m: String| {
                Diagnostic::error(crate::backends::ros2::config::BAD_CONFIG, m).with_help(format!(
                    "give --wrench-topic ARM=TOPIC, ARM one of the script's arms: {}",
                    driven.arm_list()
                ))
            };
            let Some((arm, topic)) = item.split_once('=') else {
                return Err(bad(format!("--wrench-topic `{item}` names no arm")));
            };
            let Some(k) = driven.arms.iter().position(|(a, _)| a == arm.trim()) else {
                return Err(bad(format!(
                    "--wrench-topic names arm `{}`, which the script does not have",
                    arm.trim()
                )));
            };
            if out[k].is_some() {
                return Err(bad(format!(
                    "--wrench-topic gives arm `{}` two topics",
                    arm.trim()
                )));
            }
            out[k] = Some(topic.trim().to_string());
        }
        Ok(out)
    }

    fn fill_common(&self, c: &mut BridgeConfig) -> Result<(), Diagnostic> {
        c.security = resolve_security_from_env(self.keystore.as_deref(), self.enclave.as_deref())?;
        c.domain_id = self.domain_id;
        c.loopback_only = self.loopback_only;
        c.node_name = self.node_name.clone();
        c.state_topic = self.state_topic.clone();
        c.gripper_topics = self.gripper_topics.clone();
        c.watchdog.timeout = self.watchdog;
        c.max_state_age = self.max_state_age;
        c.sim_clock = self
            .sim_time
            .then(|| crate::backends::ros2::sim_clock::SimClockConfig {
                wall_timeout: self.clock_timeout,
                ..Default::default()
            });
        Ok(())
    }
}

/// Every joint of `required` was on the wire in the states received so far: a driven joint
/// always is (a state without one is refused), another one must be among the joints skipped.
pub fn check_required_joints(
    required: &[String],
    driven: &Driven,
    stats: &BridgeStats,
    topic: &str,
) -> Result<(), Diagnostic> {
    let missing: Vec<String> = required
        .iter()
        .filter(|j| !driven.names.contains(j) && !stats.ignored_joints.contains(j))
        .map(|j| format!("`{j}`"))
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let seen: Vec<&str> = driven
        .names
        .iter()
        .chain(&stats.ignored_joints)
        .map(String::as_str)
        .collect();
    Err(Diagnostic::error(
        MISSING_JOINT,
        format!(
            "the robot's first state on `{topic}` lacks required joint {}; no torque was sent (it carries {})",
            missing.join(", "),
            seen.join(", ")
        ),
    )
    .with_help("check the robot's joint_state_broadcaster (or the gripper driver) publishes that joint, or drop --require-joint / `require_joint`"))
}

/// The first joint of `driven` whose measured position `q` (driven order) is more than `tol`
/// from the script's `start`, as an error; joints no `start` sets are not compared.
pub fn check_start(
    schedule: &Schedule,
    driven: &Driven,
    q: &[f64],
    tol: f64,
) -> Result<(), Diagnostic> {
    let Some(start) = &schedule.robot.start_q else {
        return Ok(());
    };
    for ((name, &dof), &measured) in driven.names.iter().zip(&driven.dofs).zip(q) {
        if !schedule.robot.start_dofs.contains(&dof) {
            continue;
        }
        let Some(&want) = start.get(dof) else {
            continue;
        };
        if (measured - want).abs() > tol {
            return Err(Diagnostic::error(
                START_MISMATCH,
                format!(
                    "joint `{name}` is at {measured:.4} rad, {:.4} rad from the script's start {want:.4} rad (tolerance {tol} rad); no torque was sent",
                    (measured - want).abs()
                ),
            )
            .with_help("move the robot to the script's `start` configuration first (or fix `start`), or widen --start-tolerance"));
        }
    }
    Ok(())
}
