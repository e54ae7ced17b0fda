//! A script's inputs on the ROS 2 backend, end to end over real DDS in a network namespace:
//! `imp sim-serve` plays the Panda, a Cyclone DDS peer (tests/peers/cyclone_peer.py `inputs`)
//! publishes the operator's `go` and perception's `target` pose, and `imp run --backend ros2`
//! waits for `go`, moves to the target, and reacts to `stale(target)` once the peer stops. A pose
//! in a frame the model does not have makes a safe stop with its message. And the subscriptions
//! themselves (`backends/ros2/inputs.rs`) against a publisher in this process: polled without a
//! message they allocate nothing; a NaN or an empty frame is refused with its code.
#![cfg(all(feature = "sim", feature = "ros2"))]

#[path = "support/robots.rs"]
mod robots;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

mod ros2_support;

use ros2_support::{reexec_in_netns, stderr_of, stop_with_sigint, wait_bounded, wait_until};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// The Panda's ready pose (franka_ros), the script's `start` and where sim-serve holds it.
const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
/// As in tests/ros2_e2e.rs: survives a descheduled process on this shared machine.
const WATCHDOG_MS: &str = "150";

/// The tests of this file run one at a time: a 1 kHz simulator beside a 1 kHz loop is a core's
/// work on this 2-core machine.
fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static ONE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    ONE.lock().unwrap_or_else(|e| e.into_inner())
}

fn imp() -> Command {
    robots::imp_command()
}

fn tmp(name: &str) -> PathBuf {
    robots::fresh_dir("ros2-inputs", name)
}

/// The pick's reach: wait for `go` and a fresh `target`, move there, fail when it goes stale.
fn reach_script(dir: &Path) -> PathBuf {
    let q: Vec<String> = READY.iter().map(|v| v.to_string()).collect();
    let text = format!(
        r#"robot panda = urdf("{uri}") {{
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    rate 1 kHz
    start hand = [{q}] rad
}}
input go = ros2 bool "/operator/go"
input target = ros2 pose "/perception/object" max_age 0.3 s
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
task reach {{
    phase wait until go and not stale(target) timeout 20 s {{
        add hold, posture
        on timeout fail "no go from the operator"
    }}
    phase reach for 8 s {{
        move hold.reference to target.position over 2 s min_jerk
        when stale(target) fail "lost the target"
    }}
}}
"#,
        uri = robots::PANDA_URI,
        q = q.join(", "),
    );
    let path = dir.join("reach.imp");
    std::fs::write(&path, text).expect("script");
    path
}

/// Starts `imp sim-serve` serving `script`'s robot at its start, and waits for its ready line.
fn start_sim_serve(domain: u16, dir: &Path, script: &Path) -> Child {
    let log = dir.join("serve.log");
    let child = imp()
        .args([
            "sim-serve",
            "--loopback-only",
            "--domain",
            &domain.to_string(),
        ])
        .args(["--duration", "120", "--scene"])
        .arg(script)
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

/// `imp run SCRIPT --backend ros2 --report DIR --record DIR/run.mcap`, waited for.
fn run(script: &Path, domain: u16, report: &Path) -> std::process::Output {
    std::fs::create_dir_all(report).expect("report dir");
    let child = imp()
        .arg("run")
        .arg(script)
        .args(["--backend", "ros2", "--quiet", "--loopback-only"])
        .args(["--domain", &domain.to_string(), "--decimate", "1"])
        .args([
            "--watchdog-ms",
            WATCHDOG_MS,
            "--max-state-age-ms",
            WATCHDOG_MS,
        ])
        .arg("--report")
        .arg(report)
        .arg("--record")
        .arg(report.join("run.mcap"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start imp run --backend ros2");
    wait_bounded(child, Duration::from_secs(90), "imp run")
}

fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()))
}

/// trace.csv as named columns of numbers (the phase column dropped).
fn read_trace(path: &Path) -> std::collections::HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(path).expect("trace.csv");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols: std::collections::HashMap<String, Vec<f64>> = Default::default();
    for line in lines {
        for (h, c) in header.iter().zip(line.split(',')) {
            if h != "phase" {
                let v = c.parse::<f64>().unwrap_or_else(|_| panic!("{h} = {c}"));
                cols.entry(h.clone()).or_default().push(v);
            }
        }
    }
    cols
}

