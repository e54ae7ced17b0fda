//! `imp run --backend ros2` end to end against `imp sim-serve`, over real DDS on loopback inside
//! a network namespace: the step response matches `--backend sim`, and a SIGKILLed robot trips
//! the watchdog with a clear message, a non-zero exit and an intact trace.
#![cfg(all(feature = "sim", feature = "ros2"))]

#[path = "support/robots.rs"]
mod robots;

mod ros2_support;

use ros2_support::{reexec_in_netns, stop_with_sigint, wait_bounded, wait_until};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const SCRIPT: &str = "tests/fixtures/ros2_step.imp";

/// The `joints` of a forward effort controller for Baxter's left arm, as sim-serve's
/// `--effort-joints`: it refuses every command of another length (issue 13: imp sent one torque
/// per model joint, 15 for Baxter, and a 7-joint controller refused them all).
const LEFT_CONTROLLER: [&str; 2] = [
    "--effort-joints",
    "left_s0,left_s1,left_e0,left_e1,left_w0,left_w1,left_w2",
];

/// Watchdog and maximum state age of these runs. The bridge default (20 ms at 1 kHz) tripped
/// spuriously on this shared 2-core machine at load ~10, where one process can be descheduled
/// for tens of ms; 150 ms survives that and still lets the kill test bound the trip time.
const WATCHDOG_MS: f64 = 150.0;

fn imp() -> Command {
    robots::imp_command()
}

fn tmp(name: &str) -> PathBuf {
    robots::fresh_dir("ros2-e2e", name)
}

/// Starts `imp sim-serve` on `domain` with `--commands commands` and `robot` (e.g. `--robot
/// baxter`) and waits for its ready line.
fn start_sim_serve(domain: u16, dir: &Path, commands: &str, robot: &[&str]) -> Child {
    let log = dir.join("sim-serve.log");
    let child = imp()
        .args(["sim-serve", "--loopback-only", "--domain"])
        .arg(domain.to_string())
        // Bounded, so that a failed test leaves no simulator running.
        .args(["--duration", "240"])
        .args(["--commands", commands])
        .args(robot)
        .arg("--stats")
        .arg(dir.join("sim-serve.json"))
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

/// `imp run SCRIPT --backend ros2` on `domain`, as a child process.
fn start_ros2_run(domain: u16, report: &Path, decimate: &str, commands: &str) -> Child {
    start_ros2_run_of(SCRIPT, &[], domain, report, decimate, commands)
}

/// `imp run SCRIPT --backend ros2` with `extra` arguments (such as `--max-time`).
fn start_ros2_run_of(
    script: &str,
    extra: &[&str],
    domain: u16,
    report: &Path,
    decimate: &str,
    commands: &str,
) -> Child {
    imp()
        .args([
            "run",
            script,
            "--backend",
            "ros2",
            "--quiet",
            "--loopback-only",
        ])
        .args(["--domain", &domain.to_string(), "--decimate", decimate])
        .args(["--commands", commands])
        .args(extra)
        .args(["--watchdog-ms", &WATCHDOG_MS.to_string()])
        .args(["--max-state-age-ms", &WATCHDOG_MS.to_string()])
        .arg("--report")
        .arg(report)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start imp run --backend ros2")
}

/// Stops sim-serve with SIGINT (it then writes its counters) and returns them.
fn stop_sim_serve(child: Child, dir: &Path) -> serde_json::Value {
    stop_with_sigint(child, "imp sim-serve");
    read_json(&dir.join("sim-serve.json"))
}

fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()))
}

/// trace.csv as (header, rows of numbers with the phase column dropped); panics on any row
/// that does not parse or has the wrong width.
fn read_trace(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("trace.csv");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("trace header")
        .split(',')
        .map(str::to_string)
        .collect();
    assert_eq!(&header[..2], ["t", "phase"]);
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(
            cells.len(),
            header.len(),
            "row {i} has the wrong width: {line}"
        );
        let row: Vec<f64> = cells
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != 1)
            .map(|(k, c)| {
                c.parse::<f64>()
                    .unwrap_or_else(|_| panic!("row {i} column {k} is not a number: {c}"))
            })
            .collect();
        rows.push(row);
    }
    let header = header
        .into_iter()
        .enumerate()
        .filter(|(k, _)| *k != 1)
        .map(|(_, h)| h)
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// Linear interpolation of `(t, x)` samples (t increasing) at `t`.
fn interp(samples: &[(f64, f64)], t: f64) -> f64 {
    let i = samples.partition_point(|s| s.0 < t);
    if i == 0 {
        return samples[0].1;
    }
    if i >= samples.len() {
        return samples[samples.len() - 1].1;
    }
    let ((t0, x0), (t1, x1)) = (samples[i - 1], samples[i]);
    if t1 <= t0 {
        x1
    } else {
        x0 + (x1 - x0) * (t - t0) / (t1 - t0)
    }
}

