//! System identification in simulation (thesis Ch. 4): scripts for slow static pushes and 5 cm
//! reference steps are generated, run on the simulator through the ordinary pipeline, and the
//! traces are fitted for endpoint stiffness, damping and inertia along x, beside the values the
//! model predicts (Eqns 4.2, 4.4, 4.5, 4.7).

use super::fit::{LineFit, StepFit, calc_line_fit, calc_step_fit, calc_unit_step};
use super::linear::{Predictions, calc_predictions};
use super::plots::{Series, draw_xy};
use super::thesis;
use crate::diagnostics::Diagnostic;
use crate::model::Model;
use crate::model::analysis::{AnalysisRequest, analyze};
use crate::pipeline::{self, LoadOptions};
use crate::runtime::run::{RunOptions, run as run_loop};
use crate::runtime::summary::Summary;
use crate::runtime::trace::Trace;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Which trials to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TrialKind {
    /// Slow pushes: stiffness by linear regression.
    Static,
    /// 5 cm reference steps: damping and inertia with k fixed.
    Step,
    /// Both.
    All,
}

/// What the simulated arm is made of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Plant {
    /// The URDF's links and viscous joint damping (Eqn 4.3) with the reflected motor inertias of
    /// Eqn 4.6: the plant the thesis's expected values assume.
    #[default]
    Urdf,
    /// The links alone: no joint damping and no reflected inertia, so only the controller's
    /// impedances act on them.
    Ideal,
}

/// The configurations of Ch. 4: each arm alone, and both hands bolted by the linkage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmConfig {
    Left,
    Right,
    Linkage,
}

impl ArmConfig {
    pub const ALL: [ArmConfig; 3] = [ArmConfig::Left, ArmConfig::Right, ArmConfig::Linkage];

    pub fn name(self) -> &'static str {
        match self {
            ArmConfig::Left => "left",
            ArmConfig::Right => "right",
            ArmConfig::Linkage => "linkage",
        }
    }
}

/// How to run the identification.
#[derive(Clone, Debug)]
pub struct SysidOptions {
    pub trials: TrialKind,
    /// Nominal Cartesian stiffness settings, N/m.
    pub stiffness: Vec<f64>,
    /// Scripts, per-run reports, `sysid.json` and the plots go here.
    pub report_dir: PathBuf,
    /// A URDF to use instead of the scripts' candidates.
    pub urdf: Option<PathBuf>,
    /// Size of the reference step, m (the thesis's is 5 cm, [`DEFAULT_STEP`]).
    pub step: f64,
    /// The simulated plant.
    pub plant: Plant,
    /// Print one line per run.
    pub verbose: bool,
}

/// One row of `sysid.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TrialResult {
    pub stiffness: f64,
    pub config: String,
    pub k_fit: Option<f64>,
    pub k_ci95: Option<[f64; 2]>,
    pub k_expected: f64,
    pub b_fit: Option<f64>,
    pub b_expected: f64,
    pub m_fit: Option<f64>,
    pub m_expected: f64,
    pub m_expected_urdf_only: f64,
}

/// What the fits say beyond the fitted values.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TrialDetails {
    pub stiffness: f64,
    pub config: String,
    /// Samples in the force–displacement regression.
    pub num_static_points: Option<usize>,
    /// Peak push force, N, and displacement, m.
    pub max_force: Option<f64>,
    pub max_displacement: Option<f64>,
    /// Displacement on release minus displacement on loading at half the peak force, mm
    /// (from separate line fits of the two halves).
    pub hysteresis_mm: Option<f64>,
    /// RMS residual of the step fit, mm, and whether Levenberg–Marquardt converged.
    pub step_rms_mm: Option<f64>,
    pub step_converged: Option<bool>,
    /// The stiffness the step fit held fixed, N/m.
    pub step_k: Option<f64>,
}

/// Tables 4.3–4.5 composition errors for one stiffness setting, percent.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Composition {
    pub stiffness: f64,
    /// Linkage k against the sum of the arms' expected k, and against the sum of the fits.
    pub k_error_vs_expected: Option<f64>,
    pub k_error_vs_measured_sum: Option<f64>,
    pub b_error_vs_expected: Option<f64>,
    pub b_error_vs_measured_sum: Option<f64>,
    /// Against 2 m_x + m_l (with reflected inertia), 2 m_x,URDF + m_l, and the fits + m_l.
    pub m_error_vs_expected: Option<f64>,
    pub m_error_vs_expected_urdf_only: Option<f64>,
    pub m_error_vs_measured_sum: Option<f64>,
    /// What the linearised full model predicts the linkage b reads against the arms' sum.
    pub b_error_linear_vs_sum: Option<f64>,
}

