//! `docs/reproduction.md`: runs the simulated system identification and the singularity task,
//! and writes their tables beside the thesis's hardware numbers (Tables 4.3–4.5), with the
//! plots and the Ch. 6 nullspace figures found in the output folder.

use super::linear::Prediction;
use super::singularity::SingularityResult;
#[cfg(feature = "sim")]
use super::singularity::run_singularity;
use super::sysid::Plant;
#[cfg(feature = "sim")]
use super::sysid::{DEFAULT_STEP, SysidOptions, TrialKind, run_sysid};
use super::sysid::{SysidReport, TrialResult};
use super::thesis::{self, HardwareRow};
use crate::diagnostics::Diagnostic;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Where things go: `docs_dir/reproduction.md`, and plots under `docs_dir/reproduction/`.
#[derive(Clone, Debug)]
pub struct ReproductionOptions {
    pub docs_dir: PathBuf,
    pub singularity_script: PathBuf,
    pub urdf: Option<PathBuf>,
}

/// The small step that checks the simulator against the linearised model, m.
pub const SMALL_STEP: f64 = 0.01;

fn err(m: impl Into<String>) -> Diagnostic {
    Diagnostic::error("imp::reproduce", m)
}

fn pct(a: f64, b: f64) -> f64 {
    100.0 * (a - b).abs() / b.abs()
}

fn find<'a>(r: &'a SysidReport, k: f64, config: &str) -> Option<&'a TrialResult> {
    r.trials
        .iter()
        .find(|t| t.stiffness == k && t.config == config)
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".to_string(), |v| format!("{v:.digits$}"))
}

/// Runs everything and writes the markdown. The nullspace figures are not generated here
/// (they are examples); those present in `reproduction/nullspace/` are linked.
#[cfg(feature = "sim")]
pub fn write_reproduction(opts: &ReproductionOptions) -> Result<PathBuf, Diagnostic> {
    let out = opts.docs_dir.join("reproduction");
    let sysid_run = |trials, stiffness: &[f64], dir: &str, step, plant| {
        run_sysid(&SysidOptions {
            trials,
            stiffness: stiffness.to_vec(),
            report_dir: out.join(dir),
            urdf: opts.urdf.clone(),
            step,
            plant,
            verbose: true,
        })
    };
    let all = &thesis::STIFFNESS_SETTINGS;
    let sysid = sysid_run(TrialKind::All, all, "sysid", DEFAULT_STEP, Plant::Urdf)?;
    // The same step trial at 1 cm, where the arm stays in the linearised model's range.
    let small = sysid_run(
        TrialKind::Step,
        &all[..1],
        "sysid_1cm",
        SMALL_STEP,
        Plant::Urdf,
    )?;
    // The same trials on the links alone: what the controller's impedances do by themselves.
    let ideal = sysid_run(
        TrialKind::All,
        all,
        "sysid_links_only",
        DEFAULT_STEP,
        Plant::Ideal,
    )?;
    let sing = run_singularity(
        &opts.singularity_script,
        &out.join("singularity"),
        opts.urdf.clone(),
    )?;
    let runs = Runs {
        sysid: &sysid,
        small_step: Some(&small),
        ideal: Some(&ideal),
        singularity: &sing,
    };
    let md = calc_markdown(&runs, &out);
    let path = opts.docs_dir.join("reproduction.md");
    std::fs::write(&path, md).map_err(|e| err(format!("cannot write {}: {e}", path.display())))?;
    Ok(path)
}

/// The thesis's printed errors of a hardware row, as table cells.
fn hardware_errors(hw: &HardwareRow) -> [String; 4] {
    hw.errors
        .map(|e| e.map_or("–".to_string(), |v| format!("{v:.1}%")))
}

