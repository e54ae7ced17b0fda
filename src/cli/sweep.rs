//! `imp sweep SCRIPT`: run a script over a grid of its params and Monte Carlo draws, on every
//! core, into a folder of runs.csv, summary.json and plots, with a printed table.

use super::script;
use crate::diagnostics::Diagnostic;
use crate::pipeline::LoadOptions;
use crate::sweep::engine_local::{self, LocalOptions};
use crate::sweep::report;
use crate::sweep::slurm::{self, Shard, SlurmOptions, Submission};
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
    /// A histogram `hist_NAME.svg` of a probe (each run's largest `max` over the phases) or of a
    /// runs.csv column such as `press.down.mean` (repeatable).
    #[arg(long, value_name = "PROBE|COLUMN")]
    pub plot: Vec<String>,
    /// Write the full run report (trace, summary, plots) of the K worst runs into
    /// DIR/worst/run-INDEX: the runs that did not succeed first, then by --rank-by.
    #[arg(long, value_name = "K")]
    pub report_worst: Option<usize>,
    /// What ranks the worst runs after the failures: a probe or a runs.csv column, largest
    /// first.
    #[arg(long, value_name = "PROBE|COLUMN", requires = "report_worst")]
    pub rank_by: Option<String>,
    /// Where the runs run: this machine's cores, or a Slurm job array.
    #[arg(long, value_enum, default_value_t = Engine::Local)]
    pub engine: Engine,
    /// Slurm: the array's shard count K (default: the runs left, at most 64).
    #[arg(long)]
    pub shards: Option<usize>,
    /// Slurm: the partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// Slurm: each array task's time limit, in Slurm's spelling (`30`, `2:00:00`).
    #[arg(long, value_name = "TIME")]
    pub time: Option<String>,
    /// Slurm: at most this many array tasks at once (`--array=0-K%M`).
    #[arg(long, value_name = "M")]
    pub array_max: Option<usize>,
    /// Slurm: another `#SBATCH` line for the script, as `--sbatch-arg=--mem=2G` (repeatable).
    #[arg(long, value_name = "ARG", allow_hyphen_values = true)]
    pub sbatch_arg: Vec<String>,
    /// Slurm: the `imp` the nodes run (default: this one's path, which the nodes must see).
    #[arg(long, value_name = "PATH")]
    pub imp: Option<PathBuf>,
    /// Slurm: print the job id and return; `imp sweep --collect DIR` merges the rows later.
    #[arg(long)]
    pub no_wait: bool,
    /// Merge a Slurm sweep's shards in DIR into runs.csv and summary.json.
    #[arg(long, value_name = "DIR", conflicts_with = "file")]
    pub collect: Option<PathBuf>,
    /// Run only shard i of K (what each array task runs), into DIR/shards.
    #[arg(long, value_name = "i/K", value_parser = crate::sweep::slurm::parse_shard)]
    pub shard: Option<Shard>,
}

