//! The tick loop: read state, advance the schedule, compose torques, saturate, write; with a trace, probe statistics, a safe stop on faults and a summary at the end.

use super::backend::Backend;
use super::columns::Columns;
pub use super::columns::trace_columns;
use super::feedback::Feedback;
use super::input_tally::InputTally;
use super::record::{RecordOptions, Recorder};
use super::safety::{SafeStop, StopCause, first_non_finite};
use super::summary::{CaptureRecord, Outcome, PhaseSpan, ProbeTable, Safety, Summary};
use super::trace::TraceWriter;
use crate::check::program::ProbeKind;
use crate::compile::schedule::Schedule;
use crate::control::ControlData;
use crate::diagnostics::Diagnostic;
use crate::model::{Data, Model, calc_gravity, calc_joint_kinematics};
use crate::runtime::sequencer::{ScheduleData, Signals, TaskOutcome};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

mod record;
use record::write_plots;

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Where `trace.csv`, `summary.json` and the plots go (none: nothing is written).
    pub report_dir: Option<PathBuf>,
    /// Record every n-th tick in the trace.
    pub decimate: usize,
    /// Pace the loop to the wall clock (the simulator otherwise runs as fast as it can).
    pub realtime: bool,
    /// Stop after this much task time even if phases remain.
    pub max_time: Option<f64>,
    /// Show a progress bar on stderr.
    pub progress: bool,
    pub seed: u64,
    /// Set by Ctrl-C; the loop then stops safely.
    pub interrupt: Arc<AtomicBool>,
    /// The number of a termination signal (SIGTERM, SIGHUP) that arrived, 0 for none; the loop
    /// then stops safely as for Ctrl-C and names the signal.
    pub signal: Arc<AtomicUsize>,
    /// Real-time scheduling of the thread that ticks (`--rt-priority`, `--cpu`), applied once
    /// the loop's other threads exist.
    pub rt: super::rt::RtRequest,
    /// Joint damping of the safe-stop hold, N·m·s/rad.
    pub hold_damping: f64,
    /// Also write the run as an MCAP file (`--record`).
    pub record: Option<RecordOptions>,
    /// Also serve the run over the Foxglove WebSocket protocol (`--live`).
    pub live: Option<super::live::LiveOptions>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            report_dir: None,
            decimate: 10,
            realtime: false,
            max_time: None,
            progress: false,
            seed: 0,
            interrupt: Arc::new(AtomicBool::new(false)),
            signal: Arc::new(AtomicUsize::new(0)),
            rt: super::rt::RtRequest::default(),
            hold_damping: 5.0,
            record: None,
            live: None,
        }
    }
}

/// What went wrong at which script line: the first active element whose own torques are not
/// finite (each is evaluated alone on a copy of the tick's data; this runs only on a fault),
/// else the phase being run.
fn blame(schedule: &Schedule, cdata: &crate::control::ControlData, phase: usize) -> String {
    for (i, e) in schedule.elements.iter().enumerate() {
        if !cdata.active[i] {
            continue;
        }
        let mut alone = cdata.clone();
        alone
            .active
            .iter_mut()
            .enumerate()
            .for_each(|(j, a)| *a = j == i);
        let bad = match schedule.controller(phase).calc_torques(&mut alone) {
            Ok(_) => first_non_finite(alone.tau.as_slice()).is_some(),
            Err(_) => true,
        };
        if bad {
            return format!("element `{}` ({})", e.name, schedule.locate(e.span));
        }
    }
    match schedule.phases.get(phase) {
        Some(p) => format!(
            "the torques composed in phase `{}` ({})",
            p.name,
            schedule.locate(p.span)
        ),
        None => "the composed torques".to_string(),
    }
}

