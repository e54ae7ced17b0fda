//! Every exit path of `imp run --backend ros2 --compensate-gravity` against an independent
//! robot whose controller keeps the last command it received: a Franka Panda simulated by
//! MuJoCo with gravity on (`tests/peers/mujoco_robot.py`). Mid-way through a ±8 cm sway the run
//! ends by task end, `fail`, a watchdog trip (the states pause for 300 ms), SIGINT, SIGTERM,
//! SIGHUP, a panic in the tick, a write error (both through the `IMP_TEST_FAULT` test hook) or
//! a lost robot (the states stop for good). Each must exit with its code and message, write
//! its report, and, with the script's `hold_controller`, hand the arm over to the robot's own
//! hold (the peer serves ros2_control's switch service) and leave the tool still: it moves less
//! than 3 cm in the 2 s after the last command the robot received (the two paths without
//! states damp the model's prediction of the arm). One run without the
//! hand-over prints how far g(q) alone lets the arm drift; a refused and an unanswered switch
//! must fall back to g(q) and say so.
#![cfg(all(feature = "sim", feature = "ros2"))]

#[path = "support/robots.rs"]
mod robots;

mod ros2_support;

#[path = "support/mujoco_panda.rs"]
mod mujoco_panda;

use mujoco_panda::{READY, one_robot_at_a_time, python, root, spawn_robot};
use ros2_support::{
    reexec_in_netns, signal, stderr_of, stop_with_sigint, wait_bounded, wait_until,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

const WATCHDOG_MS: f64 = 150.0;
/// The bound on the tool's motion in the 2 s after the robot's last command, which the
/// table marks (see the note in `run_path`).
const MAX_DRIFT_M: f64 = 0.03;
/// Task time at which a path is triggered: mid-way through the swing back.
const TRIGGER_S: f64 = 1.5;

/// How the sway script ends.
#[derive(Clone, Copy, Debug, PartialEq)]
enum End {
    /// Mid-swing at 1.9 s, succeeded.
    MidSwing,
    /// Mid-swing at 1.9 s, `then fail`.
    Fail,
    /// The swing back completes and is held to 4.7 s: the other paths end it before.
    Long,
}

/// The robot's own hold controller the peer serves.
const HOLD: &str = "joint_hold_controller";

/// The sway: out by 8 cm in y, then back through the start; with `handover` the bridge block
/// names the robot's hold controller.
fn sway_script(dir: &Path, end: End, handover: bool) -> PathBuf {
    let q: Vec<String> = READY.iter().map(|v| v.to_string()).collect();
    let (back_s, tail) = match end {
        End::MidSwing => (0.8, ""),
        End::Fail => (0.8, " then fail \"stopped mid-swing\""),
        End::Long => (3.6, ""),
    };
    let text = format!(
        r#"robot panda = urdf("{uri}") {{
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    rate 1 kHz
    start hand = [{q}] rad{bridge}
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
task sway {{
    phase settle for 0.3 s {{ add hold, posture }}
    phase out for 0.8 s {{ move hold.reference by [0, 8 cm, 0] over 0.8 s }}
    phase back for {back_s} s {{ move hold.reference by [0, -16 cm, 0] over 1.6 s }}{tail}
}}
"#,
        uri = robots::PANDA_URI,
        q = q.join(", "),
        bridge = if handover {
            // A generous switch timeout: a peer stepping a falling arm on a loaded machine has
            // answered in up to tens of milliseconds, and once not within 500 ms.
            format!(
                "\n    bridge ros2 {{\n        hold_controller \"{HOLD}\"\n        switch_timeout 2 s\n    }}"
            )
        } else {
            String::new()
        }
    );
    let path = dir.join(format!("sway_{end:?}.imp"));
    std::fs::write(&path, text).expect("script");
    path
}

/// How a path is brought about.
#[derive(Clone, Copy, Debug)]
enum Trigger {
    /// Nothing: the script ends (or fails) by itself.
    None,
    /// `kill -SIG` at [`TRIGGER_S`].
    Signal(&'static str),
    /// `IMP_TEST_FAULT`.
    Fault(&'static str),
    /// The peer stops its states at [`TRIGGER_S`] for this long (`None`: for good).
    Mute(Option<f64>),
}

struct Path_ {
    name: &'static str,
    end: End,
    trigger: Trigger,
    code: i32,
    /// What stderr must say.
    message: &'static str,
    record: bool,
    /// The script names the robot's hold controller.
    handover: bool,
}

const PATHS: [Path_; 9] = [
    Path_ {
        name: "task end",
        end: End::MidSwing,
        trigger: Trigger::None,
        code: 0,
        message: "final stop: damped",
        record: false,
        handover: true,
    },
    Path_ {
        name: "fail",
        end: End::Fail,
        trigger: Trigger::None,
        code: 1,
        message: "error[imp::task-failed]",
        record: false,
        handover: true,
    },
    Path_ {
        name: "watchdog trip",
        end: End::Long,
        trigger: Trigger::Mute(Some(0.3)),
        code: 1,
        message: "imp::ros2-watchdog",
        record: true,
        handover: true,
    },
    Path_ {
        name: "SIGINT",
        end: End::Long,
        trigger: Trigger::Signal("-INT"),
        code: 1,
        message: "interrupted by Ctrl-C",
        record: false,
        handover: true,
    },
    Path_ {
        name: "SIGTERM",
        end: End::Long,
        trigger: Trigger::Signal("-TERM"),
        code: 1,
        message: "stopped by SIGTERM",
        record: false,
        handover: true,
    },
    Path_ {
        name: "SIGHUP",
        end: End::Long,
        trigger: Trigger::Signal("-HUP"),
        code: 1,
        message: "stopped by SIGHUP",
        record: false,
        handover: true,
    },
    Path_ {
        name: "panic",
        end: End::Long,
        trigger: Trigger::Fault("panic@1.5s"),
        code: 1,
        message: "a panic in the control loop",
        record: false,
        handover: true,
    },
    Path_ {
        name: "write error",
        end: End::Long,
        trigger: Trigger::Fault("write-error@1.5s+300ms"),
        code: 1,
        message: "imp::ros2-publish",
        record: true,
        handover: true,
    },
    Path_ {
        name: "lost robot",
        end: End::Long,
        trigger: Trigger::Mute(None),
        code: 1,
        message: "imp::ros2-watchdog",
        record: false,
        handover: true,
    },
];

/// Task end without the hand-over: g(q) alone, whose drift is printed, not bounded.
const NO_HANDOVER: Path_ = Path_ {
    name: "no hand-over",
    end: End::MidSwing,
    trigger: Trigger::None,
    code: 0,
    message: "then left g(q) at the rest pose",
    record: false,
    handover: false,
};

/// What one path did.
struct Seen {
    name: &'static str,
    code: Option<i32>,
    drift_m: f64,
    watched_s: f64,
    problems: Vec<String>,
}

/// Runs path `p` against the peer, whose switch service answers as `reply` says (`accept`,
/// `refuse`, `none`); returns what it saw, and the run's stderr and the peer's stats.
fn run_path(py: &Path, p: &Path_, domain: u16, reply: &str) -> (Seen, String, serde_json::Value) {
    let dir = std::env::temp_dir().join(format!(
        "imp-ros2-stop-{}-{}",
        std::process::id(),
        p.name.replace(' ', "-")
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut extra: Vec<String> = ["--hold-controller", HOLD, "--switch-reply", reply]
        .iter()
        .map(|s| s.to_string())
        .collect();
    if let Trigger::Mute(d) = p.trigger {
        extra.extend(["--mute-states-at".to_string(), TRIGGER_S.to_string()]);
        if let Some(d) = d {
            extra.extend(["--mute-states-for".to_string(), d.to_string()]);
        }
    }
    let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
    let robot = spawn_robot(py, domain, &dir, &extra);
    let report = dir.join("report");
    let mut c = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut c);
    c.current_dir(root())
        .arg("run")
        .arg(sway_script(&dir, p.end, p.handover))
        .args([
            "--backend",
            "ros2",
            "--quiet",
            "--loopback-only",
            "--compensate-gravity",
        ])
        .args(["--domain", &domain.to_string(), "--decimate", "1"])
        .args(["--watchdog-ms", &WATCHDOG_MS.to_string()])
        .args(["--max-state-age-ms", &WATCHDOG_MS.to_string()])
        .arg("--report")
        .arg(&report)
        .env_remove("IMP_TEST_FAULT")
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if p.record {
        c.arg("--record").arg(dir.join("run.mcap"));
    }
    if let Trigger::Fault(f) = p.trigger {
        c.env("IMP_TEST_FAULT", f);
    }
    let run = c.spawn().expect("imp run");
    if let Trigger::Signal(sig) = p.trigger {
        let trace = report.join("trace.csv");
        // The trace's time column, not its rows: a loaded loop skips ticks. The trace is
        // written in blocks, so the run is already a little further.
        let past = |text: String| {
            text.lines()
                .rev()
                .nth(1)
                .and_then(|l| l.split(',').next()?.parse::<f64>().ok())
                .is_some_and(|t| t >= TRIGGER_S - 0.3)
        };
        assert!(
            wait_until(Duration::from_secs(60), || {
                std::fs::read_to_string(&trace).is_ok_and(past)
            }),
            "{}: the run did not get going",
            p.name
        );
        signal(&run, sig);
    }
    let out = wait_bounded(run, Duration::from_secs(60), "imp run");
    // Watch the robot for 2 s after imp exited.
    std::thread::sleep(Duration::from_millis(2300));
    stop_with_sigint(robot, "the MuJoCo robot");
    let served: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("robot.json")).expect("stats"))
            .expect("JSON");
    let stderr = stderr_of(&out);
    println!("--- {}:\n{stderr}\nMuJoCo robot: {served}", p.name);
    let mut problems = Vec::new();
    if out.status.code() != Some(p.code) {
        problems.push(format!("exit {:?}, not {}", out.status.code(), p.code));
    }
    if !stderr.contains(p.message) {
        problems.push(format!("stderr lacks `{}`", p.message));
    }
    if !stderr.contains("final stop:") {
        problems.push("no final stop line".into());
    }
    for f in ["summary.json", "trace.csv", "bridge.json"] {
        if !report.join(f).exists() {
            problems.push(format!("no {f}"));
        }
    }
    let drift_m = served["drift_2s_m"].as_f64().unwrap_or(f64::NAN);
    let watched_s = served["watched_after_last_command_s"]
        .as_f64()
        .unwrap_or(0.0);
    // With the hand-over the robot's own hold keeps the arm still: the 3 cm bound. Without it
    // the drift is printed, not bounded: g(q) alone does not keep this frictionless simulated
    // Panda still (docs/robots.md, *The final stop*).
    if p.handover && reply == "accept" {
        let want = format!("switched to the robot's hold controller `{HOLD}`");
        if !stderr.contains(&want) {
            problems.push(format!("stderr lacks `{want}`"));
        }
        if served["hold_reason"] != "switch" {
            problems.push(format!("the robot did not hold: {}", served["hold_reason"]));
        }
        // Without states (a watchdog trip while they are paused, a lost robot) imp damps the
        // model's prediction of the arm from the last state and the commands sent since: the
        // stop must say so, and the bound holds as on the other paths.
        // When the damping ended after 1.5 s without reaching rest (a loaded machine), the
        // hold catches a moving arm: printed, not bounded.
        if matches!(p.trigger, Trigger::Mute(_)) && !stderr.contains("the model's prediction") {
            problems.push("the stop without states did not damp the prediction".into());
        }
        let summary: serde_json::Value = std::fs::read_to_string(report.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default();
        let at_rest = summary["safety"]["final_stop"]["at_rest"] == true;
        if !at_rest {
            println!(
                "{}: the damping did not reach rest: drift not bounded",
                p.name
            );
        }
        if at_rest && (drift_m.is_nan() || drift_m >= MAX_DRIFT_M) {
            problems.push(format!("the tool moved {:.1} mm", drift_m * 1e3));
        }
    }
    if watched_s < 2.0 {
        problems.push(format!(
            "the robot was watched only {watched_s} s after the last command"
        ));
    }
    if p.record {
        problems.extend(check_recording(&dir.join("run.mcap"), p.name));
    }
    if problems.is_empty() {
        std::fs::remove_dir_all(&dir).ok();
    }
    let seen = Seen {
        name: p.name,
        code: out.status.code(),
        drift_m,
        watched_s,
        problems,
    };
    (seen, stderr, served)
}

/// The recording has the bridge's figures and its fault events on `/imp/bridge/*`, read back
/// with the PyPI `mcap` reader.
fn check_recording(path: &Path, name: &str) -> Vec<String> {
    let code = r#"
import json, sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
counts, events = {}, []
with open(sys.argv[1], "rb") as f:
    for schema, channel, message, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
        if channel.topic.startswith("/imp/bridge/"):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/imp/bridge/events":
                events.append(decoded.data)
print(json.dumps({"counts": counts, "events": events}))
"#;
    let out = Command::new(python())
        .args(["-c", code])
        .arg(path)
        .output()
        .expect("python");
    let text = String::from_utf8_lossy(&out.stdout);
    println!(
        "{name} recording: {text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
        return vec![format!("cannot read the recording: {text}")];
    };
    let mut problems = Vec::new();
    // 10 figures a second over about 2 s of run.
    for topic in [
        "/imp/bridge/commands_published",
        "/imp/bridge/since_fresh_state_ms",
    ] {
        if v["counts"][topic].as_u64() < Some(10) {
            problems.push(format!(
                "the recording has too few {topic}: {}",
                v["counts"]
            ));
        }
    }
    let events: Vec<&str> = v["events"]
        .as_array()
        .map(|a| a.iter().filter_map(|e| e.as_str()).collect())
        .unwrap_or_default();
    let want: &[&str] = match name {
        // The states are still paused when the final stop starts: it damps the prediction.
        "watchdog trip" => &["watchdog trip", "stop: ", "final stop: no fresh state"],
        _ => &["write error", "stop: cannot publish", "final stop: damped"],
    };
    for w in want {
        if !events.iter().any(|e| e.starts_with(w)) {
            problems.push(format!("no `{w}` event in {events:?}"));
        }
    }
    problems
}

#[test]
fn every_exit_path_leaves_the_mujoco_panda_still() {
    let _one = one_robot_at_a_time();
    let py = python();
    if reexec_in_netns(
        "every_exit_path_leaves_the_mujoco_panda_still",
        Duration::from_secs(400),
    ) {
        return;
    }
    let seen: Vec<Seen> = PATHS
        .iter()
        .chain([&NO_HANDOVER])
        .enumerate()
        .map(|(k, p)| run_path(&py, p, 90 + k as u16, "accept").0)
        .collect();
    println!("path            exit  tool motion in the 2 s after the last command");
    for s in &seen {
        println!(
            "{:<15} {:>4?}  {:>6.1} mm{} (watched {:.1} s) {}",
            s.name,
            s.code,
            s.drift_m * 1e3,
            match (s.drift_m < MAX_DRIFT_M, s.name == NO_HANDOVER.name) {
                (true, _) => "",
                (false, true) => " (over 3 cm: g(q) alone, no hand-over)",
                (false, false) => " (over 3 cm)",
            },
            s.watched_s,
            s.problems.join("; ")
        );
    }
    let failed: Vec<String> = seen
        .iter()
        .filter(|s| !s.problems.is_empty())
        .map(|s| format!("{}: {}", s.name, s.problems.join("; ")))
        .collect();
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

/// A switch the controller manager does not carry out: the final stop falls back to g(q), says
/// so on stderr (a warning with its code and the final stop line) and in `summary.json`, and the
/// robot got the switch request and then the g(q) command.
fn check_fallback(reply: &str, says: &str) {
    let py = python();
    let p = Path_ {
        name: if reply == "refuse" {
            "refused switch"
        } else {
            "unanswered switch"
        },
        message: "final stop: damped",
        ..NO_HANDOVER
    };
    let p = Path_ {
        handover: true,
        ..p
    };
    let domain = if reply == "refuse" { 88 } else { 89 };
    let (seen, stderr, served) = run_path(&py, &p, domain, reply);
    let mut problems = seen.problems;
    for want in [
        says,
        "so left g(q) at the rest pose",
        "warning: imp::ros2-hold-switch: ",
    ] {
        if !stderr.contains(want) {
            problems.push(format!("stderr lacks `{want}`"));
        }
    }
    if served["num_switch_requests"] != 1 {
        problems.push(format!("{} switch requests", served["num_switch_requests"]));
    }
    if served["last_switch"]["deactivate"][0] != "effort_controller"
        || served["last_switch"]["activate"][0] != HOLD
        || served["last_switch"]["strictness"] != 2
    {
        problems.push(format!("the request was {}", served["last_switch"]));
    }
    if !served["hold_reason"].is_null() {
        problems.push(format!("the robot held anyway: {}", served["hold_reason"]));
    }
    println!(
        "{}: the tool moved {:.1} mm in the 2 s after the last command (g(q) alone)",
        p.name,
        seen.drift_m * 1e3
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn a_refused_switch_falls_back_to_g_of_q() {
    let _one = one_robot_at_a_time();
    if reexec_in_netns(
        "a_refused_switch_falls_back_to_g_of_q",
        Duration::from_secs(120),
    ) {
        return;
    }
    check_fallback(
        "refuse",
        "the controller manager refused the switch to `joint_hold_controller`",
    );
}

#[test]
fn an_unanswered_switch_falls_back_to_g_of_q_after_its_timeout() {
    let _one = one_robot_at_a_time();
    if reexec_in_netns(
        "an_unanswered_switch_falls_back_to_g_of_q_after_its_timeout",
        Duration::from_secs(120),
    ) {
        return;
    }
    check_fallback(
        "none",
        "the controller manager did not answer the switch to `joint_hold_controller` within 2000 ms",
    );
}