/// A table row of the linearised model's fits at stiffness `k` (empty if there are none):
/// `num_expected` blank expected-value cells, then left, right and linkage of `value`, and the
/// linkage's error against the arms' sum plus `extra`.
fn calc_linear_row(
    sysid: &SysidReport,
    k: f64,
    num_expected: usize,
    value: impl Fn(&Prediction) -> f64,
    digits: usize,
    extra: f64,
) -> String {
    let Some(row) = sysid.linear.iter().find(|r| r.stiffness == k) else {
        return String::new();
    };
    let p = &row.predictions;
    let (l, r, b) = (value(&p.left), value(&p.right), value(&p.linkage));
    format!(
        "| {k} N/m | linearised model |{} {l:.digits$} | | {r:.digits$} | | {b:.digits$} | | {:.1}% |\n",
        " |".repeat(num_expected),
        pct(b, l + r + extra)
    )
}

/// Smallest and largest of the values present (NaN, NaN if none).
fn calc_range(v: impl Iterator<Item = Option<f64>>) -> (f64, f64) {
    v.flatten()
        .fold((f64::NAN, f64::NAN), |(lo, hi), x| (x.min(lo), x.max(hi)))
}

/// What the links alone show: the commanded impedances compose.
fn calc_links_only_note(ideal: &SysidReport) -> String {
    let (klo, khi) = calc_range(ideal.composition.iter().map(|c| c.k_error_vs_measured_sum));
    let (blo, bhi) = calc_range(ideal.composition.iter().map(|c| c.b_error_vs_measured_sum));
    let within = bhi < 7.0;
    format!(
        "The same trials on the links alone (`imp sysid --plant ideal`: no joint damping and no \
         reflected inertia, so only the controller's impedances act; rows \"links only\" above) \
         separate the two: the linkage's damping is {blo:.1}–{bhi:.1}% from the two arms' sum \
         and its stiffness {klo:.2}–{khi:.2}%. {}\n",
        if within {
            "Within the thesis's 7%, then: the impedances the controller commands compose in \
             the closed chain, and what does not compose through a 1-DOF fit is the URDF's joint \
             damping."
        } else {
            "Even on the links alone the damping does not compose within the thesis's 7%."
        }
    )
}

/// Why the simulated damping does not compose, from the linearised model and the 1 cm step
/// (empty when neither was run).
fn calc_damping_explanation(sysid: &SysidReport, small: Option<&SysidReport>) -> String {
    let k = thesis::STIFFNESS_SETTINGS[0];
    let Some(p) = sysid.linear.iter().find(|r| r.stiffness == k) else {
        return String::new();
    };
    let p = &p.predictions;
    let arms = p.left.b + p.right.b;
    let bare_arms = p.bare_left.b + p.bare_right.b;
    let mut s = String::new();
    let _ = write!(
        s,
        "Why: `imp::experiments::linear` linearises the full model at the Table 4.2 pose (each \
         arm's M + I_r, Jᵀ B_x J + B_q + B_f and Jᵀ K_x J + K_q; bolted, both hands share one \
         twist at the linkage midpoint), steps it and fits it exactly as the simulated trials \
         are fitted. At {k} N/m it predicts left {:.1}, right {:.1} and linkage {:.1} N·s/m, \
         the linkage {:.1}% below the arms' sum, so the shortfall is already in the model, not \
         in the simulator or the fit.",
        p.left.b,
        p.right.b,
        p.linkage.b,
        100.0 * (arms - p.linkage.b) / arms
    );
    let sim_small = small.and_then(|r| {
        let get = |c: &str| find(r, k, c).and_then(|t| t.b_fit);
        Some((get("left")?, get("right")?, get("linkage")?))
    });
    if let Some((l, r, b)) = sim_small {
        let worst = [(l, p.left.b), (r, p.right.b), (b, p.linkage.b)]
            .iter()
            .map(|(a, m)| pct(*a, *m))
            .fold(0.0, f64::max);
        let _ = write!(
            s,
            " A {:.0} cm step in the simulator, small enough for the linearisation, reads left \
             {l:.1}, right {r:.1} and linkage {b:.1} N·s/m, each within {worst:.1}% of the model \
             (the 5 cm steps, over which the arm's geometry changes, read a few per cent more).",
            SMALL_STEP * 100.0
        );
    }
    let _ = writeln!(
        s,
        " Where it comes from: the arms move as mirror images, so the bolted bar holds each \
         hand's motion along y and its turning about x and z. Holding just those three on the \
         left arm alone, the model reads {:.1} N·s/m against half the linkage's {:.1}. Free, the \
         x step also swings the hand along y and turns it, and that motion dissipates through \
         the joint-space damping, mostly the URDF's 0.7 N·m·s/rad (B_q is 0.01), which a 1-DOF \
         fit along x books as x damping. Without B_f and I_r the model's arms read {:.1} and \
         {:.1} N·s/m and the linkage {:.1}, {:.1}% from their sum. That the hardware composed \
         within 7% suggests its joint losses are not the URDF's viscous damping, which the thesis \
         itself calls at best a rough approximation.",
        p.left_held.b,
        0.5 * p.linkage.b,
        p.bare_left.b,
        p.bare_right.b,
        p.bare_linkage.b,
        pct(p.bare_linkage.b, bare_arms)
    );
    s
}

