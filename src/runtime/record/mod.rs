//! `imp run --record FILE.mcap`: the run as an MCAP file of ROS 2 (CDR) messages, as
//! `ros2 bag record -s mcap` writes them, for Foxglove, PlotJuggler and `ros2 bag play`.
//!
//! The tick loop copies each recorded tick into a [`Sample`] taken from a fixed pool and hands
//! it to a writer thread over a bounded queue; when the pool is empty (the writer is behind)
//! the sample is dropped and counted, and the tick never waits. The writer
//! ([`writer`]) computes the link frames from the model, encodes the messages and writes them
//! in chunks, so a file cut short (a full disk) stays readable up to its last complete chunk.

pub mod layout;
pub mod schema;
#[cfg(feature = "ros2")]
pub mod writer;

use crate::compile::schedule::Schedule;
use crate::control::ControlData;
use crate::diagnostics::Diagnostic;
use crate::model::Model;
use crate::runtime::backend::{BRIDGE_FIGURES, BridgeFigures};
use crate::runtime::sequencer::ScheduleData;
use layout::Layout;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

/// Samples in the pool: at 1 kHz, about a second of writer lag before samples are dropped.
pub const POOL_SIZE: usize = 1024;

/// What to record and where (`imp run --record FILE --record-decimate N`).
#[derive(Clone, Debug)]
pub struct RecordOptions {
    pub path: PathBuf,
    /// Record every n-th tick (phase changes are recorded at the tick they happen).
    pub decimate: usize,
    /// The URDF text, published once on `/robot_description`.
    pub urdf: Option<Arc<str>>,
}

/// The phase a sample was taken in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseCode {
    /// Before the first phase started, or a task without phases.
    None,
    /// Index into [`Layout::phases`].
    Phase(usize),
    /// The safe stop's hold.
    SafeStop,
    /// A parallel block runs; the number changes whenever a branch's phase does, and
    /// [`Sample::lanes`] has each branch's phase.
    Branches(u64),
}

/// One recorded tick. Its vectors are sized once; filling it allocates nothing.
#[derive(Clone, Debug)]
pub struct Sample {
    pub t: f64,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub tau: Vec<f64>,
    pub probes: Vec<f64>,
    /// Per [`Layout::refs`]: the reference's position and orientation (x, y, z, w) while its
    /// element is on.
    pub refs: Vec<Option<([f64; 3], [f64; 4])>>,
    /// Per arm: `[force; torque]` of its tip sensor, when the backend has one.
    pub wrenches: Vec<Option<[f64; 6]>>,
    pub phase: PhaseCode,
    /// The captures taken at this tick: index into [`Layout::captures`] and the value.
    pub captured: Vec<(usize, crate::runtime::sequencer::CaptureSlot)>,
    /// Per [`Layout::inputs`]: the input's reading (NaN before its first value).
    pub inputs: Vec<f64>,
    /// Per [`Layout::branches`]: the phase (index into [`Layout::phases`]) the branch runs,
    /// `usize::MAX` when it runs none.
    pub lanes: Vec<usize>,
}

impl Sample {
    fn new(layout: &Layout) -> Sample {
        let n = layout.joints.len();
        Sample {
            t: 0.0,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            tau: vec![0.0; n],
            probes: vec![f64::NAN; layout.probes.len()],
            refs: vec![None; layout.refs.len()],
            wrenches: vec![None; layout.arms.len()],
            phase: PhaseCode::None,
            captured: Vec::with_capacity(2 * layout.captures.len()),
            inputs: vec![f64::NAN; layout.inputs.len()],
            lanes: vec![usize::MAX; layout.branches.len()],
        }
    }
}

/// The recording's (or the live server's) figures in `summary.json`.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct RecordSummary {
    /// The MCAP file, or the live server's `ws://` address.
    pub path: String,
    /// Ticks handed to the writer.
    pub samples: u64,
    /// Ticks dropped because the writer was behind (the queue was full).
    pub dropped: u64,
    /// Messages written.
    pub messages: u64,
    /// `--live`: the clients that connected during the run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub clients: Option<u64>,
    /// `--live`: messages dropped for clients that read too slowly (counted per client).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub client_dropped: Option<u64>,
    /// The first write error (a full disk); the file then ends at its last complete chunk.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// Something recorded besides the ticks: the bridge's figures (10 times a second) and its fault
/// events, on `/imp/bridge/*`. Rare, so it may allocate.
#[derive(Clone, Debug)]
pub enum Note {
    /// The figures at task time `t`, one per [`BRIDGE_FIGURES`] name.
    Figures(f64, BridgeFigures),
    /// A fault event at task time `t`: a watchdog trip, an overrun burst, a write error, the
    /// stop cause, the final stop.
    Event(f64, String),
}

/// Notes waiting for the writer before new ones are dropped (a burst of events).
pub const NOTE_QUEUE: usize = 256;
/// Task time between two recorded samples of the bridge's figures, s.
pub const FIGURES_EVERY_S: f64 = 0.1;
/// Overruns within one figures period that make an `overrun burst` event.
pub const OVERRUN_BURST: f64 = 5.0;