/// Runs `schedule` on `backend` until the last phase ends, a fault, or Ctrl-C. The trace and
/// summary are written as the run goes, so a stop loses nothing already recorded.
pub fn run(
    schedule: &Schedule,
    model: &Model,
    backend: &mut dyn Backend,
    opts: &RunOptions,
) -> Result<Summary, Diagnostic> {
    let mut session = Session::new(schedule, model, backend, opts)?;
    let mut failed = None;
    loop {
        let t = backend.time();
        // A panic in a tick is caught so that the backend's final stop still runs and the
        // report is still written; the run then ends as a safe stop naming the panic.
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| session.tick(backend, t))) {
            Ok(Ok(flow)) if flow.is_break() => break,
            Ok(Ok(_)) => {}
            Ok(Err(d)) => {
                failed = Some(d);
                break;
            }
            Err(payload) => {
                let message = panic_message(payload.as_ref());
                session.lp.stop.record(StopCause::Panic { message });
                break;
            }
        }
    }
    let summary = session.finish(backend);
    match failed {
        Some(d) => Err(d),
        None => summary,
    }
}

/// The text of a caught panic's payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_string())
}

/// The tick loop one tick at a time, for a host that owns the loop (the embedded controller):
/// [`run`] is `new`, `tick` at the backend's time until it breaks, then `finish`.
pub struct Session<'a> {
    lp: Loop<'a>,
    /// The time of the last tick.
    t: f64,
}

impl<'a> Session<'a> {
    /// Binds `backend` to the model's degrees of freedom and allocates everything the ticks use.
    pub fn new(
        schedule: &'a Schedule,
        model: &'a Model,
        backend: &mut dyn Backend,
        opts: &'a RunOptions,
    ) -> Result<Self, Diagnostic> {
        let joints: Vec<String> = model.dof_names().to_vec();
        backend.bind(&joints, schedule)?;
        let mut lp = Loop::new(schedule, model, opts, joints)?;
        lp.require_force_sensors(backend)?;
        super::rt::apply(&opts.rt)?;
        Ok(Session { lp, t: 0.0 })
    }

    /// One tick at task time `t`: the loop's numbered steps. Breaks when the run is over (the
    /// last phase ended, the safe stop's hold is over, `max_time`, or a backend that cannot go
    /// on); the torques are then not written when the task ended before step 4.
    pub fn tick(
        &mut self,
        backend: &mut dyn Backend,
        t: f64,
    ) -> Result<ControlFlow<()>, Diagnostic> {
        let opts = self.lp.opts;
        let lp = &mut self.lp;
        self.t = t;
        // 1. State.
        if lp.read_state(backend, t).is_break() {
            return Ok(ControlFlow::Break(()));
        }
        // 2. Kinematics, probes and the schedule: phase transitions and timed events. The tick
        // that ends the task is the last in the statistics and the trace.
        if lp.stop.safe.is_active() {
            lp.note_measured();
        } else if lp.advance_schedule(backend, t).is_break() {
            lp.push_stats();
            lp.write_row(t, true)?;
            let phase = lp.measured.first().copied().unwrap_or(0);
            lp.record_sample(backend, t, phase, true);
            return Ok(ControlFlow::Break(()));
        }
        // 3. Ctrl-C, SIGTERM or SIGHUP.
        if !lp.stop.safe.is_active() {
            if opts.interrupt.load(Ordering::Relaxed) {
                lp.stop.trigger(StopCause::Interrupted, t);
            } else if let n @ 1.. = opts.signal.load(Ordering::Relaxed) {
                lp.stop.trigger(StopCause::Signal { number: n as i32 }, t);
            }
        }
        // 4. Composed, saturated torques (or the safe stop's).
        lp.calc_torques(t);
        // 5. Write.
        if lp.write_torques(backend, t).is_break() {
            return Ok(ControlFlow::Break(()));
        }
        // 6. Record: probe statistics, the trace row and the progress bar.
        lp.record(backend, t)?;
        // 7. Next tick, unless the run is over.
        Ok(lp.advance(backend, t))
    }

    /// After the last tick: closes the phases and the trace, and writes the summary and the
    /// plots.
    pub fn finish(self, backend: &mut dyn Backend) -> Result<Summary, Diagnostic> {
        self.lp.finish(backend, self.t)
    }

    /// The summary so far, as `finish` would give it after this tick (nothing is written).
    pub fn summary(&self, backend: &dyn Backend) -> Summary {
        self.lp.summary(backend, self.t)
    }

    /// The torques of the last tick, in the model's degree-of-freedom order.
    pub fn tau(&self) -> &[f64] {
        self.lp.cdata.tau.as_slice()
    }

    /// The index of the phase being run (the last one once the task has ended).
    pub fn phase(&self) -> usize {
        self.lp.phase_idx()
    }

