//! The ROS 2 bridge as a tick-loop backend: joins DDS in `bind`, reads the newest joint state, publishes limited torques and paces the loop on the wall clock.

use crate::backends::ros2::bridge::{BAD_COMMAND, DDS_SETUP, PUBLISH_FAILED, WATCHDOG_TRIPPED};
use crate::backends::ros2::fault::{self, TestFault, write_fails};
use crate::backends::ros2::final_stop::{StopPlan, run_final_stop};
use crate::backends::ros2::gripper_action::{GRIP_NEEDS_WIDTH, GRIPPER_FAILED, GripperActions};
use crate::backends::ros2::handover::Handover;
use crate::backends::ros2::inputs::{Inputs, Kinematics};
use crate::backends::ros2::predict::Predictor;
use crate::backends::ros2::wrench::{BAD_WRENCH, calc_base_wrench};
use crate::backends::ros2::{Bridge, Driven};
use crate::compile::schedule::Schedule;
use crate::diagnostics::Diagnostic;
use crate::model::{
    Data, FrameId, Model, calc_frame_placement, calc_gravity, calc_joint_kinematics,
};
use crate::runtime::backend::{
    BRIDGE_FIGURES, Backend, BackendFault, BridgeFigures, FinalStop, calc_wrench_probes,
};
use crate::runtime::bridge_stats::BridgeStats;
use crate::runtime::sequencer::Event;
use std::borrow::Cow;
use std::time::{Duration, Instant};

/// Fault code of an event the hardware cannot carry out (pushes, scene removals).
pub const SIM_ONLY_EVENT: &str = "imp::ros2-sim-only-event";
/// Fault code of a gripper action without a configured topic.
pub const NO_GRIPPER_TOPIC: &str = "imp::ros2-no-gripper-topic";
/// Diagnostic code when no robot answers at start-up.
pub const NO_ROBOT: &str = "imp::ros2-no-robot";
/// How long `bind` keeps listening after the first state for a second writer of the states.
pub const WRITER_SETTLE: Duration = Duration::from_millis(200);
/// Help of a force/torque reading in an unknown frame.
const WRENCH_FRAME_HELP: &str = "the sensor's header.frame_id must name a URDF link of the script's robot (the reading is turned into the base frame through the model)";
/// Ticks between two checks of the discovered writers during the run.
pub const WRITER_CHECK_TICKS: u64 = 100;
/// Diagnostic code when the robot's first state lacks a `--require-joint` joint.
pub const MISSING_JOINT: &str = "imp::ros2-missing-joint";
/// Diagnostic code when the measured first state is far from the script's `start`.
pub const START_MISMATCH: &str = "imp::ros2-start-mismatch";

mod settings;
pub use settings::{CommandKind, Ros2Settings, check_required_joints, check_start};

fn code_of(d: &Diagnostic) -> &'static str {
    match &d.code {
        Cow::Borrowed(s) => s,
        Cow::Owned(_) => "imp::ros2",
    }
}

fn fault(d: Diagnostic) -> BackendFault {
    let message = match &d.help {
        Some(h) => format!("{} (help: {h})", d.message),
        None => d.message.clone(),
    };
    BackendFault::new(code_of(&d), message)
}

