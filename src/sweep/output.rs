//! A sweep's output folder: `sweep.json` (what was asked, so that `--resume` and `--collect`
//! continue the same sweep), `runs.csv` written row by row as runs finish and sorted at the
//! end, `summary.json` and the plots.

use super::row::{self, Row};
use super::{Sweep, SweepArgs, report};
use crate::diagnostics::Diagnostic;
use serde_json::{Value, json};
use std::io::Write;
use std::path::{Path, PathBuf};

/// What `sweep.json` records: the script and the sweep's arguments.
pub fn request(script: &Path, args: &SweepArgs, urdf: Option<&Path>, xacro: &[String]) -> Value {
    json!({
        "script": script.display().to_string(),
        "grid": args.grid,
        "vary": args.vary,
        "runs": args.runs,
        "seed": args.seed,
        "max_time": args.max_time,
        "urdf": urdf.map(|u| u.display().to_string()),
        "xacro_args": xacro,
    })
}

/// The request back from `sweep.json`: (script, args, urdf, xacro args).
pub fn read_request(
    dir: &Path,
) -> Result<(PathBuf, SweepArgs, Option<PathBuf>, Vec<String>), Diagnostic> {
    let path = dir.join("sweep.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        out_error(dir, &format!("cannot read `{}`: {e}", path.display()))
            .with_help("give the --out folder of a sweep")
    })?;
    let v: Value = serde_json::from_str(&text)
        .map_err(|e| out_error(dir, &format!("`{}` is not a sweep's: {e}", path.display())))?;
    let strings = |k: &str| -> Vec<String> {
        v[k].as_array()
            .into_iter()
            .flatten()
            .filter_map(|s| s.as_str().map(String::from))
            .collect()
    };
    let args = SweepArgs {
        grid: strings("grid"),
        vary: strings("vary"),
        runs: v["runs"].as_u64().unwrap_or(1) as usize,
        seed: v["seed"].as_u64().unwrap_or(0),
        max_time: v["max_time"].as_f64(),
    };
    let script = PathBuf::from(v["script"].as_str().unwrap_or_default());
    let urdf = v["urdf"].as_str().map(PathBuf::from);
    Ok((script, args, urdf, strings("xacro_args")))
}

pub fn out_error(dir: &Path, why: &str) -> Diagnostic {
    Diagnostic::error(
        "imp::sweep-out",
        format!("--out `{}`: {why}", dir.display()),
    )
}

/// Makes `dir` ready for `sweep` and returns the rows already there: none for a new sweep, the
/// finished ones with `resume`. A folder holding another sweep, or any sweep without `resume`,
/// is an error, as is a folder that cannot be written.
pub fn prepare(
    dir: &Path,
    sweep: &Sweep,
    request: &Value,
    resume: bool,
) -> Result<Vec<Row>, Diagnostic> {
    std::fs::create_dir_all(dir).map_err(|e| {
        out_error(dir, &format!("cannot create it: {e}")).with_help("give a folder you can write")
    })?;
    let probe = dir.join(".imp-sweep-write-test");
    std::fs::write(&probe, b"").map_err(|e| {
        out_error(dir, &format!("cannot write in it: {e}")).with_help("give a folder you can write")
    })?;
    let _ = std::fs::remove_file(&probe);
    let req_path = dir.join("sweep.json");
    if let Ok(old) = std::fs::read_to_string(&req_path) {
        if !resume {
            return Err(out_error(dir, "it already holds a sweep")
                .with_help("pass --resume to run only its missing runs, or give another --out"));
        }
        let old: Value = serde_json::from_str(&old).unwrap_or(Value::Null);
        if &old != request {
            return Err(
                out_error(dir, "it holds another sweep (its sweep.json differs)")
                    .with_help("resume with the same script and flags, or give another --out"),
            );
        }
    }
    let text = serde_json::to_string_pretty(request).unwrap_or_default();
    std::fs::write(&req_path, text)
        .map_err(|e| out_error(dir, &format!("cannot write sweep.json: {e}")))?;
    let csv = dir.join("runs.csv");
    let (header, rows) = row::read(&csv).map_err(|e| out_error(dir, &e))?;
    if !rows.is_empty() && header != sweep.header() {
        return Err(
            out_error(dir, "its runs.csv has other columns than this sweep's")
                .with_help("give another --out"),
        );
    }
    // Rewrite the kept rows (dropping a row a kill cut short), so that new rows append cleanly.
    row::write(&csv, &sweep.header(), &rows).map_err(|e| out_error(dir, &e))?;
    Ok(rows)
}

