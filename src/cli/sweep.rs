//! `imp sweep SCRIPT`: run a script over a grid of its params and Monte Carlo draws, on every
//! core, into a folder of runs.csv, summary.json and plots, with a printed table.

use super::script;
use crate::diagnostics::Diagnostic;
use crate::pipeline::LoadOptions;
use crate::sweep::engine_local::{self, LocalOptions};
use crate::sweep::{Sweep, SweepArgs as Request, output};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Arguments of `imp sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// The script to sweep (not needed with --collect).
    pub file: Option<PathBuf>,
    /// A grid axis over a param, in its unit: `NAME=LOW..HIGH step STEP` or `NAME=A, B, C`
    /// (repeatable; the sweep runs every combination). `NAME[i]` is entry i of a vector param.
    #[arg(long, value_name = "NAME=LOW..HIGH step S")]
    pub grid: Vec<String>,
    /// A param drawn per run: `NAME ~ uniform(LOW, HIGH)` or `NAME ~ normal(MEAN, SIGMA)`, in
    /// its unit (repeatable). A draw outside the param's bounds is drawn again.
    #[arg(long, value_name = "NAME ~ DIST")]
    pub vary: Vec<String>,
    /// Runs per grid cell.
    #[arg(long, default_value_t = 1)]
    pub runs: usize,
    /// The sweep's seed: each run's draws and simulator seed come from it and the run's index.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Runs at once (default: the core count).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// The output folder: runs.csv, summary.json, sweep.json and plots.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Stop each run after this many seconds of task time (a row with outcome `max-time`).
    #[arg(long, value_name = "SECONDS")]
    pub max_time: Option<f64>,
    /// Stop a run after this many seconds of wall time (a row with outcome `run-timeout`).
    #[arg(long, value_name = "SECONDS")]
    pub run_timeout: Option<f64>,
    /// Run only the runs that have no row in the --out folder's runs.csv.
    #[arg(long)]
    pub resume: bool,
    /// Use this URDF file instead of the script's `urdf(...)` candidates.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// An argument for a `.xacro` robot description, `name:=value` (repeatable).
    #[arg(long = "xacro-arg", value_name = "NAME:=VALUE")]
    pub xacro_arg: Vec<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: &SweepArgs) -> ExitCode {
    match sweep(args) {
        Ok(code) => code,
        Err(diags) => {
            script::print_diagnostics(&diags, 100);
            let usage = diags.iter().any(|d| d.code == "imp::unreadable-input");
            ExitCode::from(if usage { 2 } else { 1 })
        }
    }
}

fn bad_option(msg: String, help: &str) -> Vec<Diagnostic> {
    vec![Diagnostic::error("imp::bad-option", msg).with_help(help)]
}

fn sweep(args: &SweepArgs) -> Result<ExitCode, Vec<Diagnostic>> {
    let Some(file) = &args.file else {
        return Err(bad_option(
            "no script given".into(),
            "imp sweep SCRIPT --out DIR ...",
        ));
    };
    let Some(out) = &args.out else {
        return Err(bad_option(
            "--out is missing".into(),
            "give the folder for runs.csv and summary.json: --out sweeps/NAME",
        ));
    };
    for (flag, v) in [
        ("--max-time", args.max_time),
        ("--run-timeout", args.run_timeout),
    ] {
        if let Some(v) = v
            && !(v.is_finite() && v > 0.0)
        {
            return Err(bad_option(
                format!("{flag} is {v}"),
                "give a positive number of seconds",
            ));
        }
    }
    let request = Request {
        grid: args.grid.clone(),
        vary: args.vary.clone(),
        runs: args.runs,
        seed: args.seed,
        max_time: args.max_time,
    };
    let load = LoadOptions {
        urdf: args.urdf.clone(),
        xacro_args: args.xacro_arg.clone(),
        ..LoadOptions::default()
    };
    let sweep = Sweep::new(file, load, &request)?;
    let req = output::request(file, &request, args.urdf.as_deref(), &args.xacro_arg);
    let mut rows = output::prepare(out, &sweep, &req, args.resume).map_err(|d| vec![d])?;
    let todo = output::missing(&sweep, &rows);
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    }
    let opts = LocalOptions {
        jobs: args.jobs.unwrap_or_else(engine_local::default_jobs).max(1),
        run_timeout: args.run_timeout.map(Duration::from_secs_f64),
        interrupt,
        progress: !args.quiet,
    };
    eprintln!(
        "{}: {} runs ({} done before), {} at once",
        file.display(),
        sweep.plan.len(),
        rows.len(),
        opts.jobs
    );
    let csv = out.join("runs.csv");
    let mut appender = output::Appender::open(&csv, sweep.header())
        .map_err(|e| vec![output::out_error(out, &e)])?;
    let mut write_error = None;
    let interrupted = engine_local::run_local(&sweep, &todo, &opts, |row| {
        if let Err(e) = appender.push(&row) {
            write_error.get_or_insert(e);
        }
        rows.push(row);
    });
    if let Some(e) = write_error {
        return Err(vec![output::out_error(out, &e)]);
    }
    let summary = output::finish(out, &sweep, &rows).map_err(|d| vec![d])?;
    eprint!("{}", crate::sweep::report::table(&summary));
    eprintln!("  written to {}", out.display());
    if interrupted {
        eprintln!(
            "interrupted: {} of {} runs done; `--resume` runs the rest",
            rows.len(),
            sweep.plan.len()
        );
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}
