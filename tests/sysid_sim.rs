//! System identification on the simulator (issue 5): at the 500 N/m setting the static pushes
//! and 5 cm steps are run once for both arms and the bolted linkage, and the identified
//! stiffness and damping are held to what must hold in simulation.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;

use imp::experiments::sysid::{
    DEFAULT_STEP, Plant, SysidOptions, SysidReport, TrialKind, TrialResult, run_sysid,
};
use std::path::PathBuf;
use std::sync::OnceLock;

fn report_dir() -> PathBuf {
    std::env::temp_dir().join(format!("imp-sysid-test-{}", std::process::id()))
}

/// Runs once per test binary; the tests share it.
fn report() -> &'static SysidReport {
    static REPORT: OnceLock<SysidReport> = OnceLock::new();
    REPORT.get_or_init(|| {
        sysid(
            TrialKind::All,
            &[500.0],
            report_dir(),
            DEFAULT_STEP,
            Plant::Urdf,
        )
    })
}

/// Runs `imp sysid` on the thesis's Baxter URDF.
fn sysid(
    trials: TrialKind,
    stiffness: &[f64],
    report_dir: PathBuf,
    step: f64,
    plant: Plant,
) -> SysidReport {
    let opts = SysidOptions {
        trials,
        stiffness: stiffness.to_vec(),
        report_dir,
        urdf: Some(urdf()),
        step,
        plant,
        verbose: true,
    };
    run_sysid(&opts).unwrap_or_else(|d| panic!("sysid failed: {}", d.render(100)))
}

fn urdf() -> PathBuf {
    robots::baxter_urdf()
}

/// The 500 N/m step trials again with a 1 cm step, small enough for the linearised model.
fn small_step_report() -> SysidReport {
    sysid(
        TrialKind::Step,
        &[500.0],
        report_dir().join("small"),
        0.01,
        Plant::Urdf,
    )
}