    /// How the task ended, once it has.
    pub fn outcome(&self) -> Option<TaskOutcome> {
        self.lp.sd.outcome
    }

    /// Whether a safe stop is running (or ran).
    pub fn safe_stop(&self) -> bool {
        self.lp.stop.safe.is_active()
    }

    /// Starts the safe stop at `t` for `cause`, a fault the host found (the first is reported).
    pub fn trigger_safe_stop(&mut self, cause: StopCause, t: f64) {
        self.lp.stop.trigger(cause, t);
    }

    /// The trace columns after `t` and `phase` (the names of [`Session::trace_row`]'s values).
    pub fn trace_columns(&self) -> &[String] {
        self.lp.columns.names()
    }

    /// The trace row of the last tick and its phase label, as `trace.csv` has them. Allocates
    /// nothing.
    pub fn trace_row(&mut self) -> (&str, &[f64]) {
        let lp = &mut self.lp;
        let phase_idx = lp.phase_idx();
        lp.columns
            .fill_row(lp.schedule, &lp.cdata, &lp.sd, &lp.probes, &mut lp.row);
        (lp.phase_label(phase_idx), &lp.row)
    }
}

/// The first fault of a run and the safe stop it triggers.
struct Stop {
    cause: Option<StopCause>,
    safe: SafeStop,
}

impl Stop {
    /// Records `cause` unless an earlier fault was recorded (the first one is reported).
    fn record(&mut self, cause: StopCause) {
        self.cause.get_or_insert(cause);
    }

    /// Records `cause` and starts the safe stop at `t`.
    fn trigger(&mut self, cause: StopCause, t: f64) {
        self.record(cause);
        self.safe.trigger(t);
    }
}

fn io_err(what: &str, e: std::io::Error) -> Diagnostic {
    Diagnostic::error("imp::report-io", format!("cannot write {what}: {e}"))
        .with_help("check that the report folder is writable")
}

/// Everything the tick loop keeps between ticks, allocated once before the first tick.
struct Loop<'a> {
    schedule: &'a Schedule,
    model: &'a Model,
    opts: &'a RunOptions,
    joints: Vec<String>,
    mdata: Data,
    sd: ScheduleData,
    cdata: ControlData,
    columns: Columns,
    row: Vec<f64>,
    probes: Vec<f64>,
    table: ProbeTable,
    /// The phases the tick's probe readings belong to: those running when they were read,
    /// before the schedule advanced on them (a phase's statistics include the reading that
    /// ended it). One per running branch inside a parallel block.
    measured: Vec<usize>,
    trace: Option<TraceWriter>,
    recorder: Option<Recorder>,
    /// The `--live` server's side of the loop, a recorder of its own.
    live: Option<Recorder>,
    stop: Stop,
    saturation_events: u64,
    phases: Vec<PhaseSpan>,
    /// The schedule's phase of each span in `phases`.
    phase_ids: Vec<usize>,
    /// The URDF's effort limits, which bound the torque once g(q) is added.
    effort: Vec<f64>,
    /// Force feedback, when an element needs it.
    feedback: Option<Feedback>,
    bar: Option<indicatif::ProgressBar>,
    /// Every capture taken so far, for the summary.
    captures: Vec<(usize, crate::runtime::sequencer::CaptureSlot)>,
    /// Each arm's sensed tip wrench this tick, for force elements (NaN where not read).
    wrenches: Vec<[f64; 6]>,
    /// The arms whose tip wrench a force element reads.
    force_arms: Vec<bool>,
    wall0: Instant,
    ticks: u64,
    started: bool,
    /// Counts the phase changes (for the recording's `/imp/phase` in a parallel block).
    generation: u64,
    /// Whether the recording has the stop cause as an event.
    cause_noted: bool,
    input_tally: InputTally,
}

