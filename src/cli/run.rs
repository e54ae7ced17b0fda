//! `imp run FILE`: compile a script and drive a robot with it, with a progress bar, a short summary and an optional report folder.

use super::script;
use crate::runtime::run::RunOptions;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Which robot to drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendKind {
    /// The built-in Rapier simulation.
    Sim,
    /// A torque-controlled robot over ROS 2.
    Ros2,
}

/// Arguments of `imp run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The script to run.
    pub file: PathBuf,
    #[arg(long, value_enum, default_value_t = BackendKind::Sim)]
    pub backend: BackendKind,
    /// Write trace.csv, summary.json and plots here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Seed of the simulation (the run is deterministic for a script and seed).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Pace the simulation to the wall clock.
    #[arg(long)]
    pub realtime: bool,
    /// Use this URDF file instead of the script's `urdf(...)` candidates.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Record every N-th tick in the trace.
    #[arg(long, default_value_t = 10)]
    pub decimate: usize,
    /// Stop after this many seconds of task time.
    #[arg(long)]
    pub max_time: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Control rate in Hz, overriding the script's `rate`.
    #[arg(long)]
    pub rate: Option<f64>,
    /// Simulator: leave out the reflected motor inertias (thesis Eqn 4.6) of Baxter's joints.
    #[arg(long)]
    pub no_armature: bool,
}

pub fn run(args: &RunArgs) -> ExitCode {
    let loaded = match script::load(&args.file, args.urdf.clone(), args.rate, 100) {
        Ok(l) => l,
        Err(code) => return code,
    };
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A second handler cannot be installed in the same process (tests); the run then simply has no Ctrl-C.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    }
    let opts = RunOptions {
        report_dir: args.report.clone(),
        decimate: args.decimate.max(1),
        realtime: args.realtime,
        max_time: args.max_time,
        progress: !args.quiet,
        seed: args.seed,
        interrupt,
        ..RunOptions::default()
    };
    let result = match args.backend {
        BackendKind::Sim => run_sim(&loaded, &opts, args.no_armature),
        BackendKind::Ros2 => {
            eprintln!(
                "error[imp::backend-unavailable]: the ROS 2 backend is not wired into `imp run` yet\n  help: use `--backend sim`"
            );
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(summary) => {
            let ratio = if summary.wall_time_s > 0.0 {
                summary.sim_time_s / summary.wall_time_s
            } else {
                f64::INFINITY
            };
            eprintln!(
                "{}: {} ticks, {:.2} s task time in {:.2} s wall time ({ratio:.1}x real time), {} saturation events",
                summary.script,
                summary.ticks,
                summary.sim_time_s,
                summary.wall_time_s,
                summary.safety.saturation_events
            );
            for p in &summary.phases {
                eprintln!(
                    "  phase {:<16} {:>8.3} s .. {:>8.3} s",
                    p.name, p.start_s, p.end_s
                );
            }
            for (name, ps) in &summary.probes {
                for (phase, st) in &ps.per_phase {
                    eprintln!(
                        "  probe {name:<20} {phase:<16} mean {:>10.4}  min {:>10.4}  max {:>10.4}",
                        st.mean, st.min, st.max
                    );
                }
            }
            if let Some(dir) = &args.report {
                eprintln!("  report written to {}", dir.display());
            }
            if summary.safety.safe_stop {
                eprintln!(
                    "error[imp::safe-stop]: the run stopped safely: {}",
                    summary.safety.reason.as_deref().unwrap_or("unknown reason")
                );
                return ExitCode::from(1);
            }
            ExitCode::SUCCESS
        }
        Err(d) => {
            script::print_diagnostics(&[d], 100);
            ExitCode::from(1)
        }
    }
}

#[cfg(feature = "sim")]
fn run_sim(
    loaded: &script::Loaded,
    opts: &RunOptions,
    no_armature: bool,
) -> Result<crate::runtime::summary::Summary, crate::diagnostics::Diagnostic> {
    use crate::backends::sim::SimConfig;
    use crate::backends::sim_backend::SimBackend;
    let mut config = SimConfig {
        dt: loaded.schedule.dt(),
        seed: opts.seed,
        ..SimConfig::default()
    };
    if no_armature {
        config = config.without_armature();
    }
    let mut backend = SimBackend::new(&loaded.urdf_path, config)?;
    crate::runtime::run::run(&loaded.schedule, &loaded.model, &mut backend, opts)
}

#[cfg(not(feature = "sim"))]
fn run_sim(
    _: &script::Loaded,
    _: &RunOptions,
    _: bool,
) -> Result<crate::runtime::summary::Summary, crate::diagnostics::Diagnostic> {
    Err(crate::diagnostics::Diagnostic::error(
        "imp::backend-unavailable",
        "this `imp` was built without the simulator",
    )
    .with_help("rebuild with `--features sim`"))
}
