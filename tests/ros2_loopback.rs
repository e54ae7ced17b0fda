//! Rust↔Rust over real DDS on loopback: the bridge against a robot peer built on ros2-client,
//! for both command mappings, with no loss at 1 kHz, and the watchdog over a silent peer.

mod ros2_support;

use imp::backends::ros2::bridge::{
    create_context, create_node, create_publisher, create_subscription,
};
use imp::backends::ros2::msg::{Float64MultiArray, Header, JointCommand, JointState, Time};
use imp::backends::ros2::{Bridge, BridgeConfig, CommandMapping, WatchdogStatus};
use ros2_client::{Node, Publisher, Subscription};
use ros2_support::{joint_names, reexec_in_netns, sleep_until, wait_until};
use std::time::{Duration, Instant};

const N: usize = 7;
const NUM_MSGS: usize = 400;
const PERIOD: Duration = Duration::from_millis(1);

struct Robot {
    node: Node,
    states: Publisher<JointState>,
    _ctx: ros2_client::Context,
}

impl Robot {
    fn new(domain: u16) -> Robot {
        let ctx = create_context(domain, true).expect("robot context");
        let mut node = create_node(&ctx, "fake_robot").expect("robot node");
        let states = create_publisher(&mut node, "/joint_states", 10).expect("state publisher");
        Robot {
            node,
            states,
            _ctx: ctx,
        }
    }

    /// A state whose joints are listed in reverse order, positions `k + i/10`.
    fn state(names: &[String], k: usize) -> JointState {
        let rev: Vec<usize> = (0..names.len()).rev().collect();
        JointState {
            header: Header {
                stamp: Time::now(),
                frame_id: String::new(),
            },
            name: rev.iter().map(|&i| names[i].clone()).collect(),
            position: rev.iter().map(|&i| k as f64 + i as f64 / 10.0).collect(),
            velocity: rev.iter().map(|&i| -(i as f64)).collect(),
            effort: vec![],
        }
    }
}

fn bridge_config(domain: u16, names: &[String]) -> BridgeConfig {
    let mut cfg = BridgeConfig::new(names.to_vec());
    cfg.domain_id = Some(domain);
    cfg.loopback_only = true;
    // The loss tests must not depend on scheduling on a shared machine: a generous watchdog
    // and age limit. The watchdog's timing has its own test.
    cfg.watchdog.timeout = Duration::from_secs(1);
    cfg.max_state_age = Some(Duration::from_secs(1));
    // Commands in a different order from the model to exercise the mapping.
    let mut order = names.to_vec();
    order.rotate_left(2);
    cfg.commands = CommandMapping::effort_controller(order);
    cfg
}

/// Runs `NUM_MSGS` ticks at 1 kHz: the robot publishes a state and the bridge reads it and
/// sends torque `k + i/100` for joint `i`; then drains what is still in flight (the watchdog
/// trips then, as states stop). Returns the watchdog trips while the ticks ran.
fn run_ticks(
    bridge: &mut Bridge,
    robot: &Robot,
    names: &[String],
    mut poll_robot: impl FnMut(),
) -> u64 {
    let start = Instant::now();
    let mut tau = vec![0.0; N];
    for k in 0..NUM_MSGS {
        robot
            .states
            .publish(Robot::state(names, k))
            .expect("robot publish");
        bridge.read_state().expect("valid states");
        for (i, t) in tau.iter_mut().enumerate() {
            *t = k as f64 + i as f64 / 100.0;
        }
        let rep = bridge.send_torque(&tau).expect("send torque");
        assert!(!rep.safe, "watchdog tripped at tick {k}");
        poll_robot();
        if sleep_until(start + PERIOD * (k as u32 + 1)) {
            bridge.record_overrun();
        }
    }
    let num_trips = bridge.stats().num_watchdog_trips;
    // Let the last samples arrive.
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(300) {
        let _ = bridge.read_state();
        poll_robot();
        std::thread::sleep(Duration::from_millis(1));
    }
    num_trips
}