#[test]
fn issue_6_step_response_through_sim_serve_matches_sim() {
    if reexec_in_netns(
        "issue_6_step_response_through_sim_serve_matches_sim",
        Duration::from_secs(240),
    ) {
        return;
    }
    let robot = ["--robot", "baxter", LEFT_CONTROLLER[0], LEFT_CONTROLLER[1]];
    step_through_sim_serve(61, "effort", &robot);
}

#[test]
fn issue_6_baxter_joint_commands_through_sim_serve() {
    if reexec_in_netns(
        "issue_6_baxter_joint_commands_through_sim_serve",
        Duration::from_secs(240),
    ) {
        return;
    }
    // sim-serve takes the robot (and scene) from the script here.
    step_through_sim_serve(63, "baxter", &["--scene", SCRIPT]);
}

/// Runs the step script on the simulator and through sim-serve with `commands`, and compares.
fn step_through_sim_serve(domain: u16, commands: &str, robot: &[&str]) {
    let dir = tmp(&format!("step-{commands}"));
    // The reference: the same script on the built-in simulator.
    let sim_report = dir.join("sim");
    let out = imp()
        .args(["run", SCRIPT, "--quiet", "--decimate", "5", "--report"])
        .arg(&sim_report)
        .output()
        .expect("imp run --backend sim");
    assert!(
        out.status.success(),
        "sim run failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let serve = start_sim_serve(domain, &dir, commands, robot);
    let ros_report = dir.join("ros2");
    let run = start_ros2_run(domain, &ros_report, "5", commands);
    let out = wait_bounded(run, Duration::from_secs(120), "imp run --backend ros2");
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    let served = stop_sim_serve(serve, &dir);
    println!("{stderr}\nsim-serve: {served}");
    assert!(out.status.success(), "ros2 run failed: {stderr}");

    let summary = read_json(&ros_report.join("summary.json"));
    assert_eq!(summary["backend"], "ros2");
    assert_eq!(summary["safety"]["safe_stop"], false, "{summary}");
    let b = &summary["bridge"];
    assert_eq!(b["watchdog_trips"], 0, "{summary}");
    assert!(b["state_age_median_ms"].as_f64().is_some(), "{summary}");
    // No message lost: every command the bridge published was applied by the robot, none was
    // refused for a full send window, and every state that arrived was valid and fresh.
    let bridge = read_json(&ros_report.join("bridge.json"));
    let published = bridge["num_commands_published"].as_u64().expect("count");
    assert!(published >= 2000, "{bridge}");
    assert_eq!(
        served["num_commands"].as_u64(),
        Some(published),
        "{bridge} {served}"
    );
    assert_eq!(served["num_bad_commands"], 0, "{served}");
    assert_eq!(bridge["num_publish_would_block"], 0, "{bridge}");
    assert_eq!(bridge["num_states_stale"], 0, "{bridge}");
    // Issue 13: the bridge drives the script's one arm; Baxter's other joints on the wire are
    // ignored and counted, and the summary says what went where.
    let ignored = bridge["ignored_joints"].as_array().expect("ignored");
    assert!(ignored.iter().any(|j| j == "head_pan"), "{bridge}");
    assert!(ignored.iter().any(|j| j == "right_s0"), "{bridge}");
    assert!(
        bridge["num_ignored_joint_values"].as_u64() > Some(0),
        "{bridge}"
    );
    let left: Vec<&str> = LEFT_CONTROLLER[1].split(',').collect();
    let topics = &summary["bridge"]["command_topics"];
    assert_eq!(topics.as_array().map(Vec::len), Some(1), "{summary}");
    assert_eq!(topics[0]["joints"], serde_json::json!(left), "{summary}");
    // The final stop (damping to rest, then the last command) runs before the summary is
    // written, so the summary counts every command the bridge published.
    assert_eq!(
        summary["bridge"]["commands_published"].as_u64(),
        Some(published)
    );
    assert!(
        stderr.contains(&format!("{published} published on `"))
            && stderr.contains("` [left_s0, left_s1,"),
        "{stderr}"
    );
    assert_eq!(bridge["num_states_invalid"], 0, "{bridge}");
    assert!(
        bridge["num_states_received"].as_u64().unwrap_or(0) >= 2000,
        "{bridge}"
    );
    println!(
        "state age median {} ms, p99 {} ms, loop overruns {} over {} ticks",
        b["state_age_median_ms"], b["state_age_p99_ms"], b["loop_overruns"], summary["ticks"]
    );

    // The same step response. Both start at q = 0 at rest; the bridge adds 1-2 ms of loop
    // latency (sim-serve applies the torque computed from the state it published a tick or
    // two before), and on this loaded machine a process can stall for up to ~20 ms (sim-serve
    // then catches up on the last torque). At the response's peak hand speed of ~0.14 m/s,
    // 20 ms is 2.8 mm, so the traces must agree within 3 mm (6 % of the 5 cm step) everywhere
    // and within 0.5 mm once settled (the last half second).
    let (hs, rs) = read_trace(&sim_report.join("trace.csv"));
    let (hr, rr) = read_trace(&ros_report.join("trace.csv"));
    let (xs, xr) = (column(&hs, "left.x"), column(&hr, "left.x"));
    let sim: Vec<(f64, f64)> = rs.iter().map(|r| (r[0], r[xs])).collect();
    let ros: Vec<(f64, f64)> = rr.iter().map(|r| (r[0], r[xr])).collect();
    let x_start = sim[0].1;
    let (t_end, _) = sim[sim.len() - 1];
    let peak_sim = sim.iter().map(|s| s.1).fold(f64::MIN, f64::max) - x_start;
    assert!(
        peak_sim > 0.02,
        "the step did not move the hand: {peak_sim}"
    );
    let mut max_err: f64 = 0.0;
    let mut max_settled: f64 = 0.0;
    for &(t, x) in sim
        .iter()
        .filter(|s| s.0 <= t_end.min(ros[ros.len() - 1].0))
    {
        let e = (interp(&ros, t) - x).abs();
        max_err = max_err.max(e);
        if t >= t_end - 0.5 {
            max_settled = max_settled.max(e);
        }
    }
    println!("step response: max |x_ros2 - x_sim| {max_err:.5} m, settled {max_settled:.5} m");
    assert!(max_err < 3e-3, "step responses differ by {max_err} m");
    assert!(
        max_settled < 5e-4,
        "settled positions differ by {max_settled} m"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_6_killed_sim_serve_trips_the_watchdog() {
    if reexec_in_netns(
        "issue_6_killed_sim_serve_trips_the_watchdog",
        Duration::from_secs(240),
    ) {
        return;
    }
    let dir = tmp("kill");
    let robot = ["--robot", "baxter", LEFT_CONTROLLER[0], LEFT_CONTROLLER[1]];
    let mut serve = start_sim_serve(62, &dir, "effort", &robot);
    let report = dir.join("ros2");
    let run = start_ros2_run(62, &report, "1", "effort");
    // Kill mid-step (0.8 s into the run, 0.3 s after the step, while the hand still moves).
    let trace = report.join("trace.csv");
    let moving = wait_until(Duration::from_secs(60), || {
        std::fs::read_to_string(&trace).is_ok_and(|s| s.lines().count() > 800)
    });
    assert!(moving, "the ros2 run did not get going");
    serve.kill().expect("SIGKILL sim-serve");
    let _ = serve.wait();
    let out = wait_bounded(run, Duration::from_secs(60), "imp run --backend ros2");
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    println!("{stderr}");
    assert_eq!(
        out.status.code(),
        Some(1),
        "non-zero exit expected: {stderr}"
    );
    assert!(stderr.contains("error[imp::safe-stop]"), "{stderr}");
    assert!(stderr.contains("no fresh joint state"), "{stderr}");
    assert!(stderr.contains("imp::ros2-watchdog"), "{stderr}");

    let summary = read_json(&report.join("summary.json"));
    assert_eq!(summary["safety"]["safe_stop"], true);
    assert_eq!(summary["bridge"]["watchdog_trips"], 1, "{summary}");
    // The trip came within 2x the watchdog period of the last fresh state, i.e. of the kill
    // (states arrived every millisecond until then). The bridge reports the silence it saw.
    let reason = summary["safety"]["reason"].as_str().expect("reason");
    let silence: f64 = reason
        .split(" for ")
        .nth(1)
        .and_then(|s| s.split(" ms").next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no silence in: {reason}"));
    assert!(
        (WATCHDOG_MS..=2.0 * WATCHDOG_MS).contains(&silence),
        "tripped after {silence} ms of silence (watchdog {WATCHDOG_MS} ms)"
    );

    // The trace up to the stop is intact: every row parses, time increases, and it ends within
    // two watchdog periods (plus a 50 ms scheduling margin) of the last state that changed q.
    let (h, rows) = read_trace(&trace);
    assert!(rows.len() > 800, "{} rows", rows.len());
    for w in rows.windows(2) {
        assert!(
            w[1][0] > w[0][0],
            "time goes back: {} then {}",
            w[0][0],
            w[1][0]
        );
    }
    let q_cols: Vec<usize> = (0..h.len()).filter(|&k| h[k].starts_with("q.")).collect();
    let last_change = rows
        .windows(2)
        .rposition(|w| q_cols.iter().any(|&k| w[1][k] != w[0][k]))
        .expect("q changed")
        + 1;
    let (t_change, t_last) = (rows[last_change][0], rows[rows.len() - 1][0]);
    println!("last new state at t = {t_change:.3} s, last row at t = {t_last:.3} s");
    assert!(
        t_change > 0.7,
        "the robot stopped before the kill: {t_change}"
    );
    assert!(
        t_last - t_change <= 2.0 * WATCHDOG_MS / 1e3 + 0.05,
        "the trace ran on for {} s after the last state",
        t_last - t_change
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_6_no_robot_is_a_clear_error() {
    if reexec_in_netns(
        "issue_6_no_robot_is_a_clear_error",
        Duration::from_secs(120),
    ) {
        return;
    }
    let out = imp()
        .args([
            "run",
            SCRIPT,
            "--backend",
            "ros2",
            "--quiet",
            "--loopback-only",
        ])
        .args(["--domain", "64", "--connect-timeout", "1"])
        .output()
        .expect("imp run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("imp::ros2-no-robot"), "{stderr}");
    assert!(
        stderr.contains("imp sim-serve"),
        "the help names the fix: {stderr}"
    );
}

#[test]
fn issue_6_bad_flags_are_clear_errors() {
    let out = imp()
        .args([
            "run",
            SCRIPT,
            "--backend",
            "ros2",
            "--quiet",
            "--watchdog-ms",
            "0",
        ])
        .output()
        .expect("imp run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("--watchdog-ms is 0"), "{stderr}");
    let out = imp().args(["sim-serve"]).output().expect("imp sim-serve");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("--robot baxter"), "{stderr}");
    let out = imp()
        .args(["sim-serve", "--robot", "baxter", "--initial-q", "left_e9=1"])
        .output()
        .expect("imp sim-serve");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("`left_e9` is not a joint"), "{stderr}");
    let out = imp()
        .args(["sim-serve", "--robot", "baxter", "--rate", "0"])
        .output()
        .expect("imp sim-serve");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--rate is 0"));
}

/// Plays a robot in this process that publishes `names` at 1 kHz and takes the left arm's
/// efforts while `imp run` drives it; after 500 commands joint `bad.0` reads `bad.1`.
fn run_against_bad_states(domain: u16, names: &[String], bad: (&str, f64)) -> String {
    use imp::backends::ros2::msg::Time;
    use imp::backends::ros2::{BridgeConfig, CommandMapping, RobotEndpoint};
    let mut cfg = BridgeConfig::new(names.to_vec());
    cfg.domain_id = Some(domain);
    cfg.loopback_only = true;
    cfg.node_name = "bad_robot".into();
    let left: Vec<String> = LEFT_CONTROLLER[1]
        .split(',')
        .filter(|j| names.iter().any(|n| n == j))
        .map(str::to_string)
        .collect();
    cfg.commands = CommandMapping::effort_controller(left);
    let mut robot = RobotEndpoint::new(&cfg).expect("robot endpoint");
    let dir = tmp(&format!("bad-{domain}"));
    let mut run = start_ros2_run(domain, &dir.join("ros2"), "10", "effort");
    let n = names.len();
    let (mut q, qd) = (vec![0.0; n], vec![0.0; n]);
    let i_bad = names.iter().position(|j| j == bad.0);
    let start = Instant::now();
    let mut k: u64 = 0;
    while run.try_wait().expect("wait").is_none() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "imp run did not stop"
        );
        // Good states until the bridge has sent 0.5 s of commands, then bad ones (every one,
        // so that a burst cannot supersede the bad state with a good one).
        let _ = robot.take_commands();
        if robot.num_commands() >= 500
            && let Some(i) = i_bad
        {
            q[i] = bad.1;
        }
        let _ = robot.publish_state(Time::now(), &q, &qd, &[]);
        k += 1;
        ros2_support::sleep_until(start + Duration::from_millis(k));
    }
    let out = run.wait_with_output().expect("output");
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
    stderr
}

#[test]
fn issue_6_nan_or_unknown_joint_in_a_state_is_a_clear_error() {
    if reexec_in_netns(
        "issue_6_nan_or_unknown_joint_in_a_state_is_a_clear_error",
        Duration::from_secs(180),
    ) {
        return;
    }
    let model = imp::model::Model::from_urdf_file(&robots::baxter_urdf()).expect("Baxter model");
    // Issue 13: a joint no arm drives (here a bogus one) is ignored; a NaN on a driven joint
    // mid-run is a safe stop.
    let mut names: Vec<String> = model.dof_names().to_vec();
    names.push("bogus_joint".into());
    let stderr = run_against_bad_states(65, &names, ("left_e1", f64::NAN));
    assert!(stderr.contains("imp::ros2-bad-joint-state"), "{stderr}");
    assert!(stderr.contains("is NaN"), "{stderr}");
    assert!(stderr.contains("error[imp::safe-stop]"), "{stderr}");
    // A driven joint missing from the states: the run never starts, and the error names the
    // joint and the topic.
    names.retain(|j| j != "left_w2" && j != "bogus_joint");
    let stderr = run_against_bad_states(66, &names, ("", 0.0));
    assert!(
        stderr.contains("lacks joint `left_w2` (on `/joint_states`)"),
        "{stderr}"
    );
}

#[test]
fn issue_6_grip_actions_go_to_the_gripper_topic() {
    use imp::backends::ros2::bridge::{create_context, create_node, create_subscription};
    use imp::backends::ros2::msg::Float64MultiArray;
    if reexec_in_netns(
        "issue_6_grip_actions_go_to_the_gripper_topic",
        Duration::from_secs(180),
    ) {
        return;
    }
    const GRIP: &str = "tests/fixtures/ros2_grip.imp";
    const TOPIC: &str = "/robot/end_effector/left_gripper/command";
    let dir = tmp("grip");
    let context = create_context(67, true).expect("DDS");
    let mut node = create_node(&context, "gripper_listener").expect("node");
    let sub = create_subscription::<Float64MultiArray>(&mut node, TOPIC, 10).expect("sub");
    // The script's scene: sim-serve then simulates its robot block's armature.
    let robot = ["--scene", GRIP, LEFT_CONTROLLER[0], LEFT_CONTROLLER[1]];
    let serve = start_sim_serve(67, &dir, "effort", &robot);
    let grip_run = |extra: &[&str]| {
        let mut c = imp();
        c.args([
            "run",
            GRIP,
            "--backend",
            "ros2",
            "--quiet",
            "--loopback-only",
        ])
        .args(["--domain", "67"])
        .args(["--watchdog-ms", &WATCHDOG_MS.to_string()])
        .args(["--max-state-age-ms", &WATCHDOG_MS.to_string()])
        .args(extra);
        c
    };
    // Without a gripper topic the first grip stops the run with a clear message.
    let out = grip_run(&[]).output().expect("imp run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("imp::ros2-no-gripper-topic"), "{stderr}");
    assert!(stderr.contains("--gripper-topic"), "{stderr}");
    // With one, close (0) then open (1) arrive on it.
    let mut run = grip_run(&["--gripper-topic", TOPIC])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("imp run");
    // Taken while the run goes on: rustdds drops a reader's unread samples once their writer
    // has left (the bridge's participant ends with `imp run`).
    let mut got: Vec<Vec<f64>> = Vec::new();
    let drain = |got: &mut Vec<Vec<f64>>| loop {
        match sub.take() {
            Ok(Some((m, _))) => got.push(m.data),
            Ok(None) => break,
            Err(e) => panic!("cannot decode a gripper command: {e}"),
        }
    };
    let t0 = Instant::now();
    while run.try_wait().expect("wait").is_none() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "imp run did not finish"
        );
        drain(&mut got);
        std::thread::sleep(Duration::from_millis(250));
    }
    let out = run.wait_with_output().expect("output");
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    drain(&mut got);
    stop_sim_serve(serve, &dir);
    assert_eq!(got, [vec![0.0], vec![1.0]], "gripper commands");
    std::fs::remove_dir_all(&dir).ok();
}

/// The thesis's step-response script, `tasks/sysid_step.imp`, for its first 11 s: home, start
/// pose and the first 5 cm step of both hands at 500 N/m (from 8 s). The hands' response to the
/// step through sim-serve must match the built-in simulator's. Homing swings the arms fast, so
/// the comparison is of the step itself: x(t) − x(8 s) for each backend.
#[test]
fn issue_6_sysid_step_through_sim_serve_matches_sim() {
    if reexec_in_netns(
        "issue_6_sysid_step_through_sim_serve_matches_sim",
        Duration::from_secs(300),
    ) {
        return;
    }
    const SYSID: &str = "tasks/sysid_step.imp";
    let extra = ["--max-time", "11"];
    let dir = tmp("sysid-step");
    let sim_report = dir.join("sim");
    let out = imp()
        .args(["run", SYSID, "--quiet", "--decimate", "5", "--report"])
        .arg(&sim_report)
        .args(extra)
        .output()
        .expect("imp run --backend sim");
    assert!(
        out.status.success(),
        "sim run failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Both arms' joints, left then right: the script's arm order.
    let both = format!(
        "{},{}",
        LEFT_CONTROLLER[1],
        LEFT_CONTROLLER[1].replace("left", "right")
    );
    // The scene brings the script's armature (the robot block's, since issue 12; without it
    // sim-serve's arms are lighter and the steps differ by 17 mm).
    let robot = ["--scene", SYSID, "--effort-joints", &both];
    let serve = start_sim_serve(64, &dir, "effort", &robot);
    let ros_report = dir.join("ros2");
    let run = start_ros2_run_of(SYSID, &extra, 64, &ros_report, "5", "effort");
    let out = wait_bounded(run, Duration::from_secs(180), "imp run --backend ros2");
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    let served = stop_sim_serve(serve, &dir);
    println!("{stderr}\nsim-serve: {served}");
    assert!(out.status.success(), "ros2 run failed: {stderr}");
    let summary = read_json(&ros_report.join("summary.json"));
    assert_eq!(summary["safety"]["safe_stop"], false, "{summary}");
    assert_eq!(summary["bridge"]["watchdog_trips"], 0, "{summary}");
    let bridge = read_json(&ros_report.join("bridge.json"));
    let published = bridge["num_commands_published"].as_u64().expect("count");
    assert_eq!(
        served["num_commands"].as_u64(),
        Some(published),
        "{bridge} {served}"
    );
    assert_eq!(bridge["num_publish_would_block"], 0, "{bridge}");
    assert_eq!(served["num_bad_commands"], 0, "{served}");
    let (hs, rs) = read_trace(&sim_report.join("trace.csv"));
    let (hr, rr) = read_trace(&ros_report.join("trace.csv"));
    for arm in ["left", "right"] {
        let col = format!("{arm}.x");
        let (xs, xr) = (column(&hs, &col), column(&hr, &col));
        let sim: Vec<(f64, f64)> = rs.iter().map(|r| (r[0], r[xs])).collect();
        let ros: Vec<(f64, f64)> = rr.iter().map(|r| (r[0], r[xr])).collect();
        let (s0, r0) = (interp(&sim, 8.0), interp(&ros, 8.0));
        let t_end = sim[sim.len() - 1].0.min(ros[ros.len() - 1].0);
        let step_sim = interp(&sim, t_end) - s0;
        assert!(
            step_sim > 0.03,
            "{arm}: the step moved the hand only {step_sim} m"
        );
        let mut max_err: f64 = 0.0;
        for &(t, x) in sim.iter().filter(|s| s.0 >= 8.0 && s.0 <= t_end) {
            max_err = max_err.max(((interp(&ros, t) - r0) - (x - s0)).abs());
        }
        println!("{arm}: step {step_sim:.4} m, max |dx_ros2 - dx_sim| {max_err:.5} m");
        // As in the short step test: a 20 ms stall at the step's peak speed is about 3 mm.
        assert!(
            max_err < 3e-3,
            "{arm}: step responses differ by {max_err} m"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