impl<'a> Loop<'a> {
    fn new(
        schedule: &'a Schedule,
        model: &'a Model,
        opts: &'a RunOptions,
        joints: Vec<String>,
    ) -> Result<Self, Diagnostic> {
        let n = model.num_dofs();
        let mdata = Data::new(model);
        let (sd, cdata) = schedule.make_data()?;
        let columns = Columns::new(schedule, model);
        let row = vec![0.0; columns.names().len()];
        let probes = vec![f64::NAN; schedule.probes.len()];
        let table = ProbeTable::new(schedule.probes.len(), schedule.phases.len().max(1));
        let trace = match &opts.report_dir {
            Some(dir) => {
                std::fs::create_dir_all(dir).map_err(|e| io_err("the report folder", e))?;
                Some(
                    TraceWriter::create_with_branches(
                        &dir.join("trace.csv"),
                        columns.names(),
                        &schedule
                            .branches
                            .iter()
                            .map(|b| b.name.clone())
                            .collect::<Vec<_>>(),
                        200,
                    )
                    .map_err(|e| io_err("trace.csv", e))?,
                )
            }
            None => None,
        };
        let recorder = match &opts.record {
            Some(r) => Some(Recorder::start(r, schedule, model)?),
            None => None,
        };
        let live = match &opts.live {
            Some(l) => Some(super::live::start_recorder(l, schedule, model)?),
            None => None,
        };
        let stop = Stop {
            cause: None,
            safe: SafeStop::new(n, opts.hold_damping, 0.2, 0.5),
        };
        let wall0 = Instant::now();
        Ok(Loop {
            schedule,
            model,
            opts,
            joints,
            mdata,
            sd,
            cdata,
            columns,
            row,
            probes,
            table,
            measured: Vec::with_capacity(schedule.branches.len().max(1)),
            trace,
            recorder,
            live,
            stop,
            saturation_events: 0,
            phases: Vec::with_capacity(schedule.phases.len()),
            phase_ids: Vec::with_capacity(schedule.phases.len()),
            effort: model.effort_limits(),
            feedback: Feedback::new(schedule, model),
            bar: opts.progress.then(|| progress_bar(schedule)),
            captures: Vec::with_capacity(4 * schedule.captures.len()),
            wrenches: vec![[f64::NAN; 6]; schedule.arms.len()],
            force_arms: force_arms(schedule),
            wall0,
            ticks: 0,
            started: false,
            generation: 0,
            cause_noted: false,
            input_tally: InputTally::new(schedule),
        })
    }

    /// Step 1: reads the joint state; a backend fault ends the loop, a non-finite state starts
    /// the safe stop.
    fn read_state(&mut self, backend: &mut dyn Backend, t: f64) -> ControlFlow<()> {
        let cdata = &mut self.cdata;
        if let Err(f) = backend.read_state(cdata.q.as_mut_slice(), cdata.qdot.as_mut_slice()) {
            let message = f.to_string();
            self.stop.trigger(StopCause::Backend { message }, t);
            return ControlFlow::Break(());
        }
        if let Some(i) =
            first_non_finite(cdata.q.as_slice()).or_else(|| first_non_finite(cdata.qdot.as_slice()))
        {
            let what = format!("the measured state of joint `{}`", self.joints[i]);
            self.stop.trigger(StopCause::NonFinite { what }, t);
        }
        ControlFlow::Continue(())
    }

