//! Lint `imp::bad-bridge`: a `bridge ros2 { ... }` setting the bridge cannot use.

use super::Lint;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Checks the robot block's `bridge ros2 { ... }` settings: known setting names, topic names
/// that are valid ROS 2 names, joints that exist in the model and are driven by the script's
/// arms, each driven joint once in `effort_joints`, no topic claimed twice, and an `enclave`
/// that is an SROS2 enclave path given with a `keystore`.
///
/// # Why is this bad?
/// A bad topic name or an unknown joint would only fail when the robot is already connected,
/// or worse, a command would go to a topic nobody reads while the run reports success.
///
/// # Example
/// ```text
/// bridge ros2 {
///     wrench_topic left = "/ft/wrench"
///     wrench_topic right = "/ft/wrench"
/// }
/// ```
/// Use instead:
/// ```text
/// bridge ros2 {
///     wrench_topic left = "/left_ft/wrench"
///     wrench_topic right = "/right_ft/wrench"
/// }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::bad-bridge",
    severity: Severity::Error,
    summary: "a `bridge ros2` setting the bridge cannot use",
};

/// The cases of this lint; [`BadBridge::diag`] writes each one's message, label and help.
pub enum BadBridge<'a> {
    /// `bridge KIND` with a kind other than `ros2`.
    Kind { kind: &'a str },
    /// A setting the block does not know; `suggestion` is the closest known one.
    Setting {
        name: &'a str,
        suggestion: Option<&'a str>,
    },
    /// `SETTING ARM = ..` on a setting that takes no arm, or the other way round.
    ArmForm { name: &'a str, per_arm: bool },
    /// A topic that is not a valid ROS 2 topic name; `why` says what is wrong.
    Topic { topic: &'a str, why: &'a str },
    /// An `enclave` that is not an SROS2 enclave path; `why` says what is wrong.
    Enclave { enclave: &'a str, why: &'a str },
    /// `enclave` without `keystore`.
    EnclaveWithoutKeystore,
    /// Two settings claim one topic.
    TopicTwice { topic: &'a str, first: Span },
    /// A joint in `effort_joints` or `require_joint` the model does not have.
    Joint {
        joint: &'a str,
        suggestion: Option<&'a str>,
    },
    /// A joint in `effort_joints` that no arm drives.
    NotDriven { joint: &'a str },
    /// `effort_joints` lists a joint twice.
    JointTwice { joint: &'a str },
    /// `effort_joints` leaves out driven joints (joined).
    MissingJoints { missing: &'a str },
    /// `effort_topic` given both for the whole robot and per arm, or per arm for some arms
    /// only, or together with `commands baxter`.
    Mapping { why: &'a str },
    /// An arm given both a `gripper_action` and a `grasp_action`.
    GripperTwice { arm: &'a str },
}

/// The settings a `bridge ros2` block knows.
pub const SETTINGS: &[&str] = &[
    "domain",
    "commands",
    "clock",
    "state_topic",
    "effort_topic",
    "effort_joints",
    "wrench_topic",
    "watchdog",
    "max_state_age",
    "start_tolerance",
    "require_joint",
    "keystore",
    "enclave",
    "gripper_action",
    "grasp_action",
    "gripper_timeout",
    "grasp_epsilon",
    "gripper_position",
    "rmw",
    "hold_controller",
    "switch_timeout",
];

impl BadBridge<'_> {
    /// The diagnostic of this case, its label at `span`.
    pub fn diag(&self, span: Span) -> Diagnostic {
        match self {
            BadBridge::Kind { kind } => LINT
                .diag(format!("unknown bridge `{kind}`"))
                .with_label(span, "not a bridge kind")
                .with_help("the only bridge is `bridge ros2 { ... }`"),
            BadBridge::Setting { name, suggestion } => {
                let all = SETTINGS
                    .iter()
                    .map(|s| format!("`{s}`"))
                    .collect::<Vec<_>>()
                    .join(", ");
                LINT.diag(format!("`bridge ros2` has no setting `{name}`"))
                    .with_label(span, "unknown setting")
                    .with_help(match suggestion {
                        Some(s) => format!("did you mean `{s}`? settings here: {all}"),
                        None => format!("settings here: {all}"),
                    })
            }
            BadBridge::ArmForm { name, per_arm } => {
                if *per_arm {
                    LINT.diag(format!("`{name}` takes no arm"))
                        .with_label(span, "written as `ARM = VALUE`")
                        .with_help(format!("write `{name} VALUE`"))
                } else {
                    LINT.diag(format!("`{name}` is set per arm"))
                        .with_label(span, "no arm given")
                        .with_help(format!("write `{name} ARM = \"/topic\"`"))
                }
            }
            BadBridge::Topic { topic, why } => LINT
                .diag(format!("`{topic}` is not a valid ROS 2 topic name: {why}"))
                .with_label(span, "not a topic name")
                .with_help("topic names are `/`-separated tokens of letters, digits and `_`, not starting with a digit, as in \"/effort_controller/commands\""),
            BadBridge::Enclave { enclave, why } => LINT
                .diag(format!("`{enclave}` is not an enclave name: {why}"))
                .with_label(span, "not an enclave")
                .with_help("enclaves are paths like \"/imp\" or \"/robots/panda\", folders in the keystore's enclaves folder"),
            BadBridge::EnclaveWithoutKeystore => LINT
                .diag("`enclave` is given without a `keystore`")
                .with_label(span, "enclave of which keystore?")
                .with_help("add `keystore \"DIR\"` (the SROS2 keystore; relative to the script's folder), or drop `enclave`"),
            BadBridge::TopicTwice { topic, first } => LINT
                .diag(format!("topic `{topic}` is claimed twice"))
                .with_label(span, "claimed again here")
                .with_label(*first, "first claimed here")
                .with_help("each arm's controller and sensor needs its own topic (one controller for the whole robot: `effort_topic \"/topic\"` without an arm)"),
            BadBridge::Joint { joint, suggestion } => LINT
                .diag(format!("joint `{joint}` is not in the model"))
                .with_label(span, "unknown joint")
                .with_help(match suggestion {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => "name joints as the URDF does".to_string(),
                }),
            BadBridge::NotDriven { joint } => LINT
                .diag(format!("`effort_joints` names `{joint}`, which no arm of the script drives"))
                .with_label(span, "not driven")
                .with_help("the effort command carries the script's arms' joints; a robot's other joints get no command from imp"),
            BadBridge::JointTwice { joint } => LINT
                .diag(format!("`effort_joints` lists `{joint}` twice"))
                .with_label(span, "listed again")
                .with_help("each driven joint goes into the effort command exactly once"),
            BadBridge::MissingJoints { missing } => LINT
                .diag(format!("`effort_joints` leaves out driven joints {missing}"))
                .with_label(span, "incomplete joint order")
                .with_help("list every joint of the script's arms, in the order of the controller's `joints`"),
            BadBridge::Mapping { why } => LINT
                .diag(format!("the effort command mapping is ambiguous: {why}"))
                .with_label(span, "here")
                .with_help("give one `effort_topic \"/topic\"` for the whole robot, or `effort_topic ARM = \"/topic\"` for every arm"),
            BadBridge::GripperTwice { arm } => LINT
                .diag(format!("arm `{arm}` has both a `gripper_action` and a `grasp_action`"))
                .with_label(span, "the second gripper action")
                .with_help("an arm's gripper speaks one action: `gripper_action` for control_msgs/action/GripperCommand, `grasp_action` for franka_msgs/action/Grasp"),
        }
    }
}
