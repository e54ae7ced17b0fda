//! The flagship task end to end in the simulator: `tasks/shoeshine.imp` buffs the shoe with a
//! taut cloth, and `tasks/shoeshine_disturbed.imp` survives a push, a torn-out cloth and a
//! removed shoe (issue 4).
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

struct Run {
    summary: serde_json::Value,
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
    phases: Vec<String>,
}

impl Run {
    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }
    fn probe(&self, probe: &str, phase: &str, stat: &str) -> f64 {
        self.summary["probes"][probe]["per_phase"][phase][stat]
            .as_f64()
            .unwrap_or_else(|| {
                panic!(
                    "no {stat} of {probe} in {phase}: {}",
                    self.summary["probes"]
                )
            })
    }
    /// Mean distance of an arm's tip from its reference over the last `secs` of the run.
    fn tail_error(&self, arm: &str, secs: f64) -> f64 {
        let t_end = self.rows.last().unwrap()[0];
        let (x, x0) = (
            self.col(&format!("{arm}.x")),
            self.col(&format!("{arm}.x0.x")),
        );
        let errs: Vec<f64> = self
            .rows
            .iter()
            .filter(|r| r[0] >= t_end - secs)
            .map(|r| {
                ((r[x] - r[x0]).powi(2)
                    + (r[x + 1] - r[x0 + 1]).powi(2)
                    + (r[x + 2] - r[x0 + 2]).powi(2))
                .sqrt()
            })
            .collect();
        errs.iter().sum::<f64>() / errs.len() as f64
    }
    fn max_joint_speed(&self) -> f64 {
        let cols: Vec<usize> = (0..self.header.len())
            .filter(|&i| self.header[i].starts_with("qd."))
            .collect();
        self.rows
            .iter()
            .flat_map(|r| cols.iter().map(move |&c| r[c].abs()))
            .fold(0.0, f64::max)
    }
}

fn run(script: &str, report: &Path) -> Run {
    let _ = std::fs::remove_dir_all(report);
    let out = robots::apply_env(&mut Command::new(env!("CARGO_BIN_EXE_imp")))
        .args([
            "run",
            script,
            "--quiet",
            "--decimate",
            "5",
            "--seed",
            "1",
            "--report",
        ])
        .arg(report)
        .current_dir(root())
        .output()
        .expect("imp runs");
    assert!(
        out.status.success(),
        "{script} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary =
        serde_json::from_str(&std::fs::read_to_string(report.join("summary.json")).unwrap())
            .unwrap();
    let mut rdr = csv::Reader::from_path(report.join("trace.csv")).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
    let mut rows = Vec::new();
    let mut phases = Vec::new();
    for rec in rdr.records() {
        let rec = rec.unwrap();
        phases.push(rec[1].to_string());
        rows.push(
            rec.iter()
                .enumerate()
                .map(|(i, v)| if i == 1 { f64::NAN } else { v.parse().unwrap() })
                .collect(),
        );
    }
    Run {
        summary,
        header,
        rows,
        phases,
    }
}

fn report_dir(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("imp-shoeshine-{}-{name}", std::process::id()))
}

#[test]
fn issue_4_shoeshine_buffs_with_a_taut_cloth_and_survives_disturbances() {
    let (plain_dir, dist_dir) = (report_dir("plain"), report_dir("disturbed"));
    let (pd, dd) = (plain_dir.clone(), dist_dir.clone());
    // The two runs are independent: use both cores.
    let plain = std::thread::spawn(move || run("tasks/shoeshine.imp", &pd));
    let dist = run("tasks/shoeshine_disturbed.imp", &dd);
    let plain = plain.join().expect("plain run");

    // The plain task: phases as in the thesis, buffing for at least 20 s.
    let names: Vec<&str> = plain.summary["phases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    for p in [
        "start_pose",
        "reach",
        "grip_cloth",
        "carry",
        "tension",
        "lower",
        "buff",
    ] {
        assert!(names.contains(&p), "phase {p} missing from {names:?}");
    }
    let buff = plain.summary["phases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "buff")
        .unwrap();
    assert!(buff["end_s"].as_f64().unwrap() - buff["start_s"].as_f64().unwrap() >= 20.0 - 1e-6);
    assert_eq!(plain.summary["safety"]["safe_stop"], false);
    assert!(plain.phases.iter().any(|p| p == "buff"));
    let normal = plain.probe("shoe_normal_force", "buff", "mean");
    let tension = plain.probe("cloth_tension", "buff", "mean");
    let stroke = plain.probe("stroke", "buff", "max") - plain.probe("stroke", "buff", "min");
    eprintln!(
        "buff: mean normal force {normal:.3} N, mean tension {tension:.3} N, stroke range {stroke:.3} m of 0.14 m"
    );
    assert!(
        normal > 0.0,
        "the cloth must press on the shoe while buffing"
    );
    assert!(tension > 0.0, "the cloth must stay taut while buffing");
    assert!(
        stroke > 0.5 * 0.14,
        "stroke range {stroke} m is not a clear fraction of the commanded 0.14 m"
    );

    // The disturbed task: no safe stop, bounded joint speeds, and back on track at the end.
    assert_eq!(
        dist.summary["safety"]["safe_stop"], false,
        "{}",
        dist.summary["safety"]
    );
    let vmax = dist.max_joint_speed();
    eprintln!(
        "disturbed: max joint speed {vmax:.2} rad/s (undisturbed {:.2})",
        plain.max_joint_speed()
    );
    assert!(vmax < 30.0, "joint speed {vmax} rad/s");
    for arm in ["left", "right"] {
        let (e_dist, e_plain) = (dist.tail_error(arm, 2.0), plain.tail_error(arm, 2.0));
        eprintln!(
            "{arm}: tracking error over the last 2 s {e_dist:.4} m (undisturbed {e_plain:.4} m)"
        );
        assert!(
            e_dist.is_finite() && e_dist < e_plain + 0.02,
            "{arm} did not return near its reference"
        );
    }
    // The shoe is gone for the last part of the disturbed run: no contact force is left.
    let n = dist.col("probe.shoe_normal_force");
    assert!(dist.rows.last().unwrap()[n].abs() < 1e-9);
    std::fs::remove_dir_all(&plain_dir).ok();
    std::fs::remove_dir_all(&dist_dir).ok();
}
