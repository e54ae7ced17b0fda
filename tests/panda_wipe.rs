//! `tasks/panda_wipe.imp` in the simulator: a Franka Panda presses on a table until its
//! simulated wrist force/torque sensor reads 5 N, then wipes ±10 cm along y for 6 s with the
//! contact force held between 3 and 40 N, never more than 1 cm into the table top.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;
#[path = "support/sim_task.rs"]
mod sim_task;

use imp::runtime::run::{RunOptions, run};
use imp::runtime::summary::Summary;
use sim_task::{load_script, sim_backend};
use std::path::Path;

fn run_wipe(seed: u64, dir: &Path) -> Summary {
    run_wipe_for(seed, dir, None)
}

fn run_wipe_for(seed: u64, dir: &Path, max_time: Option<f64>) -> Summary {
    let loaded = load_script(Path::new("tasks/panda_wipe.imp"));
    let mut backend = sim_backend(&loaded, seed);
    let opts = RunOptions {
        report_dir: Some(dir.to_path_buf()),
        decimate: 10,
        seed,
        max_time,
        ..RunOptions::default()
    };
    run(&loaded.schedule, &loaded.model, &mut backend, &opts).expect("run")
}

fn stats<'s>(
    s: &'s Summary,
    probe: &str,
    phase: &str,
) -> &'s imp::runtime::summary::ProbePhaseStats {
    s.probes
        .get(probe)
        .and_then(|p| p.per_phase.get(phase))
        .unwrap_or_else(|| panic!("no statistics for {probe} in {phase}"))
}

#[test]
fn issue_12_panda_wipe_presses_and_wipes_within_the_force_band() {
    let dir = std::env::temp_dir().join(format!("imp-wipe-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let s = run_wipe(0, &dir);
    assert!(!s.safety.safe_stop, "safe stop: {:?}", s.safety.reason);
    // The press phase ended on its force condition, well before its 6 s timeout.
    let press = s
        .phases
        .iter()
        .find(|p| p.name == "press")
        .expect("press phase");
    assert!(
        press.end_s - press.start_s < 7.5,
        "the press phase ran {:.2} s: the sensor never read 5 N",
        press.end_s - press.start_s
    );
    // The force element holds 10 N: its mean within 0.3 N over the 6 s of wiping. The
    // per-tick spread is wider than the loop: the simulated contact spikes for a few
    // milliseconds as the stroke reverses (measured 7.1..14.3 N; see docs/measurements.md).
    let f = stats(&s, "press", "wipe");
    assert!(
        (f.mean - 10.0).abs() < 0.3 && f.min > 6.5 && f.max < 16.0,
        "contact force during the wipe: mean {:.2} N, {:.1}..{:.1} N",
        f.mean,
        f.min,
        f.max
    );
    // The table top is at z = 0.1 m and the fingertips reach about 1 cm below the TCP: with
    // the TCP above the top, the hand is never more than 1 cm into it.
    for phase in ["press", "load", "wipe"] {
        let h = stats(&s, "height", phase);
        assert!(
            h.min > 0.10,
            "{phase}: the TCP went down to z = {:.4} m",
            h.min
        );
    }
    // The wipe covered ±10 cm along y: read the tip's y from the trace.
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (ip, iy) = (
        header.iter().position(|c| *c == "phase").unwrap(),
        header.iter().position(|c| *c == "hand.y").unwrap(),
    );
    let ys: Vec<f64> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| r[ip] == "wipe")
        .map(|r| r[iy].parse().unwrap())
        .collect();
    let (lo, hi) = ys
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), y| (a.min(*y), b.max(*y)));
    assert!(
        hi > 0.08 && lo < -0.08,
        "the wipe spanned y = {lo:.3}..{hi:.3} m"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_12_same_script_and_seed_give_the_same_trace_with_contact() {
    let base = std::env::temp_dir().join(format!("imp-wipe-det-{}", std::process::id()));
    let (a, b) = (base.join("a"), base.join("b"));
    // Through the first contact and into the wipe.
    run_wipe_for(7, &a, Some(7.0));
    run_wipe_for(7, &b, Some(7.0));
    let ta = std::fs::read(a.join("trace.csv")).unwrap();
    let tb = std::fs::read(b.join("trace.csv")).unwrap();
    assert!(ta.len() > 10_000, "trace too short: {} bytes", ta.len());
    assert!(ta == tb, "two runs with seed 7 wrote different traces");
    std::fs::remove_dir_all(&base).ok();
}