/// The linearised full model's reading of the step trials at one stiffness setting (see
/// [`super::linear`]).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct LinearRow {
    pub stiffness: f64,
    #[serde(flatten)]
    pub predictions: Predictions,
}

/// Everything `imp sysid` writes to `sysid.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SysidReport {
    pub trials: Vec<TrialResult>,
    pub details: Vec<TrialDetails>,
    pub composition: Vec<Composition>,
    pub linear: Vec<LinearRow>,
}

/// Model predictions for one arm at the Table 4.2 pose, along x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Expected {
    pub k: f64,
    pub b: f64,
    pub m: f64,
    pub m_urdf: f64,
}

/// Static pushes: number of force increments, time per increment, hold at the peak.
const NUM_RAMP_STEPS: usize = 60;
const RAMP_STEP_S: f64 = 0.25;
const HOLD_S: f64 = 2.0;
const RAMP_START_S: f64 = 1.0;
/// Peak displacement the pushes aim for, m (the thesis pushed 5–7 cm).
const PUSH_DEPTH: f64 = 0.06;
/// The thesis's reference step, m, and how much of the response is fitted, s.
pub const DEFAULT_STEP: f64 = 0.05;
const STEP_WINDOW_S: f64 = 3.0;

/// Start and end (phase time, s) of the i-th push of the ramp; pushes add up in the simulator,
/// so the force climbs one increment per step, holds, and comes down at the same rate.
fn push_window(i: usize) -> (f64, f64) {
    let n = NUM_RAMP_STEPS as f64;
    let start = RAMP_START_S + i as f64 * RAMP_STEP_S;
    let top = RAMP_START_S + (n - 1.0) * RAMP_STEP_S;
    let end = top + HOLD_S + (n - i as f64) * RAMP_STEP_S;
    (start, end)
}

/// Number of pushes acting at phase time `tau`.
fn num_pushes_at(tau: f64) -> usize {
    (0..NUM_RAMP_STEPS)
        .filter(|&i| {
            let (s, e) = push_window(i);
            s <= tau && tau < e
        })
        .count()
}

/// End of the loading half of the ramp (phase time, s).
fn loading_end() -> f64 {
    push_window(NUM_RAMP_STEPS - 1).0 + HOLD_S
}

fn push_phase_duration() -> f64 {
    push_window(0).1 + 2.0
}

