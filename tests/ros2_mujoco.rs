//! Issue 13 end to end against an independent robot: a Franka Panda (example-robot-data URDF)
//! simulated by MuJoCo with gravity on, published through Cyclone DDS with simulation-time
//! stamps and its finger joints (`tests/peers/mujoco_robot.py`). `imp run --backend ros2
//! --compensate-gravity` moves the tool 10 cm in x, y and z; MuJoCo's own forward kinematics
//! must put it within 1 cm of the target, with every command accepted. Killing the robot
//! mid-run trips the watchdog within 2 periods, writes the trace and summary, and exits 1.
#![cfg(all(feature = "sim", feature = "ros2"))]

#[path = "support/robots.rs"]
mod robots;

mod ros2_support;

#[path = "support/mujoco_panda.rs"]
mod mujoco_panda;

use mujoco_panda::{
    JOINTS, READY, one_robot_at_a_time, python, root, spawn_robot, stop_robot, tmp,
};
use ros2_support::{reexec_in_netns, stderr_of, wait_bounded, wait_until};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

const WATCHDOG_MS: f64 = 150.0;
/// The MuJoCo peer's table 2 cm below the tool and its wrist sensor on `/ft/wrench`.
const TABLE_SENSOR: [&str; 6] = [
    "--table-gap",
    "0.02",
    "--wrench-topic",
    "/ft/wrench",
    "--wrench-frame",
    "panda_link7",
];

fn script(dir: &Path) -> PathBuf {
    script_with(dir, "")
}

/// The reach script; `robot_extra` goes at the end of its robot block.
fn script_with(dir: &Path, robot_extra: &str) -> PathBuf {
    let q: Vec<String> = READY.iter().map(|v| v.to_string()).collect();
    let text = format!(
        r#"robot panda = urdf("{uri}") {{
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    rate 1 kHz
    start hand = [{q}] rad
{robot_extra}
}}
element hold = cartesian(hand) {{
    stiffness diag(800 N/m, 800 N/m, 800 N/m, 30 Nm/rad, 30 Nm/rad, 30 Nm/rad)
    damping   diag(60 Ns/m, 60 Ns/m, 60 Ns/m, 2 Nms/rad, 2 Nms/rad, 2 Nms/rad)
    reference start
}}
element posture = joint(hand) {{
    # A soft posture: at 2 Nm/rad it pulls the tool back toward the start by 8 mm.
    stiffness 0.5 Nm/rad
    damping 1 Nms/rad
    reference start
}}
task reach {{
    phase settle for 0.5 s {{ add hold, posture }}
    phase reach for 3 s {{ move hold.reference by [10 cm, 10 cm, 10 cm] over 2 s }}
}}
"#,
        uri = robots::PANDA_URI,
        q = q.join(", ")
    );
    let path = dir.join("reach.imp");
    std::fs::write(&path, text).expect("script");
    path
}

/// Starts the MuJoCo robot at the ready pose and waits for its ready line.
fn start_robot(py: &Path, domain: u16, dir: &Path) -> Child {
    spawn_robot(py, domain, dir, &[])
}

/// `imp run --backend ros2 --compensate-gravity` with the tests' watchdog and state age.
fn start_run(script: &Path, domain: u16, report: &Path) -> Child {
    let ms = WATCHDOG_MS.to_string();
    mujoco_panda::start_run(
        script,
        domain,
        report,
        &[
            "--compensate-gravity",
            "--watchdog-ms",
            &ms,
            "--max-state-age-ms",
            &ms,
        ],
    )
}

/// `imp run --backend ros2` with no bridge settings on the command line (they come from the
/// script's `bridge ros2` block); only `--loopback-only`, which the block does not carry.
fn start_run_from_block(script: &Path, report: &Path) -> Child {
    let mut c = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut c);
    c.current_dir(root())
        .arg("run")
        .arg(script)
        .args(["--backend", "ros2", "--quiet", "--loopback-only"])
        .args(["--decimate", "1"])
        .arg("--report")
        .arg(report)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("imp run")
}