/// One simulated row of Tables 4.3–4.5 at stiffness `k` (empty if a trial is missing): the
/// expected-value cells, then each configuration's fit (`cell`) and its error against `target`,
/// and the linkage's error against the arms' sum plus `extra`.
#[allow(clippy::too_many_arguments)]
fn calc_fit_row(
    report: &SysidReport,
    k: f64,
    label: &str,
    expected: impl Fn(&TrialResult, &TrialResult) -> String,
    fit: impl Fn(&TrialResult) -> Option<f64>,
    target: impl Fn(&TrialResult) -> f64,
    cell: impl Fn(&TrialResult) -> String,
    extra: f64,
) -> String {
    let (Some(l), Some(r), Some(b)) = (
        find(report, k, "left"),
        find(report, k, "right"),
        find(report, k, "linkage"),
    ) else {
        return String::new();
    };
    let e = |t: &TrialResult| opt(fit(t).map(|f| pct(f, target(t))), 1);
    let sum = fit(l).zip(fit(r)).map(|(a, c)| a + c + extra);
    format!(
        "| {k} N/m | {label} | {} | {} | {}% | {} | {}% | {} | {}% | {}% |\n",
        expected(l, r),
        cell(l),
        e(l),
        cell(r),
        e(r),
        cell(b),
        e(b),
        opt(fit(b).zip(sum).map(|(f, s)| pct(f, s)), 1)
    )
}

/// The Table 4.3 row: k with its 95% interval.
fn calc_k_row(report: &SysidReport, k: f64, label: &str) -> String {
    calc_fit_row(
        report,
        k,
        label,
        |l, r| format!("{:.1} / {:.1}", l.k_expected, r.k_expected),
        |t| t.k_fit,
        |t| t.k_expected,
        |t| match (t.k_fit, t.k_ci95) {
            (Some(f), Some([lo, hi])) => format!("{f:.1} ({lo:.1}, {hi:.1})"),
            _ => "–".into(),
        },
        0.0,
    )
}

/// The Table 4.4 row: b.
fn calc_b_row(report: &SysidReport, k: f64, label: &str) -> String {
    calc_fit_row(
        report,
        k,
        label,
        |l, r| format!("{:.1} / {:.1}", l.b_expected, r.b_expected),
        |t| t.b_fit,
        |t| t.b_expected,
        |t| opt(t.b_fit, 1),
        0.0,
    )
}

