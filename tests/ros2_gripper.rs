//! The ROS 2 backend's gripper action client end to end: `imp run --backend ros2` drives a
//! Panda served by `imp sim-serve` and grips through `control_msgs/action/GripperCommand`
//! served by a Python peer on Cyclone DDS (tests/peers/gripper_server.py), over loopback in a
//! network namespace. Each way a goal ends (reached, a stall on an object, rejected, aborted,
//! cancelled by the server, never answered, superseded by a new grip) reaches the script as its
//! condition: the phase's `ended_by`, the task's outcome, the probes in trace.csv and the
//! warnings in summary.json.
#![cfg(all(feature = "sim", feature = "ros2"))]

#[path = "support/robots.rs"]
mod robots;

mod ros2_support;

use ros2_support::{reexec_in_netns, stop_with_sigint, wait_bounded, wait_until};
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

const DOMAIN: u16 = 83;
const ACTION: &str = "/panda_gripper/gripper_action";
/// The Panda's ready pose (franka_ros).
const READY: &str = "0, -0.785, 0, -2.356, 0, 1.571, 0.785";
/// As in tests/ros2_e2e.rs: survives a descheduled process on this shared machine.
const WATCHDOG_MS: &str = "150";

/// Closes the gripper to 1 cm: reaching it goes on to `reached`, a grasp to `holding`, a
/// failed goal to `refused`, which fails the task.
const CLOSE: &str = r#"
    phase close until gripper_width(hand) < 1.2 cm timeout 4 s {
        grip hand width 1 cm speed 5 cm/s force 20 N
        when grasped(hand) goto holding
        when grip_failed(hand) goto refused
        on timeout fail "the gripper did not close"
    }
    phase reached for 0.2 s {} then succeed
    phase holding for 0.2 s {} then succeed
    phase refused for 0.1 s {} then fail "the gripper did not take the goal"
"#;

/// A second grip while the first is under way: the first goal is cancelled.
const REGRIP: &str = r#"
    phase first for 0.3 s { grip hand width 1 cm speed 5 cm/s force 20 N }
    phase second until gripper_width(hand) > 5.5 cm timeout 3 s {
        grip hand width 6 cm speed 5 cm/s force 20 N
        when grip_failed(hand) fail "the second goal failed"
        on timeout fail "the gripper did not open"
    }
"#;

fn imp() -> Command {
    robots::imp_command()
}

fn tmp(name: &str) -> PathBuf {
    robots::fresh_dir("ros2-gripper", name)
}

/// A Panda holding its ready pose, gripping through the action, then `phases`.
fn script(dir: &Path, name: &str, phases: &str) -> PathBuf {
    let text = format!(
        r#"robot panda = urdf("{uri}") {{
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    rate 1 kHz
    start hand = [{READY}] rad
    bridge ros2 {{
        gripper_action hand = "{ACTION}"
        gripper_timeout 0.5 s
    }}
}}
element hold = cartesian(hand) {{
    stiffness diag(800 N/m, 800 N/m, 800 N/m, 30 Nm/rad, 30 Nm/rad, 30 Nm/rad)
    damping   diag(60 Ns/m, 60 Ns/m, 60 Ns/m, 2 Nms/rad, 2 Nms/rad, 2 Nms/rad)
    reference start
}}
element posture = joint(hand) {{
    stiffness 2 Nm/rad
    damping 1 Nms/rad
    reference start
}}
probe width = gripper_width(hand)
probe held = grasped(hand)
probe failed = grip_failed(hand)
task gripping {{
    phase settle for 0.3 s {{ add hold, posture }}
{phases}
}}
"#,
        uri = robots::PANDA_URI,
    );
    let path = dir.join(format!("{name}.imp"));
    std::fs::write(&path, text).expect("script");
    path
}

/// Starts `imp sim-serve` serving `scene`'s robot and waits for its ready line.
fn start_sim_serve(dir: &Path, scene: &Path) -> Child {
    let log = dir.join("serve.log");
    let child = imp()
        .args([
            "sim-serve",
            "--loopback-only",
            "--domain",
            &DOMAIN.to_string(),
        ])
        .args(["--duration", "200"])
        .arg("--scene")
        .arg(scene)
        .arg("--stats")
        .arg(dir.join("serve.json"))
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).expect("log file"))
        .spawn()
        .expect("start imp sim-serve");
    let ready = wait_until(Duration::from_secs(30), || {
        std::fs::read_to_string(&log).is_ok_and(|s| s.contains("Ctrl-C stops"))
    });
    assert!(
        ready,
        "imp sim-serve did not come up: {}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    child
}