/// The indices of the sweep's runs with no row in `rows`.
pub fn missing(sweep: &Sweep, rows: &[Row]) -> Vec<usize> {
    let mut have = vec![false; sweep.plan.len()];
    for i in rows.iter().filter_map(Row::index) {
        if let Some(h) = have.get_mut(i) {
            *h = true;
        }
    }
    (0..have.len()).filter(|i| !have[*i]).collect()
}

/// Appends rows to a runs.csv as they come, each flushed, so that a kill loses no finished run.
pub struct Appender {
    file: std::fs::File,
    header: Vec<String>,
}

impl Appender {
    pub fn open(path: &Path, header: Vec<String>) -> Result<Appender, String> {
        let exists = path.exists();
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        if !exists {
            let mut w = csv::Writer::from_writer(Vec::new());
            w.write_record(&header).map_err(|e| e.to_string())?;
            file.write_all(&w.into_inner().map_err(|e| e.to_string())?)
                .map_err(|e| e.to_string())?;
        }
        Ok(Appender { file, header })
    }

    pub fn push(&mut self, row: &Row) -> Result<(), String> {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(Vec::new());
        w.write_record(row.record(&self.header))
            .map_err(|e| e.to_string())?;
        let bytes = w.into_inner().map_err(|e| e.to_string())?;
        self.file.write_all(&bytes).map_err(|e| e.to_string())?;
        self.file.flush().map_err(|e| e.to_string())
    }
}

/// Runs `todo` on the local engine, appending each row to `csv` (of the folder `out`) and to
/// `rows`; `true` when Ctrl-C cut it short.
pub fn run_to_csv(
    sweep: &Sweep,
    todo: &[usize],
    opts: &super::engine_local::LocalOptions,
    out: &Path,
    csv: &Path,
    rows: &mut Vec<Row>,
) -> Result<bool, Diagnostic> {
    let mut appender = Appender::open(csv, sweep.header()).map_err(|e| out_error(out, &e))?;
    let mut write_error = None;
    let interrupted = super::engine_local::run_local(sweep, todo, opts, |row| {
        if let Err(e) = appender.push(&row) {
            write_error.get_or_insert(e);
        }
        rows.push(row);
    });
    match write_error {
        Some(e) => Err(out_error(out, &e)),
        None => Ok(interrupted),
    }
}

/// Sorts runs.csv, writes summary.json and the plots, and returns the summary.
pub fn finish(dir: &Path, sweep: &Sweep, rows: &[Row]) -> Result<Value, Diagnostic> {
    let io = |e: String| Diagnostic::error("imp::report-io", e);
    row::write(&dir.join("runs.csv"), &sweep.header(), rows).map_err(io)?;
    let summary = report::summary(sweep, rows);
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    std::fs::write(dir.join("summary.json"), text).map_err(|e| io(format!("summary.json: {e}")))?;
    let params: Vec<(String, Option<String>)> = sweep
        .plan
        .spec
        .targets()
        .iter()
        .map(|t| (t.label(), t.unit()))
        .collect();
    super::plots::draw_all(dir, rows, &params)
        .map_err(|e| Diagnostic::error("imp::report-plot", e))?;
    Ok(summary)
}
