//! Parallel grippers driven over ROS 2 actions: `control_msgs/action/GripperCommand` or
//! `franka_msgs/action/Grasp`, one action client per arm, polled once per tick and never
//! waited on. Feedback and results feed the `gripper_width`, `grasped` and `grip_failed`
//! probes; a rejected, aborted or cancelled goal, and a server that does not answer a goal
//! within the timeout, each set `grip_failed` and leave a warning for the run's report.
//!
//! Allocation: sending a goal (a `grip ARM width ..` at a phase start) serializes the request
//! into a new buffer and draws a random goal id, in ros2-client; so do a cancel and the result
//! request that follows an accepted goal. Polling a tick in which nothing arrived allocates
//! nothing; a Grasp result's `error` string is allocated when it arrives.

use super::bridge::{DDS_SETUP, bridge_qos};
use crate::check::program::GripCommand;
use crate::diagnostics::Diagnostic;
use ros2_client::action::{ActionClient, ActionClientQosPolicies, GoalId, GoalStatusEnum};
use ros2_client::{ActionTypeName, Context, Message, Name, Node, RmwRequestId, ServiceMapping};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// Warning code of a goal that was rejected, aborted, cancelled or not answered; the fault
/// code of a goal that cannot be sent or a reply that cannot be read.
pub const GRIPPER_FAILED: &str = "imp::ros2-gripper-failed";
/// Diagnostic code when a configured gripper action server is not found at start-up.
pub const NO_GRIPPER_SERVER: &str = "imp::ros2-no-gripper-server";
/// Fault code of `grip ARM open|close` on an arm whose gripper is an action (it needs a width).
pub const GRIP_NEEDS_WIDTH: &str = "imp::ros2-grip-needs-width";
/// How long a goal may go unanswered by default.
pub const DEFAULT_GOAL_TIMEOUT: Duration = Duration::from_secs(2);
/// franka_gripper's default grasp epsilon (inner and outer), m.
pub const DEFAULT_GRASP_EPSILON: f64 = 0.005;

/// `control_msgs/msg/GripperCommand`: `float64 position`, `float64 max_effort`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GripperCommandMsg {
    pub position: f64,
    pub max_effort: f64,
}
impl Message for GripperCommandMsg {}

/// The goal of `control_msgs/action/GripperCommand`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GripperCommandGoal {
    pub command: GripperCommandMsg,
}
impl Message for GripperCommandGoal {}

/// The result, and the feedback, of `control_msgs/action/GripperCommand` (the same fields).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GripperCommandResult {
    /// The gap between the fingers, m.
    pub position: f64,
    pub effort: f64,
    /// The gripper exerts its max effort and does not move.
    pub stalled: bool,
    /// The position reached the commanded one.
    pub reached_goal: bool,
}
impl Message for GripperCommandResult {}

/// `franka_msgs/msg/GraspEpsilon`, m.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GraspEpsilon {
    pub inner: f64,
    pub outer: f64,
}
impl Message for GraspEpsilon {}

/// The goal of `franka_msgs/action/Grasp`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GraspGoal {
    pub width: f64,
    pub epsilon: GraspEpsilon,
    pub speed: f64,
    pub force: f64,
}
impl Message for GraspGoal {}

/// The result of `franka_msgs/action/Grasp`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GraspResult {
    pub success: bool,
    pub error: String,
}
impl Message for GraspResult {}

/// The feedback of `franka_msgs/action/Grasp`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GraspFeedback {
    pub current_width: f64,
}
impl Message for GraspFeedback {}

/// Which action type an arm's gripper speaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GripperKind {
    /// `control_msgs/action/GripperCommand`: position and max effort (no speed).
    Command,
    /// `franka_msgs/action/Grasp`: width, epsilon, speed and force.
    FrankaGrasp,
}

impl GripperKind {
    /// `control_msgs/action/GripperCommand` or `franka_msgs/action/Grasp`.
    pub fn type_name(self) -> &'static str {
        match self {
            GripperKind::Command => "control_msgs/action/GripperCommand",
            GripperKind::FrankaGrasp => "franka_msgs/action/Grasp",
        }
    }
}

/// One arm's gripper action.
#[derive(Clone, Debug, PartialEq)]
pub struct GripperActionConfig {
    /// The script's arm.
    pub arm: String,
    /// The action's name, such as `/panda_gripper/gripper_action`.
    pub action: String,
    pub kind: GripperKind,
}

