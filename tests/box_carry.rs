//! `tasks/baxter_box_carry.imp` in the simulator: Baxter's hands close in on a 2 kg box in a
//! parallel block (each on its own timing), squeeze it with the spring between them, lift it off
//! the bench, carry it 15 cm sideways and set it down. The box never touches the bench while
//! carried (it did not slip out), the wrist sensors show the squeeze, and at the end the box
//! rests on the bench again with its weight. With a low threshold, the task-wide overload guard
//! fails the task.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;
#[path = "support/sim_task.rs"]
mod sim_task;

use imp::runtime::run::{RunOptions, run};
use sim_task::{load_script, load_script_with, sim_backend};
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
    // The approach: each branch's phase on its own timing, the squeeze after the slower one.
    let span = |name: &str| {
        s.phases
            .iter()
            .find(|p| p.name == name)
            .unwrap_or_else(|| panic!("no phase {name}: {:?}", s.phases))
    };
    let (al, ar, sq) = (span("approach_l"), span("approach_r"), span("squeeze"));
    assert_eq!(al.branch.as_deref(), Some("left_hand"));
    assert_eq!(ar.branch.as_deref(), Some("right_hand"));
    assert_eq!(sq.branch, None);
    for (p, end) in [(al, 2.2), (ar, 3.0)] {
        assert!((p.start_s - 1.0).abs() < 1e-6, "{p:?}");
        assert!((p.end_s - end).abs() < 2e-3, "{p:?}");
        assert_eq!(p.ended_by, Some("duration"), "{p:?}");
    }
    assert!((sq.start_s - 3.0).abs() < 2e-3, "{sq:?}");
    // The trace: a phase column per branch; the left branch is over while the right one runs.
    let (il, ir) = (col("phase.left_hand"), col("phase.right_hand"));
    let at = |t: f64| {
        rows.iter()
            .find(|r| r[0].parse::<f64>().unwrap() >= t)
            .unwrap()
    };
    assert_eq!(
        [at(1.5)[ip], at(1.5)[il], at(1.5)[ir]],
        ["parallel", "approach_l", "approach_r"]
    );
    assert_eq!(
        [at(2.5)[ip], at(2.5)[il], at(2.5)[ir]],
        ["parallel", "", "approach_r"]
    );
    assert_eq!([at(3.5)[ip], at(3.5)[il], at(3.5)[ir]], ["squeeze", "", ""]);
    // Each hand went 1 cm in on its own timing: the left one is there at 2.2 s, the right one
    // (1.8 s long) is still on its way.
    let iry = col("right.y");
    let y = |r: &Vec<&str>, i: usize| -> f64 { r[i].parse().unwrap() };
    let (l0, r0) = (y(at(1.0), iy), y(at(1.0), iry));
    let (dl, dr) = (y(at(2.2), iy) - l0, y(at(2.2), iry) - r0);
    assert!((dl + 0.01).abs() < 3e-3, "left hand at 2.2 s: {dl:.4} m");
    assert!(dr > 0.002 && dr < 0.008, "right hand at 2.2 s: {dr:.4} m");
    let dr = y(at(2.95), iry) - r0;
    assert!((dr - 0.01).abs() < 3e-3, "right hand at 2.95 s: {dr:.4} m");
    assert_eq!(s.outcome.as_ref().map(|o| o.status), Some("succeeded"));
    let last: f64 = rows.last().unwrap()[ib].parse().unwrap();
    assert!(
        (last - WEIGHT).abs() < 0.1 * WEIGHT,
        "at the end the box rests with {last:.2} N"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_27_the_overload_guard_fails_the_box_carry() {
    // The squeeze holds the box with about 38 N on each hand: an overload threshold of 30 N is
    // crossed while the squeeze stiffens, and the task-wide guard ends it there.
    let loaded = load_script_with(
        Path::new("tasks/baxter_box_carry.imp"),
        &[("overload", "30 N")],
    );
    let mut backend = sim_backend(&loaded, 0);
    let opts = RunOptions {
        max_time: Some(8.0),
        ..RunOptions::default()
    };
    let s = run(&loaded.schedule, &loaded.model, &mut backend, &opts).expect("run");
    let outcome = s.outcome.as_ref().expect("an outcome");
    assert_eq!(outcome.status, "failed");
    assert_eq!(outcome.message.as_deref(), Some("overload"));
    let last = s.phases.last().unwrap();
    assert_eq!(last.name, "squeeze", "{:?}", s.phases);
    assert_eq!(last.ended_by, Some("reaction"));
    let text = std::fs::read_to_string("tasks/baxter_box_carry.imp").unwrap();
    let line = text
        .lines()
        .position(|l| l.contains("fail \"overload\""))
        .unwrap()
        + 1;
    assert_eq!(last.reaction_line, Some(line));
    assert!(last.end_s > 3.0 && last.end_s < 5.0, "{last:?}");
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
