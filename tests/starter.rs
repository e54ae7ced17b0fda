//! `imp new` → `imp check` → `imp run` on arms the repository does not ship: example-robot-data's
//! Panda, UR3, UR5, UR10 and xArm7, and hpp-baxter's left arm. Each starter script must check
//! with no diagnostic at all, run to `succeeded`, end its press by its condition with the sensor
//! reading about 3 N, and stay above the table it made.

#[path = "support/robots.rs"]
mod robots;

use std::path::{Path, PathBuf};
use std::process::Command;

fn imp(args: &[&str]) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut cmd).args(args);
    let out = cmd.output().expect("imp runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("imp-starter-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The table's top from the script's `table table { at [x, y, z] m  size [.., .., h] m }`.
fn table_top(script: &str) -> f64 {
    let line = script
        .lines()
        .find(|l| l.trim_start().starts_with("table table"))
        .expect("a table line");
    let nums = |s: &str| -> Vec<f64> {
        s.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
            .filter_map(|t| t.parse().ok())
            .collect()
    };
    let at = nums(&line[line.find("at [").unwrap()..line.find("] m").unwrap()]);
    let size = nums(&line[line.find("size [").unwrap()..]);
    at[2] + size[2] / 2.0
}

/// Rows of trace.csv as (header, rows).
fn trace(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (head, rows)
}

fn starter_runs(name: &str, urdf: &str, tip: &str) {
    let dir = scratch(name);
    let script = dir.join(format!("{name}.imp"));
    let s = script.to_str().unwrap();
    let (code, _, err) = imp(&["new", "--urdf", urdf, "--tip", tip, "-o", s]);
    assert_eq!(code, 0, "imp new: {err}");
    let text = std::fs::read_to_string(&script).unwrap();
    let (code, out, err) = imp(&["check", s]);
    assert_eq!(code, 0, "imp check:\n{err}\n{text}");
    assert!(
        out.is_empty() && err.is_empty(),
        "a starter script must check with no diagnostic:\n{err}\n{text}"
    );
    let report = dir.join("report");
    let (code, _, err) = imp(&["run", s, "--report", report.to_str().unwrap()]);
    assert_eq!(code, 0, "imp run:\n{err}\n{text}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["outcome"]["status"], "succeeded", "{summary:#}");
    let phases: Vec<(String, String)> = summary["phases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["name"].as_str().unwrap().to_string(),
                p["ended_by"].as_str().unwrap_or("").to_string(),
            )
        })
        .collect();
    let want: Vec<(String, String)> = [
        ("settle", "duration"),
        ("approach", "duration"),
        ("press", "condition"),
        ("lift", "duration"),
    ]
    .iter()
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect();
    assert_eq!(phases, want, "{summary:#}");
    let (head, rows) = trace(&report);
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let (phase, press, height) = (col("phase"), col("probe.press"), col("probe.height"));
    let value = |r: &Vec<String>, c: usize| r[c].parse::<f64>().unwrap();
    let pressing: Vec<&Vec<String>> = rows.iter().filter(|r| r[phase] == "press").collect();
    let last = pressing.last().expect("press rows");
    // The last press row is up to 10 ticks before the condition held.
    let f = value(last, press);
    assert!((2.0..4.0).contains(&f), "{name}: press ended at {f} N");
    let top = table_top(&text);
    let lowest = rows
        .iter()
        .map(|r| value(r, height))
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest > top - 0.002,
        "{name}: the tip went to z = {lowest}, the table's top is {top}"
    );
    let end = rows.last().unwrap();
    assert!(
        value(end, press) < 0.05,
        "{name}: still touching after the lift: {} N",
        value(end, press)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

const ERD: &str = "package://example-robot-data/robots";

#[test]
fn starter_on_the_panda() {
    starter_runs(
        "panda",
        &format!("{ERD}/panda_description/urdf/panda.urdf"),
        "panda_hand_tcp",
    );
}

#[test]
fn starter_on_the_ur3() {
    starter_runs(
        "ur3",
        &format!("{ERD}/ur_description/urdf/ur3_robot.urdf"),
        "tool0",
    );
}

#[test]
fn starter_on_the_ur5() {
    starter_runs(
        "ur5",
        &format!("{ERD}/ur_description/urdf/ur5_robot.urdf"),
        "tool0",
    );
}

#[test]
fn starter_on_the_ur10() {
    starter_runs(
        "ur10",
        &format!("{ERD}/ur_description/urdf/ur10_robot.urdf"),
        "tool0",
    );
}

#[test]
fn starter_on_the_xarm7() {
    starter_runs(
        "xarm7",
        &format!("{ERD}/xarm_description/urdf/xarm7.urdf"),
        "link_eef",
    );
}

#[test]
fn starter_on_hpp_baxters_left_arm() {
    starter_runs(
        "baxter",
        "package://hpp-baxter/urdf/baxter.urdf",
        "left_gripper",
    );
}

#[test]
fn starter_refuses_bad_requests() {
    let dir = scratch("bad");
    let out = dir.join("x.imp");
    let o = out.to_str().unwrap();
    let ur5 = format!("{ERD}/ur_description/urdf/ur5_robot.urdf");
    let (code, _, err) = imp(&["new", "--urdf", &ur5, "--tip", "tool9", "-o", o]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("imp::unknown-frame") && err.contains("tool0"),
        "{err}"
    );
    let (code, _, err) = imp(&["new", "--urdf", &ur5, "--tip", "base", "-o", o]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("imp::chain-without-joints"), "{err}");
    let (code, _, err) = imp(&["new", "--urdf", "no/such.urdf", "--tip", "t", "-o", o]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("imp::urdf-not-found"), "{err}");
    let (code, _, err) = imp(&["new", "--urdf", &ur5, "--tip", "tool0", "--rate", "0"]);
    assert_eq!(code, 2, "{err}");
    std::fs::write(&out, "keep me").unwrap();
    let (code, _, err) = imp(&["new", "--urdf", &ur5, "--tip", "tool0", "-o", o]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
    let _ = std::fs::remove_dir_all(&dir);
}