/// A robot over ROS 2, driven by the tick loop.
pub struct Ros2Backend {
    settings: Ros2Settings,
    bridge: Option<Bridge>,
    /// Wall clock of tick 0.
    origin: Instant,
    /// Deadline of the next tick.
    next_tick: Instant,
    period: Duration,
    /// Time of the current tick, s since tick 0.
    now: f64,
    zeros: Vec<f64>,
    /// The joints the bridge drives, and their model DOFs.
    driven: Option<Driven>,
    /// The loop's state for joints the bridge does not drive (their start, else 0).
    rest_q: Vec<f64>,
    /// The joints not driven (fingers): model DOF and the newest position and velocity a state
    /// carried (at first the start, at rest).
    observed: Vec<(usize, f64, f64)>,
    /// The driven joints' torques, gathered from the loop's model-order vector.
    tau_driven: Vec<f64>,
    /// Ticks since bind, for the periodic writer check.
    num_ticks: u64,
    /// The script's model, for the frames of force/torque readings.
    model: Option<Model>,
    mdata: Option<Data>,
    /// The loop's newest state, model order, and whether `mdata` holds its kinematics.
    q_full: Vec<f64>,
    kinematics_done: bool,
    /// Tip frame of each arm.
    tips: Vec<Option<FrameId>>,
    /// `compensate gravity`: the latched hold of a watchdog trip keeps g(q) of the last state.
    gravity_hold: bool,
    /// g(q) of the driven joints at the newest state.
    g_driven: Vec<f64>,
    /// The arm's state predicted since the last fresh one, for a final stop without states
    /// (wall clock only; made at bind when there is a model).
    predictor: Option<Predictor>,
    /// Simulation time: `/clock` at tick 0, ns.
    clock_origin_ns: u64,
    /// Simulation time: the read with which `advance` found the new state, for the next tick.
    pending: Option<crate::backends::ros2::StateRead>,
    /// `IMP_TEST_FAULT`'s fault (a test hook), read at bind.
    test_fault: Option<TestFault>,
    /// Publishes the test hook has failed so far.
    injected_failures: u64,
    /// Commands that could not be published during the run.
    write_errors: u64,
    /// Whether the final stop ran (it runs once).
    stopped: bool,
    /// The arms' gripper actions (empty without `gripper_action` / `grasp_action`).
    grippers: GripperActions,
    /// The switch to the robot's own hold (`hold_controller`), made at bind.
    handover: Option<Handover>,
    /// The script's inputs' subscriptions (made at bind).
    inputs: Inputs,
    /// The probes this backend cannot measure (made at bind).
    sim_only: Vec<Diagnostic>,
}

impl Ros2Backend {
    /// Nothing joins DDS until [`Backend::bind`].
    pub fn new(settings: Ros2Settings) -> Self {
        let now = Instant::now();
        Ros2Backend {
            settings,
            bridge: None,
            origin: now,
            next_tick: now,
            period: Duration::from_millis(1),
            now: 0.0,
            zeros: Vec::new(),
            driven: None,
            rest_q: Vec::new(),
            observed: Vec::new(),
            tau_driven: Vec::new(),
            num_ticks: 0,
            model: None,
            mdata: None,
            q_full: Vec::new(),
            kinematics_done: false,
            tips: Vec::new(),
            gravity_hold: false,
            g_driven: Vec::new(),
            predictor: None,
            clock_origin_ns: 0,
            pending: None,
            test_fault: None,
            injected_failures: 0,
            write_errors: 0,
            stopped: false,
            grippers: GripperActions::default(),
            handover: None,
            inputs: Inputs::default(),
            sim_only: Vec::new(),
        }
    }

    /// Gives the backend the script's model: force/torque readings are then turned from their
    /// header's frame into the base frame (needed with `wrench_topics`).
    pub fn with_model(mut self, model: Model) -> Self {
        self.mdata = Some(Data::new(&model));
        self.model = Some(model);
        self
    }

    /// Arm `arm`'s newest force/torque reading as `[force; torque]` in the base frame about the
    /// tip; `Ok(false)` without a sensor on that arm.
    fn calc_tip_wrench(&mut self, arm: usize, out: &mut [f64; 6]) -> Result<bool, BackendFault> {
        let Some(w) = self.bridge.as_ref().and_then(|b| b.wrench(arm)) else {
            return Ok(false);
        };
        let (Some(model), Some(data)) = (self.model.as_ref(), self.mdata.as_mut()) else {
            return Err(BackendFault::new(
                DDS_SETUP,
                "force/torque readings need the script's model (Ros2Backend::with_model)",
            ));
        };
        let Some(msg) = w.latest() else {
            return Err(BackendFault::new(
                WATCHDOG_TRIPPED,
                format!("no wrench has arrived on `{}`", w.topic),
            ));
        };
        let frame_name = msg.header.frame_id.trim_start_matches('/');
        let Some(frame) = model.frame_id(frame_name) else {
            return Err(BackendFault::new(
                BAD_WRENCH,
                format!(
                    "a WrenchStamped on `{}` is in frame `{}`, which the model does not have (help: the sensor's header.frame_id must name a URDF link of the script's robot)",
                    w.topic, msg.header.frame_id
                ),
            ));
        };
        let Some(Some(tip)) = self.tips.get(arm).copied() else {
            return Ok(false);
        };
        if !self.kinematics_done && self.q_full.len() == model.num_dofs() {
            calc_joint_kinematics(model, data, &self.q_full);
            self.kinematics_done = true;
        }
        let sensor = calc_frame_placement(model, data, frame);
        let tip = calc_frame_placement(model, data, tip).translation.vector;
        calc_base_wrench(&msg.wrench, &sensor, &tip, out);
        Ok(true)
    }