#[test]
fn issue_13_panda_in_mujoco_reaches_10_cm_in_xyz_within_1_cm() {
    let _one_at_a_time = one_robot_at_a_time();
    let py = python();
    if reexec_in_netns(
        "issue_13_panda_in_mujoco_reaches_10_cm_in_xyz_within_1_cm",
        Duration::from_secs(240),
    ) {
        return;
    }
    let dir = tmp("reach");
    let robot = start_robot(&py, 81, &dir);
    let report = dir.join("report");
    let out = wait_bounded(
        start_run(&script(&dir), 81, &report),
        Duration::from_secs(90),
        "imp run",
    );
    let stderr = stderr_of(&out);
    let served = stop_robot(robot, &dir);
    println!("{stderr}\nMuJoCo robot: {served}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let bridge: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("bridge.json")).expect("bridge"))
            .expect("JSON");
    // Every command accepted: the default joint order is the controller's 7 joints.
    assert_eq!(served["num_refused"], 0, "{served}");
    assert_eq!(
        served["num_commands"], bridge["num_commands_published"],
        "{served} {bridge}"
    );
    // Sim-time stamps and the two finger joints did not get in the way.
    assert_eq!(bridge["num_states_stale"], 0, "{bridge}");
    assert!(bridge["stamp_offset_s"].as_f64() > Some(1e9), "{bridge}");
    assert_eq!(
        bridge["ignored_joints"],
        serde_json::json!(["panda_finger_joint1", "panda_finger_joint2"])
    );
    assert_reached(&served);
    std::fs::remove_dir_all(&dir).ok();
}

/// MuJoCo's own forward kinematics put the tool within 1 cm of 10 cm in x, y and z.
fn assert_reached(served: &serde_json::Value) {
    let v = |key: &str| -> Vec<f64> {
        served[key]
            .as_array()
            .expect("tip")
            .iter()
            .map(|x| x.as_f64().expect("number"))
            .collect()
    };
    let (start, end) = (v("tip_start"), v("tip"));
    let err: f64 = (0..3)
        .map(|k| (end[k] - (start[k] + 0.1)).powi(2))
        .sum::<f64>()
        .sqrt();
    println!(
        "MuJoCo tip: start {start:?}, end {end:?}, {:.2} mm from the target",
        err * 1e3
    );
    assert!(err < 0.01, "the tool is {err} m from the target");
}

#[test]
fn issue_13_bridge_block_alone_configures_the_run() {
    let _one_at_a_time = one_robot_at_a_time();
    let py = python();
    if reexec_in_netns(
        "issue_13_bridge_block_alone_configures_the_run",
        Duration::from_secs(240),
    ) {
        return;
    }
    let dir = tmp("block");
    // Nothing on the default domain or topics: the run finds this robot only through the block.
    let robot = spawn_robot(
        &py,
        83,
        &dir,
        &[
            "--state-topic",
            "/panda/joint_states",
            "--command-topic",
            "/panda/effort_controller/commands",
        ],
    );
    let order: Vec<String> = JOINTS.split(',').map(|j| format!("\"{j}\"")).collect();
    let block = format!(
        r#"    compensate gravity
    bridge ros2 {{
        domain 83
        state_topic "/panda/joint_states"
        effort_topic "/panda/effort_controller/commands"
        effort_joints [{order}]
        watchdog {WATCHDOG_MS} ms
        max_state_age {WATCHDOG_MS} ms
        start_tolerance 0.05 rad
        require_joint "panda_finger_joint2"
    }}"#,
        order = order.join(", ")
    );
    let report = dir.join("report");
    let out = wait_bounded(
        start_run_from_block(&script_with(&dir, &block), &report),
        Duration::from_secs(90),
        "imp run",
    );
    let stderr = stderr_of(&out);
    let served = stop_robot(robot, &dir);
    println!("{stderr}\nMuJoCo robot: {served}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let bridge: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("bridge.json")).expect("bridge"))
            .expect("JSON");
    assert_eq!(served["num_refused"], 0, "{served}");
    assert_eq!(
        served["num_commands"], bridge["num_commands_published"],
        "{served} {bridge}"
    );
    assert!(
        stderr.contains("/panda/effort_controller/commands"),
        "the end-of-run line names the block's topic: {stderr}"
    );
    // The block's topic and joint order (the reach itself is the test above's; under load the
    // loop's skipped ticks make it slower, which is not what this test is about).
    assert_eq!(
        bridge["command_topics"],
        serde_json::json!([{
            "topic": "/panda/effort_controller/commands",
            "joints": JOINTS.split(',').collect::<Vec<_>>(),
        }]),
        "{bridge}"
    );
    assert!(served["num_commands"].as_u64() > Some(100), "{served}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_13_killed_mujoco_robot_trips_the_watchdog() {
    let _one_at_a_time = one_robot_at_a_time();
    let py = python();
    if reexec_in_netns(
        "issue_13_killed_mujoco_robot_trips_the_watchdog",
        Duration::from_secs(240),
    ) {
        return;
    }
    let dir = tmp("kill");
    let mut robot = start_robot(&py, 82, &dir);
    let report = dir.join("report");
    let run = start_run(&script(&dir), 82, &report);
    let trace = report.join("trace.csv");
    assert!(
        wait_until(Duration::from_secs(60), || {
            std::fs::read_to_string(&trace).is_ok_and(|s| s.lines().count() > 1500)
        }),
        "the run did not get going"
    );
    robot.kill().expect("SIGKILL the robot");
    let _ = robot.wait();
    let out = wait_bounded(run, Duration::from_secs(30), "imp run");
    let stderr = stderr_of(&out);
    println!("{stderr}");
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("imp::ros2-watchdog"), "{stderr}");
    assert!(report.join("summary.json").exists());
    // The trace ends within 2 watchdog periods of the last new state.
    let text = std::fs::read_to_string(&trace).expect("trace");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let q = header
        .iter()
        .position(|h| *h == "q.panda_joint2")
        .expect("q column");
    let rows: Vec<(f64, String)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap_or(f64::NAN), f[q].to_string())
        })
        .collect();
    let last_change = rows
        .windows(2)
        .rposition(|w| w[1].1 != w[0].1)
        .expect("q changed")
        + 1;
    let gap = rows[rows.len() - 1].0 - rows[last_change].0;
    println!("trace ran {gap:.3} s past the last new state");
    assert!(gap <= 2.0 * WATCHDOG_MS / 1e3, "{gap} s");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_13_required_joint_absent_stops_before_motion() {
    let _one_at_a_time = one_robot_at_a_time();
    let py = python();
    if reexec_in_netns(
        "issue_13_required_joint_absent_stops_before_motion",
        Duration::from_secs(240),
    ) {
        return;
    }
    let dir = tmp("require");
    let robot = start_robot(&py, 84, &dir);
    let report = dir.join("report");
    let mut run = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut run);
    let child = run
        .current_dir(root())
        .arg("run")
        .arg(script(&dir))
        .args(["--backend", "ros2", "--quiet", "--loopback-only"])
        .args(["--domain", "84", "--compensate-gravity"])
        .args(["--watchdog-ms", &WATCHDOG_MS.to_string()])
        .args(["--max-state-age-ms", &WATCHDOG_MS.to_string()])
        // The finger is on the wire (ignored, but present); the tool changer is not.
        .args(["--require-joint", "panda_finger_joint1"])
        .args(["--require-joint", "tool_changer_joint"])
        .arg("--report")
        .arg(&report)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("imp run");
    let out = wait_bounded(child, Duration::from_secs(90), "imp run");
    let stderr = stderr_of(&out);
    let served = stop_robot(robot, &dir);
    println!("{stderr}\nMuJoCo robot: {served}");
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("imp::ros2-missing-joint"), "{stderr}");
    assert!(stderr.contains("`tool_changer_joint`"), "{stderr}");
    assert!(!stderr.contains("`panda_finger_joint1`;"), "{stderr}");
    assert!(stderr.contains("help:"), "{stderr}");
    // Not a single command reached the robot.
    assert_eq!(served["num_commands"], 0, "{served}");
    assert_eq!(served["num_refused"], 0, "{served}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The Panda pressing its tool down onto a MuJoCo table 2 cm below it (a 5 cm move of the
/// spring's reference), its wrist force from the bridge block's `wrench_topic`.
fn press_script(dir: &Path, domain: u16) -> PathBuf {
    let q: Vec<String> = READY.iter().map(|v| v.to_string()).collect();
    let text = format!(
        r#"robot panda = urdf("{uri}") {{
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    rate 1 kHz
    start hand = [{q}] rad
    compensate gravity
    bridge ros2 {{
        domain {domain}
        wrench_topic hand = "/ft/wrench"
        watchdog {WATCHDOG_MS} ms
        max_state_age {WATCHDOG_MS} ms
    }}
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
probe press = tip_force(hand).z
task press {{
    phase settle for 0.5 s {{ add hold, posture }}
    phase press for 3 s {{ move hold.reference by [0, 0, -5 cm] over 1 s }}
}}
"#,
        uri = robots::PANDA_URI,
        q = q.join(", ")
    );
    let path = dir.join(format!("press{domain}.imp"));
    std::fs::write(&path, text).expect("script");
    path
}

/// Rows `(t, probe.press)` of a trace.
fn press_rows(trace: &Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(trace).expect("trace");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == "probe.press")
        .expect("probe column");
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
            (num(f[0]), num(f[k]))
        })
        .collect()
}