/// Settings shared by the grippers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GripperOptions {
    /// A goal not answered (accepted or rejected) within this fails with "no answer".
    pub goal_timeout: Duration,
    /// The Grasp goal's epsilon, inner and outer, m.
    pub grasp_epsilon: f64,
    /// GripperCommand's `position` is half the width (one finger's travel), as franka_gripper's
    /// `gripper_action` reads it; else the width.
    pub half_width: bool,
    /// How requests and replies are framed on DDS (the server's RMW).
    pub mapping: ServiceMapping,
}

impl Default for GripperOptions {
    fn default() -> Self {
        GripperOptions {
            goal_timeout: DEFAULT_GOAL_TIMEOUT,
            grasp_epsilon: DEFAULT_GRASP_EPSILON,
            half_width: false,
            mapping: ServiceMapping::Cyclone,
        }
    }
}

/// Why an arm's newest goal failed; its number is the `grip_failed(ARM)` probe's value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GripFailure {
    Rejected = 1,
    Aborted = 2,
    Canceled = 3,
    NoAnswer = 4,
}

impl GripFailure {
    /// The probe value: 1 rejected, 2 aborted, 3 cancelled, 4 no answer.
    pub fn code(self) -> f64 {
        f64::from(self as u8)
    }
}

/// What an arm's newest goal has come to, as the probes read it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GripperState {
    /// The finger gap from the newest feedback or result, m (NaN before any).
    pub width: f64,
    /// The result says the fingers hold something.
    pub grasped: bool,
    pub failure: Option<GripFailure>,
}

impl Default for GripperState {
    fn default() -> Self {
        GripperState {
            width: f64::NAN,
            grasped: false,
            failure: None,
        }
    }
}

/// Where the newest goal is.
#[derive(Clone, Copy, Debug)]
enum GoalPhase {
    Idle,
    /// Sent at `at`, waiting for accepted / rejected.
    Sent {
        request: RmwRequestId,
        goal: GoalId,
        at: Instant,
    },
    /// Accepted; the result was asked for.
    Active {
        goal: GoalId,
        result: RmwRequestId,
    },
    Done,
}

/// What a result says: the final status, the width it reports (if any) and whether the
/// fingers hold something.
struct Outcome {
    status: GoalStatusEnum,
    width: Option<f64>,
    grasped: bool,
    detail: String,
}

/// The operations of one action type's client that the goal's life uses.
trait Link {
    fn send_goal(
        &self,
        cmd: &GripCommand,
        opts: &GripperOptions,
    ) -> Result<(RmwRequestId, GoalId), String>;
    /// `Some(accepted)` once the goal's reply arrived.
    fn goal_reply(&self, request: RmwRequestId) -> Result<Option<bool>, String>;
    fn request_result(&self, goal: GoalId) -> Result<RmwRequestId, String>;
    fn result(&self, request: RmwRequestId) -> Result<Option<Outcome>, String>;
    /// The newest feedback width of `goal` that arrived since the last call.
    fn feedback(&self, goal: GoalId) -> Result<Option<f64>, String>;
    fn cancel(&self, goal: GoalId) -> Result<(), String>;
    /// Takes (and drops) any cancel replies.
    fn drain_cancel_replies(&self);
    fn goal_topics(&self) -> (String, String);
}

/// An action type's messages and how they map onto the gripper's probes.
trait Protocol: 'static {
    type Goal: Message + Clone + 'static;
    type Result: Message + Clone + 'static;
    type Feedback: Message + 'static;
    const PACKAGE: &'static str;
    const TYPE: &'static str;
    fn goal(cmd: &GripCommand, opts: &GripperOptions) -> Self::Goal;
    fn feedback_width(f: &Self::Feedback) -> f64;
    fn outcome(status: GoalStatusEnum, r: &Self::Result) -> Outcome;
}

struct CommandProtocol;

impl Protocol for CommandProtocol {
    type Goal = GripperCommandGoal;
    type Result = GripperCommandResult;
    type Feedback = GripperCommandResult;
    const PACKAGE: &'static str = "control_msgs";
    const TYPE: &'static str = "GripperCommand";

    fn goal(cmd: &GripCommand, opts: &GripperOptions) -> GripperCommandGoal {
        let scale = if opts.half_width { 0.5 } else { 1.0 };
        GripperCommandGoal {
            command: GripperCommandMsg {
                position: cmd.width * scale,
                max_effort: cmd.force,
            },
        }
    }

    fn feedback_width(f: &GripperCommandResult) -> f64 {
        f.position
    }

