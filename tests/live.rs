//! `imp run --live` and `imp view` against a real client: tests/peers/foxglove_client.py speaks
//! the Foxglove WebSocket protocol (`foxglove.websocket.v1`) with `websockets` and decodes the
//! CDR messages with `mcap-ros2-support`. Joint states against trace.csv, phases in order, a late
//! client's latched messages, a mesh through the asset handler, a stalled client, a port in use
//! and a client that sends garbage. All on the UR5 of example-robot-data.
#![cfg(all(feature = "sim", feature = "ros2"))]

#[path = "support/robots.rs"]
mod robots;

use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("imp-live-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("IMP_PYTHON") {
        return PathBuf::from(p);
    }
    let p = root().join(".venv/bin/python");
    assert!(p.exists(), "Python venv not found at {}", p.display());
    p
}

const SCRIPT: &str = r#"robot ur5 = urdf("package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf") {
    arm right = chain(base_link -> tool0)
    rate 1 kHz
    start right = [0.0, -1.2, 1.5, -1.9, -1.57, 0.0] rad
}
element hold = cartesian(right) {
    stiffness diag(400 N/m, 400 N/m, 400 N/m, 20 Nm/rad, 20 Nm/rad, 20 Nm/rad)
    damping   diag(40 Ns/m, 40 Ns/m, 40 Ns/m, 1 Nms/rad, 1 Nms/rad, 1 Nms/rad)
    reference start
}
probe z = tip_position(right).z
task t {
    phase settle for 0.4 s { add hold }
    phase reach for 0.6 s { move hold.reference by [0.05 m, 0, 0] over 0.6 s }
    phase back for 0.5 s { move hold.reference by [-0.05 m, 0, 0] over 0.5 s }
}
"#;

const PHASES: [&str; 3] = ["settle", "reach", "back"];

fn script(dir: &Path) -> PathBuf {
    let p = dir.join("ur5_live.imp");
    std::fs::write(&p, SCRIPT).unwrap();
    p
}

/// The task with a longer last phase (5.5 s in all): more than a stalled client's queue holds.
fn long_script(dir: &Path) -> PathBuf {
    let p = dir.join("ur5_long.imp");
    let text = SCRIPT.replace("phase back for 0.5 s", "phase back for 4.5 s");
    assert_ne!(text, SCRIPT);
    std::fs::write(&p, text).unwrap();
    p
}

/// A port nothing listens on now (the clients start before `imp`, which then binds it).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Runs `imp run FILE --quiet --report DIR --live PORT EXTRA...` to its end; its stderr.
fn run_live(file: &Path, report: &Path, port: u16, extra: &[&str]) -> String {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut cmd);
    let out = cmd
        .arg("run")
        .arg(file)
        .arg("--quiet")
        .arg("--report")
        .arg(report)
        .args(["--live", &port.to_string()])
        .args(extra)
        .current_dir(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains(&format!("serving the run on ws://127.0.0.1:{port}")),
        "{err}"
    );
    err
}

fn url(port: u16) -> String {
    format!("ws://127.0.0.1:{port}")
}

/// Gives a client that was just started the time to load Python and begin connecting.
fn let_clients_start() {
    std::thread::sleep(std::time::Duration::from_millis(1500));
}