fn fmt_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The script of one run: a `home` phase on stiff joint springs to Table 4.2, the Ch. 4.2
/// controller at the Table 4.1 pose, the linkage bolted if asked, then the trial.
pub fn script_text(kind: TrialKind, stiffness: f64, linkage: bool, step: f64) -> String {
    let mut s = String::new();
    let k = stiffness;
    let r = thesis::ROT_STIFFNESS;
    let _ = writeln!(
        s,
        "# Generated by `imp sysid`: {} trial at {k} N/m{}.",
        match kind {
            TrialKind::Step => "step",
            _ => "static",
        },
        if linkage {
            ", hands bolted by the linkage"
        } else {
            ", each arm on its own"
        }
    );
    if kind == TrialKind::Step {
        s.push_str("# The step is a deliberate reference jump: that is the experiment.\n");
        s.push_str("# allow(imp::reference-jump)\n");
    }
    s.push_str(
        r#"
robot baxter = urdf("package://baxter_description/urdf/baxter.urdf",
                    "package://hpp-baxter/urdf/baxter.urdf") {
    arm left  = chain(base -> left_hand | left_hand_link)
    arm right = chain(base -> right_hand | right_hand_link)
    rate 1 kHz
    # Baxter's reflected motor inertias (thesis Eqn 4.6).
    armature left  = [0.60, 0.60, 0.60, 0.60, 0.044, 0.044, 0.044] kg*m^2
    armature right = [0.60, 0.60, 0.60, 0.60, 0.044, 0.044, 0.044] kg*m^2
}
"#,
    );
    if linkage {
        let _ = writeln!(
            s,
            "\nscene {{\n    bar linkage {{ between [left, right]  mass {} kg  length 27 cm  from bolt }}\n}}",
            thesis::LINKAGE_MASS
        );
    }
    let _ = writeln!(
        s,
        "
let kx = diag({k} N/m, {k} N/m, {k} N/m, {r} Nm/rad, {r} Nm/rad, {r} Nm/rad)
let kq = [{}] Nm/rad
let bx = diag([{}] Ns/m, [{}] Nms/rad)
let bq = [{}] Nms/rad
let kq_home = [40, 40, 40, 40, 3, 3, 3] Nm/rad
let bq_home = [8, 8, 8, 8, 0.2, 0.2, 0.2] Nms/rad
let down = quat_xyzw(0.7071068, 0, 0.7071068, 0)
let x0_l = pose([{}] m, down)
let x0_r = pose([{}] m, down)
let q0_l = [{}] rad
let q0_r = [{}] rad

element hold_l = cartesian(left)  {{ stiffness kx  damping bx  relative ground  reference start }}
element hold_r = cartesian(right) {{ stiffness kx  damping bx  relative ground  reference start }}
element posture_l = joint(left)  {{ stiffness kq_home  damping bq_home  reference start }}
element posture_r = joint(right) {{ stiffness kq_home  damping bq_home  reference start }}

task sysid {{
    phase home for 4 s {{
        add posture_l, posture_r
        move posture_l.reference to q0_l over 3 s min_jerk
        move posture_r.reference to q0_r over 3 s min_jerk
    }}
    phase start_pose for 4 s {{
        add hold_l, hold_r
        retune posture_l, posture_r {{ stiffness kq  damping bq }} over 1 s
        move hold_l.reference to x0_l over 2 s min_jerk
        move hold_r.reference to x0_r over 2 s min_jerk
    }}",
        fmt_list(&thesis::KQ),
        fmt_list(&thesis::BX[..3]),
        fmt_list(&thesis::BX[3..]),
        fmt_list(&thesis::BQ),
        fmt_list(&thesis::X0_LEFT),
        fmt_list(&thesis::X0_RIGHT),
        fmt_list(&thesis::Q0_LEFT),
        fmt_list(&thesis::Q0_RIGHT),
    );
    if linkage {
        s.push_str("    phase bolt for 2 s { }\n");
    }
    match kind {
        TrialKind::Step => {
            let _ = writeln!(
                s,
                "    phase settle for 2 s {{ }}\n    phase step for {} s {{\n        move hold_l.reference, hold_r.reference by [{} cm, 0, 0]\n    }}",
                STEP_WINDOW_S + 1.0,
                step * 100.0
            );
        }
        _ => {
            // Each hand takes the same ramp; bolted, the linkage midpoint takes their sum.
            let per_step = k * PUSH_DEPTH / NUM_RAMP_STEPS as f64;
            let _ = writeln!(s, "    phase pushing for {:.3} s {{", push_phase_duration());
            for i in 0..NUM_RAMP_STEPS {
                let (start, end) = push_window(i);
                for arm in ["left", "right"] {
                    let _ = writeln!(
                        s,
                        "        push {arm} with [-{per_step:.6} N, 0, 0] for {:.3} s after {start:.3} s",
                        end - start
                    );
                }
            }
            s.push_str("    }\n");
        }
    }
    s.push_str("}\n");
    s
}

/// A finished run: its trace, summary and the model it ran on.
struct RunOutput {
    trace: Trace,
    summary: Summary,
    model: Model,
    /// Tip frame and joint names of the left and right arm.
    arms: [(String, Vec<String>); 2],
}

fn sysid_error(message: impl Into<String>) -> Diagnostic {
    Diagnostic::error("imp::sysid", message)
}

#[cfg(feature = "sim")]
fn run_script(
    opts: &SysidOptions,
    name: &str,
    text: &str,
    decimate: usize,
) -> Result<RunOutput, Diagnostic> {
    use crate::backends::sim_backend::{SimBackend, sim_config};
    let dir = opts.report_dir.join("runs");
    std::fs::create_dir_all(&dir)
        .map_err(|e| sysid_error(format!("cannot create {}: {e}", dir.display())))?;
    let path = dir.join(format!("{name}.imp"));
    std::fs::write(&path, text)
        .map_err(|e| sysid_error(format!("cannot write {}: {e}", path.display())))?;
    let options = LoadOptions {
        urdf: opts.urdf.clone(),
        ..LoadOptions::default()
    };
    let loaded = pipeline::load(&path, &options).map_err(pipeline::first_error)?;
    let ideal = opts.plant == Plant::Ideal;
    let mut config = sim_config(&loaded.schedule, 0, ideal);
    if ideal {
        config.damping_override = Some(0.0);
    }
    let mut backend = SimBackend::from_model(&loaded.model, &loaded.urdf_path, config)?;
    let run_dir = dir.join(name);
    let run_opts = RunOptions {
        report_dir: Some(run_dir.clone()),
        decimate,
        ..RunOptions::default()
    };
    let summary = run_loop(&loaded.schedule, &loaded.model, &mut backend, &run_opts)?;
    if summary.safety.safe_stop {
        return Err(sysid_error(format!(
            "run `{name}` stopped safely: {}",
            summary.safety.reason.as_deref().unwrap_or("unknown reason")
        )));
    }
    let trace = Trace::read(&run_dir.join("trace.csv"))
        .map_err(|e| sysid_error(format!("cannot read the trace of `{name}`: {e}")))?;
    let arm = |i: usize| {
        let a = &loaded.schedule.arms[i];
        (
            a.tip.clone(),
            a.chain
                .dof_names(&loaded.model)
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<String>>(),
        )
    };
    if loaded.schedule.arms.len() != 2 {
        return Err(sysid_error("the generated script must have two arms"));
    }
    let arms = [arm(0), arm(1)];
    Ok(RunOutput {
        trace,
        summary,
        model: loaded.model,
        arms,
    })
}

#[cfg(not(feature = "sim"))]
fn run_script(_: &SysidOptions, _: &str, _: &str, _: usize) -> Result<RunOutput, Diagnostic> {
    Err(Diagnostic::error(
        "imp::backend-unavailable",
        "this `imp` was built without the simulator",
    )
    .with_help("rebuild with `--features sim`"))
}

/// k_x (Eqn 4.2), b_x (Eqn 4.4 with URDF friction), m_x with reflected inertia (Eqn 4.7) and
/// without (Eqn 4.5), along x, for one arm at the Table 4.2 pose. For the ideal plant b_x has
/// no friction term and m_x no reflected inertia.
pub fn calc_expected(
    model: &Model,
    tip: &str,
    joints: &[String],
    q0: &[f64],
    stiffness: f64,
    plant: Plant,
) -> Result<Expected, Diagnostic> {
    let urdf = plant == Plant::Urdf;
    let r = thesis::ROT_STIFFNESS;
    let req = AnalysisRequest {
        tip: tip.to_string(),
        base: None,
        joints: joints.to_vec(),
        q: q0.to_vec(),
        kx: Some(vec![stiffness, stiffness, stiffness, r, r, r]),
        bx: Some(thesis::BX.to_vec()),
        kq: Some(thesis::KQ.to_vec()),
        bq: Some(thesis::BQ.to_vec()),
        joint_friction_from_urdf: urdf,
        reflected_inertia: urdf.then(|| thesis::REFLECTED_INERTIA.to_vec()),
        task: Vec::new(),
    };
    let a = analyze(model, &req)?;
    let xx = |m: &Option<nalgebra::DMatrix<f64>>, what: &str| {
        m.as_ref().map(|m| m[(0, 0)]).ok_or_else(|| {
            sysid_error(format!("{what} is singular at the nominal pose of `{tip}`"))
        })
    };
    Ok(Expected {
        k: xx(&a.k_net, "the net stiffness")?,
        b: xx(&a.b_net, "the net damping")?,
        m: xx(&a.m_x_total, "the endpoint inertia")?,
        m_urdf: xx(&a.m_x, "the URDF endpoint inertia")?,
    })
}

/// Position along x of a configuration's measured point: a hand, or the linkage midpoint.
fn calc_point_x(trace: &Trace, config: ArmConfig) -> Result<Vec<f64>, Diagnostic> {
    let col = |n: &str| {
        trace
            .column(n)
            .ok_or_else(|| sysid_error(format!("the trace has no column `{n}`")))
    };
    Ok(match config {
        ArmConfig::Left => col("left.x")?.to_vec(),
        ArmConfig::Right => col("right.x")?.to_vec(),
        ArmConfig::Linkage => col("left.x")?
            .iter()
            .zip(col("right.x")?)
            .map(|(a, b)| 0.5 * (a + b))
            .collect(),
    })
}

fn phase_start(summary: &Summary, name: &str) -> Result<f64, Diagnostic> {
    summary
        .phases
        .iter()
        .find(|p| p.name == name)
        .map(|p| p.start_s)
        .ok_or_else(|| sysid_error(format!("the run never reached phase `{name}`")))
}

/// Force–displacement samples of a static trial and their fits.
pub struct StaticResult {
    pub displacement: Vec<f64>,
    pub force: Vec<f64>,
    pub fit: LineFit,
    pub hysteresis_mm: Option<f64>,
}

fn analyse_static(
    run: &RunOutput,
    config: ArmConfig,
    stiffness: f64,
) -> Result<StaticResult, Diagnostic> {
    let t0 = phase_start(&run.summary, "pushing")?;
    let x = calc_point_x(&run.trace, config)?;
    let per_step = stiffness * PUSH_DEPTH / NUM_RAMP_STEPS as f64;
    let scale = if config == ArmConfig::Linkage {
        2.0
    } else {
        1.0
    };
    let rows: Vec<(f64, f64)> = run
        .trace
        .t
        .iter()
        .zip(&x)
        .filter(|(t, x)| **t >= t0 && x.is_finite())
        .map(|(t, x)| (t - t0, *x))
        .collect();
    let before: Vec<f64> = rows
        .iter()
        .filter(|(tau, _)| *tau < RAMP_START_S)
        .map(|(_, x)| *x)
        .collect();
    if before.is_empty() {
        return Err(sysid_error("no samples before the first push"));
    }
    let x_rest = before.iter().sum::<f64>() / before.len() as f64;
    let end = push_window(0).1;
    let mut displacement = Vec::new();
    let mut force = Vec::new();
    let (mut load, mut unload) = ((Vec::new(), Vec::new()), (Vec::new(), Vec::new()));
    for &(tau, x) in &rows {
        if tau < RAMP_START_S || tau > end {
            continue;
        }
        let f = scale * per_step * num_pushes_at(tau) as f64;
        let d = x_rest - x;
        displacement.push(d);
        force.push(f);
        let half = if tau < loading_end() {
            &mut load
        } else {
            &mut unload
        };
        half.0.push(d);
        half.1.push(f);
    }
    let fit = calc_line_fit(&displacement, &force)
        .ok_or_else(|| sysid_error("too few force–displacement samples to fit"))?;
    let f_half = 0.5 * force.iter().cloned().fold(0.0, f64::max);
    let hysteresis_mm = match (
        calc_line_fit(&load.0, &load.1),
        calc_line_fit(&unload.0, &unload.1),
    ) {
        (Some(l), Some(u)) => {
            Some(((f_half - u.intercept) / u.slope - (f_half - l.intercept) / l.slope) * 1e3)
        }
        _ => None,
    };
    Ok(StaticResult {
        displacement,
        force,
        fit,
        hysteresis_mm,
    })
}

/// Step-response samples of one configuration and the fit.
pub struct StepResult {
    pub t: Vec<f64>,
    pub y: Vec<f64>,
    pub k: f64,
    pub fit: Option<StepFit>,
}

fn analyse_step(
    run: &RunOutput,
    config: ArmConfig,
    k: f64,
    step: f64,
    guess: &Expected,
) -> Result<StepResult, Diagnostic> {
    let t0 = phase_start(&run.summary, "step")?;
    let x = calc_point_x(&run.trace, config)?;
    let before: Vec<f64> = run
        .trace
        .t
        .iter()
        .zip(&x)
        .filter(|(t, _)| **t < t0 && **t >= t0 - 0.5)
        .map(|(_, x)| *x)
        .collect();
    if before.is_empty() {
        return Err(sysid_error("no samples before the step"));
    }
    let x_rest = before.iter().sum::<f64>() / before.len() as f64;
    let (t, y): (Vec<f64>, Vec<f64>) = run
        .trace
        .t
        .iter()
        .zip(&x)
        .filter(|(tt, _)| **tt >= t0 && **tt - t0 <= STEP_WINDOW_S)
        .map(|(tt, xx)| (tt - t0, xx - x_rest))
        .unzip();
    let fit = calc_step_fit(k, step, &t, &y, guess.b, guess.m_urdf);
    Ok(StepResult { t, y, k, fit })
}

fn pct(measured: Option<f64>, reference: Option<f64>) -> Option<f64> {
    match (measured, reference) {
        (Some(m), Some(r)) if r != 0.0 => Some(100.0 * (m - r).abs() / r.abs()),
        _ => None,
    }
}

/// Runs the trials, fits them, and writes `sysid.json` and the plots into the report folder.
pub fn run_sysid(opts: &SysidOptions) -> Result<SysidReport, Diagnostic> {
    std::fs::create_dir_all(&opts.report_dir)
        .map_err(|e| sysid_error(format!("cannot create {}: {e}", opts.report_dir.display())))?;
    let mut report = SysidReport {
        trials: Vec::new(),
        details: Vec::new(),
        composition: Vec::new(),
        linear: Vec::new(),
    };
    if !(opts.step.is_finite() && opts.step > 0.0 && opts.step <= 0.2) {
        return Err(sysid_error(format!(
            "the reference step must be between 0 and 20 cm, got {} cm",
            opts.step * 100.0
        ))
        .with_help("the thesis steps x0 by 5 cm (`--step-cm 5`)"));
    }
    for &k in &opts.stiffness {
        if !(k.is_finite() && k > 0.0) {
            return Err(sysid_error(format!("stiffness must be positive, got {k}"))
                .with_help("e.g. `--stiffness 500,400,300`"));
        }
        let runs = run_setting(opts, k)?;
        let Some(e) = runs.expected else { continue };
        push_trials(&mut report, k, &runs, &e);
        push_composition(&mut report, k, runs.linear, opts.verbose);
        write_plots(&opts.report_dir, k, opts.step, &runs.statics, &runs.steps)?;
    }
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| sysid_error(format!("cannot serialise sysid.json: {e}")))?;
    let path = opts.report_dir.join("sysid.json");
    std::fs::write(&path, json)
        .map_err(|e| sysid_error(format!("cannot write {}: {e}", path.display())))?;
    Ok(report)
}

/// What the trials at one stiffness setting gave: the static and step results of each
/// configuration (indexed by [`ArmConfig`]), the model's expected values for both arms (from the
/// first run, `None` when no trial ran) and the linearised model's predictions.
struct SettingRuns {
    statics: Vec<Option<StaticResult>>,
    steps: Vec<Option<StepResult>>,
    expected: Option<[Expected; 2]>,
    linear: Option<Predictions>,
}

impl SettingRuns {
    /// The expected values of both arms at stiffness `k`, computed once from the first run's model.
    fn expected(
        &mut self,
        run: &RunOutput,
        k: f64,
        plant: Plant,
    ) -> Result<[Expected; 2], Diagnostic> {
        if let Some(e) = self.expected {
            return Ok(e);
        }
        let e = [
            calc_expected(
                &run.model,
                &run.arms[0].0,
                &run.arms[0].1,
                &thesis::Q0_LEFT,
                k,
                plant,
            )?,
            calc_expected(
                &run.model,
                &run.arms[1].0,
                &run.arms[1].1,
                &thesis::Q0_RIGHT,
                k,
                plant,
            )?,
        ];
        self.expected = Some(e);
        Ok(e)
    }
}

/// The configurations a run measures: both arms, or the linkage.
fn run_configs(linkage: bool) -> &'static [ArmConfig] {
    if linkage {
        &[ArmConfig::Linkage]
    } else {
        &[ArmConfig::Left, ArmConfig::Right]
    }
}

