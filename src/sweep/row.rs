//! One row of `runs.csv` per run: its columns (named from the script's phases, probes and
//! captures, which do not depend on the params), a row built from a run's summary, and the
//! file read back for `--resume`, `--collect` and the report.

use super::plan::RunSpec;
use crate::compile::schedule::Schedule;
use crate::runtime::summary::Summary;
use std::collections::BTreeMap;
use std::path::Path;

/// How a run ended, the `outcome` column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    Succeeded,
    /// The task's `fail "MESSAGE"`.
    Failed,
    SafeStop,
    /// `--max-time` of task time before the task ended.
    MaxTime,
    /// `--run-timeout` of wall time: the run was stopped.
    RunTimeout,
    /// The run panicked.
    Crashed,
    /// The script did not load with the run's params, or the backend did not start.
    Error,
}

impl Ending {
    pub fn as_str(self) -> &'static str {
        match self {
            Ending::Succeeded => "succeeded",
            Ending::Failed => "failed",
            Ending::SafeStop => "safe-stop",
            Ending::MaxTime => "max-time",
            Ending::RunTimeout => "run-timeout",
            Ending::Crashed => "crashed",
            Ending::Error => "error",
        }
    }
}

/// The script's phases, probes and captures: what names the columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Columns {
    pub params: Vec<String>,
    pub phases: Vec<String>,
    pub probes: Vec<String>,
    pub captures: Vec<String>,
}

/// The columns that hold a run's circumstances, not its figures: its wall times (start to row,
/// and the tick loop's alone) and the machine.
pub const CIRCUMSTANCES: [&str; 3] = ["wall_s", "loop_wall_s", "host"];

impl Columns {
    pub fn new(schedule: &Schedule, params: Vec<String>) -> Self {
        let mut phases: Vec<String> = Vec::new();
        for p in &schedule.phases {
            if !phases.contains(&p.label) {
                phases.push(p.label.clone());
            }
        }
        Columns {
            params,
            phases,
            probes: schedule
                .probes
                .iter()
                .map(|p| p.name.node.clone())
                .collect(),
            captures: schedule
                .captures
                .iter()
                .map(|c| c.name.node.clone())
                .collect(),
        }
    }

    /// The header of runs.csv.
    pub fn header(&self) -> Vec<String> {
        let mut h: Vec<String> = ["index", "cell", "seed"].map(String::from).to_vec();
        h.extend(self.params.iter().cloned());
        h.extend(["redraws", "outcome", "message", "failed_phase"].map(String::from));
        for p in &self.phases {
            h.push(format!("{p}.ended_by"));
            h.push(format!("{p}.duration_s"));
        }
        for probe in &self.probes {
            for p in &self.phases {
                for s in ["mean", "min", "max"] {
                    h.push(format!("{probe}.{p}.{s}"));
                }
            }
        }
        h.extend(self.captures.iter().map(|c| format!("capture.{c}")));
        h.extend(["wall_s", "loop_wall_s", "host", "command"].map(String::from));
        h
    }
}

/// One run's row, by column name.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Row {
    pub fields: BTreeMap<String, String>,
}

impl Row {
    pub fn get(&self, column: &str) -> &str {
        self.fields.get(column).map_or("", String::as_str)
    }

    pub fn index(&self) -> Option<usize> {
        self.get("index").parse().ok()
    }

    fn set(&mut self, column: impl Into<String>, value: impl ToString) {
        self.fields.insert(column.into(), value.to_string());
    }

    /// A number as its shortest text that reads back to the same bits (`6.8e-32`, `0.2`).
    fn set_num(&mut self, column: impl Into<String>, v: f64) {
        self.set(column, ryu::Buffer::new().format(v));
    }

    /// The row of `run` before its figures: index, cell, seed, params and the command.
    pub fn start(run: &RunSpec, columns: &Columns, command: String) -> Row {
        let mut r = Row::default();
        r.set("index", run.index);
        r.set("cell", run.cell);
        r.set("seed", run.seed);
        for (c, v) in columns.params.iter().zip(&run.values) {
            r.set_num(c.clone(), *v);
        }
        r.set("redraws", run.redraws);
        r.set("command", command);
        r.set("host", host());
        r
    }

    /// The run's wall time, start to row.
    pub fn set_wall(&mut self, wall_s: f64) {
        self.set_num("wall_s", wall_s);
    }

