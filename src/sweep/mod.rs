//! `imp sweep`: a script run over a grid of its params and Monte Carlo draws, on every core or
//! as a Slurm job array, with one row per run in `runs.csv`, success rates with their Wilson
//! intervals in `summary.json`, and plots.

pub mod engine_local;
pub mod output;
pub mod plan;
pub mod plots;
pub mod report;
pub mod row;
pub mod slurm;
pub mod spec;

use crate::diagnostics::Diagnostic;
use crate::pipeline::{self, LoadOptions, Loaded};
use plan::{Plan, RunSpec};
use row::Columns;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// A run's `--set` pairs, what its compile depends on.
type ParamSet = Vec<(String, String)>;

/// A sweep ready to run: the script's text, read once, its plan and its columns.
pub struct Sweep {
    pub script: PathBuf,
    pub text: String,
    /// How each run loads the script (the models are shared between runs).
    pub load: LoadOptions,
    pub plan: Plan,
    /// `--max-time`: task time after which a run stops.
    pub max_time: Option<f64>,
    pub columns: Columns,
    /// Compiled schedules by param set, when no param is drawn (a grid cell's runs, or a sweep
    /// of seeds alone, differ only in their seed and share one compile).
    compiled: Mutex<HashMap<ParamSet, Arc<Loaded>>>,
}

/// What a sweep varies and how often.
#[derive(Clone, Debug, Default)]
pub struct SweepArgs {
    pub grid: Vec<String>,
    pub vary: Vec<String>,
    /// Runs per grid cell.
    pub runs: usize,
    pub seed: u64,
    pub max_time: Option<f64>,
}

impl Sweep {
    /// Reads `script`, loads it once with its defaults, and checks the grid and the
    /// distributions against its params: every error comes before any run.
    pub fn new(
        script: &Path,
        mut load: LoadOptions,
        args: &SweepArgs,
    ) -> Result<Sweep, Vec<Diagnostic>> {
        let text = std::fs::read_to_string(script).map_err(|e| {
            vec![Diagnostic::error(
                "imp::unreadable-input",
                format!("cannot read `{}`: {e}", script.display()),
            )]
        })?;
        if load.models.is_none() {
            load.models = Some(crate::check::model_cache::ModelCache::default());
        }
        let base = Self::load_with(script, &text, &load, Vec::new())?;
        let spec =
            spec::parse(&args.grid, &args.vary, &base.schedule.params).map_err(|d| vec![d])?;
        if args.runs == 0 {
            return Err(vec![
                Diagnostic::error("imp::bad-option", "--runs is 0")
                    .with_help("give the number of runs per grid cell, 1 or more"),
            ]);
        }
        let params = spec.targets().iter().map(|t| t.label()).collect();
        let columns = Columns::new(&base.schedule, params);
        let plan = Plan {
            spec,
            runs: args.runs,
            seed: args.seed,
        };
        // Draw every run now, so that a distribution that cannot meet its bounds stops the sweep
        // before it starts.
        for i in 0..plan.len() {
            plan.run(i).map_err(|d| vec![d])?;
        }
        Ok(Sweep {
            script: script.to_path_buf(),
            text,
            load,
            plan,
            max_time: args.max_time,
            columns,
            compiled: Mutex::new(HashMap::new()),
        })
    }

    fn load_with(
        script: &Path,
        text: &str,
        load: &LoadOptions,
        params: Vec<(String, String)>,
    ) -> Result<Loaded, Vec<Diagnostic>> {
        let options = LoadOptions {
            params,
            ..load.clone()
        };
        pipeline::load_source(
            &script.display().to_string(),
            text.to_string(),
            script.parent().map(Path::to_path_buf),
            &options,
        )
    }

    /// The script compiled with `run`'s params: compiled once per grid cell when no param is
    /// drawn and a cell has several runs (up to 4096 cells kept), else for each run.
    pub fn load_run(&self, run: &RunSpec) -> Result<Arc<Loaded>, Vec<Diagnostic>> {
        let sets = self.plan.sets(run);
        let share =
            self.plan.spec.vary.is_empty() && self.plan.runs > 1 && self.plan.spec.cells() <= 4096;
        if share
            && let Some(l) = self
                .compiled
                .lock()
                .ok()
                .and_then(|m| m.get(&sets).cloned())
        {
            return Ok(l);
        }
        let loaded = Arc::new(Self::load_with(
            &self.script,
            &self.text,
            &self.load,
            sets.clone(),
        )?);
        if share && let Ok(mut m) = self.compiled.lock() {
            m.insert(sets, Arc::clone(&loaded));
        }
        Ok(loaded)
    }

    /// The `imp run` command that makes `run` again by itself.
    pub fn command(&self, run: &RunSpec) -> String {
        let mut c = format!(
            "imp run {}",
            shell_quote(&self.script.display().to_string())
        );
        for (n, v) in self.plan.sets(run) {
            c.push_str(&format!(" --set {}", shell_quote(&format!("{n}={v}"))));
        }
        c.push_str(&format!(" --seed {}", run.seed));
        if let Some(t) = self.max_time {
            c.push_str(&format!(" --max-time {t}"));
        }
        if let Some(u) = &self.load.urdf {
            c.push_str(&format!(
                " --urdf {}",
                shell_quote(&u.display().to_string())
            ));
        }
        for x in &self.load.xacro_args {
            c.push_str(&format!(" --xacro-arg {}", shell_quote(x)));
        }
        c
    }

    /// runs.csv's header.
    pub fn header(&self) -> Vec<String> {
        self.columns.header()
    }
}

/// `text` as one shell word: as it is when it is safe, else in single quotes.
pub fn shell_quote(text: &str) -> String {
    let safe = !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+[]@%".contains(c));
    if safe {
        text.to_string()
    } else {
        format!("'{}'", text.replace('\'', "'\\''"))
    }
}

/// Splits a command line written by [`shell_quote`] back into its words.
pub fn shell_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut cur = String::new();
    let (mut quoted, mut any) = (false, false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\'' => {
                quoted = !quoted;
                any = true;
            }
            '\\' if !quoted => {
                if let Some(n) = chars.next() {
                    cur.push(n);
                }
            }
            c if c.is_whitespace() && !quoted => {
                if any || !cur.is_empty() {
                    words.push(std::mem::take(&mut cur));
                }
                any = false;
            }
            c => cur.push(c),
        }
    }
    if any || !cur.is_empty() {
        words.push(cur);
    }
    words
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_words_split_back() {
        let line = format!(
            "imp run {} --set {}",
            shell_quote("a b.imp"),
            shell_quote("k=400 N/m")
        );
        assert_eq!(line, "imp run 'a b.imp' --set 'k=400 N/m'");
        assert_eq!(
            shell_words(&line),
            ["imp", "run", "a b.imp", "--set", "k=400 N/m"]
        );
        assert_eq!(shell_words(&shell_quote("it's")), ["it's"]);
    }
}