#[test]
fn effort_controller_round_trip_loses_nothing_at_1khz() {
    if reexec_in_netns(
        "effort_controller_round_trip_loses_nothing_at_1khz",
        Duration::from_secs(60),
    ) {
        return;
    }
    let domain = 11;
    let names = joint_names(N);
    let mut robot = Robot::new(domain);
    let cmd_sub: Subscription<Float64MultiArray> =
        create_subscription(&mut robot.node, "/effort_controller/commands", 10)
            .expect("command subscription");
    let mut bridge = Bridge::new(bridge_config(domain, &names)).expect("bridge");
    assert!(
        bridge.wait_for_peers(Duration::from_secs(15)),
        "bridge and robot did not discover each other"
    );
    assert!(wait_until(Duration::from_secs(15), || {
        robot.node.subscription_count("/joint_states") > 0
            && robot.node.publisher_count("/effort_controller/commands") > 0
    }));
    let mut received: Vec<Float64MultiArray> = Vec::new();
    let num_trips = run_ticks(&mut bridge, &robot, &names, || {
        while let Ok(Some((m, _))) = cmd_sub.take() {
            received.push(m);
        }
    });

    let stats = bridge.stats();
    eprintln!("{}", stats.summary_lines().join("\n"));
    assert_eq!(stats.num_states_received, NUM_MSGS as u64, "states lost");
    assert_eq!(stats.num_states_invalid, 0);
    assert_eq!(stats.num_publish_would_block, 0);
    assert_eq!(num_trips, 0, "watchdog tripped while states flowed");
    assert_eq!(received.len(), NUM_MSGS, "commands lost");
    // The newest state is the last one, mapped back into model order.
    let s = bridge.state().expect("a state");
    for i in 0..N {
        assert_eq!(s.q[i], (NUM_MSGS - 1) as f64 + i as f64 / 10.0);
        assert_eq!(s.qd[i], -(i as f64));
    }
    // Commands come in order, in the configured joint order (model order rotated by 2).
    for (k, m) in received.iter().enumerate() {
        assert_eq!(m.data.len(), N);
        for (slot, v) in m.data.iter().enumerate() {
            let joint = (slot + 2) % N;
            assert_eq!(
                *v,
                k as f64 + joint as f64 / 100.0,
                "command {k} slot {slot}"
            );
        }
        assert_eq!(m.layout.dim[0].size, N as u32);
    }
}

#[test]
fn baxter_limbs_get_torque_mode_commands_by_name() {
    if reexec_in_netns(
        "baxter_limbs_get_torque_mode_commands_by_name",
        Duration::from_secs(60),
    ) {
        return;
    }
    let domain = 12;
    let names = joint_names(N);
    let mut robot = Robot::new(domain);
    let left: Subscription<JointCommand> =
        create_subscription(&mut robot.node, "/robot/limb/left/joint_command", 10).expect("left");
    let right: Subscription<JointCommand> =
        create_subscription(&mut robot.node, "/robot/limb/right/joint_command", 10).expect("right");
    let mut cfg = bridge_config(domain, &names);
    let left_joints = vec!["j4".to_string(), "j0".to_string(), "j2".to_string()];
    let right_joints = vec!["j1".to_string(), "j6".to_string()];
    cfg.commands = CommandMapping::baxter(vec![
        ("left".into(), left_joints.clone()),
        ("right".into(), right_joints.clone()),
    ]);
    let mut bridge = Bridge::new(cfg).expect("bridge");
    assert!(bridge.wait_for_peers(Duration::from_secs(15)));
    assert!(wait_until(Duration::from_secs(15), || {
        robot.node.subscription_count("/joint_states") > 0
            && robot.node.publisher_count("/robot/limb/left/joint_command") > 0
            && robot
                .node
                .publisher_count("/robot/limb/right/joint_command")
                > 0
    }));
    let mut got_left = Vec::new();
    let mut got_right = Vec::new();
    let num_trips = run_ticks(&mut bridge, &robot, &names, || {
        while let Ok(Some((m, _))) = left.take() {
            got_left.push(m);
        }
        while let Ok(Some((m, _))) = right.take() {
            got_right.push(m);
        }
    });
    assert_eq!(num_trips, 0, "watchdog tripped while states flowed");
    assert_eq!(bridge.stats().num_publish_would_block, 0);
    assert_eq!(got_left.len(), NUM_MSGS, "left commands lost");
    assert_eq!(got_right.len(), NUM_MSGS, "right commands lost");
    for (side, got, joints) in [
        ("left", &got_left, &left_joints),
        ("right", &got_right, &right_joints),
    ] {
        for (k, m) in got.iter().enumerate() {
            assert_eq!(m.mode, JointCommand::TORQUE_MODE, "{side}");
            assert_eq!(&m.names, joints, "{side}");
            for (name, v) in m.names.iter().zip(&m.command) {
                let i: usize = name[1..].parse().expect("jN");
                assert_eq!(*v, k as f64 + i as f64 / 100.0, "{side} {name} at {k}");
            }
        }
    }
}