/// Runs the trials `opts.trials` asks for at stiffness `k`: static first, whose slopes the step
/// fits then hold fixed.
fn run_setting(opts: &SysidOptions, k: f64) -> Result<SettingRuns, Diagnostic> {
    let mut runs = SettingRuns {
        statics: vec![None, None, None],
        steps: vec![None, None, None],
        expected: None,
        linear: None,
    };
    if matches!(opts.trials, TrialKind::Static | TrialKind::All) {
        run_static_trials(opts, k, &mut runs)?;
    }
    if matches!(opts.trials, TrialKind::Step | TrialKind::All) {
        run_step_trials(opts, k, &mut runs)?;
    }
    Ok(runs)
}

/// The static trials at stiffness `k`: the arms, then the linkage.
fn run_static_trials(
    opts: &SysidOptions,
    k: f64,
    runs: &mut SettingRuns,
) -> Result<(), Diagnostic> {
    for linkage in [false, true] {
        let name = format!("static_{k}_{}", if linkage { "linkage" } else { "arms" });
        let run = run_script(
            opts,
            &name,
            &script_text(TrialKind::Static, k, linkage, opts.step),
            10,
        )?;
        runs.expected(&run, k, opts.plant)?;
        for &c in run_configs(linkage) {
            let r = analyse_static(&run, c, k)?;
            if opts.verbose {
                eprintln!(
                    "  static {k} N/m {:<7}  k {:.1} N/m (95% CI {:.1}..{:.1}), hysteresis {:.3} mm",
                    c.name(),
                    r.fit.slope,
                    r.fit.slope_ci95[0],
                    r.fit.slope_ci95[1],
                    r.hysteresis_mm.unwrap_or(f64::NAN)
                );
            }
            runs.statics[c as usize] = Some(r);
        }
    }
    Ok(())
}