/// Starts tests/peers/foxglove_client.py on the request `req`.
fn client(req: Value) -> Child {
    let mut c = Command::new(python())
        .arg(root().join("tests/peers/foxglove_client.py"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the Python peer runs");
    c.stdin
        .take()
        .unwrap()
        .write_all(req.to_string().as_bytes())
        .unwrap();
    c
}

fn answer(c: Child) -> Value {
    let out = c.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "foxglove_client.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    // The server refused none of the client's requests (an error status, level 2: a
    // subscription to a channel it did not know yet, say).
    let errors: Vec<&Value> = v["status"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|s| s[0] == 2)
        .collect();
    assert!(errors.is_empty(), "the server sent errors: {errors:?}");
    v
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// trace.csv's rows as (t, joint positions), with the position columns in `names` order.
fn trace_q(dir: &Path, names: &[String]) -> Vec<(f64, Vec<f64>)> {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cols: Vec<usize> = names
        .iter()
        .map(|n| {
            let c = format!("q.{n}");
            header
                .iter()
                .position(|h| *h == c)
                .unwrap_or_else(|| panic!("no column {c} in {header:?}"))
        })
        .collect();
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            let t: f64 = v[0].parse().unwrap();
            (t, cols.iter().map(|&c| v[c].parse().unwrap()).collect())
        })
        .collect()
}

/// Phases as received: each phase's first message, in order, a run of the schedule's order.
fn check_phases(got: &Value) {
    let phases: Vec<&str> = got["phases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[1].as_str().unwrap())
        .collect();
    assert!(phases.len() >= 2, "phases {phases:?}");
    let first = PHASES.iter().position(|p| *p == phases[0]).unwrap();
    assert_eq!(
        phases,
        PHASES[first..first + phases.len()],
        "phases in order"
    );
    let t: Vec<u64> = got["phases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[0].as_u64().unwrap())
        .collect();
    assert!(t.windows(2).all(|w| w[0] <= w[1]), "phase times {t:?}");
}

#[test]
fn a_live_client_sees_the_trace_the_phases_and_the_robot() {
    let dir = tmp("client");
    let file = script(&dir);
    let report = dir.join("report");
    let port = free_port();
    let topics = [
        "/joint_states",
        "/imp/phase",
        "/imp/probe/z",
        "/tf_static",
        "/robot_description",
    ];
    let early =
        client(json!({"url": url(port), "mode": "subscribe", "topics": topics, "timeout": 30}));
    // A client that subscribes to the latched topics and the phase in the middle of the run,
    // once it has seen the joint states reach 0.6 s (the `reach` phase).
    let late = client(
        json!({"url": url(port), "mode": "subscribe", "asset": true, "timeout": 30,
        "topics": ["/joint_states"], "later_after_s": 0.6,
        "later": ["/tf_static", "/robot_description", "/imp/phase"]}),
    );
    let_clients_start();
    run_live(&file, &report, port, &["--realtime"]);
    let (got, late) = (answer(early), answer(late));
    assert_eq!(got["subprotocol"], "foxglove.websocket.v1");

    let names: Vec<String> = serde_json::from_value(got["joint_names"].clone()).unwrap();
    let trace = trace_q(&report, &names);
    let js = got["joint_states"].as_array().unwrap();
    assert!(js.len() > 100, "{} joint states", js.len());
    let mut matched = 0;
    for m in js {
        let (t_ns, stamp) = (m[0].as_u64().unwrap(), m[1].as_u64().unwrap());
        assert_eq!(t_ns, stamp, "the message time is the header stamp");
        let q: Vec<f64> = serde_json::from_value(m[2].clone()).unwrap();
        let t = stamp as f64 * 1e-9;
        if let Some((_, row)) = trace.iter().find(|(tt, _)| (tt - t).abs() < 1e-7) {
            for (a, b) in q.iter().zip(row) {
                assert!(
                    (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                    "t {t}: {q:?} vs {row:?}"
                );
            }
            matched += 1;
        }
    }
    // The client gets the trace's rows (every 10th tick), and the tick of each phase change.
    let changes = got["phases"].as_array().unwrap().len();
    assert!(
        matched + changes >= js.len() && matched > 100,
        "{matched} of {} matched ({changes} phase changes)",
        js.len()
    );
    check_phases(&got);
    let probe = got["probes"]["/imp/probe/z"].as_array().unwrap();
    assert!(probe.len() > 100 && probe.iter().all(|p| p[1].as_f64().unwrap().is_finite()));
    assert!(got["tf_static_frames"].as_u64().unwrap() > 0);
    assert!(got["robot_description_len"].as_u64().unwrap() > 1000);

    // The late client gets what it missed: the static frames, the URDF and the phase being run.
    assert!(late["tf_static_frames"].as_u64().unwrap() > 0, "{late}");
    assert!(late["robot_description_len"].as_u64().unwrap() > 1000);
    let late_phases = late["phases"].as_array().unwrap();
    let at = late["later_subscribed_at"].as_u64().unwrap();
    assert!(at >= 600_000_000, "{at}");
    assert!(!late_phases.is_empty(), "{late}");
    assert_ne!(late_phases[0][1], "settle", "{late_phases:?}");
    assert!(
        late_phases[0][0].as_u64().unwrap() <= at,
        "the phase being run, latched"
    );
    let asset = &late["asset"];
    assert_eq!(asset["status"], 0, "{asset}");
    assert!(asset["size"].as_u64().unwrap() > 1000, "{asset}");

    let s = summary(&report);
    assert_eq!(s["live"]["dropped"], 0);
    assert_eq!(s["live"]["client_dropped"], 0);
    assert_eq!(s["live"]["clients"], 2);
    assert!(
        s["live"]["path"]
            .as_str()
            .unwrap()
            .starts_with("ws://127.0.0.1:")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_stalled_client_changes_nothing_and_its_drops_are_counted() {
    let dir = tmp("stall");
    let file = long_script(&dir);
    let alone = dir.join("alone");
    // Every tick is sent, so that the stalled client's queue fills.
    let (code, _, err) = robots::run_imp(&[
        "run",
        file.to_str().unwrap(),
        "--quiet",
        "--decimate",
        "1",
        "--report",
        alone.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let with = dir.join("with");
    let port = free_port();
    let mut stall = client(json!({"url": url(port), "mode": "stall", "timeout": 120}));
    let_clients_start();
    run_live(&file, &with, port, &["--decimate", "1"]);
    let _ = stall.kill();
    let got: Value = serde_json::from_slice(&stall.wait_with_output().unwrap().stdout).unwrap();
    assert!(got["subscribed"].as_u64().unwrap() > 5, "{got}");
    assert_eq!(
        std::fs::read(alone.join("trace.csv")).unwrap(),
        std::fs::read(with.join("trace.csv")).unwrap(),
        "trace.csv is byte-identical with a stalled client"
    );
    let s = summary(&with);
    assert_eq!(s["live"]["clients"], 1);
    // Where the stall shows depends on the machine's load: on a quiet machine the client's own
    // queue fills (`client_dropped`); on a loaded one the sending thread falls behind first and
    // the recorder drops whole samples (`dropped`). Either way the drops are counted, and the
    // trace above is untouched.
    let client_dropped = s["live"]["client_dropped"].as_u64().unwrap();
    let dropped = s["live"]["dropped"].as_u64().unwrap();
    assert!(
        client_dropped + dropped > 0,
        "the stalled client's drops are counted: {}",
        s["live"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_port_in_use_stops_the_run_before_it_starts() {
    let dir = tmp("port");
    let file = script(&dir);
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let report = dir.join("report");
    let (code, _, err) = robots::run_imp(&[
        "run",
        file.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
        "--live",
        &port,
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("imp::live-io") && err.contains(&port), "{err}");
    assert!(!report.exists(), "nothing ran");
    let (code, _, err) = robots::run_imp(&["run", file.to_str().unwrap(), "--live", "localhost"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("imp::live-io"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_client_sending_garbage_is_dropped_and_the_run_goes_on() {
    let dir = tmp("garbage");
    let file = script(&dir);
    let report = dir.join("report");
    let port = free_port();
    let bad = client(json!({"url": url(port), "mode": "garbage"}));
    // A client beside the bad ones is served as usual.
    let good = client(
        json!({"url": url(port), "mode": "subscribe", "topics": ["/imp/phase", "/joint_states"], "timeout": 30}),
    );
    let_clients_start();
    run_live(&file, &report, port, &["--realtime"]);
    let (bad, good) = (answer(bad), answer(good));
    // The request that is not HTTP is refused (an HTTP 400, or no answer) and closed.
    let reply = bad["raw_reply"].as_str().unwrap();
    assert!(reply.is_empty() || reply.contains(" 400"), "{bad}");
    assert_eq!(bad["raw_closed"], true, "{bad}");
    // The WebSocket client that sends a frame that is not the protocol is closed.
    assert_eq!(bad["ws_closed_by_server"], true, "{bad}");
    assert!(
        good["joint_states"].as_array().unwrap().len() > 100,
        "{good}"
    );
    let s = summary(&report);
    assert_eq!(s["outcome"]["status"], "succeeded", "{s}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn imp_view_serves_a_recording() {
    let dir = tmp("view");
    let file = script(&dir);
    let mcap = dir.join("run.mcap");
    let report = dir.join("report");
    let (code, _, err) = robots::run_imp(&[
        "run",
        file.to_str().unwrap(),
        "--quiet",
        "--report",
        report.to_str().unwrap(),
        "--record",
        mcap.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let port = free_port();
    let (code, _, err) = robots::run_imp(&[
        "view",
        mcap.to_str().unwrap(),
        "--port",
        "0",
        "--speed",
        "0",
    ]);
    assert_eq!(code, 2, "{err}");
    // Playback starts when the client has subscribed, so this one starts after the server.
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut cmd);
    let mut view = cmd
        .arg("view")
        .arg(&mcap)
        .args(["--port", &port.to_string(), "--speed", "4", "--once"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(view.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    assert!(line.contains(&url(port)), "{line}");
    std::thread::spawn(move || for _ in err.lines() {});
    let got = answer(client(
        json!({"url": url(port), "mode": "subscribe", "timeout": 30,
        "topics": ["/joint_states", "/imp/phase", "/tf_static"]}),
    ));
    assert!(view.wait().unwrap().success());
    let s = summary(&report);
    assert_eq!(
        got["joint_states"].as_array().unwrap().len() as u64,
        s["record"]["samples"].as_u64().unwrap(),
        "every recorded joint state"
    );
    let phases: Vec<&str> = got["phases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[1].as_str().unwrap())
        .collect();
    assert_eq!(phases, PHASES);
    assert!(got["tf_static_frames"].as_u64().unwrap() > 0);
    let caps = got["server_info"]["capabilities"].as_array().unwrap();
    assert!(caps.iter().any(|c| c == "playbackControl"), "{caps:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