    /// Step 2: frames, probes, the schedule's start or advance, and its due events. Breaks
    /// when the last phase has ended.
    fn advance_schedule(&mut self, backend: &mut dyn Backend, t: f64) -> ControlFlow<()> {
        let schedule = self.schedule;
        if let Some(fb) = self.feedback.as_mut()
            && let Err(e) =
                fb.calc_before_frames(schedule, self.model, &mut self.mdata, &mut self.cdata)
        {
            let message = format!("kinematics: {e}");
            self.stop.trigger(StopCause::Backend { message }, t);
        }
        if let Err(e) = schedule
            .binding
            .calc_frames(self.model, &mut self.mdata, &mut self.cdata)
        {
            let message = format!("kinematics: {e}");
            self.stop.trigger(StopCause::Backend { message }, t);
        }
        if let Some(fb) = self.feedback.as_mut()
            && let Err(f) = fb.calc_after_frames(
                schedule,
                self.model,
                &mut self.mdata,
                &mut self.cdata,
                backend,
            )
        {
            let message = f.to_string();
            self.stop.trigger(StopCause::Backend { message }, t);
        }
        if let Err(f) = backend.read_inputs(schedule, t, &mut self.sd.inputs) {
            let message = f.to_string();
            self.stop.trigger(StopCause::Backend { message }, t);
        }
        self.input_tally.update(schedule, &self.sd, t);
        backend.calc_probes(schedule, &mut self.probes);
        calc_runtime_probes(schedule, &self.sd, &self.cdata, &mut self.probes);
        self.read_force_sensors(backend, t);
        if !self.started {
            let signals = Signals {
                probes: &self.probes,
                tip_wrenches: &self.wrenches,
            };
            schedule.calc_start_with(&mut self.sd, &mut self.cdata, &signals, t);
            self.log_captures();
            self.started = true;
            self.note_measured();
            if !schedule.phases.is_empty() {
                match schedule.blocks.iter().find(|b| b.first_phase == 0) {
                    Some(b) => {
                        for gi in b.branches.clone() {
                            self.start_phase_span(schedule.branches[gi].first, t);
                        }
                    }
                    None => self.start_phase_span(0, t),
                }
            }
        } else {
            self.note_measured();
            let signals = Signals {
                probes: &self.probes,
                tip_wrenches: &self.wrenches,
            };
            schedule.calc_advance(&mut self.sd, &mut self.cdata, &signals, t);
            self.log_captures();
            self.sd.last_end = None;
            for i in 0..self.sd.ended.len() {
                let end = self.sd.ended[i];
                let open = (0..self.phases.len())
                    .rev()
                    .find(|&j| self.phase_ids[j] == end.phase && self.phases[j].ended_by.is_none());
                if let Some(span) = open.map(|j| &mut self.phases[j]) {
                    span.end_s = t;
                    span.ended_by = Some(end.by.as_str());
                    span.reaction_line = end
                        .reaction
                        .map(|s| crate::span::line_col(&schedule.source.text, s.start as usize).0);
                }
            }
            for i in 0..self.sd.started.len() {
                self.start_phase_span(self.sd.started[i], t);
            }
            if !self.sd.ended.is_empty() || !self.sd.started.is_empty() {
                self.generation += 1;
            }
            if self.sd.finished {
                return ControlFlow::Break(());
            }
        }
        for ev in self.sd.due.iter() {
            if let Err(f) = backend.apply(schedule, ev) {
                let message = f.to_string();
                self.stop.trigger(StopCause::Backend { message }, t);
            }
        }
        ControlFlow::Continue(())
    }

    /// Before the first tick: an arm that a force element reads must have a force/torque
    /// reading on this backend, or the run does not start.
    fn require_force_sensors(&mut self, backend: &mut dyn Backend) -> Result<(), Diagnostic> {
        let mut w = [0.0; 6];
        for (arm, _) in self.force_arms.iter().enumerate().filter(|(_, f)| **f) {
            // A reading that has not arrived yet is the watchdog's business once the run ticks.
            if let Ok(false) = backend.read_tip_wrench(arm, &mut w) {
                let a = &self.schedule.arms[arm];
                let element = self.schedule.elements.iter().find(|e| {
                    e.arm == Some(arm) && e.initial.clone().force_tracking_mut().is_some()
                });
                let mut d = Diagnostic::error(
                    "imp::no-force-sensor",
                    format!(
                        "the `{}` backend has no force/torque reading at arm `{}`'s tip, which a force element reads",
                        backend.name(),
                        a.name
                    ),
                )
                .with_help("on ROS 2, name the arm's WrenchStamped topic (`--wrench-topic`, or `wrench` in the script's bridge block)");
                if let Some(e) = element {
                    d = d.with_label(e.span, "reads the tip force");
                }
                return Err(d.with_source(self.schedule.source.clone()));
            }
        }
        Ok(())
    }

    /// Reads the tip wrenches that force elements use; a backend fault starts the safe stop.
    fn read_force_sensors(&mut self, backend: &mut dyn Backend, t: f64) {
        for (arm, w) in self.wrenches.iter_mut().enumerate() {
            if !self.force_arms[arm] {
                continue;
            }
            match backend.read_tip_wrench(arm, w) {
                Ok(true) => {}
                Ok(false) => {
                    w.fill(f64::NAN);
                    let message = format!(
                        "no force/torque reading at arm `{}`'s tip, which a force element reads [imp::no-force-sensor]",
                        self.schedule.arms[arm].name
                    );
                    self.stop.trigger(StopCause::Backend { message }, t);
                }
                Err(f) => {
                    w.fill(f64::NAN);
                    let message = f.to_string();
                    self.stop.trigger(StopCause::Backend { message }, t);
                }
            }
        }
    }