#[test]
fn issue_13_mujoco_table_force_reaches_tip_force_and_a_stale_sensor_trips_the_watchdog() {
    let _one_at_a_time = one_robot_at_a_time();
    let py = python();
    if reexec_in_netns(
        "issue_13_mujoco_table_force_reaches_tip_force_and_a_stale_sensor_trips_the_watchdog",
        Duration::from_secs(300),
    ) {
        return;
    }
    let dir = tmp("press");
    let sensor = TABLE_SENSOR;
    let robot = spawn_robot(&py, 85, &dir, &sensor);
    let report = dir.join("report");
    let out = wait_bounded(
        start_run_from_block(&press_script(&dir, 85), &report),
        Duration::from_secs(90),
        "imp run",
    );
    let stderr = stderr_of(&out);
    let served = stop_robot(robot, &dir);
    println!("{stderr}\nMuJoCo robot: {served}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let mujoco_z = served["contact_force_world_median"][2]
        .as_f64()
        .unwrap_or_else(|| panic!("no contact force: {served}"));
    let rows = press_rows(&report.join("trace.csv"));
    let end = rows.last().expect("rows").0;
    // The peer's window: 0.5 s ending 0.1 s before the task's end (0.3 s before its last
    // command, which comes after imp's 0.2 s end-of-run hold). Medians: on a loaded machine
    // the contact chatters for a few steps now and then (0 N, then 50 N), and two means over
    // windows a few steps apart differ by more than the sensor's error.
    let mut last: Vec<f64> = rows
        .iter()
        .filter(|(t, _)| *t > end - 0.6 && *t <= end - 0.1)
        .map(|r| r.1)
        .collect();
    last.sort_by(f64::total_cmp);
    // An empty window is NaN, which the bound below rejects.
    let imp_z = last.get(last.len() / 2).copied().unwrap_or(f64::NAN);
    println!(
        "table force on the tool, median over 0.5 s before the end: MuJoCo {mujoco_z:.3} N (mean {:.3} N), imp tip_force {imp_z:.3} N",
        served["contact_force_world"][2]
            .as_f64()
            .unwrap_or(f64::NAN)
    );
    // The spring pushes 3 cm past the table top at 800 N/m: about 24 N, less what the posture
    // and the contact's give take.
    assert!(mujoco_z > 10.0, "the tool does not press: {mujoco_z} N");
    assert!(
        (imp_z - mujoco_z).abs() < 0.05 * mujoco_z,
        "imp reads {imp_z} N, MuJoCo {mujoco_z} N"
    );
    // The same with a sensor that goes silent 1.5 s after the first command.
    let silent: Vec<&str> = sensor
        .iter()
        .copied()
        .chain(["--wrench-for", "1.5"])
        .collect();
    let robot = spawn_robot(&py, 86, &dir, &silent);
    let report = dir.join("report-silent");
    let out = wait_bounded(
        start_run_from_block(&press_script(&dir, 86), &report),
        Duration::from_secs(90),
        "imp run",
    );
    let stderr = stderr_of(&out);
    let served = stop_robot(robot, &dir);
    println!("{stderr}\nMuJoCo robot: {served}");
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("no fresh wrench on `/ft/wrench`"),
        "{stderr}"
    );
    assert!(stderr.contains("imp::ros2-watchdog"), "{stderr}");
    let rows = press_rows(&report.join("trace.csv"));
    let end = rows.last().expect("rows").0;
    assert!(
        end > 1.0 && end < 3.5,
        "the run stopped at {end} s, not after the sensor went silent"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// [`press_script`]'s robot with a force element: it lowers the tool onto the MuJoCo table
/// until the bridge's WrenchStamped reads 3 N, then holds 10 N and wipes ±3 cm along y.
fn force_script(dir: &Path, domain: u16) -> PathBuf {
    let text = std::fs::read_to_string(press_script(dir, domain)).expect("press script");
    let head = &text[..text.find("probe press").expect("probe line")];
    let text = format!(
        r#"{head}element f_press = force(hold) {{
    target 10 N  direction [0, 0, -1]  admittance 20 mm/s/N  max_speed 1.5 cm/s  max_travel 6 cm
}}
probe press = tip_force(hand).z
task press {{
    phase settle for 0.5 s {{ add hold, posture }}
    phase touch until press > 3 N timeout 5 s {{
        add f_press
        on timeout fail "the tool never touched the table"
    }}
    phase load for 1 s {{ }}
    phase hold for 2 s {{ }}
    phase wipe for 3 s {{ oscillate hold.reference amplitude 3 cm at 0.5 Hz along [0, 1, 0] ramp 0.5 s }}
}}
"#
    );
    let path = dir.join(format!("force{domain}.imp"));
    std::fs::write(&path, text).expect("script");
    path
}