#[test]
fn silent_peer_trips_the_watchdog_within_twice_its_period_and_it_stays_latched() {
    if reexec_in_netns(
        "silent_peer_trips_the_watchdog_within_twice_its_period_and_it_stays_latched",
        Duration::from_secs(60),
    ) {
        return;
    }
    let domain = 13;
    let names = joint_names(N);
    let mut robot = Robot::new(domain);
    let cmd_sub: Subscription<Float64MultiArray> =
        create_subscription(&mut robot.node, "/effort_controller/commands", 10)
            .expect("command subscription");
    let mut cfg = bridge_config(domain, &names);
    // 50 ms so that a loaded machine does not trip it while states flow (the 20 ms default
    // is covered by the watchdog's unit tests on a simulated clock).
    cfg.watchdog.timeout = Duration::from_millis(50);
    cfg.max_state_age = Some(Duration::from_millis(50));
    let mut bridge = Bridge::new(cfg).expect("bridge");
    assert!(bridge.wait_for_peers(Duration::from_secs(15)));
    assert!(wait_until(Duration::from_secs(15), || {
        robot.node.subscription_count("/joint_states") > 0
    }));
    let timeout = bridge.watchdog().config().timeout;
    let tau = vec![5.0; N];
    let start = Instant::now();
    let mut last_fresh: Option<Instant> = None;
    let mut stopped_at: Option<Instant> = None;
    let mut tripped_at: Option<Instant> = None;
    let mut num_safe_after_resume = 0;
    let mut last_cmd = None;
    // 200 ticks with states, 100 silent ticks, 200 ticks with states again.
    for k in 0..500u32 {
        let publishing = !(200..300).contains(&k);
        if k == 200 {
            stopped_at = Some(Instant::now());
        }
        if publishing {
            robot
                .states
                .publish(Robot::state(&names, k as usize))
                .expect("robot publish");
        }
        let read = bridge.read_state().expect("valid");
        if read.fresh && tripped_at.is_none() {
            last_fresh = Some(Instant::now());
        }
        if read.watchdog != WatchdogStatus::Ok && tripped_at.is_none() {
            tripped_at = Some(Instant::now());
            assert!(k >= 200, "tripped while states were flowing (tick {k})");
        }
        let rep = bridge.send_torque(&tau).expect("send");
        if k >= 350 {
            assert!(rep.safe, "watchdog cleared by resumed states at tick {k}");
            num_safe_after_resume += 1;
        }
        while let Ok(Some((m, _))) = cmd_sub.take() {
            last_cmd = Some(m);
        }
        sleep_until(start + PERIOD * (k + 1));
    }
    assert!(
        tripped_at.is_some(),
        "the watchdog must trip when states stop"
    );
    assert!(last_fresh.is_some(), "states before the silence");
    // On the bridge's own control clock: from the last fresh state to the latch.
    let wd = bridge.watchdog();
    let silence = Duration::from_nanos(wd.tripped_at_ns().expect("tripped") - wd.last_fresh_ns());
    eprintln!("watchdog tripped {silence:?} after the last fresh state (timeout {timeout:?})");
    assert!(
        silence >= timeout,
        "tripped after {silence:?}, before the timeout"
    );
    // In real time, from the robot's first missing state to the latch.
    let delay = tripped_at.expect("tripped") - stopped_at.expect("stopped");
    eprintln!("watchdog latched {delay:?} after the robot went silent");
    assert!(
        delay <= 2 * timeout,
        "latched {delay:?} after the silence, later than 2x the timeout"
    );
    assert_eq!(num_safe_after_resume, 150);
    assert_eq!(bridge.stats().num_watchdog_trips, 1);
    assert!(bridge.watchdog().is_safe());
    let d = bridge.trip_diagnostic().expect("a trip message");
    assert_eq!(d.code, "imp::ros2-watchdog");
    assert!(
        d.message
            .contains("no fresh joint state on `/joint_states`"),
        "{}",
        d.message
    );
    assert!(
        d.render(100).contains("stopped publishing"),
        "{}",
        d.render(100)
    );
    // The robot saw zero torque (the default safe state) once latched.
    std::thread::sleep(Duration::from_millis(100));
    while let Ok(Some((m, _))) = cmd_sub.take() {
        last_cmd = Some(m);
    }
    assert_eq!(last_cmd.expect("commands").data, vec![0.0; N]);
    // Issue 13: with a hold bias (g(q) of the last state, for a robot that does not cancel
    // gravity) the latched hold carries it; the controller's torque still does not get through.
    let bias: Vec<f64> = (0..N).map(|i| 0.5 * i as f64).collect();
    bridge.set_hold_bias(&bias);
    let rep = bridge.send_torque(&[9.0; N]).expect("send");
    assert!(rep.safe);
    assert_eq!(bridge.last_torque(), bias.as_slice());
}