    /// Notes the captures taken at this advance for the summary (at phase boundaries only;
    /// no allocation while the reserved room lasts).
    fn log_captures(&mut self) {
        for &c in &self.sd.captured_now {
            if let Some(slot) = self.sd.captures.get(c) {
                self.captures.push((c, *slot));
            }
        }
    }

    /// The captures taken so far, as the summary lists them.
    fn capture_records(&self) -> Vec<CaptureRecord> {
        use crate::check::program::CaptureSource;
        let mut out = Vec::with_capacity(self.captures.len());
        for (c, slot) in &self.captures {
            let Some(def) = self.schedule.captures.get(*c) else {
                continue;
            };
            let phase = self.schedule.phases.get(slot.phase);
            let scalar = matches!(def.source, CaptureSource::Probe { .. });
            let (p, q) = (slot.position, slot.orientation.coords);
            out.push(CaptureRecord {
                name: def.name.node.clone(),
                phase: phase.map(|p| p.name.clone()).unwrap_or_default(),
                pass: phase.and_then(|p| p.pass),
                t_s: slot.t,
                value: scalar.then_some(slot.value),
                position_m: (!scalar).then_some([p.x, p.y, p.z]),
                orientation_xyzw: matches!(def.source, CaptureSource::Pose { .. })
                    .then_some([q.x, q.y, q.z, q.w]),
            });
        }
        out
    }

    fn start_phase_span(&mut self, k: usize, t: f64) {
        // The name is filled in by `summary` (a `String::new()` allocates nothing).
        self.phases.push(PhaseSpan {
            pass: self.schedule.phases[k].pass,
            ..PhaseSpan::new(String::new(), t)
        });
        self.phase_ids.push(k);
        if let Some(b) = &self.bar {
            b.set_message(self.schedule.phases[k].name.clone());
        }
    }

    /// Step 4: the composed, saturated torques; a fault is pinned on the element that produced
    /// it and starts the safe stop, whose torques then replace them.
    fn calc_torques(&mut self, t: f64) {
        let (schedule, cdata, sd) = (self.schedule, &mut self.cdata, &self.sd);
        if !self.stop.safe.is_active() {
            cdata.active.copy_from_slice(&sd.active);
            // The controller reports non-finite inputs or outputs as an error (and zeroes its
            // output); either way the fault is pinned on the element that produced it.
            let fault = match schedule.controller(sd.phase).calc_torques(cdata) {
                Ok(rep) => {
                    self.saturation_events += u64::from(rep.num_clamped);
                    first_non_finite(cdata.tau.as_slice())
                        .map(|_| String::from("a non-finite torque"))
                }
                Err(e) => Some(e.to_string()),
            };
            match fault {
                Some(detail) => {
                    let what = format!("{} ({detail})", blame(schedule, cdata, sd.phase));
                    self.stop.trigger(StopCause::NonFinite { what }, t);
                }
                None => self.stop.safe.record_good(cdata.tau.as_slice()),
            }
        }
        if self.stop.safe.is_active() {
            self.stop
                .safe
                .calc_torque(t, cdata.qdot.as_slice(), cdata.tau.as_mut_slice());
        }
        // `compensate gravity`: g(q) at the measured configuration, for the task's torques and
        // the safe stop's hold alike (the frames step computed the kinematics, except in a safe
        // stop, which skips it).
        if schedule.robot.compensate_gravity {
            if self.stop.safe.is_active() {
                calc_joint_kinematics(self.model, &mut self.mdata, cdata.q.as_slice());
            }
            let g = calc_gravity(self.model, &mut self.mdata);
            for ((tau, g), limit) in cdata.tau.iter_mut().zip(g.iter()).zip(&self.effort) {
                *tau = (*tau + g).clamp(-limit, *limit);
            }
        }
    }