/// The step trials at stiffness `k`: the arms, then the linkage, each fit holding k at the
/// static trial's slope (or the expected k without one), and the linearised model's predictions.
fn run_step_trials(opts: &SysidOptions, k: f64, runs: &mut SettingRuns) -> Result<(), Diagnostic> {
    for linkage in [false, true] {
        let name = format!("step_{k}_{}", if linkage { "linkage" } else { "arms" });
        let run = run_script(
            opts,
            &name,
            &script_text(TrialKind::Step, k, linkage, opts.step),
            2,
        )?;
        let e = runs.expected(&run, k, opts.plant)?;
        if runs.linear.is_none() {
            runs.linear = Some(calc_predictions(
                &run.model,
                &run.arms,
                k,
                opts.step,
                STEP_WINDOW_S,
                opts.plant == Plant::Urdf,
            )?);
        }
        for &c in run_configs(linkage) {
            let guess = config_expected(&e, c);
            let k_fixed = runs.statics[c as usize]
                .as_ref()
                .map_or(guess.k, |s| s.fit.slope);
            let r = analyse_step(&run, c, k_fixed, opts.step, &guess)?;
            if opts.verbose {
                eprintln!(
                    "  step   {k} N/m {:<7}  b {:.2} N·s/m  m {:.3} kg (k fixed at {k_fixed:.1})",
                    c.name(),
                    r.fit.map_or(f64::NAN, |f| f.b),
                    r.fit.map_or(f64::NAN, |f| f.m)
                );
            }
            runs.steps[c as usize] = Some(r);
        }
    }
    Ok(())
}

