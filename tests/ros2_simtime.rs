//! Simulation time end to end: the MuJoCo Panda publishes `/clock` and runs the same step task
//! at 1× and at 0.25× real time; `imp run --use-sim-time` (and the bridge block's `clock sim`)
//! must end the phases at the same simulation times and move the tool along the same path.
#![cfg(all(feature = "sim", feature = "ros2"))]

#[path = "support/robots.rs"]
mod robots;

mod ros2_support;

#[path = "support/mujoco_panda.rs"]
mod mujoco_panda;

use mujoco_panda::*;
use ros2_support::{reexec_in_netns, stderr_of, wait_bounded};
use std::time::Duration;

/// One run at real-time factor `rtf`: the summary, the bridge stats and the robot's stats.
fn run_at(
    rtf: &str,
    domain: u16,
    name: &str,
    block: bool,
) -> (serde_json::Value, serde_json::Value, serde_json::Value) {
    let py = python();
    let dir = tmp(name);
    let robot = start_robot(&py, domain, &dir, &["--publish-clock", "--rtf", rtf]);
    let report = dir.join("report");
    let (extra, flags): (&str, &[&str]) = if block {
        ("    bridge ros2 {\n        clock sim\n    }", &[])
    } else {
        ("", &["--use-sim-time"])
    };
    let mut args = vec!["--watchdog-ms", "150", "--max-state-age-ms", "150"];
    args.extend_from_slice(flags);
    let out = wait_bounded(
        start_run(&step_script(&dir, extra), domain, &report, &args),
        Duration::from_secs(90),
        "imp run",
    );
    let stderr = stderr_of(&out);
    let served = stop_robot(robot, &dir);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let summary = read_json(&report.join("summary.json"));
    let bridge = read_json(&report.join("bridge.json"));
    std::fs::remove_dir_all(&dir).ok();
    (summary, bridge, served)
}

fn phase_ends(summary: &serde_json::Value) -> Vec<f64> {
    summary["phases"]
        .as_array()
        .expect("phases")
        .iter()
        .map(|p| p["end_s"].as_f64().expect("end"))
        .collect()
}

#[test]
fn issue_26_sim_time_runs_agree_at_1x_and_a_quarter() {
    let _one = one_robot_at_a_time();
    if reexec_in_netns(
        "issue_26_sim_time_runs_agree_at_1x_and_a_quarter",
        Duration::from_secs(240),
    ) {
        return;
    }
    let (s1, b1, r1) = run_at("1", 91, "rtf1", false);
    let (s4, b4, r4) = run_at("0.25", 91, "rtf025", true);
    let (e1, e4) = (phase_ends(&s1), phase_ends(&s4));
    println!("phase ends (sim s): 1x {e1:?}, 0.25x {e4:?}");
    println!(
        "wall s: 1x {}, 0.25x {}; ticks {} / {}",
        s1["wall_time_s"], s4["wall_time_s"], s1["ticks"], s4["ticks"]
    );
    println!("bridge 1x {b1}\nbridge 0.25x {b4}");
    assert_eq!(e1.len(), 2);
    // Phases end on simulation time: within a tick (1 ms) at both speeds, at 0.3 s and 1.8 s.
    for (a, b) in e1.iter().zip(&e4) {
        assert!(
            (a - b).abs() <= 1.5e-3,
            "phase ends differ: {e1:?} vs {e4:?}"
        );
    }
    assert!((e1[1] - 1.8).abs() <= 2e-3, "{e1:?}");
    // The slow run did run at a quarter of real time (or slower): 1.8 s of simulation took at
    // least 6.5 s. (A loaded machine may not reach 1x: the peer then runs slower, steps once
    // per state all the same, and the phases still end on simulation time.)
    let w1 = s1["wall_time_s"].as_f64().expect("wall");
    let w4 = s4["wall_time_s"].as_f64().expect("wall");
    println!(
        "real-time factor reached: {:.2} and {:.2}",
        1.8 / w1,
        1.8 / w4
    );
    assert!(w4 >= 0.9 * 1.8 / 0.25, "wall times {w1} s and {w4} s");
    let (p1, p4) = (tool_path(&r1), tool_path(&r4));
    let dev = path_deviation(&p1, &p4, 1.8);
    println!("tool paths differ by at most {:.3} mm", dev * 1e3);
    // The step moved the tool (10 cm in y and z), and both runs moved it the same way.
    let last = p1.iter().rfind(|(t, _)| *t <= 1.8).expect("path").1;
    assert!((last[1] - p1[0].1[1]).abs() > 0.05, "{last:?}");
    assert!(dev < 1e-3, "the tool paths differ by {dev} m");
    assert_eq!(b4["num_watchdog_trips"], 0, "{b4}");
}