/// The Table 4.5 row: m, the linkage against the arms' sum plus the linkage's mass.
fn calc_m_row(report: &SysidReport, k: f64, label: &str) -> String {
    calc_fit_row(
        report,
        k,
        label,
        |l, r| {
            format!(
                "{:.2} / {:.2} | {:.2} / {:.2}",
                l.m_expected_urdf_only, r.m_expected_urdf_only, l.m_expected, r.m_expected
            )
        },
        |t| t.m_fit,
        |t| t.m_expected,
        |t| opt(t.m_fit, 2),
        thesis::LINKAGE_MASS,
    )
}

/// What the report is written from.
pub struct Runs<'a> {
    /// The Ch. 4 trials on the URDF plant.
    pub sysid: &'a SysidReport,
    /// The 500 N/m step trials with a 1 cm step.
    pub small_step: Option<&'a SysidReport>,
    /// The Ch. 4 trials on the links alone ([`Plant::Ideal`]).
    pub ideal: Option<&'a SysidReport>,
    pub singularity: &'a SingularityResult,
}

/// The markdown text; `out` is the folder the plots are in (links are relative to its parent).
pub fn calc_markdown(runs: &Runs, out: &Path) -> String {
    let mut s = String::new();
    push_intro(&mut s);
    push_stiffness_table(&mut s, runs);
    push_damping_table(&mut s, runs);
    push_inertia_table(&mut s, runs);
    push_singularity(&mut s, runs.singularity);
    push_nullspace_figures(&mut s, out);
    s
}

/// What was run and how: the opening paragraphs.
fn push_intro(s: &mut String) {
    let _ = writeln!(
        s,
        "# Reproduction of the thesis's experiments in simulation\n\n\
         Generated by `bash scripts/reproduce.sh` (which builds `imp`, runs the Ch. 6 nullspace \
         examples, then `imp reproduce`). Every simulated number below comes from that run; the \
         hardware numbers and their errors are copied as printed in the thesis's Tables 4.3–4.5 (its Table 4.3 has no error against the arms' sum). The simulator is Rapier with \
         the Baxter URDF, the URDF's viscous joint damping, the reflected motor inertias of Eqn 4.6 \
         as joint armature and no gravity (the controller is assumed to cancel it). It has no \
         Coulomb friction, no series-elastic actuators and no sensor noise.\n\n\
         Settings (Ch. 4.2): Kx = 500, 400, 300 N/m with 5 N·m/rad rotational, Kq (4.14), Bx \
         (4.15), Bq (4.16), damping against ground (Eqn 4.1), start pose of Tables 4.1–4.2 at the \
         `left_hand`/`right_hand` frames. Static trials ramp a push at the hand (for the linkage, \
         half at each hand, which is the same resultant at the midpoint) to k·6 cm at 4 mm/s, hold 2 \
         s, and release at the same rate; k is the slope of force against displacement over the \
         whole loop. Step trials step x0 by 5 cm; b and m of k/(m s² + b s + k) are fitted to 3 s \
         of x(t) by Levenberg–Marquardt with k fixed from the static trial. Raw data: \
         `reproduction/sysid/sysid.json`, and each generated script and its trace under \
         `reproduction/sysid/runs/`.\n"
    );
}

