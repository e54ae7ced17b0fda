//! The language for real tasks (issue 14) in the simulator: compound conditions (`and`, `or`,
//! `not`, parentheses, `elapsed`, inline probes, `distance(E) > D`) end phases when they should.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;

use std::path::PathBuf;
use std::process::{Command, Output};

/// The Baxter robot block with the model the tests use.
fn baxter_robot() -> String {
    let urdf = robots::baxter_urdf();
    format!(
        "robot baxter = urdf(\"{}\") {{\n    arm left = chain(base -> left_gripper)\n    rate 1 kHz\n    armature left = [0.60, 0.60, 0.60, 0.60, 0.044, 0.044, 0.044] kg*m^2\n}}\n",
        urdf.display()
    )
}

const HOLD: &str = "element hold = cartesian(left) {
    stiffness diag(300 N/m, 300 N/m, 300 N/m, 5 Nm/rad, 5 Nm/rad, 5 Nm/rad)
    damping diag(20 Ns/m, 20 Ns/m, 20 Ns/m, 0.3 Nms/rad, 0.3 Nms/rad, 0.3 Nms/rad)
}
";

/// Writes `body` after the robot and the `hold` element, runs it and returns the output and
/// the parsed summary (if written).
fn run(name: &str, body: &str) -> (Output, Option<serde_json::Value>) {
    let dir = std::env::temp_dir().join(format!("imp-lang-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let script: PathBuf = dir.join(format!("{name}.imp"));
    std::fs::write(&script, format!("{}{HOLD}{body}", baxter_robot())).expect("script");
    let mut c = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut c);
    let out = c
        .args(["run", "--quiet", "--report"])
        .arg(dir.join("report"))
        .arg(&script)
        .output()
        .expect("imp runs");
    let summary = std::fs::read_to_string(dir.join("report/summary.json"))
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok());
    (out, summary)
}

fn phase_times(summary: &serde_json::Value) -> Vec<(String, f64, f64)> {
    summary["phases"]
        .as_array()
        .expect("phases")
        .iter()
        .map(|p| {
            (
                p["name"].as_str().unwrap_or_default().to_string(),
                p["start_s"].as_f64().unwrap_or(f64::NAN),
                p["end_s"].as_f64().unwrap_or(f64::NAN),
            )
        })
        .collect()
}

#[test]
fn issue_14_compound_conditions_end_phases_on_time() {
    let (out, summary) = run(
        "conditions",
        "probe height = tip_position(left).z
task t {
    phase a until time > 0.3 s and elapsed > 0.8 s timeout 5 s { add hold }
    phase b until (elapsed > 1.0 s or time > 4 s) and not distance(hold) > 5 cm timeout 5 s { }
    phase c until tip_position(left).z < 10 m and height > -10 m timeout 5 s { }
    phase d until not (time < 0.25 s) timeout 5 s { }
}
",
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let phases = phase_times(&summary.expect("summary.json"));
    let names: Vec<&str> = phases.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(names, ["a", "b", "c", "d"], "{phases:?}");
    let near = |x: f64, want: f64| (x - want).abs() <= 0.0025;
    // `time > 0.3 s` holds from 0.3 s, `elapsed > 0.8 s` only from 0.8 s: `and` waits for both.
    assert!(near(phases[0].2, 0.8), "{phases:?}");
    // `elapsed > 1.0 s` (not `time > 4 s`), while the hand stays within 5 cm of its reference.
    assert!(near(phases[1].2, 1.0), "{phases:?}");
    // An inline probe that holds at once ends the phase on its first tick.
    assert!(phases[2].2 - phases[2].1 <= 0.0025, "{phases:?}");
    // `not (time < 0.25 s)`.
    assert!(near(phases[3].2 - phases[3].1, 0.25), "{phases:?}");
}