    /// A run that ended without a summary.
    pub fn ended(&mut self, ending: Ending, message: &str, wall_s: f64) {
        self.set("outcome", ending.as_str());
        self.set("message", message);
        self.set_num("wall_s", wall_s);
    }

    /// The figures of a run's `summary`; `timed_out`: `--run-timeout` stopped it.
    pub fn fill(&mut self, s: &Summary, columns: &Columns, timed_out: bool) {
        let (ending, message) = match (&s.outcome, s.safety.safe_stop) {
            _ if timed_out => (Ending::RunTimeout, "stopped by --run-timeout".to_string()),
            (Some(o), _) if o.status == "succeeded" => (Ending::Succeeded, String::new()),
            (Some(o), _) => (Ending::Failed, o.message.clone().unwrap_or_default()),
            (None, true) => (
                Ending::SafeStop,
                s.safety.reason.clone().unwrap_or_default(),
            ),
            (None, false) => (
                Ending::MaxTime,
                format!("stopped at --max-time {} s", s.sim_time_s),
            ),
        };
        self.ended(ending, &message, s.wall_time_s);
        self.set_num("loop_wall_s", s.wall_time_s);
        if ending != Ending::Succeeded
            && let Some(p) = s.phases.last()
        {
            self.set("failed_phase", &p.name);
        }
        for span in &s.phases {
            let label = match span.pass {
                Some(k) => format!("{}#{k}", span.name),
                None => span.name.clone(),
            };
            if !columns.phases.contains(&label) {
                continue;
            }
            let d = span.end_s - span.start_s;
            let key = format!("{label}.duration_s");
            let total = self.get(&key).parse::<f64>().map_or(d, |t| t + d);
            self.set_num(key, total);
            self.set(format!("{label}.ended_by"), span.ended_by.unwrap_or(""));
        }
        for (probe, ps) in &s.probes {
            for (phase, st) in &ps.per_phase {
                self.set_num(format!("{probe}.{phase}.mean"), st.mean);
                self.set_num(format!("{probe}.{phase}.min"), st.min);
                self.set_num(format!("{probe}.{phase}.max"), st.max);
            }
        }
        for c in &s.captures {
            let v = match (c.value, c.position_m) {
                (Some(v), _) => ryu::Buffer::new().format(v).to_string(),
                (None, Some(p)) => p
                    .iter()
                    .map(|x| ryu::Buffer::new().format(*x).to_string())
                    .collect::<Vec<_>>()
                    .join(" "),
                _ => String::new(),
            };
            self.set(format!("capture.{}", c.name), v);
        }
    }

    /// The row as CSV fields in `header`'s order.
    pub fn record(&self, header: &[String]) -> Vec<String> {
        header.iter().map(|h| self.get(h).to_string()).collect()
    }
}

/// This machine's name, for the `host` column.
pub fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .or_else(|_| std::env::var("HOSTNAME"))
        .unwrap_or_default()
}

/// The rows of a runs.csv file (none when there is no file), with its header.
pub fn read(path: &Path) -> Result<(Vec<String>, Vec<Row>), String> {
    if !path.exists() {
        return Ok((Vec::new(), Vec::new()));
    }
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let header: Vec<String> = r
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .iter()
        .map(String::from)
        .collect();
    let mut rows = Vec::new();
    for rec in r.records() {
        // A row cut short by a kill is dropped; its run is missing and runs again.
        let Ok(rec) = rec else { continue };
        if rec.len() != header.len() {
            continue;
        }
        let fields = header
            .iter()
            .cloned()
            .zip(rec.iter().map(String::from))
            .collect();
        rows.push(Row { fields });
    }
    Ok((header, rows))
}

/// Writes `rows` (sorted by index, one per index) to `path` under `header`.
pub fn write(path: &Path, header: &[String], rows: &[Row]) -> Result<(), String> {
    let mut sorted: Vec<&Row> = rows.iter().collect();
    sorted.sort_by_key(|r| r.index());
    sorted.dedup_by_key(|r| r.index());
    let tmp = path.with_extension("csv.tmp");
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let mut w = csv::Writer::from_path(&tmp).map_err(|e| err(&e))?;
    w.write_record(header).map_err(|e| err(&e))?;
    for r in sorted {
        w.write_record(r.record(header)).map_err(|e| err(&e))?;
    }
    w.flush().map_err(|e| err(&e))?;
    drop(w);
    std::fs::rename(&tmp, path).map_err(|e| err(&e))
}
