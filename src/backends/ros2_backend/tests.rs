//! Unit tests of the ROS 2 backend: the settings' mapping onto the bridge, faults, an unbound
//! backend.
use super::*;
use crate::backends::ros2::{CommandMapping, SafeMode};

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

#[test]
fn bridge_config_maps_flags_onto_both_command_mappings() {
    let joints = names(&["right_s0", "left_s0", "left_e1"]);
    let driven = Driven {
        names: joints.clone(),
        dofs: vec![1, 2, 3],
        arms: vec![],
    };
    let mut s = Ros2Settings {
        domain_id: Some(7),
        loopback_only: true,
        watchdog: Duration::from_millis(150),
        max_state_age: None,
        ..Ros2Settings::default()
    };
    let c = s
        .bridge_config(&driven, Duration::from_millis(2))
        .expect("config");
    assert!(c.validate_driven().is_ok());
    assert_eq!(c.domain_id, Some(7));
    assert!(c.loopback_only);
    assert_eq!(c.watchdog.timeout, Duration::from_millis(150));
    assert_eq!(c.max_state_age, None);
    assert_eq!(c.control_period, Duration::from_millis(2));
    assert_eq!(c.safe_mode, SafeMode::Damping(vec![5.0; 3]));
    assert_eq!(
        c.commands.topics(),
        [("/effort_controller/commands".to_string(), joints.clone())]
    );
    // The robot's side publishes every joint and applies the same command.
    let all = names(&["head_pan", "right_s0", "left_s0", "left_e1"]);
    let r = s
        .robot_config(&all, &driven, Duration::from_millis(2))
        .expect("robot");
    assert!(r.validate().is_ok());
    assert_eq!(r.joint_names, all);
    s.commands = CommandKind::Baxter;
    s.hold_damping = 0.0;
    let c = s
        .bridge_config(&driven, Duration::from_millis(1))
        .expect("config");
    assert_eq!(c.safe_mode, SafeMode::Zero);
    let CommandMapping::Baxter { limbs } = &c.commands else {
        panic!("not Baxter: {:?}", c.commands);
    };
    assert_eq!(limbs.len(), 2);
    assert_eq!(limbs[0].joints, names(&["left_s0", "left_e1"]));
    assert_eq!(limbs[1].joints, names(&["right_s0"]));
    s.effort_joints = Some(joints);
    assert!(s.bridge_config(&driven, Duration::from_millis(1)).is_err());
}

#[test]
fn faults_keep_the_code_and_the_help() {
    let d = Diagnostic::error(WATCHDOG_TRIPPED, "silence").with_help("check the robot");
    let f = fault(d);
    assert_eq!(f.code, WATCHDOG_TRIPPED);
    assert_eq!(f.message, "silence (help: check the robot)");
}

#[test]
fn unbound_backend_faults_instead_of_panicking() {
    let mut b = Ros2Backend::new(Ros2Settings::default());
    let (mut q, mut qd) = ([0.0; 2], [0.0; 2]);
    assert_eq!(
        b.read_state(&mut q, &mut qd).map_err(|f| f.code),
        Err(DDS_SETUP)
    );
    assert!(b.write_torques(&[0.0; 2]).is_err());
    assert!(b.bridge_stats().is_none());
    assert!(b.stats_json().is_null());
    assert!(b.finish().is_none());
}