    /// Step 5: writes the torques; a failed write starts the safe stop, or ends the loop when
    /// the safe stop is already running.
    fn write_torques(&mut self, backend: &mut dyn Backend, t: f64) -> ControlFlow<()> {
        if let Err(f) = backend.write_torques(self.cdata.tau.as_slice()) {
            self.stop.record(StopCause::Backend {
                message: f.to_string(),
            });
            if !self.stop.safe.is_active() {
                self.stop.safe.trigger(t);
            } else {
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    }

    /// The phase being run, as an index into the schedule's phases.
    fn phase_idx(&self) -> usize {
        self.sd
            .phase
            .min(self.schedule.phases.len().saturating_sub(1))
    }

    /// Step 7: ends the loop when the safe stop is over, `max_time` is reached or the backend
    /// cannot advance; else advances the backend (paced to the wall clock when asked).
    fn advance(&mut self, backend: &mut dyn Backend, t: f64) -> ControlFlow<()> {
        if self.stop.safe.finished(t) {
            return ControlFlow::Break(());
        }
        if let Some(max) = self.opts.max_time
            && t >= max
            && !self.stop.safe.is_active()
        {
            return ControlFlow::Break(());
        }
        if let Err(f) = backend.advance() {
            self.stop.record(StopCause::Backend {
                message: f.to_string(),
            });
            return ControlFlow::Break(());
        }
        if self.opts.realtime {
            let ahead = backend.time() - self.wall0.elapsed().as_secs_f64();
            if ahead > 0.0 {
                std::thread::sleep(std::time::Duration::from_secs_f64(ahead));
            }
        }
        ControlFlow::Continue(())
    }

    /// After the last tick at `t`: closes the phases and the trace, and writes the summary and
    /// the plots.
    fn finish(mut self, backend: &mut dyn Backend, t: f64) -> Result<Summary, Diagnostic> {
        let (schedule, opts) = (self.schedule, self.opts);
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        // The robot first: the final stop runs before anything is written.
        let final_stop = backend.final_stop();
        let figures = backend.bridge_figures();
        for rec in [self.recorder.as_mut(), self.live.as_mut()]
            .into_iter()
            .flatten()
        {
            rec.watch_bridge(t, figures, true);
            if let Some(c) = self.stop.cause.as_ref().filter(|_| !self.cause_noted) {
                rec.event(t, format!("stop: {}", c.describe()));
            }
            if let Some(f) = &final_stop {
                rec.event(t, format!("final stop: {}", f.description));
            }
        }
        if let Some(tr) = self.trace.as_mut() {
            tr.flush().map_err(|e| io_err("trace.csv", e))?;
        }
        drop(self.trace.take());
        let record = self.recorder.take().map(Recorder::finish);
        let live = self.live.take().map(Recorder::finish).map(|mut l| {
            l.clients = opts.live.as_ref().map(|o| o.server.clients());
            l.client_dropped = opts.live.as_ref().map(|o| o.server.client_dropped());
            l
        });
        let mut summary = Summary {
            record,
            live,
            ..self.summary(backend, t)
        };
        if let Some(w) = final_stop.as_ref().and_then(|f| f.warning.clone()) {
            summary.warnings.push(w);
        }
        summary.safety.final_stop = final_stop;
        if let Some(dir) = &opts.report_dir {
            let json = serde_json::to_string_pretty(&summary)
                .map_err(|e| io_err("summary.json", std::io::Error::other(e)))?;
            std::fs::write(dir.join("summary.json"), json)
                .map_err(|e| io_err("summary.json", e))?;
            write_plots(schedule, self.model, dir, &summary)
                .map_err(|e| Diagnostic::error("imp::report-plot", e))?;
        }
        Ok(summary)
    }

    /// The summary after the tick at `t`, the phase being run ending at `t` (without the
    /// recording's, which `finish` adds).
    fn summary(&self, backend: &dyn Backend, t: f64) -> Summary {
        let (schedule, opts) = (self.schedule, self.opts);
        // The spans' names are filled here, not at the phase's start, so that a tick that starts
        // a phase allocates nothing.
        let mut phases = self.phases.clone();
        for (span, &k) in phases.iter_mut().zip(&self.phase_ids) {
            span.name.clone_from(&schedule.phases[k].name);
            span.branch = schedule.phases[k]
                .branch
                .map(|b| schedule.branches[b].name.clone());
            if span.ended_by.is_none() {
                span.end_s = t;
            }
        }
        if schedule.blocks.is_empty()
            && let Some(last) = phases.last_mut()
        {
            last.end_s = t;
        }
        let phase_names: Vec<String> = schedule.phases.iter().map(|p| p.label.clone()).collect();
        let probe_names: Vec<String> = schedule
            .probes
            .iter()
            .map(|p| p.name.node.clone())
            .collect();
        Summary {
            script: schedule.source.name.clone(),
            backend: backend.name().to_string(),
            seed: opts.seed,
            sim_time_s: t,
            wall_time_s: self.wall0.elapsed().as_secs_f64(),
            ticks: self.ticks,
            rate_hz: schedule.rate_hz,
            params: schedule.params.iter().map(|p| p.to_json()).collect(),
            inputs: self.input_tally.records(schedule),
            phases,
            probes: self.table.to_summary(&probe_names, &phase_names),
            captures: self.capture_records(),
            outcome: self.sd.outcome.map(|o| match o {
                TaskOutcome::Succeeded => Outcome {
                    status: "succeeded",
                    message: None,
                },
                TaskOutcome::Failed { phase, at } => Outcome {
                    status: "failed",
                    message: Some(schedule.fail_message(phase, at).to_string()),
                },
            }),
            safety: Safety {
                saturation_events: self.saturation_events,
                safe_stop: self.stop.cause.is_some(),
                reason: self.stop.cause.as_ref().map(StopCause::describe),
                final_stop: None,
            },
            warnings: backend
                .warnings()
                .iter()
                .map(|d| format!("{}: {}", d.code, d.message))
                .collect(),
            bridge: backend.bridge_stats(),
            record: None,
            live: None,
        }
    }
}

/// A progress bar over the task's expected length (10 s for a phase without a bound).
fn progress_bar(schedule: &Schedule) -> indicatif::ProgressBar {
    let total_hint: f64 = schedule
        .phases
        .iter()
        .map(|p| p.duration.or(p.timeout).unwrap_or(10.0))
        .sum();
    let b = indicatif::ProgressBar::new((total_hint.max(schedule.dt()) * 1000.0) as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} ms  {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    b
}

/// Probes the runtime computes itself from the model: strokes, tip and joint positions and
/// commanded torques.
fn calc_runtime_probes(
    schedule: &Schedule,
    sd: &crate::runtime::sequencer::ScheduleData,
    cdata: &crate::control::ControlData,
    out: &mut [f64],
) {
    for (i, p) in schedule.probes.iter().enumerate() {
        match &p.kind {
            ProbeKind::Stroke { arm } => {
                let Some(a) = schedule.arms.get(arm.0) else {
                    continue;
                };
                let pos = cdata.frames[a.tip_slot].pose.translation.vector;
                // Along the direction of the arm's current oscillation, about where it started.
                out[i] = schedule
                    .elements
                    .iter()
                    .enumerate()
                    .filter(|(_, e)| e.arm == Some(arm.0))
                    .find_map(|(e, _)| schedule.oscillation_of(sd, e))
                    .map_or(f64::NAN, |(dir, origin)| (pos - origin).dot(&dir));
            }
            ProbeKind::TipPosition { arm, component } => {
                out[i] = schedule.arms.get(arm.0).map_or(f64::NAN, |a| {
                    component.of(&cdata.frames[a.tip_slot].pose.translation.vector)
                });
            }
            ProbeKind::JointTorque { arm } => {
                out[i] = schedule.arms.get(arm.0).map_or(f64::NAN, |a| {
                    a.chain
                        .dofs()
                        .iter()
                        .map(|&d| cdata.tau[d] * cdata.tau[d])
                        .sum::<f64>()
                        .sqrt()
                });
            }
            ProbeKind::JointPosition { dof, .. } => {
                out[i] = dof
                    .and_then(|d| cdata.q.get(d).copied())
                    .unwrap_or(f64::NAN);
            }
            _ => {}
        }
    }
}

/// Which arms a force element reads the tip wrench of.
fn force_arms(schedule: &Schedule) -> Vec<bool> {
    let mut out = vec![false; schedule.arms.len()];
    for e in &schedule.elements {
        if let Some(a) = e.arm
            && e.initial.clone().force_tracking_mut().is_some()
            && let Some(f) = out.get_mut(a)
        {
            *f = true;
        }
    }
    out
}
