//! The local engine: a sweep's runs on `--jobs` threads in this process, sharing the script's
//! text and its robot model (compiled per run's params), each run a row whatever its end: a
//! crash, a safe stop, `--max-time`, or `--run-timeout`, which stops a run at its next tick.

use super::Sweep;
use super::plan::RunSpec;
use super::row::{Ending, Row};
use crate::backends::sim_backend::{SimBackend, sim_config};
use crate::runtime::run::RunOptions;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

/// How to run a sweep's runs here.
#[derive(Clone, Debug)]
pub struct LocalOptions {
    /// Runs at once (threads).
    pub jobs: usize,
    /// `--run-timeout`: wall time after which a run is stopped.
    pub run_timeout: Option<Duration>,
    /// Ctrl-C: no run starts after it, and the runs it stopped leave no row.
    pub interrupt: Arc<AtomicBool>,
    /// Show a progress bar with an ETA on stderr.
    pub progress: bool,
}

impl Default for LocalOptions {
    fn default() -> Self {
        LocalOptions {
            jobs: default_jobs(),
            run_timeout: None,
            interrupt: Arc::new(AtomicBool::new(false)),
            progress: false,
        }
    }
}

/// The machine's core count.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// One worker's run in progress: when it started, the flag that stops it, and whether
/// `--run-timeout` did.
#[derive(Default)]
struct Slot {
    started: Mutex<Option<Instant>>,
    stop: Arc<AtomicBool>,
    timed_out: AtomicBool,
}

/// Runs the sweep's runs `indices` and hands each row to `done`, on the calling thread, as the
/// runs finish. Returns `true` when Ctrl-C cut the sweep short.
pub fn run_local(
    sweep: &Sweep,
    indices: &[usize],
    opts: &LocalOptions,
    mut done: impl FnMut(Row),
) -> bool {
    let jobs = opts.jobs.clamp(1, indices.len().max(1));
    let next = AtomicUsize::new(0);
    let slots: Vec<Slot> = (0..jobs).map(|_| Slot::default()).collect();
    let bar = progress_bar(indices.len() as u64, opts.progress);
    let (tx, rx) = mpsc::channel::<Row>();
    std::thread::scope(|scope| {
        for slot in &slots {
            let (tx, next) = (tx.clone(), &next);
            scope.spawn(move || {
                while !opts.interrupt.load(Ordering::Relaxed) {
                    let Some(&index) = indices.get(next.fetch_add(1, Ordering::Relaxed)) else {
                        break;
                    };
                    let row = match sweep.plan.run(index) {
                        Ok(spec) => run_one(sweep, &spec, slot),
                        Err(_) => continue,
                    };
                    if opts.interrupt.load(Ordering::Relaxed) {
                        break;
                    }
                    if tx.send(row).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        loop {
            match rx.recv_timeout(Duration::from_millis(20)) {
                Ok(row) => {
                    bar.inc(1);
                    done(row);
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
                Err(mpsc::RecvTimeoutError::Timeout) => {}
            }
            watch(&slots, opts);
        }
    });
    bar.finish_and_clear();
    opts.interrupt.load(Ordering::Relaxed)
}

/// Stops the runs past `--run-timeout`, and every run on Ctrl-C.
fn watch(slots: &[Slot], opts: &LocalOptions) {
    let all = opts.interrupt.load(Ordering::Relaxed);
    for s in slots {
        let started = s.started.lock().ok().and_then(|g| *g);
        let Some(t0) = started else { continue };
        if opts.run_timeout.is_some_and(|t| t0.elapsed() > t) && !s.stop.load(Ordering::Relaxed) {
            s.timed_out.store(true, Ordering::Relaxed);
            s.stop.store(true, Ordering::Relaxed);
        }
        if all {
            s.stop.store(true, Ordering::Relaxed);
        }
    }
}

fn progress_bar(len: u64, show: bool) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{bar:40} {pos}/{len} runs  {elapsed_precise} elapsed, ETA {eta_precise}",
    ) {
        bar.set_style(style);
    }
    bar
}

/// One run, start to row: compile with the run's params, simulate, and fill the row from the
/// summary, or say why there is none.
fn run_one(sweep: &Sweep, spec: &RunSpec, slot: &Slot) -> Row {
    let t0 = Instant::now();
    let mut row = Row::start(spec, &sweep.columns, sweep.command(spec));
    slot.stop.store(false, Ordering::Relaxed);
    slot.timed_out.store(false, Ordering::Relaxed);
    if let Ok(mut g) = slot.started.lock() {
        *g = Some(t0);
    }
    let result = catch_unwind(AssertUnwindSafe(|| simulate(sweep, spec, &slot.stop, None)));
    if let Ok(mut g) = slot.started.lock() {
        *g = None;
    }
    let timed_out = slot.timed_out.load(Ordering::Relaxed);
    match result {
        Ok(Ok(summary)) => row.fill(&summary, &sweep.columns, timed_out),
        Ok(Err(message)) => row.ended(Ending::Error, &message, 0.0),
        Err(panic) => {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "the run panicked".into());
            row.ended(Ending::Crashed, &format!("crashed: {message}"), 0.0);
        }
    }
    row.set_wall(t0.elapsed().as_secs_f64());
    row
}

/// Runs run `index` again with its full report (trace, summary, plots) in `dir`.
pub fn report_run(sweep: &Sweep, index: usize, dir: &std::path::Path) -> Result<(), String> {
    let spec = sweep.plan.run(index).map_err(|d| d.message)?;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let stop = Arc::new(AtomicBool::new(false));
    simulate(sweep, &spec, &stop, Some(dir.to_path_buf())).map(|_| ())
}

/// The run itself, as `imp run --seed` runs it on the simulator (`report`: `--report DIR`).
fn simulate(
    sweep: &Sweep,
    spec: &RunSpec,
    stop: &Arc<AtomicBool>,
    report: Option<std::path::PathBuf>,
) -> Result<crate::runtime::summary::Summary, String> {
    let loaded = sweep.load_run(spec).map_err(|d| {
        let d = crate::pipeline::first_error(d);
        format!("{}: {}", d.code, d.message)
    })?;
    let opts = RunOptions {
        max_time: sweep.max_time,
        seed: spec.seed,
        interrupt: Arc::clone(stop),
        report_dir: report,
        ..RunOptions::default()
    };
    let config = sim_config(&loaded.schedule, spec.seed, false);
    let mut backend = SimBackend::from_model(&loaded.model, &loaded.urdf_path, config)
        .map_err(|d| format!("{}: {}", d.code, d.message))?;
    crate::runtime::run::run(&loaded.schedule, &loaded.model, &mut backend, &opts)
        .map_err(|d| format!("{}: {}", d.code, d.message))
}