/// Table 4.3, static stiffness, with the agreement paragraph and the static plots.
fn push_stiffness_table(s: &mut String, runs: &Runs) {
    let sysid = runs.sysid;
    let _ = writeln!(s, "## Static stiffness (Table 4.3)\n");
    let _ = writeln!(
        s,
        "| Kx | source | expected k_x | left (95% CI) | err | right (95% CI) | err | linkage (95% CI) | err vs 2k_x | err vs left+right |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    for (i, &k) in thesis::STIFFNESS_SETTINGS.iter().enumerate() {
        let hw = &thesis::TABLE_4_3[i];
        let ex = thesis::TABLE_4_3_EXPECTED[i];
        let e = hardware_errors(hw);
        let _ = writeln!(
            s,
            "| {k} N/m | Baxter (thesis) | {ex:.1} | {:.1} | {} | {:.1} | {} | {:.1} | {} | {} |",
            hw.left, e[0], hw.right, e[1], hw.linkage, e[2], e[3]
        );
        s.push_str(&calc_k_row(sysid, k, "simulation"));
        if let Some(ideal) = runs.ideal {
            s.push_str(&calc_k_row(ideal, k, "simulation, links only"));
        }
    }
    let worst_arm = sysid
        .trials
        .iter()
        .filter(|t| t.config != "linkage")
        .filter_map(|t| t.k_fit.map(|f| pct(f, t.k_expected)))
        .fold(0.0, f64::max);
    let worst_link = sysid
        .composition
        .iter()
        .filter_map(|c| c.k_error_vs_measured_sum)
        .fold(0.0, f64::max);
    let hyst = sysid
        .details
        .iter()
        .filter_map(|d| d.hysteresis_mm)
        .fold(0.0, f64::max);
    let _ = writeln!(
        s,
        "\nAgreement: in simulation every arm's stiffness is within {worst_arm:.2}% of the Eqn 4.2 \
         prediction and the linkage within {worst_link:.2}% of the sum of the two arms, as on the \
         hardware (within 2% and 3%). The simulated loops close with at most {hyst:.2} mm between \
         loading and release, which is the viscous lag b·v/k at 4 mm/s; the hysteresis the thesis \
         saw on the left arm came from Coulomb friction, which the simulator does not model, so \
         it cannot appear here.\n"
    );
    for k in thesis::STIFFNESS_SETTINGS {
        let _ = writeln!(s, "![static {k}](reproduction/sysid/static_{k}.svg)");
    }
}

/// Table 4.4, damping, with why it does not compose and the step plots at 1 cm.
fn push_damping_table(s: &mut String, runs: &Runs) {
    let (sysid, small) = (runs.sysid, runs.small_step);
    let _ = writeln!(s, "\n## Damping (Table 4.4)\n");
    let _ = writeln!(
        s,
        "| Kx | source | expected b_x | left | err | right | err | linkage | err vs 2b_x | err vs left+right |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    for (i, &k) in thesis::STIFFNESS_SETTINGS.iter().enumerate() {
        let hw = &thesis::TABLE_4_4[i];
        let ex = thesis::TABLE_4_4_EXPECTED;
        let e = hardware_errors(hw);
        let _ = writeln!(
            s,
            "| {k} N/m | Baxter (thesis) | {ex:.1} | {:.1} | {} | {:.1} | {} | {:.1} | {} | {} |",
            hw.left, e[0], hw.right, e[1], hw.linkage, e[2], e[3]
        );
        s.push_str(&calc_b_row(sysid, k, "simulation"));
        if let Some(ideal) = runs.ideal {
            s.push_str(&calc_b_row(ideal, k, "simulation, links only"));
        }
        s.push_str(&calc_linear_row(sysid, k, 1, |p| p.b, 1, 0.0));
    }

    let arms_more_b = sysid
        .trials
        .iter()
        .filter(|t| t.config != "linkage")
        .all(|t| t.b_fit.is_some_and(|b| b > t.b_expected));
    let (bmin, bmax) = calc_range(sysid.composition.iter().map(|c| c.b_error_vs_measured_sum));
    let _ = writeln!(
        s,
        "\nDifference: the simulated single arms read {} damping than Eqn 4.4 predicts, and the \
         bolted linkage reads {bmin:.1}–{bmax:.1}% less than the sum of the two arms, where the \
         hardware composed within 7% at 500 and 400 N/m.\n",
        if arms_more_b {
            "more"
        } else {
            "not uniformly more"
        },
    );
    let _ = writeln!(s, "{}", calc_damping_explanation(sysid, small));
    if let Some(ideal) = runs.ideal {
        let _ = writeln!(s, "{}", calc_links_only_note(ideal));
        let _ = writeln!(
            s,
            "![step {k} links only](reproduction/sysid_links_only/step_{k}.svg)\n",
            k = thesis::STIFFNESS_SETTINGS[0]
        );
    }
    let _ = writeln!(
        s,
        "![step 1 cm](reproduction/sysid_1cm/step_{}.svg)\n",
        thesis::STIFFNESS_SETTINGS[0]
    );
}

