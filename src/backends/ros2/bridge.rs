//! The bridge itself: a ROS 2 node that reads joint states and publishes limited torque
//! commands, stepping the watchdog once per control tick.

use super::config::{BridgeConfig, CommandMapping};
use super::msg::{
    Float64MultiArray, JointCommand, JointState, MultiArrayDimension, MultiArrayLayout, RosMessage,
    system_now_nanos,
};
use super::security::{SECURITY, Security};
use super::sim_clock::SimClock;
use super::state::{JointSample, JointStateMapper};
use super::watchdog::{Watchdog, WatchdogStatus, calc_safe_torque};
use super::wrench::WrenchIn;
use crate::control::saturation::{LimitReport, calc_limited_torque};
use crate::diagnostics::Diagnostic;
use crate::runtime::bridge_stats::BridgeStats;
use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use ros2_client::{
    Context, Gid, MessageInfo, Name, Node, NodeName, NodeOptions, Publisher, Subscription,
    WriteError,
};
use std::net::{IpAddr, Ipv4Addr};
use std::time::{Duration, Instant};

mod writers;

/// Diagnostic code for DDS set-up failures.
pub const DDS_SETUP: &str = "imp::ros2-dds-setup";
/// Diagnostic code for a command that could not be published.
pub const PUBLISH_FAILED: &str = "imp::ros2-publish";
/// Diagnostic code of the message that explains a watchdog trip.
pub const WATCHDOG_TRIPPED: &str = "imp::ros2-watchdog";
/// Diagnostic code for a torque vector of the wrong length.
pub const BAD_COMMAND: &str = "imp::ros2-bad-command";
/// Diagnostic code for a second writer on a topic the bridge trusts one writer on.
pub const SECOND_WRITER: &str = "imp::ros2-second-writer";
/// Diagnostic code when the robot's state writer is replaced mid-run (a restarted driver).
pub const ROBOT_RESTARTED: &str = "imp::ros2-robot-restarted";

/// QoS of every bridge endpoint: Reliable, KeepLast(`depth`), volatile, and writers that fail
/// at once instead of blocking when the send window is full.
pub fn bridge_qos(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::Volatile)
        .history(History::KeepLast {
            depth: depth.max(1),
        })
}

/// Creates a DDS context on `domain_id`; with `loopback_only` it only uses and advertises
/// 127.0.0.1.
pub fn create_context(domain_id: u16, loopback_only: bool) -> Result<Context, Diagnostic> {
    create_secure_context(domain_id, loopback_only, None)
}

/// [`create_context`], with DDS Security on the enclave of `security` when given: only
/// participants that authenticate against the same identity CA, and whose permissions allow
/// it, then exchange data with this one.
pub fn create_secure_context(
    domain_id: u16,
    loopback_only: bool,
    security: Option<&Security>,
) -> Result<Context, Diagnostic> {
    let mut builder = DomainParticipantBuilder::new(domain_id);
    if loopback_only {
        builder = builder.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
    }
    if let Some(sec) = security {
        builder = sec.apply(builder)?;
    }
    let participant = builder.build().map_err(|e| match security {
        Some(sec) => Diagnostic::error(
            SECURITY,
            format!(
                "DDS Security refused to start the participant on domain {domain_id} with {}: {e}",
                sec.describe()
            ),
        )
        .with_help("the enclave's certificate must be signed by its identity_ca.cert.pem, its governance.p7s and permissions.p7s by its permissions_ca.cert.pem, and the permissions must grant this domain and subject (docs/robots.md)"),
        None => Diagnostic::error(
            DDS_SETUP,
            format!("cannot join DDS domain {domain_id}: {e}"),
        )
        .with_help("check ROS_DOMAIN_ID and that UDP ports 7400+ are free on this host"),
    })?;
    Context::from_domain_participant(participant)
        .map_err(|e| Diagnostic::error(DDS_SETUP, format!("cannot create the ROS 2 context: {e}")))
}