/// The gripper server in `mode`, once it printed its ready line.
fn start_peer(mode: &str) -> (Child, BufReader<std::process::ChildStdout>) {
    let mut child = Command::new(ros2_support::python_with_cyclonedds())
        .arg(ros2_support::peer_script("gripper_server.py"))
        .args(["--domain", &DOMAIN.to_string(), "--action", ACTION])
        .args(["--mode", mode, "--seconds", "60"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("start the gripper server");
    let mut out = BufReader::new(child.stdout.take().expect("peer stdout"));
    let mut line = String::new();
    out.read_line(&mut line).expect("peer ready line");
    assert!(line.contains("ready"), "gripper server: `{line}`");
    (child, out)
}

/// Stops the server (closes its stdin) and returns its report.
fn stop_peer(mut child: Child, mut out: BufReader<std::process::ChildStdout>) -> serde_json::Value {
    drop(child.stdin.take());
    let mut rest = String::new();
    out.read_to_string(&mut rest).expect("peer report");
    let status = wait_bounded(child, Duration::from_secs(10), "the gripper server").status;
    assert!(status.success(), "the gripper server failed: {status}");
    serde_json::from_str(rest.trim()).unwrap_or_else(|e| panic!("peer report `{rest}`: {e}"))
}

/// What one run left: its exit code, stderr, summary.json and the trace's columns by name.
struct Run {
    code: Option<i32>,
    stderr: String,
    summary: serde_json::Value,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Run {
    /// Probe `name`'s column of trace.csv.
    fn column(&self, name: &str) -> Vec<f64> {
        let col = format!("probe.{name}");
        let k = self
            .header
            .iter()
            .position(|h| *h == col)
            .unwrap_or_else(|| panic!("no trace column `{col}`: {:?}", self.header));
        self.rows
            .iter()
            .map(|r| r[k].parse::<f64>().unwrap_or(f64::NAN))
            .collect()
    }

    fn max(&self, name: &str) -> f64 {
        self.column(name)
            .into_iter()
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max)
    }

    fn last(&self, name: &str) -> f64 {
        *self.column(name).last().expect("a trace row")
    }

    fn phase(&self, name: &str) -> &serde_json::Value {
        self.summary["phases"]
            .as_array()
            .and_then(|p| p.iter().find(|p| p["name"] == name))
            .unwrap_or_else(|| panic!("no phase `{name}`: {}", self.summary["phases"]))
    }

    fn ran(&self, name: &str) -> bool {
        self.summary["phases"]
            .as_array()
            .is_some_and(|p| p.iter().any(|p| p["name"] == name))
    }
}

fn run(script: &Path, dir: &Path, tag: &str) -> Run {
    let report = dir.join(tag);
    let child = imp()
        .arg("run")
        .arg(script)
        .args(["--backend", "ros2", "--quiet", "--loopback-only"])
        .args(["--domain", &DOMAIN.to_string()])
        .args([
            "--watchdog-ms",
            WATCHDOG_MS,
            "--max-state-age-ms",
            WATCHDOG_MS,
        ])
        .arg("--report")
        .arg(&report)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start imp run --backend ros2");
    let out = wait_bounded(child, Duration::from_secs(60), "imp run");
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(report.join("summary.json"))
            .unwrap_or_else(|e| panic!("no summary.json ({e}): {stderr}")),
    )
    .expect("summary JSON");
    let trace = std::fs::read_to_string(report.join("trace.csv")).expect("trace.csv");
    let mut lines = trace.lines();
    let header = lines
        .next()
        .expect("trace header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    Run {
        code: out.status.code(),
        stderr,
        summary,
        header,
        rows,
    }
}

/// Runs `script` against a server in `mode` and a fresh `imp sim-serve` (a robot left by the
/// previous run's final stop drifts from the start); returns the run and the server's report.
fn against(mode: &str, script: &Path, dir: &Path, tag: &str) -> (Run, serde_json::Value) {
    let serve = start_sim_serve(dir, script);
    let (peer, out) = start_peer(mode);
    let r = run(script, dir, tag);
    let report = stop_peer(peer, out);
    stop_with_sigint(serve, "imp sim-serve");
    println!(
        "{tag}: exit {:?}, phases {}, outcome {}, warnings {}, failed max {}, held max {}, width last {}, peer {report}",
        r.code,
        r.summary["phases"],
        r.summary["outcome"],
        r.summary["warnings"],
        r.max("failed"),
        r.max("held"),
        r.last("width"),
    );
    (r, report)
}

/// A failed goal: the `when grip_failed` reaction goes to `refused`, which fails the task, with
/// `grip_failed` at `code`
/// and a warning that says `why`.
fn assert_failed(r: &Run, code: f64, why: &str) {
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert_eq!(r.phase("close")["ended_by"], "reaction", "{}", r.summary);
    assert_eq!(r.summary["outcome"]["status"], "failed", "{}", r.summary);
    assert!(r.ran("refused"), "{}", r.summary);
    assert!(!r.ran("reached") && !r.ran("holding"), "{}", r.summary);
    assert_eq!(r.last("failed"), code, "grip_failed in the trace");
    assert_eq!(r.max("held"), 0.0);
    let warnings = r.summary["warnings"].to_string();
    assert!(
        warnings.contains("imp::ros2-gripper-failed") && warnings.contains(why),
        "{warnings}"
    );
}

#[test]
fn gripper_action_goals_reach_the_script_as_conditions() {
    if reexec_in_netns(
        "gripper_action_goals_reach_the_script_as_conditions",
        Duration::from_secs(300),
    ) {
        return;
    }
    let dir = tmp("modes");
    let close = script(&dir, "close", CLOSE);

    // Reached: the width condition ends the phase; nothing failed, nothing held.
    let (r, peer) = against("reach", &close, &dir, "reach");
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(r.phase("close")["ended_by"], "condition", "{}", r.summary);
    assert!(r.ran("reached") && !r.ran("holding"), "{}", r.summary);
    assert!(r.last("width") < 0.012, "width {}", r.last("width"));
    assert_eq!((r.max("failed"), r.max("held")), (0.0, 0.0));
    assert_eq!(peer["goals"][0]["position"], 0.01, "{peer}");
    assert_eq!(peer["goals"][0]["max_effort"], 20.0, "{peer}");
    assert!(peer["feedback"].as_u64().unwrap_or(0) > 0, "{peer}");

    // Stalled on the 4 cm object (reported ABORTED, stalled, not reached_goal): a grasp.
    let (r, peer) = against("stall", &close, &dir, "stall");
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(r.phase("close")["ended_by"], "reaction", "{}", r.summary);
    assert!(r.ran("holding") && !r.ran("reached"), "{}", r.summary);
    assert_eq!(r.last("held"), 1.0);
    assert!(
        (r.last("width") - 0.04).abs() < 1e-9,
        "width {}",
        r.last("width")
    );
    assert_eq!(r.max("failed"), 0.0);
    assert_eq!(peer["results"][0]["stalled"], true, "{peer}");

    let (r, _) = against("reject", &close, &dir, "reject");
    assert_failed(&r, 1.0, "was rejected");
    let (r, _) = against("abort", &close, &dir, "abort");
    assert_failed(&r, 2.0, "ended aborted");
    let (r, _) = against("cancel", &close, &dir, "cancel");
    assert_failed(&r, 3.0, "ended canceled");

    // Never answered: grip_failed after the 0.5 s gripper_timeout, and the goal is cancelled.
    let (r, peer) = against("silent", &close, &dir, "silent");
    assert_failed(&r, 4.0, "got no answer within 0.5 s");
    let p = r.phase("close");
    let took = p["end_s"].as_f64().expect("end") - p["start_s"].as_f64().expect("start");
    assert!((0.5..1.5).contains(&took), "the close phase took {took} s");
    assert_eq!(peer["goals"].as_array().map(Vec::len), Some(1), "{peer}");
    assert_eq!(peer["cancels"], 1, "{peer}");

    // A second grip while the first is under way cancels the first, and the second is reached.
    let regrip = script(&dir, "regrip", REGRIP);
    let (r, peer) = against("reach", &regrip, &dir, "regrip");
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(r.phase("second")["ended_by"], "condition", "{}", r.summary);
    assert_eq!(r.max("failed"), 0.0);
    assert_eq!(peer["cancels"], 1, "{peer}");
    assert_eq!(peer["goals"].as_array().map(Vec::len), Some(2), "{peer}");
    assert_eq!(
        peer["results"][0]["status"], 5,
        "the first goal ended CANCELED: {peer}"
    );

    std::fs::remove_dir_all(&dir).ok();
}