#[test]
fn issue_23_a_force_element_holds_10_n_on_the_mujoco_table() {
    let _one_at_a_time = one_robot_at_a_time();
    let py = python();
    if reexec_in_netns(
        "issue_23_a_force_element_holds_10_n_on_the_mujoco_table",
        Duration::from_secs(300),
    ) {
        return;
    }
    let dir = tmp("force");
    let sensor = TABLE_SENSOR;
    let robot = spawn_robot(&py, 87, &dir, &sensor);
    let report = dir.join("report");
    let out = wait_bounded(
        start_run_from_block(&force_script(&dir, 87), &report),
        Duration::from_secs(120),
        "imp run",
    );
    let stderr = stderr_of(&out);
    let served = stop_robot(robot, &dir);
    println!("{stderr}\nMuJoCo robot: {served}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(report.join("summary.json")).expect("summary"),
    )
    .expect("summary json");
    let stat = |phase: &str, what: &str| {
        summary["probes"]["press"]["per_phase"][phase][what]
            .as_f64()
            .unwrap_or_else(|| panic!("no {what} for {phase}: {summary}"))
    };
    let (hold, wipe) = (stat("hold", "mean"), stat("wipe", "mean"));
    println!(
        "MuJoCo table, force element at 10 N: hold mean {hold:.2} N ({:.2}..{:.2}), wipe mean {wipe:.2} N ({:.2}..{:.2})",
        stat("hold", "min"),
        stat("hold", "max"),
        stat("wipe", "min"),
        stat("wipe", "max")
    );
    assert!((hold - 10.0).abs() < 1.0, "hold mean {hold} N");
    assert!((wipe - 10.0).abs() < 1.0, "wipe mean {wipe} N");
    std::fs::remove_dir_all(&dir).ok();
}