/// Creates a node with no rosout and no parameter services (nothing that needs a spinner).
pub fn create_node(context: &Context, name: &str) -> Result<Node, Diagnostic> {
    let node_name = NodeName::new("/", name).map_err(|e| {
        Diagnostic::error(
            DDS_SETUP,
            format!("`{name}` is not a ROS 2 node name: {e:?}"),
        )
        .with_help("node names use letters, digits and single underscores")
    })?;
    context
        .new_node(
            node_name,
            NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .map_err(|e| Diagnostic::error(DDS_SETUP, format!("cannot create node `{name}`: {e:?}")))
}

fn topic_name(topic: &str) -> Result<Name, Diagnostic> {
    Name::parse(topic).map_err(|e| {
        Diagnostic::error(
            DDS_SETUP,
            format!("`{topic}` is not a ROS 2 topic name: {e:?}"),
        )
        .with_help("topic names look like `/joint_states` or `/robot/limb/left/joint_command`")
    })
}

/// A reader or writer that could not be made: [`SECURITY`] when the enclave's permissions
/// forbid it, else [`DDS_SETUP`].
fn endpoint_error(message: String) -> Diagnostic {
    if message.contains("not allowed by security") {
        Diagnostic::error(SECURITY, message).with_help(
            "the enclave's permissions.p7s must allow this topic (`rt/` + the topic name) under <publish> for a writer, <subscribe> for a reader; use the enclave made for this role (docs/robots.md)",
        )
    } else {
        Diagnostic::error(DDS_SETUP, message)
    }
}

/// A publisher on `topic` with [`bridge_qos`].
pub fn create_publisher<M: RosMessage>(
    node: &mut Node,
    topic: &str,
    depth: usize,
) -> Result<Publisher<M>, Diagnostic> {
    let qos = bridge_qos(depth);
    let t = node
        .create_topic(&topic_name(topic)?, M::type_name(), &qos)
        .map_err(|e| endpoint_error(format!("cannot create topic `{topic}`: {e}")))?;
    node.create_publisher(&t, Some(qos))
        .map_err(|e| endpoint_error(format!("cannot publish on `{topic}`: {e}")))
}

/// A subscription on `topic` with [`bridge_qos`].
pub fn create_subscription<M: RosMessage + 'static>(
    node: &mut Node,
    topic: &str,
    depth: usize,
) -> Result<Subscription<M>, Diagnostic> {
    let qos = bridge_qos(depth);
    let t = node
        .create_topic(&topic_name(topic)?, M::type_name(), &qos)
        .map_err(|e| endpoint_error(format!("cannot create topic `{topic}`: {e}")))?;
    node.create_subscription(&t, Some(qos))
        .map_err(|e| endpoint_error(format!("cannot subscribe to `{topic}`: {e}")))
}

/// One command writer with the model indices of its joints and a reusable message.
struct CommandOut<M: RosMessage> {
    topic: String,
    publisher: Publisher<M>,
    indices: Vec<usize>,
    /// Taken by `publish` and given back on `WouldBlock`.
    message: Option<M>,
}

enum Commands {
    Effort(Vec<CommandOut<Float64MultiArray>>),
    Baxter(Vec<CommandOut<JointCommand>>),
}

/// What [`Bridge::read_state`] found this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateRead {
    /// A new, valid state that is not stale was accepted this tick.
    pub fresh: bool,
    /// Messages taken from DDS this tick (the newest is used, the others are superseded).
    pub num_taken: usize,
    /// Age of the accepted state (system clock − header stamp), when `fresh`.
    pub age: Option<Duration>,
    /// The watchdog after this tick.
    pub watchdog: WatchdogStatus,
}

impl StateRead {
    /// Whether the watchdog is latched after this tick.
    pub fn watchdog_tripped(&self) -> bool {
        self.watchdog != WatchdogStatus::Ok
    }
}