/// One trial row and one details row per configuration at stiffness `k`.
fn push_trials(report: &mut SysidReport, k: f64, runs: &SettingRuns, e: &[Expected; 2]) {
    for c in ArmConfig::ALL {
        let ex = config_expected(e, c);
        let st = runs.statics[c as usize].as_ref();
        let sp = runs.steps[c as usize].as_ref();
        report.trials.push(TrialResult {
            stiffness: k,
            config: c.name().to_string(),
            k_fit: st.map(|s| s.fit.slope),
            k_ci95: st.map(|s| s.fit.slope_ci95),
            k_expected: ex.k,
            b_fit: sp.and_then(|s| s.fit).map(|f| f.b),
            b_expected: ex.b,
            m_fit: sp.and_then(|s| s.fit).map(|f| f.m),
            m_expected: ex.m,
            m_expected_urdf_only: ex.m_urdf,
        });
        report.details.push(TrialDetails {
            stiffness: k,
            config: c.name().to_string(),
            num_static_points: st.map(|s| s.fit.num_points),
            max_force: st.map(|s| s.force.iter().cloned().fold(0.0, f64::max)),
            max_displacement: st.map(|s| s.displacement.iter().cloned().fold(0.0, f64::max)),
            hysteresis_mm: st.and_then(|s| s.hysteresis_mm),
            step_rms_mm: sp.and_then(|s| s.fit).map(|f| f.rms * 1e3),
            step_converged: sp.and_then(|s| s.fit).map(|f| f.converged),
            step_k: sp.map(|s| s.k),
        });
    }
}