/// The topics of an MCAP file, as tests/peers/mcap_read.py's PyPI `mcap` reader counts them.
fn mcap_topics(path: &Path) -> serde_json::Value {
    use std::io::Write;
    let mut child = Command::new(ros2_support::python_with_cyclonedds())
        .arg(ros2_support::peer_script("mcap_read.py"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mcap_read.py");
    let req = serde_json::json!({
        "path": path, "base": "panda_link0", "tip": "panda_hand_tcp", "samples": 0
    });
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(req.to_string().as_bytes())
        .expect("request");
    // Its answer is large: read it as it comes (a full pipe would stall the reader).
    let out = child.wait_with_output().expect("mcap_read.py");
    assert!(out.status.success(), "mcap_read.py: {}", stderr_of(&out));
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    got["mcap"]["topics"].clone()
}

fn input_of<'a>(summary: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    summary["inputs"]
        .as_array()
        .and_then(|a| a.iter().find(|i| i["name"] == name))
        .unwrap_or_else(|| panic!("no input {name} in the summary: {summary}"))
}

#[test]
fn inputs_from_a_cyclone_peer_drive_the_reach_and_its_stale_reaction() {
    let _one = one_at_a_time();
    if reexec_in_netns(
        "inputs_from_a_cyclone_peer_drive_the_reach_and_its_stale_reaction",
        Duration::from_secs(240),
    ) {
        return;
    }
    let dir = tmp("reach");
    let script = reach_script(&dir);
    let serve = start_sim_serve(91, &dir, &script);
    // Times from the peer's first command. The target is in the base frame.
    let target = [0.35, 0.05, 0.45];
    let plan = serde_json::json!([
        {"topic": "/operator/go", "type": "bool", "value": false, "from": 0.0, "until": 1.0},
        {"topic": "/operator/go", "type": "bool", "value": true, "from": 1.0, "until": 7.0},
        {"topic": "/perception/object", "type": "pose", "value": target,
         "frame": "/panda_link0", "from": 0.5, "until": 4.5},
    ]);
    let peer = ros2_support::start_inputs_peer(91, &plan);
    let report = dir.join("report");
    let out = run(&script, 91, &report);
    let stderr = stderr_of(&out);
    let peer = wait_bounded(peer, Duration::from_secs(60), "cyclone_peer.py inputs");
    stop_with_sigint(serve, "imp sim-serve");
    let sent: serde_json::Value =
        serde_json::from_slice(&peer.stdout).expect("the peer's JSON line");
    println!("{stderr}\npeer: {sent}");
    // The stale target ended the reach: the task failed with the script's message.
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("lost the target"), "{stderr}");
    let summary = read_json(&report.join("summary.json"));
    assert_eq!(summary["outcome"]["status"], "failed", "{summary}");
    assert_eq!(summary["safety"]["safe_stop"], false, "{summary}");
    let phases = summary["phases"].as_array().expect("phases");
    assert_eq!(phases[0]["ended_by"], "condition", "{summary}");
    let go_at = phases[0]["end_s"].as_f64().expect("end of wait");
    let stale_at = phases[1]["end_s"].as_f64().expect("end of reach");
    println!("go taken at {go_at:.3} s, target stale at {stale_at:.3} s");
    // The peer's plan starts when it sees the first command, which on a loaded machine can be
    // seconds after the run's first tick: its times are checked from the first `go` it sent,
    // which arrived at the plan's 0 s. go turned true 1 s later.
    let go_first = input_of(&summary, "go")["first_s"]
        .as_f64()
        .expect("go first_s");
    assert!((go_at - go_first - 1.0).abs() < 0.3, "{summary}");
    assert_eq!(phases[1]["ended_by"], "reaction", "{summary}");

    let t = read_trace(&report.join("trace.csv"));
    let (time, go) = (&t["t"], &t["input.go"]);
    // go: NaN before the first message, false, then true from the wait's end on.
    let first_go = go
        .iter()
        .position(|v| !v.is_nan())
        .expect("go never arrived");
    assert_eq!(go[first_go], 0.0, "the first go was not false");
    for (k, &v) in go.iter().enumerate() {
        if time[k] >= go_at {
            assert_eq!(v, 1.0, "go at {} s is {v}", time[k]);
        }
    }
    // The target in the base frame (`/panda_link0`, its leading slash ignored), as sent, from
    // the tick each message arrived (its age 0 there) on.
    let (tx, ty, tz) = (
        &t["input.target.x"],
        &t["input.target.y"],
        &t["input.target.z"],
    );
    let age = &t["input.target.age"];
    let arrivals: Vec<usize> = (0..time.len()).filter(|&k| age[k] == 0.0).collect();
    assert!(
        arrivals.len() > 50,
        "{} arrivals in the trace",
        arrivals.len()
    );
    for k in (0..time.len()).filter(|&k| !tz[k].is_nan()) {
        assert_eq!([tx[k], ty[k], tz[k]], target, "at {} s", time[k]);
    }
    // The reach got there: the hand within 2 cm of the target before it went stale.
    let k = time.partition_point(|&s| s < stale_at - 0.2);
    let (hx, hy, hz) = (t["hand.x"][k], t["hand.y"][k], t["hand.z"][k]);
    let miss = ((hx - tx[k]).powi(2) + (hy - ty[k]).powi(2) + (hz - tz[k]).powi(2)).sqrt();
    println!("hand at ({hx:.4}, {hy:.4}, {hz:.4}), {miss:.4} m from the target");
    assert!(miss < 0.02, "the hand is {miss} m from the target");
    // The age column counts on the run clock: at the end it has grown to max_age, one second
    // per second of the run since the last message.
    let j = time.len() - 1;
    println!("target age {:.4} s at {:.4} s", age[j], time[j]);
    // The trace's last row is the reaction's tick, where the age had just passed max_age.
    let at_stale = age[j] + (stale_at - time[j]);
    assert!(
        (time[j] - stale_at).abs() < 1e-6 && age[j] > 0.3,
        "age {} at {} s, the reaction at {stale_at} s",
        age[j],
        time[j]
    );
    assert!(
        at_stale > 0.3 && at_stale < 0.4,
        "age {at_stale} at {stale_at} s"
    );
    let grew = (age[j] - age[j - 10]) - (time[j] - time[j - 10]);
    assert!(grew.abs() < 1e-9, "the age grew {grew} s off the clock");

    // summary.json: what each input did.
    let sent = sent["sent"].as_array().expect("sent");
    let target_in = input_of(&summary, "target");
    println!("summary inputs: {}", summary["inputs"]);
    assert_eq!(target_in["type"], "pose");
    assert_eq!(target_in["topic"], "/perception/object");
    assert_eq!(target_in["max_age_s"], 0.3);
    let values = target_in["values"].as_u64().expect("values");
    let published = sent[2].as_u64().expect("sent");
    // Messages 20 ms apart arrive in ticks of their own: each is a value, unless the loop
    // stalled past two of them (this shared machine's load), which merges them into one.
    assert!(
        values <= published && values * 10 >= published * 9,
        "{values} of {published}"
    );
    let first = target_in["first_s"].as_f64().expect("first_s");
    let last = target_in["last_s"].as_f64().expect("last_s");
    // The target from the plan's 0.5 s to 4.5 s; stale 0.3 s (and up to a tick) after the last.
    assert!(
        (first - go_first - 0.5).abs() < 0.3,
        "first {first}, go {go_first}"
    );
    assert!(
        (last - first - 4.0).abs() < 0.3,
        "first {first}, last {last}"
    );
    let after = stale_at - last;
    assert!(
        after > 0.3 && after < 0.35,
        "stale {after} s after the last target"
    );
    // The stale share is per tick: the trace (every tick) says when stale(target) held.
    let share = target_in["stale_share"].as_f64().expect("stale_share");
    let stale_rows = age
        .iter()
        .filter(|a| a.is_nan() || **a > 0.3 + 1e-9)
        .count();
    let want = stale_rows as f64 / age.len() as f64;
    assert!(
        (share - want).abs() < 0.01,
        "stale share {share}, trace {want}"
    );
    let go_in = input_of(&summary, "go");
    assert_eq!(go_in["type"], "bool");
    assert!(go_in["values"].as_u64() > Some(100), "{go_in}");

    // The recording has the inputs' channels, read back by the MCAP readers of mcap_read.py.
    let got = mcap_topics(&report.join("run.mcap"));
    for topic in [
        "/imp/input/go",
        "/imp/input/target/x",
        "/imp/input/target/z",
    ] {
        let n = got[topic]["count"].as_u64().unwrap_or(0);
        println!("{topic}: {n} messages");
        assert!(n > 100, "{topic}: {n} messages in {got}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_pose_in_an_unknown_frame_makes_a_safe_stop() {
    let _one = one_at_a_time();
    if reexec_in_netns(
        "a_pose_in_an_unknown_frame_makes_a_safe_stop",
        Duration::from_secs(240),
    ) {
        return;
    }
    let dir = tmp("frame");
    let script = reach_script(&dir);
    let serve = start_sim_serve(92, &dir, &script);
    let plan = serde_json::json!([
        {"topic": "/operator/go", "type": "bool", "value": true, "from": 0.0, "until": 5.0},
        {"topic": "/perception/object", "type": "pose", "value": [0.35, 0.0, 0.3],
         "frame": "camera_color_optical_frame", "from": 0.5, "until": 5.0},
    ]);
    let peer = ros2_support::start_inputs_peer(92, &plan);
    let report = dir.join("report");
    let out = run(&script, 92, &report);
    let stderr = stderr_of(&out);
    let _ = wait_bounded(peer, Duration::from_secs(60), "cyclone_peer.py inputs");
    // Only imp's exit is under test here: sim-serve is stopped without judging its own.
    ros2_support::signal(&serve, "-INT");
    let _ = wait_bounded(serve, Duration::from_secs(20), "imp sim-serve");
    println!("{stderr}");
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("imp::ros2-input-frame"), "{stderr}");
    assert!(
        stderr.contains("frame `camera_color_optical_frame`, which is not a link of the model"),
        "{stderr}"
    );
    assert!(stderr.contains("header.frame_id `panda_link0`"), "{stderr}");
    let summary = read_json(&report.join("summary.json"));
    assert_eq!(summary["safety"]["safe_stop"], true, "{summary}");
    let reason = summary["safety"]["reason"].as_str().expect("reason");
    assert!(reason.contains("imp::ros2-input-frame"), "{reason}");
    // The stop came with the first pose, the plan's 0.5 s, while the task still waited for it
    // (the run ends after the safe stop's 0.2 s ramp and 0.5 s hold; the plan's times count
    // from the first `go`, see the reach test).
    let stop_at = summary["sim_time_s"].as_f64().expect("sim_time_s") - 0.7;
    let go_first = input_of(&summary, "go")["first_s"]
        .as_f64()
        .expect("go first_s");
    assert!(
        (stop_at - go_first - 0.5).abs() < 0.4,
        "stopped at {stop_at} s, go {go_first}"
    );
    assert_eq!(input_of(&summary, "target")["values"], 0, "{summary}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn input_subscriptions_poll_without_allocating_and_refuse_bad_messages() {
    use imp::backends::ros2::bridge::{
        create_context, create_node, create_publisher, create_subscription,
    };
    use imp::backends::ros2::inputs::{BAD_INPUT, INPUT_FRAME, Inputs, Kinematics};
    use imp::backends::ros2::msg::{Bool, Header, Point, Pose, PoseStamped, Quaternion};
    use imp::runtime::sequencer::InputSlot;
    if reexec_in_netns(
        "input_subscriptions_poll_without_allocating_and_refuse_bad_messages",
        Duration::from_secs(120),
    ) {
        return;
    }
    let dir = tmp("poll");
    let script = reach_script(&dir);
    let options = imp::pipeline::LoadOptions {
        packages: robots::package_path(),
        ..Default::default()
    };
    let text = std::fs::read_to_string(&script).expect("script");
    let loaded = imp::pipeline::load_source("reach.imp", text, None, &options)
        .unwrap_or_else(|d| panic!("{}", d[0].render(100)));
    let (schedule, model) = (&loaded.schedule, &loaded.model);
    let reader_ctx = create_context(93, true).expect("DDS");
    let mut reader_node = create_node(&reader_ctx, "imp_inputs").expect("node");
    let mut inputs = Inputs::new(&mut reader_node, &schedule.inputs, 10).expect("inputs");
    assert_eq!(inputs.len(), 2);
    let writer_ctx = create_context(93, true).expect("DDS");
    let mut writer_node = create_node(&writer_ctx, "operator").expect("node");
    let go = create_publisher::<Bool>(&mut writer_node, "/operator/go", 10).expect("go");
    let target =
        create_publisher::<PoseStamped>(&mut writer_node, "/perception/object", 10).expect("pose");
    let mut data = imp::model::Data::new(model);
    let q = READY.to_vec();
    let mut q_full = vec![0.0; model.num_dofs()];
    q_full[..7].copy_from_slice(&q);
    let mut done = false;
    let mut slots = vec![InputSlot::EMPTY; 2];
    let mut poll = |inputs: &mut Inputs, slots: &mut [InputSlot], t: f64| {
        let kin = Kinematics {
            model,
            data: &mut data,
            q: &q_full,
            done: &mut done,
        };
        inputs.poll(t, Some(kin), slots)
    };
    // Nothing published yet: a thousand polls leave the slots empty and allocate no more than
    // ros2-client's own `Subscription::take` does on two bare readers (one allocation per take
    // in its try_take_one, as for the bridge's state and wrench readers): the input layer adds
    // none.
    let bare = [
        create_subscription::<Bool>(&mut reader_node, "/bare/a", 10).expect("bare"),
        create_subscription::<Bool>(&mut reader_node, "/bare/b", 10).expect("bare"),
    ];
    let base = counting_alloc::count_allocs(|| {
        for _ in 0..1000 {
            for b in &bare {
                let _ = b.take();
            }
        }
    });
    poll(&mut inputs, &mut slots, 0.0).expect("poll");
    let n = counting_alloc::count_allocs(|| {
        for k in 0..1000 {
            poll(&mut inputs, &mut slots, k as f64 * 1e-3).expect("poll");
        }
    });
    println!("1000 empty polls: {n} allocations; 2000 bare takes: {base}");
    assert!(
        n <= base,
        "{n} allocations in 1000 empty polls, {base} in bare takes"
    );
    assert!(!slots[0].received && !slots[1].received);
    let pose = |frame: &str, z: f64| PoseStamped {
        header: Header {
            frame_id: frame.into(),
            ..Header::default()
        },
        pose: Pose {
            position: Point { x: 0.4, y: -0.1, z },
            orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 2.0,
            },
        },
    };
    // The reader and the writer find each other, then a value arrives at the tick that takes it.
    let mut t = 1.0;
    let arrived = wait_until(Duration::from_secs(10), || {
        let _ = go.publish(Bool { data: true });
        let _ = target.publish(pose("/panda_link0", 0.2));
        std::thread::sleep(Duration::from_millis(5));
        t += 1e-3;
        poll(&mut inputs, &mut slots, t).expect("poll");
        slots[0].received && slots[1].received
    });
    assert!(arrived, "no input arrived");
    assert_eq!(slots[0].value, 1.0);
    assert!(
        slots[0].stamp > 1.0 && slots[0].stamp <= t,
        "stamp {}",
        slots[0].stamp
    );
    assert_eq!(slots[1].position, nalgebra::Vector3::new(0.4, -0.1, 0.2));
    // The quaternion (0, 0, 0, 2) is normalised.
    assert!((slots[1].orientation.w - 1.0).abs() < 1e-12);
    // A NaN, then an empty frame: each is refused with its code, the slot keeps the last value.
    for (msg, code) in [
        (pose("panda_link0", f64::NAN), BAD_INPUT),
        (pose("", 0.3), INPUT_FRAME),
    ] {
        target.publish(msg).expect("publish");
        let mut err = None;
        let got = wait_until(Duration::from_secs(5), || {
            err = poll(&mut inputs, &mut slots, t).err();
            err.is_some()
        });
        assert!(got, "the bad pose never arrived");
        let err = err.expect("error");
        println!("{}", err.render(100));
        assert_eq!(err.code, code);
        assert_eq!(slots[1].position.z, 0.2);
    }
    std::fs::remove_dir_all(&dir).ok();
}
