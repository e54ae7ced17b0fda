//! Interoperability with Cyclone DDS: a Python robot peer written only against `cyclonedds`
//! publishes JointState and reads our commands, over DDS on loopback in a network namespace.
//! The bridge must decode Cyclone's states, and Cyclone must decode our commands, losing none.

mod ros2_support;

use imp::backends::ros2::{Bridge, BridgeConfig, CommandMapping};
use ros2_support::{joint_names, reexec_in_netns, sleep_until};
use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const N: usize = 7;
const COUNT: u64 = 300;

fn spawn_peer(domain: u16, mapping: &str) -> Child {
    let py = ros2_support::python_with_cyclonedds();
    Command::new(py)
        .arg(ros2_support::peer_script("cyclone_peer.py"))
        .args([
            "robot",
            "--domain",
            &domain.to_string(),
            "--mapping",
            mapping,
        ])
        .args(["--count", &COUNT.to_string(), "--joints", &N.to_string()])
        .args(["--timeout", "40", "--quiet", "1.0"])
        .stdout(Stdio::piped())
        .spawn()
        .expect("start the Cyclone peer")
}

/// Waits for the peer to exit (killing it after `timeout`) and parses its JSON report.
fn peer_report(mut child: Child, timeout: Duration) -> serde_json::Value {
    let mut stdout = child.stdout.take().expect("peer stdout");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stdout.read_to_string(&mut s);
        s
    });
    let deadline = Instant::now() + timeout;
    let status = loop {
        if let Some(st) = child.try_wait().expect("wait for the peer") {
            break st;
        }
        if Instant::now() >= deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the Cyclone peer did not finish within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = reader.join().expect("peer stdout reader");
    assert!(
        status.success(),
        "the Cyclone peer failed ({status}): {out}"
    );
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("peer report `{out}`: {e}"))
}

fn config(domain: u16, commands: CommandMapping) -> BridgeConfig {
    let mut cfg = BridgeConfig::new(joint_names(N));
    cfg.domain_id = Some(domain);
    cfg.loopback_only = true;
    cfg.commands = commands;
    // A Python peer on a shared machine has hiccups (a 500 ms stall was seen with both cores
    // busy compiling); this test checks decoding and loss, the watchdog's timing is checked
    // against the Rust peer.
    cfg.watchdog.timeout = Duration::from_millis(2000);
    cfg.max_state_age = Some(Duration::from_millis(2000));
    // The command writers keep the last `history_depth` samples (10 by default), so a peer
    // that stalls for more than 10 ticks before acknowledging can lose the oldest, as KeepLast
    // allows (one of 300 commands went missing in one run of this test on an idle machine).
    // Keeping every sample of the run leaves loss to the wire, which is what is checked here.
    cfg.history_depth = COUNT as usize;
    cfg
}

/// Runs the bridge at 1 kHz until all of the peer's states have arrived, checking every
/// accepted state; torque of tick `t` on joint `i` is `t + i/100`. Returns the number of ticks.
fn run_bridge(bridge: &mut Bridge) -> u64 {
    assert!(
        bridge.wait_for_peers(Duration::from_secs(30)),
        "the bridge did not discover the Cyclone peer"
    );
    assert!(
        bridge
            .wait_for_first_state(Duration::from_secs(30))
            .expect("a valid state"),
        "no JointState from the Cyclone peer"
    );
    let start = Instant::now();
    let mut tau = vec![0.0; N];
    let mut ticks = 0u64;
    let mut last_k = -1.0;
    while bridge.stats().num_states_received < COUNT && start.elapsed() < Duration::from_secs(20) {
        let read = bridge.read_state().expect("Cyclone's JointState decodes");
        assert!(!read.watchdog_tripped(), "watchdog tripped at tick {ticks}");
        if read.fresh {
            let s = bridge.state().expect("state");
            let k = s.q[0];
            assert!(k > last_k, "states out of order: {k} after {last_k}");
            last_k = k;
            for i in 0..N {
                assert!((s.q[i] - (k + i as f64 / 10.0)).abs() < 1e-12, "q[{i}]");
                assert_eq!(s.qd[i], -(i as f64), "qd[{i}]");
                assert_eq!(s.effort[i], 2.0 * i as f64, "effort[{i}]");
            }
        }
        for (i, t) in tau.iter_mut().enumerate() {
            *t = ticks as f64 + i as f64 / 100.0;
        }
        bridge.send_torque(&tau).expect("send");
        ticks += 1;
        if sleep_until(start + Duration::from_millis(ticks)) {
            bridge.record_overrun();
        }
    }
    eprintln!("{}", bridge.stats().summary_lines().join("\n"));
    assert_eq!(
        bridge.stats().num_states_received,
        COUNT,
        "JointStates from Cyclone were lost"
    );
    assert_eq!(
        last_k,
        (COUNT - 1) as f64,
        "the newest state was not the last one"
    );
    assert_eq!(bridge.stats().num_states_invalid, 0);
    assert_eq!(bridge.stats().num_publish_would_block, 0);
    ticks
}

#[test]
fn cyclone_robot_and_effort_controller_commands() {
    if reexec_in_netns(
        "cyclone_robot_and_effort_controller_commands",
        Duration::from_secs(120),
    ) {
        return;
    }
    let domain = 21;
    let peer = spawn_peer(domain, "effort");
    let mut order = joint_names(N);
    order.reverse();
    let mut bridge =
        Bridge::new(config(domain, CommandMapping::effort_controller(order))).expect("bridge");
    let ticks = run_bridge(&mut bridge);
    let report = peer_report(peer, Duration::from_secs(60));
    let cmds = report["commands"]["effort"].as_array().expect("commands");
    assert_eq!(
        cmds.len() as u64,
        ticks,
        "commands lost on the way to Cyclone"
    );
    for (t, c) in cmds.iter().enumerate() {
        let data: Vec<f64> = serde_json::from_value(c["data"].clone()).expect("data");
        // Reverse joint order: slot s carries joint N-1-s.
        let want: Vec<f64> = (0..N)
            .map(|s| t as f64 + (N - 1 - s) as f64 / 100.0)
            .collect();
        assert_eq!(data, want, "command {t}");
        assert_eq!(c["dim"], serde_json::json!([["joints", N, N]]));
    }
}