/// What [`Bridge::send_torque`] published.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SendReport {
    /// The safe torque was sent instead of the controller's.
    pub safe: bool,
    /// Every writer accepted its sample (false when a send window was full).
    pub published: bool,
    pub limits: LimitReport,
}

/// The ROS 2 bridge: state in, torque out, with the watchdog and limits in between.
///
/// Call [`Bridge::read_state`] then [`Bridge::send_torque`] once per control tick.
pub struct Bridge {
    config: BridgeConfig,
    node: Node,
    // Keeps the DDS participant alive as long as the bridge; asked for discovered writers.
    context: Context,
    states: Subscription<JointState>,
    commands: Commands,
    grippers: Vec<(String, Publisher<Float64MultiArray>)>,
    mapper: JointStateMapper,
    sample: JointSample,
    /// Decoding target; swapped with `sample` when a state is accepted.
    scratch: JointSample,
    has_sample: bool,
    watchdog: Watchdog,
    origin: Instant,
    tau_prev: Vec<f64>,
    tau_safe: Vec<f64>,
    /// Added to the safe torque while the watchdog is latched: g(q) at the last state for a
    /// robot that does not cancel gravity itself (zeros otherwise).
    hold_bias: Vec<f64>,
    tau_out: Vec<f64>,
    stats: BridgeStats,
    /// The writer states are taken from: the first one heard from.
    state_writer: Option<Gid>,
    /// Each arm's force/torque sensor input (script arm order; `None`: no sensor).
    wrenches: Vec<Option<WrenchIn>>,
    /// Simulation time: `/clock` is the bridge's clock (`None`: the monotonic wall clock).
    clock: Option<SimClock>,
    /// Set during [`Bridge::send_final`]: the latched hold does not replace the torque.
    final_override: bool,
}

impl Bridge {
    /// Joins the DDS domain and creates the state reader and command writers.
    pub fn new(config: BridgeConfig) -> Result<Bridge, Diagnostic> {
        config.validate_driven()?;
        let domain_id = config.resolve_domain_id()?;
        let context =
            create_secure_context(domain_id, config.loopback_only, config.security.as_ref())?;
        let mut node = create_node(&context, &config.node_name)?;
        let depth = config.history_depth;
        let states = create_subscription::<JointState>(&mut node, &config.state_topic, depth)?;
        let index_of = |names: &[String]| -> Vec<usize> {
            names
                .iter()
                .filter_map(|n| config.joint_names.iter().position(|j| j == n))
                .collect()
        };
        let commands = match &config.commands {
            CommandMapping::Effort { controllers } => {
                let mut outs = Vec::with_capacity(controllers.len());
                for c in controllers {
                    outs.push(CommandOut {
                        topic: c.topic.clone(),
                        publisher: create_publisher(&mut node, &c.topic, depth)?,
                        indices: index_of(&c.joint_order),
                        message: Some(effort_message(c.joint_order.len())),
                    });
                }
                Commands::Effort(outs)
            }
            CommandMapping::Baxter { limbs } => {
                let mut outs = Vec::with_capacity(limbs.len());
                for limb in limbs {
                    outs.push(CommandOut {
                        topic: limb.topic.clone(),
                        publisher: create_publisher(&mut node, &limb.topic, depth)?,
                        indices: index_of(&limb.joints),
                        message: Some(JointCommand {
                            mode: JointCommand::TORQUE_MODE,
                            command: vec![0.0; limb.joints.len()],
                            names: limb.joints.clone(),
                        }),
                    });
                }
                Commands::Baxter(outs)
            }
        };
        let mut grippers = Vec::with_capacity(config.gripper_topics.len());
        for topic in &config.gripper_topics {
            grippers.push((topic.clone(), create_publisher(&mut node, topic, depth)?));
        }
        let mut wrenches = Vec::with_capacity(config.wrench_topics.len());
        for topic in &config.wrench_topics {
            wrenches.push(match topic {
                Some(t) => Some(WrenchIn::new(&mut node, t, depth)?),
                None => None,
            });
        }
        let clock = match &config.sim_clock {
            Some(c) => Some(SimClock::new(&mut node, c.clone(), depth)?),
            None => None,
        };
        let n = config.joint_names.len();
        let origin = Instant::now();
        let stats = BridgeStats {
            command_topics: config.commands.topics(),
            security: config.security.as_ref().map(|s| s.describe()),
            ..BridgeStats::default()
        };
        Ok(Bridge {
            mapper: JointStateMapper::new(
                config.joint_names.clone(),
                config.ignored_joints.clone(),
            )
            .with_ignore_unknown(config.ignore_other_joints)
            .with_observed(config.observed_joints.clone()),
            state_writer: None,
            wrenches,
            clock,
            final_override: false,
            sample: JointSample::with_observed(n, config.observed_joints.len()),
            scratch: JointSample::with_observed(n, config.observed_joints.len()),
            has_sample: false,
            watchdog: Watchdog::new(config.watchdog, 0),
            origin,
            tau_prev: vec![0.0; n],
            tau_safe: vec![0.0; n],
            hold_bias: vec![0.0; n],
            tau_out: vec![0.0; n],
            stats,
            config,
            node,
            context,
            states,
            commands,
            grippers,
        })
    }