    fn outcome(status: GoalStatusEnum, r: &GripperCommandResult) -> Outcome {
        Outcome {
            status,
            width: Some(r.position),
            // Stopped short of the commanded width with the effort reached: something is held.
            grasped: r.stalled && !r.reached_goal,
            detail: format!(
                "position {:.4} m, effort {:.2} N, stalled {}, reached_goal {}",
                r.position, r.effort, r.stalled, r.reached_goal
            ),
        }
    }
}

struct GraspProtocol;

impl Protocol for GraspProtocol {
    type Goal = GraspGoal;
    type Result = GraspResult;
    type Feedback = GraspFeedback;
    const PACKAGE: &'static str = "franka_msgs";
    const TYPE: &'static str = "Grasp";

    fn goal(cmd: &GripCommand, opts: &GripperOptions) -> GraspGoal {
        GraspGoal {
            width: cmd.width,
            epsilon: GraspEpsilon {
                inner: opts.grasp_epsilon,
                outer: opts.grasp_epsilon,
            },
            speed: cmd.speed,
            force: cmd.force,
        }
    }

    fn feedback_width(f: &GraspFeedback) -> f64 {
        f.current_width
    }

    fn outcome(status: GoalStatusEnum, r: &GraspResult) -> Outcome {
        Outcome {
            status,
            width: None,
            // franka_gripper's grasp succeeds when the fingers hold an object whose width is
            // within epsilon of the goal's.
            grasped: r.success && status == GoalStatusEnum::Succeeded,
            detail: if r.error.is_empty() {
                format!("success {}", r.success)
            } else {
                format!("success {}, error `{}`", r.success, r.error)
            },
        }
    }
}

struct Client<P: Protocol> {
    client: ActionClient<P::Goal, P::Result, P::Feedback>,
    action: String,
}

fn text(e: impl std::fmt::Debug) -> String {
    format!("{e:?}")
}

impl<P: Protocol> Link for Client<P> {
    fn send_goal(
        &self,
        cmd: &GripCommand,
        opts: &GripperOptions,
    ) -> Result<(RmwRequestId, GoalId), String> {
        self.client.send_goal(P::goal(cmd, opts)).map_err(text)
    }

    fn goal_reply(&self, request: RmwRequestId) -> Result<Option<bool>, String> {
        self.client
            .receive_goal_response(request)
            .map(|r| r.map(|r| r.accepted))
            .map_err(text)
    }

    fn request_result(&self, goal: GoalId) -> Result<RmwRequestId, String> {
        self.client.request_result(goal).map_err(text)
    }

    fn result(&self, request: RmwRequestId) -> Result<Option<Outcome>, String> {
        self.client
            .receive_result(request)
            .map(|r| r.map(|(status, result)| P::outcome(status, &result)))
            .map_err(text)
    }

    fn feedback(&self, goal: GoalId) -> Result<Option<f64>, String> {
        let mut newest = None;
        while let Some(f) = self.client.receive_feedback(goal).map_err(text)? {
            newest = Some(P::feedback_width(&f));
        }
        Ok(newest)
    }

    fn cancel(&self, goal: GoalId) -> Result<(), String> {
        self.client.cancel_goal(goal).map(|_| ()).map_err(text)
    }

    fn drain_cancel_replies(&self) {
        while let Ok(Some(_)) = self.client.cancel_client().receive_response() {}
    }

    fn goal_topics(&self) -> (String, String) {
        let base = self.action.trim_start_matches('/');
        (
            format!("rq/{base}/_action/send_goalRequest"),
            format!("rr/{base}/_action/send_goalReply"),
        )
    }
}

/// One arm's gripper: its action client and its newest goal.
struct Gripper {
    arm: usize,
    arm_name: String,
    config: GripperActionConfig,
    link: Box<dyn Link>,
    phase: GoalPhase,
    state: GripperState,
}

/// Counters of the grippers' goals over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GripperCounts {
    pub goals_sent: u64,
    pub accepted: u64,
    pub rejected: u64,
    pub results: u64,
    pub cancels_sent: u64,
    pub unanswered: u64,
}

/// Every arm's gripper action (arms without one are absent).
#[derive(Default)]
pub struct GripperActions {
    grippers: Vec<Gripper>,
    options: GripperOptions,
    warnings: Vec<Diagnostic>,
    counts: GripperCounts,
}

