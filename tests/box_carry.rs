//! `tasks/baxter_box_carry.imp` in the simulator: Baxter squeezes a 2 kg box between its hands
//! with the spring between them, lifts it off the bench, carries it 15 cm sideways and sets it
//! down. The box never touches the bench while carried (it did not slip out), the wrist sensors
//! show the squeeze, and at the end the box rests on the bench again with its weight.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;
#[path = "support/sim_task.rs"]
mod sim_task;

use imp::runtime::run::{RunOptions, run};
use sim_task::{load_script, sim_backend};
use std::path::Path;

const WEIGHT: f64 = 2.0 * 9.81;

#[test]
fn issue_12_baxter_carries_a_2_kg_box_between_its_hands() {
    let loaded = load_script(Path::new("tasks/baxter_box_carry.imp"));
    let mut backend = sim_backend(&loaded, 0);
    let dir = std::env::temp_dir().join(format!("imp-box-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = RunOptions {
        report_dir: Some(dir.clone()),
        decimate: 10,
        ..RunOptions::default()
    };
    let s = run(&loaded.schedule, &loaded.model, &mut backend, &opts).expect("run");
    assert!(!s.safety.safe_stop, "{:?}", s.safety.reason);
    let stat = |probe: &str, phase: &str| {
        s.probes[probe]
            .per_phase
            .get(phase)
            .cloned()
            .unwrap_or_else(|| panic!("no {probe} in {phase}"))
    };
    // Before the lift the box rests on the bench with its weight.
    let rest = stat("on_bench", "settle");
    assert!(
        (rest.mean - WEIGHT).abs() < 0.05 * WEIGHT,
        "at rest {:.2} N",
        rest.mean
    );
    // Carried: not a single contact with the bench, squeezed from both sides.
    let carried = stat("on_bench", "carry");
    assert!(
        carried.max <= 0.0,
        "the box touched the bench while carried: {:.1} N",
        carried.max
    );
    let (l, r) = (stat("squeeze_l", "carry"), stat("squeeze_r", "carry"));
    assert!(
        l.min > 20.0 && r.max < -20.0,
        "squeeze {:.1}..{:.1} N, {:.1}..{:.1} N",
        l.min,
        l.max,
        r.min,
        r.max
    );
    // The hands went 15 cm to the left, and the box came down with them.
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|c| *c == n).unwrap();
    let (ip, iy, ib) = (col("phase"), col("left.y"), col("probe.on_bench"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let y_at = |phase: &str| -> f64 {
        rows.iter()
            .rfind(|r| r[ip] == phase)
            .map(|r| r[iy].parse().unwrap())
            .unwrap()
    };
    let moved = y_at("set_down") - y_at("squeeze");
    assert!((moved - 0.15).abs() < 0.01, "the hands moved {moved:.3} m");
    let last: f64 = rows.last().unwrap()[ib].parse().unwrap();
    assert!(
        (last - WEIGHT).abs() < 0.1 * WEIGHT,
        "at the end the box rests with {last:.2} N"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The centimetres in a bar-misfit message ("... hands about 27.6 cm apart ..." or "... hands
/// 28.3 cm apart ...").
fn gap_cm(message: &str) -> f64 {
    let after = message.split("hands").nth(1).expect("a gap in the message");
    after
        .split_whitespace()
        .find_map(|w| w.parse::<f64>().ok())
        .expect("a number")
}

#[test]
fn issue_12_check_warns_of_a_misfit_bar_where_the_simulator_finds_it() {
    // The ui fixture: joint springs bring the hands about 27 cm apart, then a 40 cm bar bolts.
    let loaded = load_script(Path::new("tests/ui/err/bar-misfit.imp"));
    let checked = loaded
        .warnings
        .iter()
        .find(|d| d.code == "imp::bar-misfit")
        .unwrap_or_else(|| panic!("no imp::bar-misfit in {:?}", loaded.warnings));
    let mut backend = sim_backend(&loaded, 0);
    let s = run(
        &loaded.schedule,
        &loaded.model,
        &mut backend,
        &RunOptions::default(),
    )
    .expect("run");
    let simulated = s
        .warnings
        .iter()
        .find(|w| w.starts_with("imp::sim::bar-misfit"))
        .unwrap_or_else(|| panic!("no imp::sim::bar-misfit in {:?}", s.warnings));
    let (est, real) = (gap_cm(&checked.message), gap_cm(simulated));
    // The checker's estimate (the references' FK) is where the simulated hands really are.
    assert!(
        (est - real).abs() < 1.0,
        "checker {est} cm, simulator {real} cm"
    );
    assert!(
        (est - 40.0).abs() > 2.0,
        "the fixture must misfit: {est} cm"
    );
}