/// How the linkage at stiffness `k` composes from the arms (the last three trial rows), and the
/// linearised model's row.
fn push_composition(report: &mut SysidReport, k: f64, linear: Option<Predictions>, verbose: bool) {
    let n = report.trials.len();
    let [l, r, bolted] = [
        &report.trials[n - 3],
        &report.trials[n - 2],
        &report.trials[n - 1],
    ];
    let sum = |a: Option<f64>, b: Option<f64>| Some(a? + b?);
    let ml = thesis::LINKAGE_MASS;
    report.composition.push(Composition {
        stiffness: k,
        k_error_vs_expected: pct(bolted.k_fit, Some(bolted.k_expected)),
        k_error_vs_measured_sum: pct(bolted.k_fit, sum(l.k_fit, r.k_fit)),
        b_error_vs_expected: pct(bolted.b_fit, Some(bolted.b_expected)),
        b_error_vs_measured_sum: pct(bolted.b_fit, sum(l.b_fit, r.b_fit)),
        m_error_vs_expected: pct(bolted.m_fit, Some(bolted.m_expected)),
        m_error_vs_expected_urdf_only: pct(bolted.m_fit, Some(bolted.m_expected_urdf_only)),
        m_error_vs_measured_sum: pct(bolted.m_fit, sum(l.m_fit, r.m_fit).map(|s| s + ml)),
        b_error_linear_vs_sum: linear
            .and_then(|p| pct(Some(p.linkage.b), Some(p.left.b + p.right.b))),
    });
    if let Some(p) = linear {
        if verbose {
            eprintln!(
                "  linearised model {k} N/m: b left {:.2} right {:.2} linkage {:.2} (held left arm {:.2}); m left {:.2} right {:.2} linkage {:.2}",
                p.left.b, p.right.b, p.linkage.b, p.left_held.b, p.left.m, p.right.m, p.linkage.m
            );
        }
        report.linear.push(LinearRow {
            stiffness: k,
            predictions: p,
        });
    }
}