    /// The joints the bridge drives (after `bind`).
    pub fn driven(&self) -> Option<&Driven> {
        self.driven.as_ref()
    }

    pub fn bridge(&self) -> Option<&Bridge> {
        self.bridge.as_ref()
    }

    /// All bridge counters as JSON (`null` before `bind`).
    pub fn stats_json(&self) -> serde_json::Value {
        self.bridge
            .as_ref()
            .map_or(serde_json::Value::Null, |b| b.stats().summary_json())
    }

    /// The final stop (see [`crate::backends::ros2::final_stop`]): damps the arm to rest and
    /// leaves g(q) at the rest pose with `compensate gravity`, else zero torque. Runs once;
    /// `None` before `bind`.
    pub fn finish(&mut self) -> Option<FinalStop> {
        if self.stopped {
            return None;
        }
        let (Some(driven), Some(bridge)) = (self.driven.as_ref(), self.bridge.as_mut()) else {
            return None;
        };
        self.stopped = true;
        let q = if self.q_full.len() == self.rest_q.len() {
            self.q_full.clone()
        } else {
            self.rest_q.clone()
        };
        let origin = self.origin;
        let task_time = move || origin.elapsed().as_secs_f64();
        let plan = StopPlan {
            driven,
            model: self.model.as_ref(),
            gravity: self.gravity_hold,
            q,
            damping: self.settings.hold_damping,
            fresh_for: self.settings.watchdog,
            period: self.period,
            fault: self.test_fault,
            task_time: &task_time,
            injected: &mut self.injected_failures,
            handover: self.handover.as_ref(),
            predictor: self.predictor.as_mut(),
        };
        Some(run_final_stop(bridge, plan))
    }

    /// The first wrench topic whose newest reading names a frame the model does not have.
    fn bad_wrench_frame(model: Option<&Model>, bridge: &Bridge) -> Option<String> {
        let model = model?;
        (0..bridge.config().wrench_topics.len()).find_map(|arm| {
            let w = bridge.wrench(arm)?;
            let frame = &w.latest()?.header.frame_id;
            model
                .frame_id(frame.trim_start_matches('/'))
                .is_none()
                .then(|| {
                    format!(
                        "a WrenchStamped on `{}` is in frame `{frame}`, which the model does not have",
                        w.topic
                    )
                })
        })
    }

    /// Waits up to the connect timeout for a first reading on every wrench topic.
    fn wait_for_wrenches(&self, bridge: &mut Bridge) -> Result<(), Diagnostic> {
        if bridge.config().wrench_topics.iter().all(Option::is_none) {
            return Ok(());
        }
        if self.model.is_none() {
            return Err(Diagnostic::error(
                DDS_SETUP,
                "force/torque topics need the script's model (Ros2Backend::with_model)",
            ));
        }
        let deadline = Instant::now() + self.settings.connect_timeout;
        loop {
            bridge.read_state()?;
            match bridge.silent_wrench(self.settings.watchdog) {
                None => {
                    return match Self::bad_wrench_frame(self.model.as_ref(), bridge) {
                        Some(m) => {
                            Err(Diagnostic::error(BAD_WRENCH, m).with_help(WRENCH_FRAME_HELP))
                        }
                        None => Ok(()),
                    };
                }
                Some((topic, _)) if Instant::now() >= deadline => {
                    return Err(Diagnostic::error(
                        NO_ROBOT,
                        format!(
                            "no fresh wrench arrived on `{topic}` within {:.1} s",
                            self.settings.connect_timeout.as_secs_f64()
                        ),
                    )
                    .with_help("start the force/torque sensor's driver (geometry_msgs/WrenchStamped) on the same DDS domain, or drop --wrench-topic"));
                }
                Some(_) => std::thread::sleep(Duration::from_millis(1)),
            }
        }
    }

    fn bridge_mut(&mut self) -> Result<&mut Bridge, BackendFault> {
        self.bridge
            .as_mut()
            .ok_or_else(|| BackendFault::new(DDS_SETUP, "the ROS 2 backend was used before bind"))
    }
}