#[test]
fn malformed_states_over_dds_are_error_values_and_grippers_publish() {
    if reexec_in_netns(
        "malformed_states_over_dds_are_error_values_and_grippers_publish",
        Duration::from_secs(60),
    ) {
        return;
    }
    let domain = 14;
    let names = joint_names(N);
    let mut robot = Robot::new(domain);
    let gripper: Subscription<Float64MultiArray> =
        create_subscription(&mut robot.node, "/left_gripper/commands", 10).expect("gripper sub");
    let _cmds: Subscription<Float64MultiArray> =
        create_subscription(&mut robot.node, "/effort_controller/commands", 10).expect("sub");
    let mut cfg = bridge_config(domain, &names);
    cfg.gripper_topics = vec!["/left_gripper/commands".into()];
    cfg.watchdog.timeout = Duration::from_secs(2);
    let mut bridge = Bridge::new(cfg).expect("bridge");
    assert!(bridge.wait_for_peers(Duration::from_secs(15)));
    assert!(wait_until(Duration::from_secs(15), || {
        robot.node.subscription_count("/joint_states") > 0
            && robot.node.publisher_count("/left_gripper/commands") > 0
    }));

    let good = Robot::state(&names, 1);
    let mut nan = Robot::state(&names, 2);
    nan.velocity[3] = f64::NAN;
    let mut unknown = Robot::state(&names, 3);
    unknown.name[0] = "elbow_of_another_robot".into();
    let mut short = Robot::state(&names, 4);
    short.position.pop();
    let cases = [
        (nan, "velocity of `j3` is NaN"),
        // Issue 13: the other robot's joint is skipped; the driven joint it replaced is missing.
        (unknown, "lacks joint `j6` (on `/joint_states`)"),
        (short, "6 position values for 7 joint names"),
    ];
    robot.states.publish(good).expect("publish");
    assert!(wait_until(Duration::from_secs(5), || {
        bridge.read_state().is_ok_and(|r| r.fresh)
    }));
    let q_good = bridge.state().expect("good state").q.clone();
    for (bad, want) in cases {
        robot.states.publish(bad).expect("publish");
        let mut err = None;
        assert!(wait_until(Duration::from_secs(5), || {
            match bridge.read_state() {
                Err(d) => {
                    err = Some(d);
                    true
                }
                Ok(_) => false,
            }
        }));
        let d = err.expect("an error");
        assert_eq!(d.code, "imp::ros2-bad-joint-state");
        assert!(d.message.contains(want), "`{}` lacks `{want}`", d.message);
        assert!(d.help.is_some());
        // The last good state is kept, and the watchdog goes on.
        assert_eq!(bridge.state().expect("kept").q, q_good);
    }
    assert_eq!(bridge.stats().num_states_invalid, 3);

    assert!(bridge.send_gripper(0, 0.25).expect("gripper"));
    assert!(bridge.send_gripper(1, 0.25).is_err(), "no second gripper");
    assert!(bridge.send_gripper(0, f64::NAN).is_err());
    let mut got = None;
    assert!(wait_until(Duration::from_secs(5), || {
        if let Ok(Some((m, _))) = gripper.take() {
            got = Some(m);
        }
        got.is_some()
    }));
    assert_eq!(got.expect("gripper command").data, vec![0.25]);
    // A torque vector of the wrong length is an error value too.
    let e = bridge.send_torque(&[0.0; 3]).expect_err("wrong length");
    assert_eq!(e.code, "imp::ros2-bad-command");
}