/// Table 4.5, inertia, with which way the fits miss and the step plots.
fn push_inertia_table(s: &mut String, runs: &Runs) {
    let sysid = runs.sysid;
    let _ = writeln!(s, "## Inertia (Table 4.5)\n");
    let _ = writeln!(
        s,
        "| Kx | source | m_x,URDF | m_x | left | err | right | err | linkage | err vs 2m_x+m_l | err vs left+right+m_l |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let ml = thesis::LINKAGE_MASS;
    for (i, &k) in thesis::STIFFNESS_SETTINGS.iter().enumerate() {
        let hw = &thesis::TABLE_4_5[i];
        let ex = thesis::TABLE_4_5_EXPECTED;
        let e = hardware_errors(hw);
        let _ = writeln!(
            s,
            "| {k} N/m | Baxter (thesis) | {:.2} | {ex:.2} | {:.2} | {} | {:.2} | {} | {:.1} | {} | {} |",
            thesis::TABLE_4_5_EXPECTED_URDF,
            hw.left,
            e[0],
            hw.right,
            e[1],
            hw.linkage,
            e[2],
            e[3]
        );
        s.push_str(&calc_m_row(sysid, k, "simulation"));
        if let Some(ideal) = runs.ideal {
            s.push_str(&calc_m_row(ideal, k, "simulation, links only"));
        }
        s.push_str(&calc_linear_row(sysid, k, 2, |p| p.m, 2, ml));
    }
    // Which way the fits miss, read from the numbers rather than assumed.
    let arms_m: Vec<&TrialResult> = sysid
        .trials
        .iter()
        .filter(|t| t.config != "linkage" && t.m_fit.is_some())
        .collect();
    let arms_below = arms_m.iter().all(|t| t.m_fit.unwrap_or(0.0) < t.m_expected);
    let arms_near_total = arms_m.iter().all(|t| {
        let m = t.m_fit.unwrap_or(0.0);
        (m - t.m_expected).abs() < (m - t.m_expected_urdf_only).abs()
    });
    let link_above = sysid
        .trials
        .iter()
        .filter(|t| t.config == "linkage")
        .all(|t| t.m_fit.is_some_and(|m| m > t.m_expected));
    let _ = writeln!(
        s,
        "\nThe simulated arm carries the reflected motor inertias as armature; its fitted mass lies \
         {} m_x of Eqn 4.7 than the URDF-only m_x of Eqn 4.5, while the hardware's fits fell between \
         the two, nearer the URDF value. The single-arm fits {} m_x and the linkage fits {} \
         2m_x + m_l: the 1-DOF fit of a coupled response that distorts the damping distorts the \
         inertia too, so in simulation the fitted inertia does not compose either.{}\n",
        if arms_near_total {
            "nearer"
        } else {
            "further from"
        },
        if arms_below {
            "sit below"
        } else {
            "do not all sit below"
        },
        if link_above {
            "sit above"
        } else {
            "do not all sit above"
        },
        runs.ideal.map_or(String::new(), |ideal| {
            let (lo, hi) = calc_range(ideal.composition.iter().map(|c| c.m_error_vs_measured_sum));
            let (hlo, hhi) = calc_range(thesis::TABLE_4_5.iter().map(|r| r.errors[3]));
            format!(
                " On the links alone the linkage's fitted inertia is {lo:.1}–{hi:.1}% from the \
                 arms' sum plus m_l, where the hardware's was {hlo:.1}–{hhi:.1}%: unlike damping, \
                 the 1-DOF inertia of a coupled arm does not compose even without joint losses, \
                 which agrees with the thesis's own reading that the off-diagonal terms of M_x \
                 and the y motion of the single arms distort it."
            )
        }),
    );
    for k in thesis::STIFFNESS_SETTINGS {
        let _ = writeln!(s, "![step {k}](reproduction/sysid/step_{k}.svg)");
    }
}

/// The singularity task (Ch. 5.1): one row per leg and what the legs did.
fn push_singularity(s: &mut String, sing: &SingularityResult) {
    let _ = writeln!(
        s,
        "\n## Manipulation into a singularity (Ch. 5.1)\n\n`tasks/singularity.imp`: from the \
         Table 4.1 pose x0 moves along +x at 0.02 m/s to 17 cm past the workspace edge, pauses 5 s \
         and comes back: with the left arm alone under the system-identification gains \
         (4.11–4.16), with the left arm alone under the joint impedance the thesis uses for \
         free-space motion in Ch. 5.2 (Kq (5.3), Bq (5.4)), and with the hands bolted by the \
         linkage under the first leg's gains (between legs the arms are brought back to Table 4.2 \
         on stiff joint springs). Joint error is the largest |q_end − q_start| over an arm's \
         joints across the leg.\n"
    );
    let _ = writeln!(
        s,
        "| leg | max x left / right [m] | x0 at turn [m] | peak cond(J) left / right | joint error left / right [rad] |\n|---|---|---|---|---|"
    );
    for leg in [&sing.single, &sing.single_free, &sing.chain] {
        let _ = writeln!(
            s,
            "| {} | {:.3} / {:.3} | {:.3} | {:.0} / {:.0} | {:.4} / {:.4} |",
            leg.name,
            leg.max_x[0],
            leg.max_x[1],
            leg.max_x0[0],
            leg.peak_cond[0],
            leg.peak_cond[1],
            leg.joint_error[0],
            leg.joint_error[1]
        );
    }
    let back = |leg: &super::singularity::LegResult| leg.joint_error.iter().all(|e| *e < 0.01);
    let worst = |leg: &super::singularity::LegResult| leg.joint_error[0].max(leg.joint_error[1]);
    let _ = writeln!(
        s,
        "\nThe hardware's condition number rose from about 8.3 to 278 (left) and 152 (right) in the \
         closed chain; the simulated arms, with no actuator compliance, straighten further and \
         peak at {:.0} and {:.0}. {} {} {} The run had {} torque-saturation events{}.\n",
        sing.chain.peak_cond[0],
        sing.chain.peak_cond[1],
        if back(&sing.chain) {
            format!(
                "In the closed chain the joints come back to where they started (largest error {:.4} rad), as on the hardware.",
                worst(&sing.chain)
            )
        } else {
            format!(
                "In the closed chain the joints did not come back to where they started (largest error {:.4} rad).",
                worst(&sing.chain)
            )
        },
        if back(&sing.single) {
            format!(
                "The single arm under (4.14) also returns (error {:.4} rad).",
                sing.single.joint_error[0]
            )
        } else {
            format!(
                "The single arm under (4.14) does not: it comes back deterministically, the same \
                 way on every run, but {:.2} rad from q0. Near the straightened pose the joint \
                 springs decide which way the arm folds when x0 turns back; (4.14) gives E1 only \
                 0.005 N·m/rad, and the elbow folds backwards onto its −0.05 rad limit and the \
                 wrist onto W1's, with the hand short of x0.",
                sing.single.joint_error[0]
            )
        },
        if back(&sing.single_free) {
            format!(
                "Under the free-space joint impedance (5.3–5.4), which gives E1 0.7 N·m/rad, the \
                 same single arm returns to q0 (error {:.4} rad) and its condition number peaks \
                 at {:.0}, nearer the hardware's: in simulation the thesis's claim that the \
                 joint-space impedance brings the joints back holds with (5.3)'s joint stiffness \
                 and not with (4.14)'s.",
                sing.single_free.joint_error[0], sing.single_free.peak_cond[0]
            )
        } else {
            format!(
                "Under the free-space joint impedance (5.3–5.4) the single arm does not return \
                 either (error {:.4} rad).",
                sing.single_free.joint_error[0]
            )
        },
        sing.saturation_events,
        if sing.safe_stop {
            " and ended in a safe stop"
        } else {
            ""
        }
    );
    for f in ["left_x.svg", "right_x.svg", "condition.svg"] {
        let _ = writeln!(s, "![{f}](reproduction/singularity/{f})");
    }
}

/// Links to the Ch. 6 nullspace figures found in `out/nullspace`.
fn push_nullspace_figures(s: &mut String, out: &Path) {
    let _ = writeln!(
        s,
        "\n## Nullspace figures (Ch. 6)\n\nFrom `cargo run --release --example nullspace_4link` and \
         `nullspace_3link` (written to `reproduction/nullspace/`).\n"
    );
    let mut figs: Vec<String> = std::fs::read_dir(out.join("nullspace"))
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().to_string())
                .filter(|n| n.ends_with(".svg"))
                .collect()
        })
        .unwrap_or_default();
    figs.sort();
    if figs.is_empty() {
        let _ = writeln!(
            s,
            "(No nullspace figures were found: run `bash scripts/reproduce.sh`.)"
        );
    }
    for f in figs {
        let _ = writeln!(s, "![{f}](reproduction/nullspace/{f})");
    }
}