impl Backend for Ros2Backend {
    fn name(&self) -> &'static str {
        "ros2"
    }

    fn bind(&mut self, joints: &[String], schedule: &Schedule) -> Result<(), Diagnostic> {
        let period = Duration::from_secs_f64(schedule.dt());
        let driven = Driven::of_schedule(schedule, joints);
        self.sim_only = crate::runtime::backend::sim_only_probe_warnings(schedule);
        let mut config = self.settings.bridge_config(&driven, period)?;
        let observed: Vec<usize> = (0..joints.len())
            .filter(|d| !driven.dofs.contains(d))
            .collect();
        config.observed_joints = observed.iter().map(|&d| joints[d].clone()).collect();
        let mut bridge = Bridge::new(config)?;
        let depth = bridge.config().history_depth;
        self.inputs = Inputs::new(bridge.node_mut(), &schedule.inputs, depth)?;
        let wait = self.settings.connect_timeout;
        let topic = self.settings.state_topic.clone();
        if !bridge.wait_for_clock(wait) {
            return Err(Diagnostic::error(
                crate::backends::ros2::sim_clock::CLOCK_STOPPED,
                format!(
                    "simulation time was asked for, but nothing arrived on `/clock` within {:.1} s",
                    wait.as_secs_f64()
                ),
            )
            .with_help("start the simulator with its clock publisher (gz_ros2_control / ros_gz_bridge's /clock, MuJoCo's), or drop --use-sim-time / `clock sim`"));
        }
        if !bridge.wait_for_peers(wait) {
            let help = match &bridge.config().security {
                None => "start the robot (or `imp sim-serve`) on the same DDS domain (--domain / ROS_DOMAIN_ID) and with the same --commands mapping".to_string(),
                Some(sec) => format!(
                    "start the robot (or `imp sim-serve`) on the same DDS domain and --commands mapping, with DDS Security on: this run uses {}, so the robot needs an enclave of a keystore with the same identity and permissions CAs, whose permissions let it publish `{topic}` and read the commands (an unsecured or foreign-CA robot is not heard)",
                    sec.describe()
                ),
            };
            return Err(Diagnostic::error(
                NO_ROBOT,
                format!(
                    "no robot answered within {:.1} s: nobody publishes `{topic}` or reads the commands",
                    wait.as_secs_f64()
                ),
            )
            .with_help(help));
        }
        if !bridge.wait_for_first_state(wait)? {
            return Err(Diagnostic::error(
                NO_ROBOT,
                format!(
                    "the robot was found but sent no fresh joint state on `{topic}` within {:.1} s",
                    wait.as_secs_f64()
                ),
            )
            .with_help("check the robot's clock (states older than the maximum age are rejected) and that it publishes at its rate"));
        }
        check_required_joints(
            &self.settings.require_joints,
            &driven,
            bridge.stats(),
            &topic,
        )?;
        let arms: Vec<String> = schedule.arms.iter().map(|a| a.name.clone()).collect();
        self.grippers =
            crate::backends::ros2::gripper_action::open(&mut bridge, &self.settings, &arms)?;
        // One robot only: listen a little longer for a second writer of the states (its
        // samples, or discovery) and look for another commander, before any torque is sent.
        let settle = Instant::now() + WRITER_SETTLE.max(period * 5);
        while Instant::now() < settle {
            bridge.read_state()?;
            std::thread::sleep(Duration::from_millis(1));
        }
        bridge.check_writers()?;
        self.wait_for_wrenches(&mut bridge)?;
        if let Some(c) = &self.settings.hold_controller {
            let (timeout, wait) = (self.settings.switch_timeout, self.settings.connect_timeout);
            self.handover = Some(Handover::connect(&mut bridge, c, timeout, wait)?);
        }
        self.tips = schedule
            .arms
            .iter()
            .map(|a| self.model.as_ref().and_then(|m| m.frame_id(&a.tip)))
            .collect();
        if let Some(s) = bridge.state() {
            check_start(schedule, &driven, &s.q, self.settings.start_tolerance)?;
        }
        self.zeros = vec![0.0; driven.names.len()];
        self.tau_driven = vec![0.0; driven.names.len()];
        self.g_driven = vec![0.0; driven.names.len()];
        self.gravity_hold = schedule.robot.compensate_gravity && self.model.is_some();
        self.rest_q = schedule
            .robot
            .start_q
            .clone()
            .unwrap_or_else(|| vec![0.0; joints.len()]);
        self.rest_q.resize(joints.len(), 0.0);
        self.observed = observed.iter().map(|&d| (d, self.rest_q[d], 0.0)).collect();
        self.test_fault = fault::from_env()?;
        // On simulation time the loop ticks once per state: there is no stale tick to predict.
        self.predictor = self
            .model
            .as_ref()
            .filter(|_| !self.settings.sim_time)
            .and_then(|m| Predictor::new(m, &driven, self.gravity_hold));
        self.driven = Some(driven);
        self.period = period;
        self.origin = Instant::now();
        self.next_tick = self.origin + period;
        self.now = 0.0;
        self.clock_origin_ns = bridge.now_ns();
        bridge.reset_watchdog();
        self.bridge = Some(bridge);
        Ok(())
    }

    fn time(&self) -> f64 {
        self.now
    }

    fn read_state(&mut self, q: &mut [f64], qd: &mut [f64]) -> Result<(), BackendFault> {
        let Some(bridge) = self.bridge.as_mut() else {
            return Err(BackendFault::new(
                DDS_SETUP,
                "the ROS 2 backend was used before bind",
            ));
        };
        let read = match self.pending.take() {
            Some(r) => r,
            None => bridge.read_state().map_err(fault)?,
        };
        if !read.fresh
            && let (Some(p), Some(model)) = (self.predictor.as_mut(), self.model.as_ref())
        {
            // The robot kept the last command since the previous tick.
            p.advance_to(model, bridge.last_torque(), Instant::now());
        }
        if let Some((topic, silence)) = bridge.silent_wrench(self.settings.watchdog) {
            // A stale force/torque sensor trips the watchdog like a stale state.
            let message = format!(
                "no fresh wrench on `{topic}` for {} (watchdog {:.0} ms); the robot is held in the safe state",
                silence.map_or_else(
                    || "the whole run".to_string(),
                    |d| format!("{:.1} ms", d.as_secs_f64() * 1e3)
                ),
                self.settings.watchdog.as_secs_f64() * 1e3
            );
            bridge.trip_watchdog();
            let _ = bridge.send_torque(&self.zeros);
            return Err(BackendFault::new(WATCHDOG_TRIPPED, message));
        }
        if let Some(m) = Self::bad_wrench_frame(self.model.as_ref(), bridge) {
            return Err(BackendFault::new(
                BAD_WRENCH,
                format!("{m} (help: {WRENCH_FRAME_HELP})"),
            ));
        }
        self.grippers
            .poll(self.now)
            .map_err(|e| BackendFault::new(GRIPPER_FAILED, e))?;
        self.num_ticks += 1;
        if self.num_ticks.is_multiple_of(WRITER_CHECK_TICKS) {
            bridge.check_writers().map_err(fault)?;
        }
        if read.watchdog_tripped() {
            // Publish the latched hold at once: the loop stops on this fault and sends nothing more.
            let _ = bridge.send_torque(&self.zeros);
            let d = bridge.trip_diagnostic().unwrap_or_else(|| {
                Diagnostic::error(
                    WATCHDOG_TRIPPED,
                    "the bridge's watchdog latched the safe state",
                )
            });
            return Err(fault(d));
        }
        let Some(s) = bridge.state() else {
            return Err(BackendFault::new(
                WATCHDOG_TRIPPED,
                "no joint state has arrived from the robot",
            ));
        };
        let Some(driven) = self.driven.as_ref() else {
            return Err(BackendFault::new(
                DDS_SETUP,
                "the ROS 2 backend has no joints",
            ));
        };
        if q.len() != self.rest_q.len() || qd.len() != q.len() {
            return Err(BackendFault::new(
                BAD_COMMAND,
                format!(
                    "the loop asks for {} joints but the model bound has {}",
                    q.len(),
                    self.rest_q.len()
                ),
            ));
        }
        q.copy_from_slice(&self.rest_q);
        qd.fill(0.0);
        // A finger keeps its newest value when a state lacks it.
        for (slot, &(sq, sqd)) in self.observed.iter_mut().zip(&s.observed) {
            if sq.is_finite() {
                (slot.1, slot.2) = (sq, if sqd.is_finite() { sqd } else { 0.0 });
            }
            q[slot.0] = slot.1;
            qd[slot.0] = slot.2;
        }
        for (k, &dof) in driven.dofs.iter().enumerate() {
            q[dof] = s.q[k];
            qd[dof] = s.qd[k];
        }
        if self.model.is_some() {
            self.q_full.clear();
            self.q_full.extend_from_slice(q);
            self.kinematics_done = false;
        }
        if read.fresh
            && let Some(p) = self.predictor.as_mut()
        {
            p.reset(q, &s.qd, Instant::now());
        }
        if self.gravity_hold
            && let (Some(model), Some(data)) = (self.model.as_ref(), self.mdata.as_mut())
            && q.len() == model.num_dofs()
        {
            // The hold a watchdog trip latches must not drop an arm that does not cancel
            // gravity itself: it keeps g(q) of the last state.
            calc_joint_kinematics(model, data, q);
            self.kinematics_done = true;
            let g = calc_gravity(model, data);
            for (slot, &dof) in self.g_driven.iter_mut().zip(&driven.dofs) {
                *slot = g[dof];
            }
            if let Some(b) = self.bridge.as_mut() {
                b.set_hold_bias(&self.g_driven);
            }
        }
        Ok(())
    }

    fn calc_probes(&mut self, schedule: &Schedule, out: &mut [f64]) {
        // No contact or cloth sensing on hardware; the runtime computes the model-based probes.
        // A force/torque sensor gives tip_force and tip_torque.
        calc_wrench_probes(schedule, out, |arm, w| self.calc_tip_wrench(arm, w));
        self.grippers.fill_probes(schedule, out);
    }

    fn warnings(&self) -> Vec<Diagnostic> {
        let grippers = self.grippers.warnings().iter();
        self.sim_only.iter().chain(grippers).cloned().collect()
    }

    fn read_tip_wrench(&mut self, arm: usize, out: &mut [f64; 6]) -> Result<bool, BackendFault> {
        self.calc_tip_wrench(arm, out)
    }

    fn read_inputs(
        &mut self,
        _schedule: &Schedule,
        t: f64,
        slots: &mut [crate::runtime::sequencer::InputSlot],
    ) -> Result<(), BackendFault> {
        let kin = match (self.model.as_ref(), self.mdata.as_mut()) {
            (Some(model), Some(data)) => Some(Kinematics {
                model,
                data,
                q: &self.q_full,
                done: &mut self.kinematics_done,
            }),
            _ => None,
        };
        self.inputs.poll(t, kin, slots).map_err(fault)
    }

    fn apply(&mut self, schedule: &Schedule, event: &Event) -> Result<(), BackendFault> {
        let arm_name = |a: usize| {
            schedule
                .arms
                .get(a)
                .map_or_else(|| format!("#{a}"), |x| x.name.clone())
        };
        match event {
            Event::Grip { arm, .. } if self.grippers.has(*arm) => Err(BackendFault::new(
                GRIP_NEEDS_WIDTH,
                format!(
                    "arm `{}`'s gripper is a ROS 2 action, which needs a width (help: write `grip {0} width W speed V force F`)",
                    arm_name(*arm)
                ),
            )),
            Event::Grip { arm, close } => {
                let name = arm_name(*arm);
                let num = self.settings.gripper_topics.len();
                if *arm >= num {
                    return Err(BackendFault::new(
                        NO_GRIPPER_TOPIC,
                        format!(
                            "the script grips with arm `{name}` but no gripper topic is configured for it ({num} given; help: pass --gripper-topic once per arm, in the script's arm order)"
                        ),
                    ));
                }
                // Position command: 0 closed, 1 open.
                let position = if *close { 0.0 } else { 1.0 };
                self.bridge_mut()?
                    .send_gripper(*arm, position)
                    .map(|_| ())
                    .map_err(fault)
            }
            Event::Push { arm, .. } => Err(BackendFault::new(
                SIM_ONLY_EVENT,
                format!(
                    "the script pushes arm `{}`, a disturbance only the simulator can apply (help: run it with `--backend sim`, or remove the push for the robot)",
                    arm_name(*arm)
                ),
            )),
            Event::Release { arm, .. } => Err(BackendFault::new(
                SIM_ONLY_EVENT,
                format!(
                    "the script makes arm `{}` let go of an object, a disturbance only the simulator can apply (help: run it with `--backend sim`)",
                    arm_name(*arm)
                ),
            )),
            // On a real robot a bolted bar is bolted by hand: nothing to send.
            Event::Attach { .. } => Ok(()),
            Event::GripWidth { arm, command } if self.grippers.has(*arm) => self
                .grippers
                .command(*arm, command)
                .map(|_| ())
                .map_err(|e| BackendFault::new(GRIPPER_FAILED, e)),
            Event::GripWidth { arm, .. } => Err(BackendFault::new(
                "imp::ros2::no-gripper-action",
                format!(
                    "the script drives arm `{}`'s gripper to a width, and no gripper action is configured for it (help: add `gripper_action ARM = \"/ACTION\"` or `grasp_action ARM = \"/ACTION\"` to the bridge block, or use `grip ARM open|close` with --gripper-topic)",
                    arm_name(*arm)
                ),
            )),
            Event::RemoveObject { object } => Err(BackendFault::new(
                SIM_ONLY_EVENT,
                format!(
                    "the script removes scene object `{}`, which only the simulator can do (help: run it with `--backend sim`)",
                    schedule
                        .objects
                        .get(*object)
                        .map_or("?", |o| o.name.node.as_str())
                ),
            )),
        }
    }

    fn write_torques(&mut self, tau: &[f64]) -> Result<(), BackendFault> {
        let Some(driven) = self.driven.as_ref() else {
            return Err(BackendFault::new(
                DDS_SETUP,
                "the ROS 2 backend was used before bind",
            ));
        };
        for (slot, &dof) in self.tau_driven.iter_mut().zip(&driven.dofs) {
            *slot = tau.get(dof).copied().unwrap_or(f64::NAN);
        }
        if let Some(TestFault::Panic { at }) = self.test_fault
            && self.now >= at
        {
            panic!("{} injected a panic at {at} s (a test hook)", fault::ENV);
        }
        if write_fails(self.test_fault, self.now, self.injected_failures) {
            self.injected_failures += 1;
            self.write_errors += 1;
            return Err(BackendFault::new(
                PUBLISH_FAILED,
                format!(
                    "cannot publish the command: {} injected a write error at {:.3} s (a test hook)",
                    fault::ENV,
                    self.now
                ),
            ));
        }
        let Some(bridge) = self.bridge.as_mut() else {
            return Err(BackendFault::new(
                DDS_SETUP,
                "the ROS 2 backend was used before bind",
            ));
        };
        let sent = bridge.send_torque(&self.tau_driven).map(|_| ());
        if sent.is_err() {
            self.write_errors += 1;
        }
        sent.map_err(fault)
    }

    fn advance(&mut self) -> Result<(), BackendFault> {
        if self.settings.sim_time {
            // Simulation time: one tick per new state, at `/clock`'s time.
            let b = self.bridge_mut()?;
            let read = b.wait_for_new_state().map_err(fault)?;
            let t = b.now_ns().saturating_sub(self.clock_origin_ns) as f64 * 1e-9;
            self.pending = Some(read);
            self.now = self.now.max(t);
            return Ok(());
        }
        let deadline = self.next_tick;
        let now = Instant::now();
        if now > deadline {
            // Late: count it and go on at the next tick of the fixed grid (no burst of ticks
            // to catch up, no drift of the grid).
            let b = self.bridge_mut()?;
            b.record_overrun();
            b.record_wake(now - deadline);
            let late = (now - deadline).as_secs_f64();
            let skipped = (late / self.period.as_secs_f64()).floor() + 1.0;
            self.next_tick = deadline + self.period.mul_f64(skipped);
        } else {
            while Instant::now() < deadline {
                std::thread::sleep(deadline - Instant::now());
            }
            let late = Instant::now().saturating_duration_since(deadline);
            self.bridge_mut()?.record_wake(late);
            self.next_tick = deadline + self.period;
        }
        self.now = self.origin.elapsed().as_secs_f64();
        Ok(())
    }

    fn bridge_stats(&self) -> Option<BridgeStats> {
        Some(self.bridge.as_ref()?.stats().clone())
    }

    fn bridge_figures(&self) -> Option<BridgeFigures> {
        let b = self.bridge.as_ref()?;
        let s = b.stats();
        let mut values = [0.0; BRIDGE_FIGURES.len()];
        let figures = [
            s.num_states_received as f64,
            s.num_states_stale as f64,
            s.num_commands_published as f64,
            s.num_publish_would_block as f64,
            self.write_errors as f64,
            s.num_loop_overruns as f64,
            s.num_watchdog_trips as f64,
            b.since_fresh().as_secs_f64() * 1e3,
        ];
        values.copy_from_slice(&figures);
        Some(BridgeFigures { values })
    }

    fn final_stop(&mut self) -> Option<FinalStop> {
        self.finish()
    }
}

#[cfg(test)]
mod tests;