#[test]
fn cyclone_robot_and_baxter_joint_commands() {
    if reexec_in_netns(
        "cyclone_robot_and_baxter_joint_commands",
        Duration::from_secs(120),
    ) {
        return;
    }
    let domain = 22;
    let peer = spawn_peer(domain, "baxter");
    let left = vec!["j0".to_string(), "j1".to_string(), "j2".to_string()];
    let right = vec![
        "j6".to_string(),
        "j5".to_string(),
        "j4".to_string(),
        "j3".to_string(),
    ];
    let mapping = CommandMapping::baxter(vec![
        ("left".into(), left.clone()),
        ("right".into(), right.clone()),
    ]);
    let mut bridge = Bridge::new(config(domain, mapping)).expect("bridge");
    let ticks = run_bridge(&mut bridge);
    let report = peer_report(peer, Duration::from_secs(60));
    for (side, joints) in [("left", &left), ("right", &right)] {
        let cmds = report["commands"][side].as_array().expect("commands");
        assert_eq!(
            cmds.len() as u64,
            ticks,
            "{side} commands lost on the way to Cyclone"
        );
        for (t, c) in cmds.iter().enumerate() {
            assert_eq!(c["mode"], 3, "{side} mode");
            let names: Vec<String> = serde_json::from_value(c["names"].clone()).expect("names");
            assert_eq!(&names, joints);
            let command: Vec<f64> = serde_json::from_value(c["command"].clone()).expect("command");
            let want: Vec<f64> = joints
                .iter()
                .map(|j| t as f64 + j[1..].parse::<f64>().expect("jN") / 100.0)
                .collect();
            assert_eq!(command, want, "{side} command {t}");
        }
    }
}

#[test]
fn sigkilled_cyclone_peer_latches_the_damping_hold_within_twice_the_watchdog_period() {
    if reexec_in_netns(
        "sigkilled_cyclone_peer_latches_the_damping_hold_within_twice_the_watchdog_period",
        Duration::from_secs(120),
    ) {
        return;
    }
    let domain = 23;
    let py = ros2_support::python_with_cyclonedds();
    let mut peer = Command::new(py)
        .arg(ros2_support::peer_script("cyclone_peer.py"))
        .args([
            "robot",
            "--domain",
            &domain.to_string(),
            "--mapping",
            "effort",
        ])
        .args([
            "--count",
            "60000",
            "--joints",
            &N.to_string(),
            "--timeout",
            "60",
        ])
        .stdout(Stdio::null())
        .spawn()
        .expect("start the Cyclone peer");
    let mut cfg = config(domain, CommandMapping::effort_controller(joint_names(N)));
    // 200 ms rather than 20 ms: a Python peer on a loaded 2-core machine must not trip it by
    // its own hiccups before the kill. What matters is the bound, not DDS liveliness (which
    // took tens of seconds to notice a dead peer).
    cfg.watchdog.timeout = Duration::from_millis(200);
    cfg.max_state_age = Some(Duration::from_millis(200));
    let damping: Vec<f64> = (0..N).map(|i| 0.5 + i as f64).collect();
    cfg.safe_mode = imp::backends::ros2::SafeMode::Damping(damping.clone());
    let timeout = cfg.watchdog.timeout;
    let mut bridge = Bridge::new(cfg).expect("bridge");
    assert!(bridge.wait_for_peers(Duration::from_secs(30)));
    assert!(
        bridge
            .wait_for_first_state(Duration::from_secs(30))
            .expect("valid")
    );
    let start = Instant::now();
    let tau = vec![3.0; N];
    let mut killed_at = None;
    let mut tripped_at = None;
    let mut ticks = 0u64;
    while start.elapsed() < Duration::from_secs(5) {
        let read = bridge.read_state().expect("valid states");
        if read.watchdog_tripped() && tripped_at.is_none() {
            tripped_at = Some(Instant::now());
            assert!(
                killed_at.is_some(),
                "watchdog tripped before the peer was killed"
            );
        }
        let rep = bridge.send_torque(&tau).expect("send");
        assert_eq!(rep.safe, tripped_at.is_some());
        ticks += 1;
        if ticks == 500 {
            peer.kill().expect("SIGKILL the peer");
            killed_at = Some(Instant::now());
        }
        if tripped_at.is_some_and(|t| t.elapsed() > Duration::from_millis(50)) {
            break;
        }
        sleep_until(start + Duration::from_millis(ticks));
    }
    let _ = peer.wait();
    let delay = tripped_at.expect("the watchdog must trip") - killed_at.expect("killed");
    eprintln!("safe state {delay:?} after SIGKILL (watchdog period {timeout:?})");
    assert!(delay <= 2 * timeout, "safe state {delay:?} after SIGKILL");
    assert_eq!(bridge.stats().num_watchdog_trips, 1);
    // Damping-only hold from the last state (velocity of joint i is -i): tau_i = B_i * i.
    let want: Vec<f64> = damping
        .iter()
        .enumerate()
        .map(|(i, b)| b * i as f64)
        .collect();
    assert_eq!(bridge.last_torque(), want.as_slice());
}
