//! The robot block's `bridge ros2 { ... }` lowered for the ROS 2 backend: the settings a script
//! gives, which command-line flags then override.

use crate::check::program::BridgeSettings;
use std::time::Duration;

/// The ROS 2 connection as the script gives it; `None` and empty mean "not written".
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BridgePlan {
    pub domain: Option<u16>,
    /// `commands baxter` (`Some(false)`: `commands effort`).
    pub baxter: Option<bool>,
    pub state_topic: Option<String>,
    /// Effort controller topics: `(None, TOPIC)` for the whole robot, or `(Some(ARM), TOPIC)`
    /// once per arm.
    pub effort_topics: Vec<(Option<String>, String)>,
    pub effort_joints: Option<Vec<String>>,
    /// `(ARM, TOPIC)` of each force/torque sensor.
    pub wrench_topics: Vec<(String, String)>,
    pub watchdog: Option<Duration>,
    /// `Some(Duration::ZERO)` disables the state-age check.
    pub max_state_age: Option<Duration>,
    /// rad.
    pub start_tolerance: Option<f64>,
    /// Joints the first state must carry.
    pub require_joints: Vec<String>,
    /// `keystore "DIR"`: the SROS2 keystore, as written (relative to the script's folder).
    pub keystore: Option<String>,
    /// `enclave "/imp"`: the keystore's enclave.
    pub enclave: Option<String>,
    /// `clock sim` (`Some(false)`: `clock wall`): run on simulation time from `/clock`.
    pub sim_clock: Option<bool>,
    /// `(ARM, ACTION, is_grasp)` of each arm's gripper action (GripperCommand, or franka_msgs
    /// Grasp).
    pub gripper_actions: Vec<(String, String, bool)>,
    pub gripper_timeout: Option<Duration>,
    /// m.
    pub grasp_epsilon: Option<f64>,
    /// `gripper_position half_width` (`Some(false)`: `width`).
    pub gripper_half_width: Option<bool>,
    /// `rmw fastrtps` (`Some(false)`: `rmw cyclonedds`).
    pub rmw_fastrtps: Option<bool>,
    /// `hold_controller "NAME"`: the robot's own hold the final stop switches to.
    pub hold_controller: Option<String>,
    /// `switch_timeout 500 ms`: how long the final stop waits for that switch.
    pub switch_timeout: Option<Duration>,
}

impl BridgePlan {
    /// The settings as `imp compile` prints them (durations in seconds; unset ones `null`).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "domain": self.domain,
            "commands": self.baxter.map(|b| if b { "baxter" } else { "effort" }),
            "state_topic": self.state_topic,
            "effort_topics": self.effort_topics.iter().map(|(arm, topic)| {
                serde_json::json!({"arm": arm, "topic": topic})
            }).collect::<Vec<_>>(),
            "effort_joints": self.effort_joints,
            "wrench_topics": self.wrench_topics.iter().map(|(arm, topic)| {
                serde_json::json!({"arm": arm, "topic": topic})
            }).collect::<Vec<_>>(),
            "watchdog_s": self.watchdog.map(|d| d.as_secs_f64()),
            "max_state_age_s": self.max_state_age.map(|d| d.as_secs_f64()),
            "start_tolerance_rad": self.start_tolerance,
            "require_joints": self.require_joints,
            "keystore": self.keystore,
            "enclave": self.enclave,
            "clock": self.sim_clock.map(|s| if s { "sim" } else { "wall" }),
            "gripper_actions": self.gripper_actions.iter().map(|(arm, action, grasp)| {
                serde_json::json!({
                    "arm": arm,
                    "action": action,
                    "type": if *grasp { "franka_msgs/action/Grasp" } else { "control_msgs/action/GripperCommand" },
                })
            }).collect::<Vec<_>>(),
            "gripper_timeout_s": self.gripper_timeout.map(|d| d.as_secs_f64()),
            "grasp_epsilon_m": self.grasp_epsilon,
            "gripper_position": self.gripper_half_width.map(|h| if h { "half_width" } else { "width" }),
            "rmw": self.rmw_fastrtps.map(|f| if f { "fastrtps" } else { "cyclonedds" }),
            "hold_controller": self.hold_controller,
            "switch_timeout_s": self.switch_timeout.map(|d| d.as_secs_f64()),
        })
    }
}

/// Lowers checked `bridge ros2` settings.
pub fn plan_bridge(b: &BridgeSettings) -> BridgePlan {
    let secs = |s: Option<f64>| s.and_then(|s| Duration::try_from_secs_f64(s).ok());
    let mut effort_topics: Vec<(Option<String>, String)> =
        b.effort_topic.iter().map(|t| (None, t.clone())).collect();
    effort_topics.extend(
        b.arm_effort_topics
            .iter()
            .map(|(a, t)| (Some(a.clone()), t.clone())),
    );
    BridgePlan {
        domain: b.domain,
        baxter: b.commands.as_deref().map(|c| c == "baxter"),
        state_topic: b.state_topic.clone(),
        effort_topics,
        effort_joints: b.effort_joints.clone(),
        wrench_topics: b.wrench_topics.clone(),
        watchdog: secs(b.watchdog_s),
        max_state_age: secs(b.max_state_age_s),
        start_tolerance: b.start_tolerance,
        require_joints: b.require_joints.clone(),
        keystore: b.keystore.clone(),
        enclave: b.enclave.clone(),
        sim_clock: b.clock.as_deref().map(|c| c == "sim"),
        gripper_actions: b.gripper_actions.clone(),
        gripper_timeout: secs(b.gripper_timeout_s),
        grasp_epsilon: b.grasp_epsilon,
        gripper_half_width: b.gripper_position.as_deref().map(|p| p == "half_width"),
        rmw_fastrtps: b.rmw.as_deref().map(|r| r == "fastrtps"),
        hold_controller: b.hold_controller.clone(),
        switch_timeout: secs(b.switch_timeout_s),
    }
}