#[test]
fn a_burst_yields_only_its_newest_state_and_stale_states_are_rejected() {
    if reexec_in_netns(
        "a_burst_yields_only_its_newest_state_and_stale_states_are_rejected",
        Duration::from_secs(60),
    ) {
        return;
    }
    let domain = 15;
    let names = joint_names(N);
    let mut robot = Robot::new(domain);
    let _cmds: Subscription<Float64MultiArray> =
        create_subscription(&mut robot.node, "/effort_controller/commands", 10).expect("sub");
    let mut cfg = bridge_config(domain, &names);
    cfg.watchdog.timeout = Duration::from_secs(5);
    cfg.max_state_age = Some(Duration::from_millis(50));
    let mut bridge = Bridge::new(cfg).expect("bridge");
    assert!(bridge.wait_for_peers(Duration::from_secs(15)));
    assert!(wait_until(Duration::from_secs(15), || {
        robot.node.subscription_count("/joint_states") > 0
    }));
    // A burst of 6 states between two ticks: one read takes all, keeps the newest.
    for k in 10..16 {
        robot
            .states
            .publish(Robot::state(&names, k))
            .expect("publish");
    }
    std::thread::sleep(Duration::from_millis(30));
    let read = bridge.read_state().expect("valid");
    assert_eq!(read.num_taken, 6);
    assert!(read.fresh);
    assert_eq!(bridge.state().expect("state").q[0], 15.0);
    assert_eq!(bridge.stats().num_states_superseded, 5);

    // A state stamped 1 s before the last one is out of order: counted, not used, not fresh.
    let mut old = Robot::state(&names, 99);
    old.header.stamp = Time::from_nanos(old.header.stamp.to_nanos() - 1_000_000_000);
    robot.states.publish(old).expect("publish");
    let read = next_read(&mut bridge);
    assert!(!read.fresh, "an out-of-order state counted as fresh");
    assert_eq!(bridge.stats().num_states_out_of_order, 1);
    assert_eq!(bridge.stats().num_states_stale, 0);
    assert_eq!(
        bridge.state().expect("state").q[0],
        15.0,
        "out-of-order state used"
    );
    // Issue 13: a state that arrived longer ago than the maximum age (50 ms) is stale, whatever
    // its stamp says: it is judged by arrival on this machine's clock.
    robot
        .states
        .publish(Robot::state(&names, 100))
        .expect("publish");
    std::thread::sleep(Duration::from_millis(120));
    let read = next_read(&mut bridge);
    assert!(!read.fresh, "a state that waited 120 ms counted as fresh");
    assert_eq!(bridge.stats().num_states_stale, 1);
    assert_eq!(
        bridge.state().expect("state").q[0],
        15.0,
        "stale state used"
    );
}