/// What the writer thread reports when it ends.
#[derive(Debug, Default)]
pub struct WriterReport {
    messages: u64,
    error: Option<String>,
}

/// The tick side of a recording: the sample pool, the queue to the writer, and the counts.
pub struct Recorder {
    layout: Arc<Layout>,
    decimate: u64,
    label: String,
    free: Receiver<Box<Sample>>,
    queue: Option<SyncSender<Box<Sample>>>,
    thread: Option<JoinHandle<WriterReport>>,
    samples: u64,
    dropped: u64,
    last_phase: Option<PhaseCode>,
    notes: Option<SyncSender<Note>>,
    /// The last figures recorded and when, to find events between two of them.
    last_figures: Option<(f64, BridgeFigures)>,
}

/// Creates (truncates) `path` to check that it is writable, before a run starts.
pub fn check_writable(path: &Path) -> Result<(), Diagnostic> {
    std::fs::File::create(path)
        .map(drop)
        .map_err(|e| open_error(path, &e))
}

fn open_error(path: &Path, e: &std::io::Error) -> Diagnostic {
    Diagnostic::error(
        "imp::record-io",
        format!("cannot write the recording `{}`: {e}", path.display()),
    )
    .with_help("give --record a path in a writable folder, e.g. --record run.mcap")
}

impl Recorder {
    /// Opens `opts.path` and starts the writer thread; a path that cannot be written is an
    /// `imp::record-io` error.
    pub fn start(
        opts: &RecordOptions,
        schedule: &Schedule,
        model: &Model,
    ) -> Result<Recorder, Diagnostic> {
        let unavailable = || {
            Diagnostic::error(
                "imp::backend-unavailable",
                "this `imp` was built without the ROS 2 messages that --record writes",
            )
            .with_help("rebuild with `--features ros2`")
        };
        if !cfg!(feature = "ros2") {
            return Err(unavailable());
        }
        let file = std::fs::File::create(&opts.path).map_err(|e| open_error(&opts.path, &e))?;
        let layout = Arc::new(Layout::new(schedule, model));
        let label = opts.path.display().to_string();
        Recorder::with_writer(layout, opts.decimate, label, |layout, rx, free| {
            #[cfg(feature = "ros2")]
            {
                let out = writer::McapOut::new(file)
                    .map_err(|e| open_error(&opts.path, &std::io::Error::other(e)))?;
                spawn_writer(
                    out,
                    layout,
                    model,
                    opts.urdf.clone(),
                    rx,
                    free,
                    "imp-record",
                )
                .map_err(|e| open_error(&opts.path, &e))
            }
            #[cfg(not(feature = "ros2"))]
            {
                let _ = (file, layout, rx, free);
                Err(unavailable())
            }
        })
    }

    /// Starts the writer thread `spawn` makes, with a pool of samples for `layout`, recording
    /// every `decimate`-th tick; `label` names the output in the summary.
    pub fn with_writer(
        layout: Arc<Layout>,
        decimate: usize,
        label: String,
        spawn: impl FnOnce(
            &Arc<Layout>,
            (Receiver<Box<Sample>>, Receiver<Note>),
            SyncSender<Box<Sample>>,
        ) -> Result<JoinHandle<WriterReport>, Diagnostic>,
    ) -> Result<Recorder, Diagnostic> {
        let (free_tx, free) = sync_channel(POOL_SIZE);
        for _ in 0..POOL_SIZE {
            // The pool's capacity is POOL_SIZE, so none of these sends can fail.
            let _ = free_tx.try_send(Box::new(Sample::new(&layout)));
        }
        let (queue, rx) = sync_channel(POOL_SIZE);
        let (notes, notes_rx) = sync_channel(NOTE_QUEUE);
        let thread = spawn(&layout, (rx, notes_rx), free_tx)?;
        Ok(Recorder {
            layout,
            decimate: decimate.max(1) as u64,
            label,
            free,
            queue: Some(queue),
            thread: Some(thread),
            samples: 0,
            dropped: 0,
            last_phase: None,
            notes: Some(notes),
            last_figures: None,
        })
    }

    /// Records the fault event `text` at task time `t` on `/imp/bridge/events` (dropped, not
    /// waited for, when the writer is far behind).
    pub fn event(&mut self, t: f64, text: String) {
        if let Some(n) = &self.notes {
            let _ = n.try_send(Note::Event(t, text));
        }
    }

