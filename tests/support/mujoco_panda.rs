//! The MuJoCo Panda peer (`tests/peers/mujoco_robot.py`) for the simulation-time and network
//! fault tests: start it with options, run a short step task against it over ROS 2, and compare
//! the tool paths it records.
#![allow(dead_code)]

use super::robots;
use super::ros2_support::{stop_with_sigint, wait_until};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

pub const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
pub const JOINTS: &str =
    "panda_joint1,panda_joint2,panda_joint3,panda_joint4,panda_joint5,panda_joint6,panda_joint7";
/// panda_link7 to panda_hand_tcp (MuJoCo fuses the fixed links into panda_link7).
pub const TIP_OFFSET: &str = "0,0,0.2104";

/// The MuJoCo robots run one at a time: a 1 kHz simulator beside a 1 kHz imp loop is all two
/// cores can serve.
pub fn one_robot_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static ONE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    ONE.lock().unwrap_or_else(|e| e.into_inner())
}

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The venv's Python with `mujoco` and `cyclonedds`; panics with the fix when missing.
pub fn python() -> PathBuf {
    let venv = root().join(".venv/bin/python");
    let py = std::env::var_os("IMP_PYTHON").map_or(venv, PathBuf::from);
    let ok = Command::new(&py)
        .args(["-c", "import mujoco, cyclonedds"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok,
        "the MuJoCo peer needs `mujoco` and `cyclonedds` in .venv: run `bash scripts/setup.sh`"
    );
    py
}

pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("imp-mujoco-panda-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// The step task: settle 0.3 s, then a 10 cm step of the reference in y and z smoothed over
/// 0.5 s, held to 1.8 s. `robot_extra` goes at the end of the robot block.
pub fn step_script(dir: &Path, robot_extra: &str) -> PathBuf {
    let q: Vec<String> = READY.iter().map(|v| v.to_string()).collect();
    let text = format!(
        r#"robot panda = urdf("{uri}") {{
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    rate 1 kHz
    start hand = [{q}] rad
    compensate gravity
{robot_extra}
}}
element hold = cartesian(hand) {{
    stiffness diag(800 N/m, 800 N/m, 800 N/m, 30 Nm/rad, 30 Nm/rad, 30 Nm/rad)
    damping   diag(60 Ns/m, 60 Ns/m, 60 Ns/m, 2 Nms/rad, 2 Nms/rad, 2 Nms/rad)
    reference start
}}
element posture = joint(hand) {{
    stiffness 0.5 Nm/rad
    damping 1 Nms/rad
    reference start
}}
task step {{
    phase settle for 0.3 s {{ add hold, posture }}
    phase step for 1.5 s {{ move hold.reference by [0 cm, 10 cm, 10 cm] over 0.5 s }}
}}
"#,
        uri = robots::PANDA_URI,
        q = q.join(", ")
    );
    let path = dir.join("step.imp");
    std::fs::write(&path, text).expect("script");
    path
}

/// Starts the MuJoCo Panda at the ready pose on `domain` (recording the tool path every 10
/// steps) with `extra` options, and waits for its ready line.
pub fn start_robot(py: &Path, domain: u16, dir: &Path, extra: &[&str]) -> Child {
    let with_path: Vec<&str> = ["--path-every", "10"]
        .into_iter()
        .chain(extra.iter().copied())
        .collect();
    spawn_robot(py, domain, dir, &with_path)
}

/// Starts the MuJoCo Panda at the ready pose on `domain` with `extra` options (and nothing
/// else), and waits for its ready line; its stats go to `dir/robot.json`.
pub fn spawn_robot(py: &Path, domain: u16, dir: &Path, extra: &[&str]) -> Child {
    let log = dir.join("robot.log");
    let initial: Vec<String> = JOINTS
        .split(',')
        .zip(READY)
        .map(|(j, q)| format!("{j}={q}"))
        .collect();
    let child = Command::new(py)
        .arg(root().join("tests/peers/mujoco_robot.py"))
        .arg("--urdf")
        .arg(robots::panda_urdf())
        .args(["--domain", &domain.to_string(), "--joints", JOINTS])
        .args(["--tip-body", "panda_link7", "--tip-offset", TIP_OFFSET])
        .args(extra)
        .arg("--stats")
        .arg(dir.join("robot.json"))
        .arg("--initial-q")
        .args(&initial)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).expect("log"))
        .spawn()
        .expect("start the MuJoCo robot");
    assert!(
        wait_until(Duration::from_secs(60), || {
            std::fs::read_to_string(&log).is_ok_and(|s| s.contains("mujoco_robot: ready"))
        }),
        "the MuJoCo robot did not come up: {}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    child
}

/// `imp run --backend ros2` of `script` on `domain`, report to `report`, with `extra` flags.
pub fn start_run(script: &Path, domain: u16, report: &Path, extra: &[&str]) -> Child {
    let mut c = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut c);
    c.current_dir(root())
        .arg("run")
        .arg(script)
        .args(["--backend", "ros2", "--quiet", "--loopback-only"])
        .args(["--domain", &domain.to_string(), "--decimate", "1"])
        .args(extra)
        .arg("--report")
        .arg(report)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("imp run")
}

/// Stops the robot with SIGINT and reads its stats.
pub fn stop_robot(child: Child, dir: &Path) -> serde_json::Value {
    stop_with_sigint(child, "the MuJoCo robot");
    serde_json::from_str(&std::fs::read_to_string(dir.join("robot.json")).expect("stats"))
        .expect("JSON")
}

pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("report file")).expect("JSON")
}

/// The robot's recorded tool path: `(simulation time s, [x, y, z])`.
pub fn tool_path(served: &serde_json::Value) -> Vec<(f64, [f64; 3])> {
    served["path"]
        .as_array()
        .expect("path")
        .iter()
        .map(|p| {
            let v: Vec<f64> = p
                .as_array()
                .expect("point")
                .iter()
                .map(|x| x.as_f64().expect("number"))
                .collect();
            (v[0], [v[1], v[2], v[3]])
        })
        .collect()
}

/// The largest distance between two tool paths over the simulation times both cover (`b`
/// linearly interpolated at `a`'s times), up to `until` s.
pub fn path_deviation(a: &[(f64, [f64; 3])], b: &[(f64, [f64; 3])], until: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for &(t, p) in a.iter().filter(|(t, _)| *t <= until) {
        let Some(k) = b.iter().position(|(tb, _)| *tb >= t) else {
            break;
        };
        let q = if k == 0 {
            b[0].1
        } else {
            let (t0, p0) = b[k - 1];
            let (t1, p1) = b[k];
            let s = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
            [0, 1, 2].map(|i| p0[i] + s * (p1[i] - p0[i]))
        };
        let d = (0..3).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>().sqrt();
        worst = worst.max(d);
    }
    worst
}