    pub fn config(&self) -> &BridgeConfig {
        &self.config
    }

    /// The bridge's node, for endpoints other modules own (gripper action clients, the
    /// hold switch's service client, input subscriptions).
    pub fn node_mut(&mut self) -> &mut Node {
        &mut self.node
    }

    /// The DDS context, for discovery queries.
    pub fn context(&self) -> &Context {
        &self.context
    }

    pub fn num_joints(&self) -> usize {
        self.config.joint_names.len()
    }

    /// Nanoseconds on the bridge's clock (the watchdog's): the monotonic wall clock, or under
    /// simulation time the newest `/clock` time (0 before the first one).
    pub fn now_ns(&self) -> u64 {
        match &self.clock {
            Some(c) => c.now_ns().unwrap_or(0),
            None => self.origin.elapsed().as_nanos().min(u64::MAX as u128) as u64,
        }
    }

    /// Whether the bridge runs on simulation time (`/clock`).
    pub fn sim_time(&self) -> bool {
        self.clock.is_some()
    }

    /// Under simulation time, waits up to `timeout` for the first `/clock` message; returns
    /// whether one came (always `true` on the wall clock).
    pub fn wait_for_clock(&mut self, timeout: Duration) -> bool {
        let Some(c) = self.clock.as_mut() else {
            return true;
        };
        let deadline = Instant::now() + timeout;
        loop {
            c.rearm();
            c.poll();
            if c.now_ns().is_some() {
                c.rearm();
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Whether a peer publishes states and every command topic has a subscriber (as far as
    /// DDS discovery knows).
    pub fn peers_matched(&self) -> bool {
        let has_sub = |topic: &str| self.node.subscription_count(topic) > 0;
        self.node.publisher_count(&self.config.state_topic) > 0
            && match &self.commands {
                Commands::Effort(outs) => outs.iter().all(|c| has_sub(&c.topic)),
                Commands::Baxter(limbs) => limbs.iter().all(|c| has_sub(&c.topic)),
            }
    }

    /// Waits up to `timeout` for [`Bridge::peers_matched`]; returns whether it happened.
    /// Meant for start-up, before the control loop; re-arms the watchdog afterwards.
    pub fn wait_for_peers(&mut self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        let matched = loop {
            if self.peers_matched() {
                break true;
            }
            if Instant::now() >= deadline {
                break false;
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        let now = self.now_ns();
        self.watchdog.reset(now);
        matched
    }

    /// Waits up to `timeout` for the first valid, fresh state (start-up, before the control
    /// loop), then re-arms the watchdog so the loop starts with a full timeout. Returns whether
    /// a state came; a malformed state is an error.
    pub fn wait_for_first_state(&mut self, timeout: Duration) -> Result<bool, Diagnostic> {
        let deadline = Instant::now() + timeout;
        let got = loop {
            // The watchdog is re-armed below, so ticks here do not count against it.
            self.watchdog.reset(self.now_ns());
            if self.read_state()?.fresh {
                break true;
            }
            if Instant::now() >= deadline {
                break false;
            }
            std::thread::sleep(Duration::from_millis(1));
        };
        let now = self.now_ns();
        self.watchdog.reset(now);
        Ok(got)
    }

    /// Takes every state DDS has delivered, keeps the newest, and steps the watchdog, at the
    /// current time.
    pub fn read_state(&mut self) -> Result<StateRead, Diagnostic> {
        // Under simulation time a silent `/clock` (wall clock) latches the safe state.
        if self.clock.as_mut().is_some_and(SimClock::poll) {
            self.trip_watchdog();
        }
        let now = self.now_ns();
        self.read_state_at(now, system_now_nanos())
    }

    /// [`Bridge::read_state`] at monotonic time `now_ns` and this machine's system clock
    /// `wall_ns` (ns since the Unix epoch, the clock DDS stamps receptions with).
    ///
    /// Freshness is judged by arrival: a state's age is the time since DDS received it, turned
    /// into the monotonic clock. Header stamps may be in any clock (simulation time from 0, an
    /// unsynchronised robot PC): they only order states (an older stamp than the last accepted
    /// one is dropped as out of order) and their offset from arrival is recorded. The watchdog
    /// is stepped also when the newest state is malformed; that state counts as not fresh.
    pub fn read_state_at(&mut self, now_ns: u64, wall_ns: i64) -> Result<StateRead, Diagnostic> {
        let mut newest: Option<(JointState, i64)> = None;
        let mut num_taken = 0usize;
        let mut take_error = None;
        let mut writer_error = None;
        loop {
            match self.states.take() {
                Ok(Some((msg, info))) => {
                    num_taken += 1;
                    if let Some(d) = self.check_state_writer(&info) {
                        writer_error.get_or_insert(d);
                        continue;
                    }
                    let received = info.received_timestamp().map_or(wall_ns, |t| t.to_nanos());
                    match &newest {
                        Some((prev, _)) if prev.header.stamp > msg.header.stamp => {}
                        _ => newest = Some((msg, received)),
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    take_error = Some(e);
                    break;
                }
            }
        }
        self.stats.num_states_received += num_taken as u64;
        self.stats.num_states_superseded += num_taken.saturating_sub(1) as u64;
        let mut fresh = false;
        let mut age = None;
        let mut error = take_error.map(|e| {
            self.stats.num_states_invalid += 1;
            Diagnostic::error(
                super::state::BAD_JOINT_STATE,
                format!(
                    "cannot decode a JointState on `{}`: {e}",
                    self.config.state_topic
                ),
            )
            .with_help("the publisher's message type must be sensor_msgs/msg/JointState")
        });
        if let Some((msg, received)) = newest {
            match self.mapper.calc_sample(&msg, &mut self.scratch) {
                Ok(()) => {
                    // Arrival on the monotonic clock: now minus how long ago DDS received it;
                    // under simulation time, `/clock` minus the state's stamp.
                    let since = if self.clock.is_some() {
                        now_ns.saturating_sub(self.scratch.stamp_ns.max(0) as u64)
                    } else {
                        wall_ns.saturating_sub(received).clamp(0, now_ns as i64) as u64
                    };
                    let a = Duration::from_nanos(since);
                    if self.has_sample && self.scratch.stamp_ns < self.sample.stamp_ns {
                        self.stats.num_states_out_of_order += 1;
                    } else if self.config.max_state_age.is_some_and(|max| a > max) {
                        self.stats.num_states_stale += 1;
                    } else {
                        self.stats
                            .stamp_offset
                            .record(received.saturating_sub(self.scratch.stamp_ns));
                        std::mem::swap(&mut self.sample, &mut self.scratch);
                        self.has_sample = true;
                        self.stats.state_age.record(a);
                        fresh = true;
                        age = Some(a);
                    }
                }
                Err(e) => {
                    self.stats.num_states_invalid += 1;
                    error = Some(e.to_diagnostic(&self.config.state_topic));
                }
            }
            self.stats.num_ignored_joint_values = self.mapper.num_skipped_values();
            if self.stats.ignored_joints.len() != self.mapper.skipped_joints().len() {
                self.stats.ignored_joints = self.mapper.skipped_joints().to_vec();
            }
        }
        if let Some(d) = writer_error {
            // Never go on with another robot's states: latch the hold at once.
            self.trip_watchdog();
            error = Some(d);
        }
        for w in self.wrenches.iter_mut().flatten() {
            if let Err(d) = w.take(now_ns, wall_ns) {
                error.get_or_insert(d);
            }
        }
        let was_safe = self.watchdog.is_safe();
        let watchdog = self.watchdog.on_tick(now_ns, fresh);
        if !was_safe && self.watchdog.is_safe() {
            self.stats.num_watchdog_trips += 1;
        }
        match error {
            Some(d) => Err(d),
            None => Ok(StateRead {
                fresh,
                num_taken,
                age,
                watchdog,
            }),
        }
    }

    /// The newest accepted state, in model joint order (`None` before the first one). Stale
    /// and malformed states never replace it.
    pub fn state(&self) -> Option<&JointSample> {
        self.has_sample.then_some(&self.sample)
    }

    /// Publishes `desired` (model joint order) after the watchdog and limits: while the
    /// watchdog is latched the safe torque replaces it; then torque and rate limits apply.
    /// A full send window is counted, not waited on.
    pub fn send_torque(&mut self, desired: &[f64]) -> Result<SendReport, Diagnostic> {
        let n = self.num_joints();
        if desired.len() != n {
            return Err(Diagnostic::error(
                BAD_COMMAND,
                format!("{} torques given for {n} joints", desired.len()),
            )
            .with_help("give one torque per model joint, in the model's joint order"));
        }
        let safe = self.watchdog.is_safe() && !self.final_override;
        let input: &[f64] = if safe {
            let qd: &[f64] = if self.has_sample {
                &self.sample.qd
            } else {
                &[]
            };
            calc_safe_torque(&self.config.safe_mode, qd, &mut self.tau_safe);
            for (t, b) in self.tau_safe.iter_mut().zip(&self.hold_bias) {
                *t += b;
            }
            &self.tau_safe
        } else {
            desired
        };
        let dt = self.config.control_period.as_secs_f64();
        let limits = calc_limited_torque(
            &self.config.limits,
            &self.tau_prev,
            input,
            dt,
            &mut self.tau_out,
        );
        let tau = &self.tau_out;
        let mut all_ok = true;
        match &mut self.commands {
            Commands::Effort(outs) => {
                for out in outs.iter_mut() {
                    let ok = publish_with(out, &mut self.stats, |m, indices| {
                        for (slot, &i) in m.data.iter_mut().zip(indices) {
                            *slot = tau[i];
                        }
                    })?;
                    all_ok &= ok;
                }
            }
            Commands::Baxter(limbs) => {
                for out in limbs.iter_mut() {
                    let ok = publish_with(out, &mut self.stats, |m, indices| {
                        for (slot, &i) in m.command.iter_mut().zip(indices) {
                            *slot = tau[i];
                        }
                    })?;
                    all_ok &= ok;
                }
            }
        }
        if all_ok {
            self.tau_prev.copy_from_slice(&self.tau_out);
        }
        Ok(SendReport {
            safe,
            published: all_ok,
            limits,
        })
    }

    /// Publishes `tau` (model joint order) after the limits, also while the watchdog is
    /// latched: the final stop's commands (damping from fresh states, then g(q) alone) replace
    /// the latched hold, whose damping would act on a velocity nobody updates any more.
    pub fn send_final(&mut self, tau: &[f64]) -> Result<SendReport, Diagnostic> {
        self.final_override = true;
        let report = self.send_torque(tau);
        self.final_override = false;
        report
    }

    /// How long ago the last fresh state was accepted (the watchdog's clock).
    pub fn since_fresh(&self) -> Duration {
        Duration::from_nanos(self.now_ns().saturating_sub(self.watchdog.last_fresh_ns()))
    }

    /// The torque of the last [`Bridge::send_torque`] call, after the safe state and limits.
    pub fn last_torque(&self) -> &[f64] {
        &self.tau_out
    }

    /// Commands gripper `index` to `position` (one value on its configured topic).
    pub fn send_gripper(&mut self, index: usize, position: f64) -> Result<bool, Diagnostic> {
        let Some((topic, publisher)) = self.grippers.get(index) else {
            return Err(Diagnostic::error(
                BAD_COMMAND,
                format!(
                    "gripper {index} has no command topic ({} configured)",
                    self.grippers.len()
                ),
            )
            .with_help("configure one gripper command topic per gripper"));
        };
        if !position.is_finite() {
            return Err(Diagnostic::error(
                BAD_COMMAND,
                format!("gripper {index} position is {position}"),
            ));
        }
        let msg = Float64MultiArray {
            layout: MultiArrayLayout::default(),
            data: vec![position],
        };
        match publisher.publish(msg) {
            Ok(()) => Ok(true),
            Err(WriteError::WouldBlock { .. }) => {
                self.stats.num_publish_would_block += 1;
                Ok(false)
            }
            Err(e) => Err(Diagnostic::error(
                PUBLISH_FAILED,
                format!("cannot publish on `{topic}`: {e}"),
            )),
        }
    }

    pub fn watchdog(&self) -> &Watchdog {
        &self.watchdog
    }

    /// Sets the torque added to the latched hold (driven order; e.g. g(q) at the newest state).
    /// A vector of another length, or with a non-finite value, is ignored.
    pub fn set_hold_bias(&mut self, bias: &[f64]) {
        if bias.len() == self.hold_bias.len() && bias.iter().all(|b| b.is_finite()) {
            self.hold_bias.copy_from_slice(bias);
        }
    }

    /// Arm `arm`'s force/torque sensor input, when one is configured.
    pub fn wrench(&self, arm: usize) -> Option<&WrenchIn> {
        self.wrenches.get(arm).and_then(Option::as_ref)
    }

    /// The first configured wrench topic silent for longer than `max` (or never heard), with
    /// how long (`None` when never heard).
    pub fn silent_wrench(&self, max: Duration) -> Option<(&str, Option<Duration>)> {
        let now = self.now_ns();
        self.wrenches
            .iter()
            .flatten()
            .find_map(|w| match w.silence_ns(now) {
                None => Some((w.topic.as_str(), None)),
                Some(s) if Duration::from_nanos(s) > max => {
                    Some((w.topic.as_str(), Some(Duration::from_nanos(s))))
                }
                Some(_) => None,
            })
    }

    /// Why the watchdog is latched, as an error to stop the run with (`None` while it is not).
    pub fn trip_diagnostic(&self) -> Option<Diagnostic> {
        let at = self.watchdog.tripped_at_ns()?;
        if let Some(d) = self.clock.as_ref().and_then(SimClock::stall_diagnostic) {
            return Some(d);
        }
        if let Some(d) = self.restart_diagnostic() {
            return Some(d);
        }
        let silence = Duration::from_nanos(at.saturating_sub(self.watchdog.last_fresh_ns()));
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        let s = &self.stats;
        let (message, help) = if s.num_states_received == 0 {
            (
                format!(
                    "no joint state arrived on `{}` within {:.0} ms; the robot is held in the safe state",
                    self.config.state_topic,
                    ms(self.config.watchdog.timeout)
                ),
                "check that the robot (or `imp sim-serve`) runs on the same ROS_DOMAIN_ID and publishes this topic".to_string(),
            )
        } else {
            (
                format!(
                    "no fresh joint state on `{}` for {:.1} ms (watchdog {:.0} ms); the robot is held in the safe state",
                    self.config.state_topic,
                    ms(silence),
                    ms(self.config.watchdog.timeout)
                ),
                if s.num_states_stale > 0 {
                    format!(
                        "{} states were rejected as stale (header stamp older than the maximum age, or older than the last state): if the robot's clock is not synchronised with this machine, disable the age check",
                        s.num_states_stale
                    )
                } else if s.num_states_invalid > 0 {
                    format!("{} states were malformed", s.num_states_invalid)
                } else {
                    "the robot stopped publishing: check that it is alive; the latch clears only on a new run".to_string()
                },
            )
        };
        Some(Diagnostic::error(WATCHDOG_TRIPPED, message).with_help(help))
    }

    /// Latches the safe state now (a malformed state, an operator stop, …).
    pub fn trip_watchdog(&mut self) {
        if !self.watchdog.is_safe() {
            self.stats.num_watchdog_trips += 1;
        }
        let now = self.now_ns();
        self.watchdog.trip_now(now);
    }

    /// Clears the latch for a new run. DDS events never call this.
    pub fn reset_watchdog(&mut self) {
        if let Some(c) = self.clock.as_mut() {
            c.rearm();
        }
        let now = self.now_ns();
        self.watchdog.reset(now);
    }

    /// Counts a control tick that took longer than its period.
    pub fn record_overrun(&mut self) {
        self.stats.num_loop_overruns += 1;
    }

    /// How late the loop woke after a tick's deadline.
    pub fn record_wake(&mut self, late: std::time::Duration) {
        self.stats.wake_lateness.record(late);
    }

    pub fn stats(&self) -> &BridgeStats {
        &self.stats
    }
}

/// Fills the writer's message with `fill` and publishes it; `Ok(false)` when the send window
/// was full (the message is kept for the next tick).
fn publish_with<M: RosMessage + Clone>(
    out: &mut CommandOut<M>,
    stats: &mut BridgeStats,
    fill: impl FnOnce(&mut M, &[usize]),
) -> Result<bool, Diagnostic> {
    let Some(mut msg) = out.message.take() else {
        return Err(Diagnostic::error(
            PUBLISH_FAILED,
            format!("no command buffer for `{}`", out.topic),
        ));
    };
    fill(&mut msg, &out.indices);
    // ros2-client's publish takes the message by value; keep a copy for the next tick.
    let keep = msg.clone();
    match out.publisher.publish(msg) {
        Ok(()) => {
            out.message = Some(keep);
            stats.num_commands_published += 1;
            Ok(true)
        }
        Err(WriteError::WouldBlock { data }) => {
            out.message = Some(data);
            stats.num_publish_would_block += 1;
            Ok(false)
        }
        Err(e) => {
            out.message = Some(keep);
            Err(Diagnostic::error(
                PUBLISH_FAILED,
                format!("cannot publish on `{}`: {e}", out.topic),
            )
            .with_help("the DDS writer failed; the robot keeps its last command"))
        }
    }
}

fn effort_message(num_joints: usize) -> Float64MultiArray {
    Float64MultiArray {
        layout: MultiArrayLayout {
            dim: vec![MultiArrayDimension {
                label: "joints".into(),
                size: num_joints as u32,
                stride: num_joints as u32,
            }],
            data_offset: 0,
        },
        data: vec![0.0; num_joints],
    }
}