    /// Samples the bridge's figures at task time `t` when a figures period has passed since the
    /// last (or always with `force`), and records as events what changed between the two: new
    /// watchdog trips, write errors, and an overrun burst.
    pub fn watch_bridge(&mut self, t: f64, figures: Option<BridgeFigures>, force: bool) {
        let Some(now) = figures else { return };
        if !force
            && self
                .last_figures
                .is_some_and(|(t0, _)| t - t0 < FIGURES_EVERY_S)
        {
            return;
        }
        let before = self
            .last_figures
            .map_or([0.0; BRIDGE_FIGURES.len()], |(_, f)| f.values);
        let change = |name: &str| {
            BRIDGE_FIGURES
                .iter()
                .position(|n| *n == name)
                .map_or(0.0, |i| now.values[i] - before[i])
        };
        let (trips, errors, overruns) = (
            change("watchdog_trips"),
            change("write_errors"),
            change("loop_overruns"),
        );
        if trips > 0.0 {
            self.event(t, format!("watchdog trip ({trips} since the last figures)"));
        }
        if errors > 0.0 {
            self.event(
                t,
                format!("write error: {errors} commands could not be published"),
            );
        }
        if overruns >= OVERRUN_BURST {
            self.event(
                t,
                format!("overrun burst: {overruns} ticks over their period since the last figures"),
            );
        }
        if let Some(n) = &self.notes {
            let _ = n.try_send(Note::Figures(t, now));
        }
        self.last_figures = Some((t, now));
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Whether tick `tick` is recorded: every n-th, and any tick whose phase differs from the
    /// last recorded one (so `/imp/phase` changes at the tick the phase did).
    pub fn wants(&self, tick: u64, phase: PhaseCode) -> bool {
        tick.is_multiple_of(self.decimate) || self.last_phase != Some(phase)
    }

    /// Records one tick: fills a pooled sample with `fill` and queues it, or counts a drop when
    /// the pool is empty. Never blocks; allocates nothing.
    pub fn push(&mut self, phase: PhaseCode, fill: impl FnOnce(&mut Sample, &Layout)) {
        let Some(queue) = &self.queue else {
            return;
        };
        let Ok(mut s) = self.free.try_recv() else {
            self.dropped += 1;
            return;
        };
        s.phase = phase;
        fill(&mut s, &self.layout);
        match queue.try_send(s) {
            Ok(()) => {
                self.samples += 1;
                self.last_phase = Some(phase);
            }
            // The queue holds at most the pool, so it is never full; a writer that has ended
            // (after a panic) drops what follows.
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => self.dropped += 1,
        }
    }

    /// Closes the queue, waits for the writer to finish the file and returns the figures.
    pub fn finish(mut self) -> RecordSummary {
        drop(self.queue.take());
        drop(self.notes.take());
        let report = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => WriterReport {
                messages: 0,
                error: Some("the recording thread panicked".into()),
            },
            None => WriterReport::default(),
        };
        RecordSummary {
            path: self.label,
            samples: self.samples,
            dropped: self.dropped,
            messages: report.messages,
            clients: None,
            client_dropped: None,
            error: report.error,
        }
    }
}

/// Starts thread `name` that encodes the samples from `rx` into `out` and returns them to the
/// pool `free`.
#[cfg(feature = "ros2")]
pub fn spawn_writer<O: writer::Out + Send + 'static>(
    out: O,
    layout: &Arc<Layout>,
    model: &Model,
    urdf: Option<Arc<str>>,
    rx: (Receiver<Box<Sample>>, Receiver<Note>),
    free: SyncSender<Box<Sample>>,
    name: &str,
) -> std::io::Result<JoinHandle<WriterReport>> {
    let w = writer::Writer::new(out, layout.clone(), model.clone(), urdf)
        .map_err(std::io::Error::other)?;
    std::thread::Builder::new()
        .name(name.into())
        .spawn(move || w.run(rx, free))
}

/// Fills `s` from the loop's state at `t`; the tip wrenches are read by the caller.
pub fn fill_state(
    s: &mut Sample,
    layout: &Layout,
    t: f64,
    schedule: &Schedule,
    cdata: &ControlData,
    sd: &ScheduleData,
    probes: &[f64],
) {
    s.t = t;
    s.q.copy_from_slice(cdata.q.as_slice());
    s.qd.copy_from_slice(cdata.qdot.as_slice());
    s.tau.copy_from_slice(cdata.tau.as_slice());
    s.probes.copy_from_slice(probes);
    for (out, c) in s.inputs.iter_mut().zip(&layout.inputs) {
        *out = sd.input_reading(c.input, c.axis);
    }
    for (out, lane) in s.lanes.iter_mut().zip(&sd.lanes) {
        *out = if lane.running { lane.phase } else { usize::MAX };
    }
    s.captured.clear();
    for &c in &sd.captured_now {
        if let Some(slot) = sd.captures.get(c)
            && s.captured.len() < s.captured.capacity()
        {
            s.captured.push((c, *slot));
        }
    }
    for (out, r) in s.refs.iter_mut().zip(&layout.refs) {
        *out = sd
            .active
            .get(r.element)
            .copied()
            .unwrap_or(false)
            .then(|| schedule.reference_of(sd, r.element))
            .flatten()
            .map(|r| {
                let q = r.orientation.quaternion();
                (
                    [r.position.x, r.position.y, r.position.z],
                    [q.i, q.j, q.k, q.w],
                )
            });
    }
}
