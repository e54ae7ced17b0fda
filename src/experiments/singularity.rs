//! Manipulation into a singularity (thesis Ch. 5.1): runs `tasks/singularity.imp` and reads
//! from its trace, for each of its three legs, how far each arm got, how ill-conditioned its Jacobian became, and how far
//! the joints ended from where they started.

use crate::diagnostics::Diagnostic;
use crate::pipeline::{self, LoadOptions};
use crate::runtime::run::{RunOptions, run as run_loop};
use crate::runtime::trace::Trace;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What one leg (single arm or closed chain) of the task did.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct LegResult {
    pub name: String,
    /// Largest x reached by each arm's hand, and its reference at the turn, m.
    pub max_x: [f64; 2],
    pub max_x0: [f64; 2],
    /// Peak Jacobian condition number of each arm during the leg.
    pub peak_cond: [f64; 2],
    /// Largest |q_end − q_start| over each arm's joints, rad.
    pub joint_error: [f64; 2],
}

/// The three legs and the run's saturation count.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SingularityResult {
    /// The left arm alone with the system-identification gains (4.11–4.16).
    pub single: LegResult,
    /// The left arm alone with the free-space joint impedance of (5.3–5.4).
    pub single_free: LegResult,
    /// Both hands bolted by the linkage, gains as in `single`.
    pub chain: LegResult,
    pub saturation_events: u64,
    pub safe_stop: bool,
    /// Final joint angles of both arms, for determinism checks.
    pub final_q: Vec<f64>,
}

fn err(m: impl Into<String>) -> Diagnostic {
    Diagnostic::error("imp::singularity", m)
}

/// Index of the last row of `phase`.
fn last_row(trace: &Trace, phase: &str) -> Result<usize, Diagnostic> {
    trace
        .phase
        .iter()
        .rposition(|p| p == phase)
        .ok_or_else(|| err(format!("the trace has no phase `{phase}`")))
}

fn col<'a>(trace: &'a Trace, name: &str) -> Result<&'a [f64], Diagnostic> {
    trace
        .column(name)
        .ok_or_else(|| err(format!("the trace has no column `{name}`")))
}

/// Reads one leg: rows after the end of `start` up to the end of `end`.
fn calc_leg(trace: &Trace, name: &str, start: &str, end: &str) -> Result<LegResult, Diagnostic> {
    let (a, b) = (last_row(trace, start)?, last_row(trace, end)?);
    let mut leg = LegResult {
        name: name.to_string(),
        max_x: [0.0; 2],
        max_x0: [0.0; 2],
        peak_cond: [0.0; 2],
        joint_error: [0.0; 2],
    };
    for (i, arm) in ["left", "right"].iter().enumerate() {
        let fold = |v: &[f64]| {
            v[a..=b]
                .iter()
                .cloned()
                .filter(|x| x.is_finite())
                .fold(f64::MIN, f64::max)
        };
        leg.max_x[i] = fold(col(trace, &format!("{arm}.x"))?);
        leg.max_x0[i] = fold(col(trace, &format!("{arm}.x0.x"))?);
        leg.peak_cond[i] = fold(col(trace, &format!("{arm}.cond"))?);
        let joints: Vec<&String> = trace
            .columns
            .iter()
            .filter(|c| c.starts_with(&format!("q.{arm}_")))
            .collect();
        if joints.is_empty() {
            return Err(err(format!("no joint columns for arm `{arm}`")));
        }
        for j in joints {
            let q = col(trace, j)?;
            leg.joint_error[i] = leg.joint_error[i].max((q[b] - q[a]).abs());
        }
    }
    Ok(leg)
}

/// Runs the singularity script at `script_path`, writing its report into `report_dir`.
#[cfg(feature = "sim")]
pub fn run_singularity(
    script_path: &Path,
    report_dir: &Path,
    urdf: Option<PathBuf>,
) -> Result<SingularityResult, Diagnostic> {
    use crate::backends::sim_backend::{SimBackend, sim_config};
    let options = LoadOptions {
        urdf,
        ..LoadOptions::default()
    };
    let loaded = pipeline::load(script_path, &options).map_err(pipeline::first_error)?;
    let config = sim_config(&loaded.schedule, 0, false);
    let mut backend = SimBackend::from_model(&loaded.model, &loaded.urdf_path, config)?;
    let opts = RunOptions {
        report_dir: Some(report_dir.to_path_buf()),
        decimate: 10,
        ..RunOptions::default()
    };
    let summary = run_loop(&loaded.schedule, &loaded.model, &mut backend, &opts)?;
    let trace = Trace::read(&report_dir.join("trace.csv"))
        .map_err(|e| err(format!("cannot read the trace back: {e}")))?;
    let single = calc_leg(&trace, "single arm, Kq (4.14)", "start_pose", "settle")?;
    let single_free = calc_leg(&trace, "single arm, Kq (5.3)", "rest", "free_settle")?;
    let chain = calc_leg(&trace, "closed chain", "bolt", "chain_settle")?;
    let last = trace.t.len().saturating_sub(1);
    let final_q = trace
        .columns
        .iter()
        .zip(&trace.values)
        .filter(|(c, _)| c.starts_with("q."))
        .map(|(_, v)| v[last])
        .collect();
    Ok(SingularityResult {
        single,
        single_free,
        chain,
        saturation_events: summary.safety.saturation_events,
        safe_stop: summary.safety.safe_stop,
        final_q,
    })
}
