//! The Slurm engine: a sweep's missing runs as a job array of shards (`#SBATCH --array=0-K%M`,
//! each task running `imp sweep … --shard i/K`), submitted with `sbatch`, followed with `squeue`
//! and `scontrol show job` plus a done file per shard (no `sacct`, which needs slurmdbd), and
//! the shards' rows merged into runs.csv.

use super::Sweep;
use super::engine_local::LocalOptions;
use super::output::{self, out_error};
use super::row::{self, Row};
use crate::diagnostics::Diagnostic;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// `--shard i/K`: this process runs the runs whose index is i modulo K.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub i: usize,
    pub k: usize,
}

/// The value parser of `--shard i/K`.
pub fn parse_shard(text: &str) -> Result<Shard, String> {
    let bad = || format!("expected i/K with 0 <= i < K, as in `--shard 2/4`, found `{text}`");
    let (i, k) = text.split_once('/').ok_or_else(bad)?;
    let (i, k) = (
        i.trim().parse().map_err(|_| bad())?,
        k.trim().parse().map_err(|_| bad())?,
    );
    if i >= k {
        return Err(bad());
    }
    Ok(Shard { i, k })
}

impl Shard {
    /// The runs of `todo` that are this shard's.
    pub fn select(self, todo: &[usize]) -> Vec<usize> {
        todo.iter()
            .copied()
            .filter(|i| i % self.k == self.i)
            .collect()
    }
}

/// How to submit the job array.
#[derive(Clone, Debug, Default)]
pub struct SlurmOptions {
    pub partition: Option<String>,
    /// `--time`, in Slurm's spelling (`30`, `1:00:00`), per array task.
    pub time: Option<String>,
    /// At most this many array tasks at once (`%M`).
    pub array_max: Option<usize>,
    /// More `#SBATCH` lines, as given (`--mem=2G`).
    pub sbatch_args: Vec<String>,
    /// The shard count K (default: the runs to do, at most 64).
    pub shards: Option<usize>,
}

/// The folder of the shards' rows, done files and Slurm logs.
pub fn shards_dir(out: &Path) -> PathBuf {
    out.join("shards")
}

pub fn shard_csv(out: &Path, i: usize) -> PathBuf {
    shards_dir(out).join(format!("shard-{i}.csv"))
}

pub fn done_file(out: &Path, i: usize) -> PathBuf {
    shards_dir(out).join(format!("shard-{i}.done"))
}

/// Removes the done files of an earlier job, before a new one is submitted.
pub fn clear_done(out: &Path) {
    let Ok(entries) = std::fs::read_dir(shards_dir(out)) else {
        return;
    };
    for p in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        if p.extension().is_some_and(|x| x == "done") {
            let _ = std::fs::remove_file(p);
        }
    }
}

fn slurm_error(msg: String) -> Diagnostic {
    Diagnostic::error("imp::sweep-slurm", msg)
}

/// `program`'s path on PATH, or the error that says it is missing.
pub fn require(program: &str) -> Result<PathBuf, Diagnostic> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .map(|d| d.join(program))
        .find(|p| p.is_file())
        .ok_or_else(|| {
            Diagnostic::error(
                "imp::sweep-no-sbatch",
                format!("--engine slurm needs `{program}`, which is not on the PATH"),
            )
            .with_help("run on a Slurm login node, or add Slurm's bin folder to PATH; the local engine needs no Slurm")
        })
}