/// Where a sweep's runs run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Engine {
    /// Threads of this process, `--jobs` at once.
    Local,
    /// A Slurm job array submitted with `sbatch`.
    Slurm,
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
    if let Some(dir) = &args.collect {
        return collect(dir);
    }
    let Some(file) = &args.file else {
        return Err(bad_option(
            "no script given".into(),
            "imp sweep SCRIPT --out DIR ..., or imp sweep --collect DIR",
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
    if args.engine == Engine::Slurm && args.shard.is_none() {
        // Before anything is read or written: without Slurm there is nothing to submit to.
        slurm::require("sbatch").map_err(|d| vec![d])?;
    }
    let sweep = Sweep::new(file, load, &request)?;
    check_names(args, &sweep)?;
    let req = output::request(file, &request, args.urdf.as_deref(), &args.xacro_arg);
    if let Some(shard) = args.shard {
        let interrupted = slurm::run_shard(&sweep, out, &req, shard, &local_options(args))
            .map_err(|d| vec![d])?;
        return Ok(if interrupted {
            ExitCode::from(130)
        } else {
            ExitCode::SUCCESS
        });
    }
    if args.engine == Engine::Slurm {
        return run_slurm(args, &sweep, out, &req);
    }
    let mut rows = output::prepare(out, &sweep, &req, args.resume).map_err(|d| vec![d])?;
    let todo = output::missing(&sweep, &rows);
    eprintln!(
        "{}: {} runs ({} done before), {} at once",
        file.display(),
        sweep.plan.len(),
        rows.len(),
        jobs(args)
    );
    let csv = out.join("runs.csv");
    let interrupted = output::run_to_csv(&sweep, &todo, &local_options(args), out, &csv, &mut rows)
        .map_err(|d| vec![d])?;
    let summary = output::finish(out, &sweep, &rows).map_err(|d| vec![d])?;
    print_summary(out, &summary);
    extras(args, out, &sweep, &rows)?;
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

fn jobs(args: &SweepArgs) -> usize {
    args.jobs.unwrap_or_else(engine_local::default_jobs).max(1)
}

/// The local engine's options, with Ctrl-C bound to their interrupt flag (once per process).
fn local_options(args: &SweepArgs) -> LocalOptions {
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    }
    LocalOptions {
        jobs: jobs(args),
        run_timeout: args.run_timeout.map(Duration::from_secs_f64),
        interrupt,
        progress: !args.quiet,
    }
}

/// `--plot` and `--rank-by` must name a probe or a runs.csv column: checked before any run.
fn check_names(args: &SweepArgs, sweep: &Sweep) -> Result<(), Vec<Diagnostic>> {
    let header = sweep.header();
    for name in args.plot.iter().chain(&args.rank_by) {
        if report::values(&header, &[], name).is_none() {
            let probes = &sweep.columns.probes;
            let help = match crate::syntax::names::closest(name, probes.iter().map(String::as_str))
            {
                Some(c) => format!("did you mean `{c}`?"),
                None => format!(
                    "the script's probes: {}; or a runs.csv column such as `{}.{}.mean`",
                    probes.join(", "),
                    probes.first().map_or("PROBE", String::as_str),
                    sweep.columns.phases.first().map_or("PHASE", String::as_str)
                ),
            };
            return Err(bad_option(
                format!("`{name}` is neither a probe of the script nor a runs.csv column"),
                &help,
            ));
        }
    }
    Ok(())
}

/// `--plot` histograms and `--report-worst` reports, after the rows are in.
fn extras(
    args: &SweepArgs,
    out: &std::path::Path,
    sweep: &Sweep,
    rows: &[crate::sweep::row::Row],
) -> Result<(), Vec<Diagnostic>> {
    let header = sweep.header();
    let plot_err = |e: String| vec![Diagnostic::error("imp::report-plot", e)];
    for name in &args.plot {
        let v = report::values(&header, rows, name).unwrap_or_default();
        let safe: String = name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '_' || c == '.' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        crate::sweep::plots::histogram(&out.join(format!("hist_{safe}.svg")), &v, name)
            .map_err(plot_err)?;
    }
    let Some(k) = args.report_worst else {
        return Ok(());
    };
    let rank = args
        .rank_by
        .as_ref()
        .and_then(|c| report::values(&header, rows, c));
    for index in report::worst(rows, rank.as_deref(), k) {
        let dir = out.join("worst").join(format!("run-{index}"));
        engine_local::report_run(sweep, index, &dir).map_err(|e| {
            vec![Diagnostic::error(
                "imp::report-io",
                format!("run {index}: {e}"),
            )]
        })?;
        eprintln!("  report of run {index} in {}", dir.display());
    }
    Ok(())
}

fn print_summary(out: &std::path::Path, summary: &serde_json::Value) {
    eprint!("{}", report::table(summary));
    eprintln!("  written to {}", out.display());
}

/// The command each array task runs: this sweep's flags with `--shard $SLURM_ARRAY_TASK_ID/K`.
fn shard_command(
    args: &SweepArgs,
    file: &std::path::Path,
    out: &std::path::Path,
) -> Result<impl Fn(usize) -> String, Vec<Diagnostic>> {
    let imp = match &args.imp {
        Some(p) => p.clone(),
        None => std::env::current_exe().map_err(|e| {
            vec![
                Diagnostic::error(
                    "imp::sweep-slurm",
                    format!("cannot find this imp's path: {e}"),
                )
                .with_help("give the nodes' imp with --imp PATH"),
            ]
        })?,
    };
    let q = |s: &str| crate::sweep::shell_quote(s);
    let path = |p: &std::path::Path| q(&p.display().to_string());
    let mut c = format!("{} sweep {}", path(&imp), path(file));
    for g in &args.grid {
        c.push_str(&format!(" --grid {}", q(g)));
    }
    for v in &args.vary {
        c.push_str(&format!(" --vary {}", q(v)));
    }
    c.push_str(&format!(" --runs {} --seed {}", args.runs, args.seed));
    if let Some(t) = args.max_time {
        c.push_str(&format!(" --max-time {t}"));
    }
    if let Some(t) = args.run_timeout {
        c.push_str(&format!(" --run-timeout {t}"));
    }
    if let Some(u) = &args.urdf {
        c.push_str(&format!(" --urdf {}", path(u)));
    }
    for x in &args.xacro_arg {
        c.push_str(&format!(" --xacro-arg {}", q(x)));
    }
    c.push_str(&format!(" --out {}", path(out)));
    Ok(move |k: usize| {
        format!(
            "{c} --shard \"$SLURM_ARRAY_TASK_ID/{k}\" --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --quiet"
        )
    })
}

/// `--engine slurm`: the missing runs as a job array, followed to its end unless `--no-wait`,
/// then merged.
fn run_slurm(
    args: &SweepArgs,
    sweep: &Sweep,
    out: &std::path::Path,
    req: &serde_json::Value,
) -> Result<ExitCode, Vec<Diagnostic>> {
    let file = args.file.as_deref().unwrap_or(std::path::Path::new(""));
    let command = shard_command(args, file, out)?;
    let workdir =
        std::env::current_dir().map_err(|e| vec![output::out_error(out, &e.to_string())])?;
    let opts = SlurmOptions {
        partition: args.partition.clone(),
        time: args.time.clone(),
        array_max: args.array_max,
        sbatch_args: args.sbatch_arg.clone(),
        shards: args.shards,
    };
    let submitted = slurm::submit_sweep(sweep, out, req, args.resume, &opts, &workdir, command)
        .map_err(|d| vec![d])?;
    if let Submission::Submitted { job, shards, runs } = &submitted {
        eprintln!("submitted job {job}: {runs} runs in {shards} shards");
        if args.no_wait {
            crate::cli::print_stdout(job);
            return Ok(ExitCode::SUCCESS);
        }
        slurm::follow(out, job, *shards, !args.quiet);
    } else {
        eprintln!("every run has its row");
    }
    let code = collect_into(out, sweep)?;
    let rows = slurm::merge(out, sweep).map_err(|d| vec![d])?;
    extras(args, out, sweep, &rows)?;
    Ok(code)
}

/// Merges the shards into runs.csv and summary.json, naming the shards that did not finish.
fn collect_into(out: &std::path::Path, sweep: &Sweep) -> Result<ExitCode, Vec<Diagnostic>> {
    let c = slurm::collect(out, sweep).map_err(|d| vec![d])?;
    print_summary(out, &c.summary);
    match c.missing {
        Some(d) => {
            script::print_diagnostics(&[d], 100);
            Ok(ExitCode::from(1))
        }
        None => Ok(ExitCode::SUCCESS),
    }
}

/// `--collect DIR`: the sweep DIR's sweep.json describes, its shards merged.
fn collect(dir: &std::path::Path) -> Result<ExitCode, Vec<Diagnostic>> {
    let (script, request, urdf, xacro_args) = output::read_request(dir).map_err(|d| vec![d])?;
    let load = LoadOptions {
        urdf,
        xacro_args,
        ..LoadOptions::default()
    };
    let sweep = Sweep::new(&script, load, &request)?;
    collect_into(dir, &sweep)
}