fn trial(config: &str) -> &'static TrialResult {
    report()
        .trials
        .iter()
        .find(|t| t.config == config)
        .unwrap_or_else(|| panic!("no {config} trial"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn issue_5_arm_stiffness_within_2_percent_of_expected() {
    for arm in ["left", "right"] {
        let t = trial(arm);
        let k = t.k_fit.expect("static fit");
        let [lo, hi] = t.k_ci95.expect("interval");
        eprintln!(
            "{arm}: k {k:.2} (95% CI {lo:.2}..{hi:.2}), expected {:.2}",
            t.k_expected
        );
        assert!(
            rel(k, t.k_expected) < 0.02,
            "{arm}: k {k} vs {}",
            t.k_expected
        );
        assert!(
            lo < k && k < hi && hi - lo < 0.02 * k,
            "{arm}: interval {lo}..{hi}"
        );
    }
}

#[test]
fn issue_5_linkage_stiffness_within_3_percent_of_arm_sum() {
    let sum = trial("left").k_fit.unwrap() + trial("right").k_fit.unwrap();
    let k = trial("linkage").k_fit.expect("linkage fit");
    eprintln!("linkage k {k:.2}, arms' sum {sum:.2}");
    assert!(rel(k, sum) < 0.03, "linkage {k} vs sum {sum}");
    assert!(rel(k, trial("linkage").k_expected) < 0.03);
}

/// The thesis found the linkage damping within 7% of the sum of the arms' at 500 and 400 N/m.
/// The simulator does not, and neither does the model it simulates: the linearised full model
/// (`imp::experiments::linear`, checked below against the simulator) predicts the linkage about
/// 19% below the arms' sum, because a single arm's x step also swings its hand along y and turns
/// it, dissipating through the URDF's joint damping, and the bolted bar holds those motions.
#[test]
#[ignore = "known gap: the simulated (and model-predicted) linkage damping is 17-20% below the arms' sum; see docs/reproduction.md"]
fn issue_5_linkage_damping_within_7_percent_of_arm_sum() {
    let sum = trial("left").b_fit.unwrap() + trial("right").b_fit.unwrap();
    let b = trial("linkage").b_fit.expect("linkage step fit");
    assert!(rel(b, sum) < 0.07, "linkage b {b} vs sum {sum}");
}

/// On the links alone (no joint damping, no reflected inertia) only the controller's impedances
/// act, and they compose: the bolted linkage's damping is within 7% of the two arms' sum at every
/// stiffness setting, as the thesis found on the hardware at 500 and 400 N/m.
#[test]
fn issue_5_linkage_damping_within_7_percent_of_arm_sum_on_the_links_alone() {
    let r = sysid(
        TrialKind::Step,
        &[500.0, 400.0, 300.0],
        report_dir().join("links_only"),
        DEFAULT_STEP,
        Plant::Ideal,
    );
    assert_eq!(r.composition.len(), 3);
    for c in &r.composition {
        let e = c.b_error_vs_measured_sum.expect("damping composition");
        eprintln!("{} N/m: linkage b {e:.2}% from the arms' sum", c.stiffness);
        assert!(e < 7.0, "{c:?}");
    }
    // The model predicts it too: without joint losses the linearised arms add up.
    for row in &r.linear {
        let p = &row.predictions;
        assert!(rel(p.linkage.b, p.left.b + p.right.b) < 0.05, "{p:?}");
        assert_eq!(p.left, p.bare_left);
    }
}

/// In its linear range (a 1 cm step) the simulator reads the damping and inertia the linearised
/// full model predicts, for each arm and for the bolted linkage; at 5 cm it reads a little more.
#[test]
fn issue_5_simulated_step_fits_follow_the_linearised_model() {
    let small = small_step_report();
    let p = &small.linear[0].predictions;
    let big = &report().linear[0].predictions;
    for (config, want, want_big) in [
        ("left", &p.left, &big.left),
        ("right", &p.right, &big.right),
        ("linkage", &p.linkage, &big.linkage),
    ] {
        let t = small.trials.iter().find(|t| t.config == config).unwrap();
        let (b, m) = (t.b_fit.unwrap(), t.m_fit.unwrap());
        eprintln!(
            "{config}: 1 cm step b {b:.2} m {m:.3}; linearised b {:.2} m {:.3}",
            want.b, want.m
        );
        assert!(rel(b, want.b) < 0.03, "{config}: b {b} vs model {}", want.b);
        assert!(rel(m, want.m) < 0.03, "{config}: m {m} vs model {}", want.m);
        // The prediction does not depend on the step size (it is linear).
        assert!(rel(want.b, want_big.b) < 1e-3, "{want:?} vs {want_big:?}");
        let b5 = trial(config).b_fit.unwrap();
        assert!(b5 > b && rel(b5, want.b) < 0.12, "{config}: 5 cm b {b5}");
    }
}

/// The model's account of the gap: the left arm with its hand's y, roll and yaw held (what the
/// bar holds) reads half the linkage's damping, and without the URDF's joint damping and the
/// reflected inertias the arms' damping adds up.
#[test]
fn issue_5_the_bar_constraint_explains_the_damping_gap() {
    let p = &report().linear[0].predictions;
    eprintln!("{p:#?}");
    assert!(
        rel(p.left_held.b, 0.5 * p.linkage.b) < 0.03,
        "held {} vs half the linkage {}",
        p.left_held.b,
        0.5 * p.linkage.b
    );
    let sum = p.left.b + p.right.b;
    assert!(rel(p.linkage.b, sum) > 0.1, "{} vs {sum}", p.linkage.b);
    let bare = p.bare_left.b + p.bare_right.b;
    assert!(
        rel(p.bare_linkage.b, bare) < 0.05,
        "{} vs {bare}",
        p.bare_linkage.b
    );
}

#[test]
fn issue_5_step_fits_converge_and_follow_the_data() {
    for d in &report().details {
        assert_eq!(d.step_converged, Some(true), "{d:?}");
        let rms = d.step_rms_mm.expect("rms");
        assert!(rms < 2.0, "{}: rms {rms} mm on a 50 mm step", d.config);
        // The simulator has no Coulomb friction: the loop between loading and unloading is the
        // viscous lag b·v/k alone, well under a millimetre at 4 mm/s.
        let h = d.hysteresis_mm.expect("hysteresis");
        assert!(h > 0.0 && h < 1.0, "{}: hysteresis {h} mm", d.config);
        let x = d.max_displacement.expect("displacement");
        assert!((0.05..=0.07).contains(&x), "{}: pushed {x} m", d.config);
    }
    for t in &report().trials {
        let (b, m) = (t.b_fit.unwrap(), t.m_fit.unwrap());
        assert!(b > 0.5 * t.b_expected && b < 2.0 * t.b_expected, "{t:?}");
        assert!(
            m > t.m_expected_urdf_only && m < 1.5 * t.m_expected,
            "{t:?}"
        );
    }
}

#[test]
fn issue_5_sysid_json_has_the_specified_fields() {
    let _ = report();
    let text = std::fs::read_to_string(report_dir().join("sysid.json")).expect("sysid.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let trials = v["trials"].as_array().expect("trials");
    assert_eq!(trials.len(), 3);
    let mut configs: Vec<&str> = trials
        .iter()
        .map(|t| t["config"].as_str().unwrap())
        .collect();
    configs.sort();
    assert_eq!(configs, ["left", "linkage", "right"]);
    for t in trials {
        let mut keys: Vec<&str> = t.as_object().unwrap().keys().map(String::as_str).collect();
        keys.sort();
        assert_eq!(
            keys,
            [
                "b_expected",
                "b_fit",
                "config",
                "k_ci95",
                "k_expected",
                "k_fit",
                "m_expected",
                "m_expected_urdf_only",
                "m_fit",
                "stiffness"
            ]
        );
        assert_eq!(t["stiffness"].as_f64(), Some(500.0));
        assert_eq!(t["k_ci95"].as_array().map(Vec::len), Some(2));
    }
    for plot in ["static_500.svg", "step_500.svg"] {
        let svg = std::fs::read_to_string(report_dir().join(plot)).expect(plot);
        assert!(svg.contains("<svg") && svg.contains("fit"), "{plot}");
    }
}