fn action_client<P: Protocol>(
    node: &mut Node,
    action: &str,
    opts: &GripperOptions,
    depth: usize,
) -> Result<Box<dyn Link>, Diagnostic> {
    let name = Name::parse(action).map_err(|e| {
        Diagnostic::error(
            DDS_SETUP,
            format!("`{action}` is not a ROS 2 action name: {e:?}"),
        )
        .with_help("action names look like `/panda_gripper/gripper_action`")
    })?;
    let qos = bridge_qos(depth);
    let policies = ActionClientQosPolicies {
        goal_service: qos.clone(),
        result_service: qos.clone(),
        cancel_service: qos.clone(),
        feedback_subscription: qos.clone(),
        status_subscription: qos,
    };
    let client = node
        .create_action_client::<P::Goal, P::Result, P::Feedback>(
            opts.mapping,
            &name,
            &ActionTypeName::new(P::PACKAGE, P::TYPE),
            policies,
        )
        .map_err(|e| {
            Diagnostic::error(
                DDS_SETUP,
                format!("cannot create the action client of `{action}`: {e:?}"),
            )
        })?;
    Ok(Box::new(Client::<P> {
        client,
        action: action.to_string(),
    }))
}

impl GripperActions {
    /// One action client per configured arm; `arms` is the script's arm order.
    pub fn new(
        node: &mut Node,
        configs: &[GripperActionConfig],
        arms: &[String],
        options: GripperOptions,
        depth: usize,
    ) -> Result<GripperActions, Diagnostic> {
        let mut grippers = Vec::with_capacity(configs.len());
        for c in configs {
            let Some(arm) = arms.iter().position(|a| *a == c.arm) else {
                return Err(Diagnostic::error(
                    super::config::BAD_CONFIG,
                    format!(
                        "the gripper action `{}` names arm `{}`, which the script does not have",
                        c.action, c.arm
                    ),
                )
                .with_help(format!("the script's arms: {}", arms.join(", "))));
            };
            let link = match c.kind {
                GripperKind::Command => {
                    action_client::<CommandProtocol>(node, &c.action, &options, depth)?
                }
                GripperKind::FrankaGrasp => {
                    action_client::<GraspProtocol>(node, &c.action, &options, depth)?
                }
            };
            grippers.push(Gripper {
                arm,
                arm_name: c.arm.clone(),
                config: c.clone(),
                link,
                phase: GoalPhase::Idle,
                state: GripperState::default(),
            });
        }
        Ok(GripperActions {
            grippers,
            options,
            warnings: Vec::new(),
            counts: GripperCounts::default(),
        })
    }

    /// Whether no arm has a gripper action.
    pub fn is_empty(&self) -> bool {
        self.grippers.is_empty()
    }

    /// Whether arm `arm`'s gripper is an action.
    pub fn has(&self, arm: usize) -> bool {
        self.grippers.iter().any(|g| g.arm == arm)
    }

    /// Arm `arm`'s gripper as the probes read it (`None`: no action on that arm).
    pub fn state(&self, arm: usize) -> Option<GripperState> {
        self.grippers.iter().find(|g| g.arm == arm).map(|g| g.state)
    }

    pub fn counts(&self) -> GripperCounts {
        self.counts
    }

    /// Failed goals, as warnings for the run's report.
    pub fn warnings(&self) -> &[Diagnostic] {
        &self.warnings
    }