/// Expected values of a configuration: one arm's, or for the linkage 2k, 2b, 2m + m_l (as the
/// sums over the two arms, which are not exact mirrors in the URDF).
fn config_expected(e: &[Expected; 2], c: ArmConfig) -> Expected {
    match c {
        ArmConfig::Left => e[0],
        ArmConfig::Right => e[1],
        ArmConfig::Linkage => Expected {
            k: e[0].k + e[1].k,
            b: e[0].b + e[1].b,
            m: e[0].m + e[1].m + thesis::LINKAGE_MASS,
            m_urdf: e[0].m_urdf + e[1].m_urdf + thesis::LINKAGE_MASS,
        },
    }
}

fn write_plots(
    dir: &Path,
    k: f64,
    step: f64,
    statics: &[Option<StaticResult>],
    steps: &[Option<StepResult>],
) -> Result<(), Diagnostic> {
    let plot_err = |e: String| Diagnostic::error("imp::report-plot", e);
    let mut series = Vec::new();
    for c in ArmConfig::ALL {
        if let Some(s) = &statics[c as usize] {
            let pts: Vec<(f64, f64)> = s
                .displacement
                .iter()
                .zip(&s.force)
                .map(|(d, f)| (d * 100.0, *f))
                .collect();
            let dmax = s.displacement.iter().cloned().fold(0.0, f64::max);
            series.push(Series::points(format!("{} (sim)", c.name()), pts));
            series.push(Series::line(
                format!("{} fit: k = {:.1} N/m", c.name(), s.fit.slope),
                vec![
                    (0.0, s.fit.intercept),
                    (dmax * 100.0, s.fit.intercept + s.fit.slope * dmax),
                ],
            ));
        }
    }
    if !series.is_empty() {
        draw_xy(
            &dir.join(format!("static_{k}.svg")),
            &format!("Force against displacement, Kx = {k} N/m"),
            "displacement along -x [cm]",
            "force [N]",
            &series,
        )
        .map_err(plot_err)?;
    }
    let mut series = Vec::new();
    for c in ArmConfig::ALL {
        if let Some(s) = &steps[c as usize] {
            let pts: Vec<(f64, f64)> = s.t.iter().zip(&s.y).map(|(t, y)| (*t, y * 100.0)).collect();
            series.push(Series::points(format!("{} (sim)", c.name()), pts));
            if let Some(f) = s.fit {
                let fit: Vec<(f64, f64)> =
                    s.t.iter()
                        .map(|&t| (t, step * 100.0 * calc_unit_step(s.k, f.b, f.m, t)))
                        .collect();
                series.push(Series::line(
                    format!("{} fit: b = {:.1} N·s/m, m = {:.2} kg", c.name(), f.b, f.m),
                    fit,
                ));
            }
        }
    }
    if !series.is_empty() {
        draw_xy(
            &dir.join(format!("step_{k}.svg")),
            &format!("Response to a {} cm step in x0, Kx = {k} N/m", step * 100.0),
            "t [s]",
            "x - x(0) [cm]",
            &series,
        )
        .map_err(plot_err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_climbs_holds_and_comes_down_at_the_same_rate() {
        assert_eq!(num_pushes_at(0.5), 0);
        assert_eq!(num_pushes_at(RAMP_START_S + 0.01), 1);
        let top = push_window(NUM_RAMP_STEPS - 1).0;
        assert_eq!(num_pushes_at(top + 0.01), NUM_RAMP_STEPS);
        assert_eq!(num_pushes_at(top + HOLD_S - 0.01), NUM_RAMP_STEPS);
        assert_eq!(
            num_pushes_at(top + HOLD_S + RAMP_STEP_S + 0.01),
            NUM_RAMP_STEPS - 1
        );
        assert_eq!(num_pushes_at(push_window(0).1 + 0.01), 0);
        // Under 5 mm/s at the nominal stiffness.
        assert!(PUSH_DEPTH / (NUM_RAMP_STEPS as f64 * RAMP_STEP_S) < 0.005);
    }
}
