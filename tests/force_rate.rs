//! `limit force_rate … on sum(ARM)` in the simulator (issue 12): a Panda's hand waits just above a
//! table and its reference steps 5 cm into it, a 40 N step in the commanded press. Without the
//! limit the table's reaction, as the wrist sensor reads it, builds up within a fraction of a
//! second; with a 20 N/s limit it grows at 20 N/s, and it still reaches the same press.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;
#[path = "support/sim_task.rs"]
mod sim_task;

use imp::runtime::run::{RunOptions, run};
use imp::runtime::summary::Summary;
use sim_task::{load_text, sim_backend};
use std::path::{Path, PathBuf};

fn run_press(limit: Option<&str>, dir: &Path) -> Summary {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/panda_force_rate.imp");
    let text = std::fs::read_to_string(&path).expect("fixture");
    let text = match limit {
        Some(l) => text.replace("# LIMIT", l),
        None => text,
    };
    let base = path.parent().map(Path::to_path_buf);
    let loaded = load_text("panda_force_rate.imp", text, base);
    let mut backend = sim_backend(&loaded, 0);
    let opts = RunOptions {
        report_dir: Some(dir.to_path_buf()),
        decimate: 1,
        ..RunOptions::default()
    };
    run(&loaded.schedule, &loaded.model, &mut backend, &opts).expect("run")
}

/// `(t, press)` from the run's trace, from the step on.
fn press_after_step(dir: &Path, step_at: f64) -> Vec<(f64, f64)> {
    let mut r = csv::Reader::from_path(dir.join("trace.csv")).expect("trace.csv");
    let header = r.headers().expect("header").clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (t, p) = (col("t"), col("probe.press"));
    r.records()
        .map(|rec| {
            let rec = rec.expect("trace row");
            (
                rec[t].parse::<f64>().unwrap(),
                rec[p].parse::<f64>().unwrap(),
            )
        })
        .filter(|(time, _)| *time >= step_at - 1e-9)
        .collect()
}

/// The time after which the press stays at `level` or above (the contact's impact spike, which
/// passes every level for a few milliseconds, does not count).
fn reaches(trace: &[(f64, f64)], level: f64) -> f64 {
    match trace.iter().rposition(|(_, p)| *p < level) {
        Some(i) if i + 1 < trace.len() => trace[i + 1].0,
        Some(_) => f64::INFINITY,
        None => trace.first().map_or(f64::INFINITY, |x| x.0),
    }
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("imp-force-rate-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn issue_12_force_rate_limit_ramps_the_press_and_still_reaches_it() {
    let (free_dir, lim_dir) = (temp_dir("free"), temp_dir("limited"));
    let free = run_press(None, &free_dir);
    let limited = run_press(Some("limit force_rate 20 N/s on sum(hand)"), &lim_dir);
    for s in [&free, &limited] {
        assert!(!s.safety.safe_stop, "safe stop: {:?}", s.safety.reason);
    }
    let step_at = free
        .phases
        .iter()
        .find(|p| p.name == "step")
        .expect("step phase")
        .start_s;
    let (free_t, lim_t) = (
        press_after_step(&free_dir, step_at),
        press_after_step(&lim_dir, step_at),
    );
    // Without the limit the press passes 10 N and 30 N within a fraction of a second.
    let free_30 = reaches(&free_t, 30.0) - step_at;
    assert!(
        free_30 < 0.4,
        "free press reached 30 N {free_30:.3} s after the step"
    );
    // With it the press climbs at the limit's rate: 10 N → 30 N takes 20 N / (20 N/s) = 1 s.
    let (lim_10, lim_30) = (reaches(&lim_t, 10.0), reaches(&lim_t, 30.0));
    let rate = 20.0 / (lim_30 - lim_10);
    println!(
        "free: 30 N {free_30:.3} s after the step; limited: 10 N → 30 N in {:.3} s, {rate:.2} N/s",
        lim_30 - lim_10
    );
    assert!(
        (rate - 20.0).abs() < 0.1 * 20.0,
        "the limited press rose at {rate:.2} N/s, wanted 20 N/s within 10%"
    );
    // Both settle on the same press, K·d with the hand stopped by the table.
    let end = |t: &[(f64, f64)]| t.last().map(|x| x.1).unwrap_or(0.0);
    let (free_end, lim_end) = (end(&free_t), end(&lim_t));
    println!("settled press: {free_end:.2} N free, {lim_end:.2} N limited");
    assert!(free_end > 30.0, "free press settles at {free_end:.1} N");
    assert!(
        (lim_end - free_end).abs() < 0.05 * free_end,
        "limited press settles at {lim_end:.2} N, free at {free_end:.2} N"
    );
    let _ = std::fs::remove_dir_all(&free_dir);
    let _ = std::fs::remove_dir_all(&lim_dir);
}