#[cfg(test)]
mod tests {
    use super::super::singularity::LegResult;
    use super::*;

    fn read_report(dir: &Path, name: &str) -> SysidReport {
        let path = dir.join(name).join("sysid.json");
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"))
    }

    /// A leg as its row of the committed singularity table prints it
    /// (`| name | x / x | x0 | cond / cond | err / err |`).
    fn leg(md: &str, name: &str) -> LegResult {
        let row = md
            .lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("no row `{name}`"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let pair = |c: &str| -> [f64; 2] {
            let v: Vec<f64> = c.split(" / ").map(|x| x.parse().expect(x)).collect();
            [v[0], v[1]]
        };
        let x0: f64 = cells[3].parse().expect("x0");
        LegResult {
            name: name.into(),
            max_x: pair(cells[2]),
            max_x0: [x0, x0],
            peak_cond: pair(cells[4]),
            joint_error: pair(cells[5]),
        }
    }

    /// The committed `docs/reproduction.md` comes back byte for byte from the committed
    /// `sysid.json` files and the numbers its singularity table prints (the singularity run keeps
    /// no JSON of its own; the run it documents had no saturation events and no safe stop),
    /// without running the slow simulations.
    #[test]
    fn issue_11_markdown_regenerates_the_committed_reproduction() {
        let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs");
        let out = docs.join("reproduction");
        let sysid = read_report(&out, "sysid");
        let small = read_report(&out, "sysid_1cm");
        let ideal = read_report(&out, "sysid_links_only");
        let want = std::fs::read_to_string(docs.join("reproduction.md")).expect("reproduction.md");
        let singularity = SingularityResult {
            single: leg(&want, "single arm, Kq (4.14)"),
            single_free: leg(&want, "single arm, Kq (5.3)"),
            chain: leg(&want, "closed chain"),
            saturation_events: 0,
            safe_stop: false,
            final_q: Vec::new(),
        };
        let runs = Runs {
            sysid: &sysid,
            small_step: Some(&small),
            ideal: Some(&ideal),
            singularity: &singularity,
        };
        let got = calc_markdown(&runs, &out);
        if got != want {
            let line = got
                .lines()
                .zip(want.lines())
                .position(|(a, b)| a != b)
                .unwrap_or(0);
            panic!(
                "first difference at line {}:\n got: {:?}\nwant: {:?}",
                line + 1,
                got.lines().nth(line),
                want.lines().nth(line)
            );
        }
    }
}