/// The sbatch script: one array task per shard, each running `shard_command` with
/// `$SLURM_ARRAY_TASK_ID` as its shard, from `workdir`.
pub fn script(
    out: &Path,
    workdir: &Path,
    shard_command: &str,
    opts: &SlurmOptions,
    shards: usize,
) -> String {
    let logs = shards_dir(out).join("slurm-%A_%a.out");
    let mut s = String::from("#!/bin/bash\n");
    s.push_str("#SBATCH --job-name=imp-sweep\n");
    let limit = opts.array_max.map_or(String::new(), |m| format!("%{m}"));
    s.push_str(&format!(
        "#SBATCH --array=0-{}{limit}\n",
        shards.saturating_sub(1)
    ));
    s.push_str(&format!("#SBATCH --output={}\n", logs.display()));
    s.push_str(&format!("#SBATCH --chdir={}\n", workdir.display()));
    if let Some(p) = &opts.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(t) = &opts.time {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
    for a in &opts.sbatch_args {
        s.push_str(&format!("#SBATCH {a}\n"));
    }
    s.push_str("set -e\n");
    s.push_str(&format!("exec {shard_command}\n"));
    s
}

/// Submits `script` with `sbatch --parsable` and returns the job id.
pub fn submit(sbatch: &Path, script: &Path) -> Result<String, Diagnostic> {
    let out = Command::new(sbatch)
        .arg("--parsable")
        .arg(script)
        .output()
        .map_err(|e| slurm_error(format!("cannot run `{}`: {e}", sbatch.display())))?;
    if !out.status.success() {
        return Err(slurm_error(format!(
            "sbatch refused the job: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ))
        .with_help(format!("the script is {}", script.display())));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() {
        return Err(slurm_error("sbatch gave no job id".into()));
    }
    Ok(id)
}

/// Whether job `job` still has array tasks in the queue (`squeue`).
fn queued(job: &str) -> bool {
    Command::new("squeue")
        .args(["-h", "-r", "-j", job, "-o", "%T"])
        .output()
        .is_ok_and(|o| o.status.success() && !String::from_utf8_lossy(&o.stdout).trim().is_empty())
}

/// Waits until every shard has its done file or the job has left the queue.
pub fn follow(out: &Path, job: &str, shards: usize, progress: bool) {
    let bar = if progress {
        indicatif::ProgressBar::new(shards as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{bar:40} {pos}/{len} shards of job {msg}  {elapsed_precise}",
    ) {
        bar.set_style(style);
    }
    bar.set_message(job.to_string());
    loop {
        let done = (0..shards).filter(|i| done_file(out, *i).exists()).count();
        bar.set_position(done as u64);
        if done == shards || !queued(job) {
            break;
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    bar.finish_and_clear();
}

/// Each array task's state from `scontrol show job` (`COMPLETED`, `FAILED`, `CANCELLED`, ...).
pub fn task_states(job: &str) -> Vec<(usize, String)> {
    let Ok(o) = Command::new("scontrol").args(["show", "job", job]).output() else {
        return Vec::new();
    };
    let text = String::from_utf8_lossy(&o.stdout);
    let mut out = Vec::new();
    for record in text.split("\n\n") {
        let field = |k: &str| {
            record
                .split_whitespace()
                .find_map(|w| w.strip_prefix(k).map(String::from))
        };
        if let (Some(t), Some(s)) = (field("ArrayTaskId="), field("JobState=")) {
            out.extend(task_ids(&t).into_iter().map(|t| (t, s.clone())));
        }
    }
    out
}

/// The task ids of `scontrol`'s `ArrayTaskId=`: `3`, or for tasks that never started a list of
/// ranges with an optional throttle, `1-3,5%2`.
fn task_ids(text: &str) -> Vec<usize> {
    let list = text.split('%').next().unwrap_or("");
    let mut ids = Vec::new();
    for part in list.split(',') {
        let (a, b) = part.split_once('-').unwrap_or((part, part));
        if let (Ok(a), Ok(b)) = (a.parse::<usize>(), b.parse::<usize>()) {
            ids.extend(a..=b.min(a + 100_000));
        }
    }
    ids
}

/// The shards without a done file, each with its array task's state when Slurm still has it.
pub fn unfinished(out: &Path, job: Option<&str>, shards: usize) -> Vec<String> {
    let states = job.map(task_states).unwrap_or_default();
    (0..shards)
        .filter(|i| !done_file(out, *i).exists())
        .map(|i| {
            let state = states
                .iter()
                .find(|(t, _)| *t == i)
                .map(|(_, s)| s.as_str());
            match (job, state) {
                (Some(j), Some(s)) => format!("shard {i} (array task {j}_{i}: {s})"),
                (Some(j), None) => format!("shard {i} (array task {j}_{i})"),
                _ => format!("shard {i}"),
            }
        })
        .collect()
}

/// The rows of `out`'s runs.csv and of every shard's file, one per index.
pub fn merge(out: &Path, sweep: &Sweep) -> Result<Vec<Row>, Diagnostic> {
    let io = |e: String| super::output::out_error(out, &e);
    let header = sweep.header();
    let (_, mut rows) = row::read(&out.join("runs.csv")).map_err(io)?;
    if let Ok(entries) = std::fs::read_dir(shards_dir(out)) {
        let mut files: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "csv"))
            .collect();
        files.sort();
        for f in files {
            let (h, r) = row::read(&f).map_err(io)?;
            if !r.is_empty() && h != header {
                return Err(io(format!(
                    "{} has other columns than this sweep's",
                    f.display()
                )));
            }
            rows.extend(r);
        }
    }
    rows.sort_by_key(Row::index);
    rows.dedup_by_key(|r| r.index());
    rows.retain(|r| r.index().is_some_and(|i| i < sweep.plan.len()));
    Ok(rows)
}

/// `--shard i/K`: one array task's share of the runs the folder `out` lacks, into its shard
/// file, then its done file. `request` must be the folder's sweep.json. `true` when Ctrl-C (or
/// Slurm's cancel) cut it short, and then there is no done file.
pub fn run_shard(
    sweep: &Sweep,
    out: &Path,
    request: &Value,
    shard: Shard,
    opts: &LocalOptions,
) -> Result<bool, Diagnostic> {
    let recorded = std::fs::read_to_string(out.join("sweep.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok());
    if recorded.as_ref() != Some(request) {
        return Err(
            out_error(out, "it holds no sweep.json of this sweep").with_help(
                "a shard runs in the --out folder its `imp sweep --engine slurm` prepared",
            ),
        );
    }
    std::fs::create_dir_all(shards_dir(out)).map_err(|e| out_error(out, &e.to_string()))?;
    let mut rows = merge(out, sweep)?;
    let todo = shard.select(&output::missing(sweep, &rows));
    let csv = shard_csv(out, shard.i);
    if output::run_to_csv(sweep, &todo, opts, out, &csv, &mut rows)? {
        return Ok(true);
    }
    std::fs::write(done_file(out, shard.i), format!("{}\n", todo.len()))
        .map_err(|e| out_error(out, &e.to_string()))?;
    Ok(false)
}

/// What `submit_sweep` did.
#[derive(Clone, Debug, PartialEq)]
pub enum Submission {
    /// Every run already has its row: nothing was submitted.
    Complete,
    /// The job array `job` of `shards` tasks runs `runs` runs.
    Submitted {
        job: String,
        shards: usize,
        runs: usize,
    },
}

/// Prepares `out` (with `resume`, keeping its rows and its shards'), writes `out/sweep.sbatch`
/// for the runs without a row, whose tasks run `shard_command(K)` from `workdir`, and submits it
/// with `sbatch` (which must be on the PATH).
pub fn submit_sweep(
    sweep: &Sweep,
    out: &Path,
    request: &Value,
    resume: bool,
    opts: &SlurmOptions,
    workdir: &Path,
    shard_command: impl Fn(usize) -> String,
) -> Result<Submission, Diagnostic> {
    let sbatch = require("sbatch")?;
    output::prepare(out, sweep, request, resume)?;
    let todo = output::missing(sweep, &merge(out, sweep)?);
    if todo.is_empty() {
        return Ok(Submission::Complete);
    }
    let k = opts
        .shards
        .unwrap_or(todo.len().min(64))
        .clamp(1, todo.len());
    let io = |e: std::io::Error| out_error(out, &e.to_string());
    std::fs::create_dir_all(shards_dir(out)).map_err(io)?;
    clear_done(out);
    let path = out.join("sweep.sbatch");
    std::fs::write(&path, script(out, workdir, &shard_command(k), opts, k)).map_err(io)?;
    let job = submit(&sbatch, &path)?;
    let meta = serde_json::json!({"job": job, "shards": k});
    std::fs::write(out.join("slurm.json"), meta.to_string()).map_err(io)?;
    Ok(Submission::Submitted {
        job,
        shards: k,
        runs: todo.len(),
    })
}

/// A merge of the folder's rows: runs.csv and summary.json rewritten from runs.csv and every
/// shard's file, the summary, and, when runs still lack a row, the error naming the shards that
/// did not finish (from `out/slurm.json`'s job).
pub struct Collected {
    pub rows: Vec<Row>,
    pub summary: Value,
    pub missing: Option<Diagnostic>,
}

/// Merges the shards of the sweep in `out` (see [`Collected`]).
pub fn collect(out: &Path, sweep: &Sweep) -> Result<Collected, Diagnostic> {
    let rows = merge(out, sweep)?;
    let summary = output::finish(out, sweep, &rows)?;
    let meta: Value = std::fs::read_to_string(out.join("slurm.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    let lacking = sweep.plan.len() - rows.len();
    let missing = (lacking > 0).then(|| {
        let shards = meta["shards"].as_u64().unwrap_or(0) as usize;
        let failed = unfinished(out, meta["job"].as_str(), shards);
        let named = if failed.is_empty() {
            "no shard is named".to_string()
        } else {
            format!("unfinished: {}", failed.join(", "))
        };
        slurm_error(format!(
            "{lacking} of {} runs have no row; {named}",
            sweep.plan.len()
        ))
        .with_help("`--resume` with the same flags submits only the missing runs")
    });
    Ok(Collected {
        rows,
        summary,
        missing,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_and_task_ids_read() {
        assert_eq!(parse_shard("2/4"), Ok(Shard { i: 2, k: 4 }));
        assert!(parse_shard("4/4").is_err() && parse_shard("x").is_err());
        assert_eq!(Shard { i: 1, k: 3 }.select(&[0, 1, 2, 3, 4, 7]), [1, 4, 7]);
        assert_eq!(task_ids("3"), [3]);
        assert_eq!(task_ids("1-3,5%2"), [1, 2, 3, 5]);
        assert!(task_ids("(null)").is_empty());
    }
}