/// Reads until a state was taken (within 5 s).
fn next_read(bridge: &mut Bridge) -> imp::backends::ros2::StateRead {
    let mut read = None;
    assert!(wait_until(Duration::from_secs(5), || {
        let r = bridge.read_state().expect("valid");
        let got = r.num_taken > 0;
        read = Some(r);
        got
    }));
    read.expect("read")
}

/// Issue 13: a robot that stamps its states with simulation time (from 0 s) and publishes
/// joints no arm drives (fingers, a mimic joint) is accepted: every state fresh, the skipped
/// joints counted, and the stamps' offset from arrival (about minus the Unix time) reported.
#[test]
fn issue_13_sim_time_stamps_and_extra_joints_are_accepted() {
    if reexec_in_netns(
        "issue_13_sim_time_stamps_and_extra_joints_are_accepted",
        Duration::from_secs(60),
    ) {
        return;
    }
    let domain = 16;
    let names = joint_names(N);
    let mut robot = Robot::new(domain);
    let _cmds: Subscription<Float64MultiArray> =
        create_subscription(&mut robot.node, "/effort_controller/commands", 10).expect("sub");
    let mut cfg = bridge_config(domain, &names);
    cfg.watchdog.timeout = Duration::from_secs(5);
    cfg.max_state_age = Some(Duration::from_millis(50));
    let mut bridge = Bridge::new(cfg).expect("bridge");
    assert!(bridge.wait_for_peers(Duration::from_secs(15)));
    assert!(wait_until(Duration::from_secs(15), || {
        robot.node.subscription_count("/joint_states") > 0
    }));
    let mut num_fresh = 0;
    for k in 0..200usize {
        let mut m = Robot::state(&names, k);
        // Simulation time: 1 ms per state from 0.
        m.header.stamp = Time::from_nanos(k as i64 * 1_000_000);
        for finger in ["finger_joint1", "finger_joint2"] {
            m.name.push(finger.into());
            m.position.push(0.02);
            m.velocity.push(0.0);
        }
        robot.states.publish(m).expect("publish");
        std::thread::sleep(Duration::from_millis(2));
        if bridge.read_state().expect("valid").fresh {
            num_fresh += 1;
        }
    }
    let s = bridge.stats();
    println!("{}", s.summary_lines().join("\n"));
    assert!(
        num_fresh >= 150,
        "only {num_fresh} of 200 states were fresh"
    );
    assert_eq!(s.num_states_stale, 0);
    assert_eq!(s.num_states_out_of_order, 0);
    assert_eq!(s.num_states_invalid, 0);
    assert_eq!(s.ignored_joints, ["finger_joint1", "finger_joint2"]);
    // Two per decoded state: every fresh one, never more than all that arrived (the older
    // states of a burst are superseded undecoded).
    let ignored = s.num_ignored_joint_values;
    assert!(
        ignored.is_multiple_of(2) && ignored >= 2 * num_fresh,
        "{ignored}"
    );
    assert!(ignored <= 2 * s.num_states_received, "{ignored}");
    let offset = s.stamp_offset.mean_s().expect("offset");
    let unix = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .expect("clock")
        .as_secs_f64();
    assert!(
        (offset - unix).abs() < 60.0,
        "offset {offset} s, now {unix} s"
    );
    // 2 ms sleeps against 1 ms stamp steps: the offset grows ~1 ms a state; the jitter is
    // reported, not judged.
    assert!(s.stamp_offset.jitter_ms().is_some_and(|j| j > 0.0));
}
