//! Round-trip latency through the bridge at 1 kHz over DDS on loopback: the bridge publishes a
//! command, an echo robot (ros2-client, woken by mio) answers with a JointState carrying the
//! command back, and the bridge reads it. Prints median and p99; asserts only that no round
//! trip was lost (latency is reported, never asserted).

mod ros2_support;

use imp::backends::ros2::bridge::{
    create_context, create_node, create_publisher, create_subscription,
};
use imp::backends::ros2::msg::{Float64MultiArray, Header, JointState, Time};
use imp::backends::ros2::{Bridge, BridgeConfig, DurationHistogram};
use ros2_client::Subscription;
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_support::{joint_names, reexec_in_netns, sleep_until, wait_until};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

const N: usize = 7;
const NUM_ROUND_TRIPS: u32 = 1000;

/// The echo robot: every command comes back as a JointState with `position = command`.
fn echo_robot(domain: u16, names: Vec<String>, stop: Arc<AtomicBool>, ready: Arc<AtomicBool>) {
    let ctx = create_context(domain, true).expect("echo context");
    let mut node = create_node(&ctx, "echo_robot").expect("echo node");
    let states = create_publisher::<JointState>(&mut node, "/joint_states", 10).expect("pub");
    let mut cmds: Subscription<Float64MultiArray> =
        create_subscription(&mut node, "/effort_controller/commands", 10).expect("sub");
    let mut poll = Poll::new().expect("mio poll");
    poll.registry()
        .register(&mut cmds, Token(1), Interest::READABLE)
        .expect("register");
    let mut events = Events::with_capacity(8);
    while node.subscription_count("/joint_states") == 0 && !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(10));
    }
    ready.store(true, Ordering::Relaxed);
    while !stop.load(Ordering::Relaxed) {
        if poll
            .poll(&mut events, Some(Duration::from_millis(50)))
            .is_err()
        {
            continue;
        }
        // Edge-triggered: read until empty.
        while let Ok(Some((cmd, _))) = cmds.take() {
            let msg = JointState {
                header: Header {
                    stamp: Time::now(),
                    frame_id: String::new(),
                },
                name: names.clone(),
                position: cmd.data.clone(),
                velocity: vec![0.0; names.len()],
                effort: vec![],
            };
            let _ = states.publish(msg);
        }
    }
}

#[test]
fn round_trip_latency_at_1khz() {
    if reexec_in_netns("round_trip_latency_at_1khz", Duration::from_secs(90)) {
        return;
    }
    let domain = 31;
    let names = joint_names(N);
    let stop = Arc::new(AtomicBool::new(false));
    let ready = Arc::new(AtomicBool::new(false));
    let echo = {
        let (names, stop, ready) = (names.clone(), stop.clone(), ready.clone());
        std::thread::spawn(move || echo_robot(domain, names, stop, ready))
    };
    let mut cfg = BridgeConfig::new(names);
    cfg.domain_id = Some(domain);
    cfg.loopback_only = true;
    cfg.watchdog.timeout = Duration::from_secs(1);
    cfg.max_state_age = Some(Duration::from_secs(1));
    let mut bridge = Bridge::new(cfg).expect("bridge");
    assert!(
        bridge.wait_for_peers(Duration::from_secs(15)),
        "no echo robot"
    );
    assert!(wait_until(Duration::from_secs(15), || ready.load(Ordering::Relaxed)));
    // Warm up: the first round trip also waits for the reliable handshake.
    let mut tau = vec![0.0; N];
    let mut hist = DurationHistogram::new(Duration::from_millis(100));
    let mut num_lost = 0;
    let start = Instant::now();
    for k in 0..=NUM_ROUND_TRIPS {
        tau[0] = k as f64 + 1.0;
        let sent = Instant::now();
        bridge.send_torque(&tau).expect("send");
        let timeout = if k == 0 {
            Duration::from_secs(5)
        } else {
            Duration::from_secs(1)
        };
        let got = loop {
            let _ = bridge.read_state().expect("valid echo");
            if bridge.state().is_some_and(|s| s.q[0] == tau[0]) {
                break Some(sent.elapsed());
            }
            if sent.elapsed() > timeout {
                break None;
            }
            std::thread::sleep(Duration::from_micros(20));
        };
        match got {
            Some(rtt) if k > 0 => hist.record(rtt),
            Some(_) => {}
            None => num_lost += 1,
        }
        sleep_until(start + Duration::from_millis(k as u64 + 1));
    }
    stop.store(true, Ordering::Relaxed);
    echo.join().expect("echo robot thread");
    let ms = |d: Option<Duration>| d.map(|d| d.as_secs_f64() * 1e3).unwrap_or(f64::NAN);
    println!(
        "ROS 2 bridge round trip at 1 kHz over loopback ({} samples): median {:.3} ms, p99 {:.3} ms, max {:.3} ms",
        hist.num_samples(),
        ms(hist.median()),
        ms(hist.p99()),
        ms(hist.max())
    );
    assert_eq!(num_lost, 0, "round trips lost");
    assert_eq!(hist.num_samples(), NUM_ROUND_TRIPS as u64);
}
