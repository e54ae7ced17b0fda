//! The robot side ([`RobotEndpoint`], what a simulator serves) against the bridge over DDS on
//! loopback, for both command mappings: states go out by name, torques come back by name.

mod ros2_support;

use imp::backends::ros2::msg::Time;
use imp::backends::ros2::{Bridge, BridgeConfig, CommandMapping, RobotEndpoint};
use ros2_support::{joint_names, reexec_in_netns, sleep_until, wait_until};
use std::time::{Duration, Instant};

const N: usize = 7;

/// 300 ticks at 1 kHz of a toy loop: the robot's q moves; the bridge commands τᵢ = 10·qᵢ + i.
fn close_the_loop(domain: u16, commands: CommandMapping) {
    let mut cfg = BridgeConfig::new(joint_names(N));
    cfg.domain_id = Some(domain);
    cfg.loopback_only = true;
    cfg.commands = commands;
    // Not a timing test: a loaded machine must not trip the watchdog here.
    cfg.watchdog.timeout = Duration::from_secs(1);
    cfg.max_state_age = Some(Duration::from_secs(1));
    let mut robot_cfg = cfg.clone();
    robot_cfg.node_name = "served_robot".into();
    let mut robot = RobotEndpoint::new(&robot_cfg).expect("robot endpoint");
    let mut bridge = Bridge::new(cfg).expect("bridge");
    assert!(
        bridge.wait_for_peers(Duration::from_secs(15)),
        "bridge sees no robot"
    );
    assert!(
        wait_until(Duration::from_secs(15), || robot.peers_matched()),
        "robot sees no bridge"
    );
    let mut q = vec![0.0; N];
    let qd = vec![0.5; N];
    let mut tau = vec![0.0; N];
    let start = Instant::now();
    let mut num_fresh = 0;
    for k in 0..300u32 {
        for (i, qi) in q.iter_mut().enumerate() {
            *qi = 0.001 * k as f64 + i as f64;
        }
        assert!(
            robot
                .publish_state(Time::now(), &q, &qd, &[])
                .expect("state")
        );
        robot.take_commands().expect("valid commands");
        let read = bridge.read_state().expect("valid state");
        assert!(!read.watchdog_tripped(), "watchdog tripped at tick {k}");
        if read.fresh {
            num_fresh += 1;
        }
        if let Some(s) = bridge.state() {
            for (i, t) in tau.iter_mut().enumerate() {
                *t = 10.0 * s.q[i] + i as f64;
            }
            assert_eq!(s.qd, qd);
        }
        bridge.send_torque(&tau).expect("send");
        sleep_until(start + Duration::from_millis(k as u64 + 1));
    }
    assert!(wait_until(Duration::from_secs(5), || {
        let _ = robot.take_commands();
        robot.num_commands() >= bridge.stats().num_commands_published
    }));
    assert_eq!(robot.num_commands(), bridge.stats().num_commands_published);
    assert!(num_fresh > 0);
    // Every state reached the bridge (the newest of each burst was used).
    assert!(wait_until(Duration::from_secs(5), || {
        let _ = bridge.read_state();
        bridge.stats().num_states_received >= 300
    }));
    assert_eq!(bridge.stats().num_states_received, 300, "states lost");
    // The robot applies, joint by joint, exactly the last torque the bridge published.
    assert_eq!(robot.torque(), bridge.last_torque());
    for (i, (&applied, &sent)) in robot.torque().iter().zip(&tau).enumerate() {
        assert_eq!(applied, sent, "joint {i}");
        assert!(applied >= 11.0 * i as f64, "joint {i}");
    }
}

#[test]
fn robot_endpoint_serves_the_effort_controller() {
    if reexec_in_netns(
        "robot_endpoint_serves_the_effort_controller",
        Duration::from_secs(60),
    ) {
        return;
    }
    let mut order = joint_names(N);
    order.swap(0, 5);
    close_the_loop(41, CommandMapping::effort_controller(order));
}

#[test]
fn robot_endpoint_serves_baxter_limbs() {
    if reexec_in_netns(
        "robot_endpoint_serves_baxter_limbs",
        Duration::from_secs(60),
    ) {
        return;
    }
    let names = joint_names(N);
    close_the_loop(
        42,
        CommandMapping::baxter(vec![
            ("left".into(), names[..3].iter().rev().cloned().collect()),
            ("right".into(), names[3..].to_vec()),
        ]),
    );
}