    /// Waits up to `timeout` until DDS discovery knows every action server's goal service
    /// (its request reader and its reply writer); the error names the first one missing.
    pub fn wait_for_servers(&self, context: &Context, timeout: Duration) -> Result<(), Diagnostic> {
        let deadline = Instant::now() + timeout;
        loop {
            let dp = context.domain_participant();
            let (readers, writers) = (dp.discovered_readers(), dp.discovered_writers());
            let missing = self.grippers.iter().find(|g| {
                let (rq, rr) = g.link.goal_topics();
                !readers
                    .iter()
                    .any(|r| r.subscription_topic_data.topic_name == rq)
                    || !writers
                        .iter()
                        .any(|w| w.publication_topic_data.topic_name == rr)
            });
            let Some(g) = missing else {
                return Ok(());
            };
            if Instant::now() >= deadline {
                return Err(Diagnostic::error(
                    NO_GRIPPER_SERVER,
                    format!(
                        "no {} server answered on `{}` (arm `{}`) within {:.1} s",
                        g.config.kind.type_name(),
                        g.config.action,
                        g.arm_name,
                        timeout.as_secs_f64()
                    ),
                )
                .with_help("start the gripper driver (franka_gripper, a ros2_control gripper_action_controller) on the same DDS domain, or fix `gripper_action` / `grasp_action` in the bridge block"));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Sends arm `arm`'s goal for `cmd`, cancelling a goal still under way. `Ok(false)`: the
    /// arm has no gripper action.
    pub fn command(&mut self, arm: usize, cmd: &GripCommand) -> Result<bool, String> {
        let Some(g) = self.grippers.iter_mut().find(|g| g.arm == arm) else {
            return Ok(false);
        };
        if let GoalPhase::Sent { goal, .. } | GoalPhase::Active { goal, .. } = g.phase {
            // A new grip supersedes the one under way: the server is told to drop it.
            g.link.cancel(goal)?;
            self.counts.cancels_sent += 1;
        }
        let (request, goal) = g.link.send_goal(cmd, &self.options)?;
        self.counts.goals_sent += 1;
        g.phase = GoalPhase::Sent {
            request,
            goal,
            at: Instant::now(),
        };
        g.state.grasped = false;
        g.state.failure = None;
        Ok(true)
    }

    /// Takes what arrived for every gripper (replies, feedback, results) and times out goals
    /// not answered; `t` (s since the run's start) dates the warnings. Never waits.
    pub fn poll(&mut self, t: f64) -> Result<(), String> {
        let now = Instant::now();
        for g in &mut self.grippers {
            g.link.drain_cancel_replies();
            match g.phase {
                GoalPhase::Idle | GoalPhase::Done => {}
                GoalPhase::Sent { request, goal, at } => match g.link.goal_reply(request)? {
                    Some(true) => {
                        self.counts.accepted += 1;
                        let result = g.link.request_result(goal)?;
                        g.phase = GoalPhase::Active { goal, result };
                    }
                    Some(false) => {
                        self.counts.rejected += 1;
                        g.phase = GoalPhase::Done;
                        let why = "was rejected by the server".to_string();
                        fail(g, &mut self.warnings, GripFailure::Rejected, why, t);
                    }
                    None if now.duration_since(at) > self.options.goal_timeout => {
                        self.counts.unanswered += 1;
                        // Should the answer come late, the gripper must not move on its own.
                        g.link.cancel(goal)?;
                        self.counts.cancels_sent += 1;
                        g.phase = GoalPhase::Done;
                        let why = format!(
                            "got no answer within {:.1} s",
                            self.options.goal_timeout.as_secs_f64()
                        );
                        fail(g, &mut self.warnings, GripFailure::NoAnswer, why, t);
                    }
                    None => {}
                },
                GoalPhase::Active { goal, result } => {
                    if let Some(w) = g.link.feedback(goal)? {
                        g.state.width = w;
                    }
                    if let Some(o) = g.link.result(result)? {
                        self.counts.results += 1;
                        g.phase = GoalPhase::Done;
                        finish(g, &mut self.warnings, o, t);
                    }
                }
            }
        }
        Ok(())
    }
}

/// The gripper actions `settings` configures for the script's `arms`, on `bridge`'s node,
/// once DDS discovery knows their servers (bounded by the connect timeout).
pub fn open(
    bridge: &mut super::Bridge,
    settings: &crate::backends::ros2_backend::Ros2Settings,
    arms: &[String],
) -> Result<GripperActions, Diagnostic> {
    if settings.gripper_actions.is_empty() {
        return Ok(GripperActions::default());
    }
    let depth = bridge.config().history_depth;
    let actions = GripperActions::new(
        bridge.node_mut(),
        &settings.gripper_actions,
        arms,
        settings.gripper_options,
        depth,
    )?;
    actions.wait_for_servers(bridge.context(), settings.connect_timeout)?;
    Ok(actions)
}

impl GripperActions {
    /// Writes the `gripper_width`, `grasped` and `grip_failed` probes (NaN for an arm without
    /// a gripper action). Allocates nothing.
    pub fn fill_probes(&self, schedule: &crate::compile::schedule::Schedule, out: &mut [f64]) {
        use crate::check::program::ProbeKind;
        for (p, o) in schedule.probes.iter().zip(out.iter_mut()) {
            let (arm, read): (usize, fn(&GripperState) -> f64) = match p.kind {
                ProbeKind::GripperWidth { arm } => (arm.0, |s| s.width),
                ProbeKind::Grasped { arm } => (arm.0, |s| f64::from(u8::from(s.grasped))),
                ProbeKind::GripFailed { arm } => {
                    (arm.0, |s| s.failure.map_or(0.0, GripFailure::code))
                }
                _ => continue,
            };
            *o = self.state(arm).map_or(f64::NAN, |s| read(&s));
        }
    }
}

/// A result into the gripper's state: grasped, or the failure its status means.
fn finish(g: &mut Gripper, warnings: &mut Vec<Diagnostic>, o: Outcome, t: f64) {
    if let Some(w) = o.width {
        g.state.width = w;
    }
    g.state.grasped = o.grasped;
    let failure = match o.status {
        GoalStatusEnum::Succeeded => None,
        // A server may abort a goal whose fingers stalled on the object: that is a grasp.
        GoalStatusEnum::Aborted if o.grasped => None,
        GoalStatusEnum::Canceled => Some(GripFailure::Canceled),
        _ => Some(GripFailure::Aborted),
    };
    if let Some(f) = failure {
        let status = format!("{:?}", o.status).to_lowercase();
        fail(g, warnings, f, format!("ended {status} ({})", o.detail), t);
    }
}

fn fail(g: &mut Gripper, warnings: &mut Vec<Diagnostic>, f: GripFailure, why: String, t: f64) {
    g.state.failure = Some(f);
    g.state.grasped = false;
    warnings.push(
        Diagnostic::warning(
            GRIPPER_FAILED,
            format!(
                "arm `{}`'s {} goal on `{}` {why} at {t:.3} s",
                g.arm_name,
                g.config.kind.type_name(),
                g.config.action
            ),
        )
        .with_help("the script's grip_failed(ARM) probe holds from then on, until the next grip"),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goals_carry_the_command_as_each_action_reads_it() {
        let cmd = GripCommand {
            width: 0.04,
            speed: 0.05,
            force: 20.0,
        };
        let opts = GripperOptions::default();
        let g = CommandProtocol::goal(&cmd, &opts);
        assert_eq!(g.command.position, 0.04);
        assert_eq!(g.command.max_effort, 20.0);
        let half = GripperOptions {
            half_width: true,
            ..opts
        };
        assert_eq!(CommandProtocol::goal(&cmd, &half).command.position, 0.02);
        let g = GraspProtocol::goal(&cmd, &opts);
        assert_eq!((g.width, g.speed, g.force), (0.04, 0.05, 20.0));
        assert_eq!(g.epsilon.inner, DEFAULT_GRASP_EPSILON);
        assert_eq!(g.epsilon.outer, DEFAULT_GRASP_EPSILON);
    }

    #[test]
    fn a_stall_short_of_the_goal_is_a_grasp_whatever_the_status() {
        let r = |stalled, reached_goal| GripperCommandResult {
            position: 0.04,
            effort: 20.0,
            stalled,
            reached_goal,
        };
        let aborted = GoalStatusEnum::Aborted;
        assert!(CommandProtocol::outcome(aborted, &r(true, false)).grasped);
        assert!(!CommandProtocol::outcome(aborted, &r(false, false)).grasped);
        assert!(!CommandProtocol::outcome(GoalStatusEnum::Succeeded, &r(false, true)).grasped);
        assert!(!CommandProtocol::outcome(aborted, &r(true, true)).grasped);
        let grasp = GraspResult {
            success: true,
            error: String::new(),
        };
        assert!(GraspProtocol::outcome(GoalStatusEnum::Succeeded, &grasp).grasped);
        assert!(!GraspProtocol::outcome(aborted, &grasp).grasped);
        assert_eq!(GripFailure::NoAnswer.code(), 4.0);
    }

    #[test]
    fn messages_encode_as_the_ros_idl_lays_them_out() {
        use ros2_client::dds::rustdds::RepresentationIdentifier;
        use ros2_client::dds::rustdds::serialization::to_writer_with_rep_id;
        let mut buf = Vec::new();
        let goal = GraspGoal {
            width: 1.0,
            epsilon: GraspEpsilon {
                inner: 2.0,
                outer: 3.0,
            },
            speed: 4.0,
            force: 5.0,
        };
        to_writer_with_rep_id(&mut buf, &goal, RepresentationIdentifier::CDR_LE).expect("CDR");
        assert_eq!(buf.len(), 40, "five float64");
        buf.clear();
        let r = GripperCommandResult {
            position: 0.5,
            effort: 1.0,
            stalled: true,
            reached_goal: false,
        };
        to_writer_with_rep_id(&mut buf, &r, RepresentationIdentifier::CDR_LE).expect("CDR");
        assert_eq!(buf.len(), 18);
        assert_eq!(&buf[16..], [1, 0]);
    }
}
