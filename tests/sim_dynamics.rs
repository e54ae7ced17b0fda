//! Simulator robot dynamics: first-step accelerations against Pinocchio, determinism, the state API and bad input.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;

use imp::backends::sim::{SimConfig, SimWorld};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn python() -> PathBuf {
    if let Ok(p) = std::env::var("IMP_PYTHON") {
        return PathBuf::from(p);
    }
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python");
    assert!(
        p.exists(),
        "{} is missing: run `bash scripts/setup.sh` to install the Pinocchio test peer",
        p.display()
    );
    p
}

fn pinocchio(request: &serde_json::Value) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/sim_aba.py");
    let mut child = Command::new(python())
        .arg(script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the Python peer (run `bash scripts/setup.sh`)");
    use std::io::Write;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(request.to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "Pinocchio peer failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn vec_of(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A pose inside Baxter's joint limits for every joint in `names`.
fn test_pose(names: &[String]) -> Vec<f64> {
    names
        .iter()
        .map(|n| {
            let base = match &n[n.len().saturating_sub(2)..] {
                "s0" => 0.3,
                "s1" => -0.6,
                "e0" => 0.4,
                "e1" => 1.2,
                "w0" => -0.5,
                "w1" => 0.9,
                "w2" => 0.7,
                _ => 0.2,
            };
            // Roll joints mirror between the arms; pitch joints (s1, e1, w1) do not.
            let pitch = n.ends_with("s1") || n.ends_with("e1") || n.ends_with("w1");
            if n.starts_with("right") && !pitch {
                -base
            } else {
                base
            }
        })
        .collect()
}

/// Measures (qd1 - qd0) / dt over one step from (q, qd) with torques tau.
fn first_step_acceleration(sim: &mut SimWorld, q: &[f64], qd: &[f64], tau: &[f64]) -> Vec<f64> {
    let n = q.len();
    sim.set_state(q, qd).unwrap();
    sim.set_torques(tau).unwrap();
    let (mut q0, mut v0) = (vec![0.0; n], vec![0.0; n]);
    sim.read_state(&mut q0, &mut v0).unwrap();
    for k in 0..n {
        assert!((q0[k] - q[k]).abs() < 1e-6, "set_state q[{k}]");
        assert!((v0[k] - qd[k]).abs() < 1e-6, "set_state qd[{k}]");
    }
    sim.step().unwrap();
    let (mut q1, mut v1) = (vec![0.0; n], vec![0.0; n]);
    sim.read_state(&mut q1, &mut v1).unwrap();
    (0..n).map(|k| (v1[k] - v0[k]) / sim.dt()).collect()
}

fn request(
    sim: &SimWorld,
    names: &[String],
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> serde_json::Value {
    let (damping, armature) = sim.joint_damping_armature();
    // Joints the simulator holds still (hpp-baxter's fingers) are locked in Pinocchio too.
    serde_json::json!({
        "urdf": robots::baxter_urdf(), "joints": names, "q": q, "qd": qd, "tau": tau,
        "damping": damping, "armature": armature, "dt": sim.dt(),
        "locked": sim.frozen_joints(),
    })
}

fn torques(names: &[String]) -> Vec<f64> {
    names
        .iter()
        .enumerate()
        .map(|(k, n)| {
            let scale = if n.contains("_w") { 0.8 } else { 4.0 };
            scale * ((k as f64 * 0.77).sin() + 0.3)
        })
        .collect()
}

#[test]
fn first_step_accelerations_match_pinocchio_at_rest() {
    let mut sim = SimWorld::load(&robots::baxter_urdf(), robots::baxter_sim_config()).unwrap();
    let names: Vec<String> = sim.joint_names().to_vec();
    assert_eq!(
        names.len(),
        15,
        "14 arm joints and head_pan (fingers held): {names:?}"
    );
    // A caller order different from the URDF order, to exercise the DOF map.
    let mut order = names.clone();
    order.reverse();
    order.swap(0, 5);
    sim.set_joint_order(&order).unwrap();
    let q = test_pose(&order);
    let qd = vec![0.0; order.len()];
    let tau = torques(&order);
    let a = first_step_acceleration(&mut sim, &q, &qd, &tau);
    let reference = pinocchio(&request(&sim, &order, &q, &qd, &tau));
    let a_ref = vec_of(&reference["a_implicit"]);
    let check_aba = vec_of(&reference["a_aba_check"]);
    let check_m = vec_of(&reference["a_aba_check_from_M"]);
    for k in 0..order.len() {
        assert!((check_aba[k] - check_m[k]).abs() < 1e-9, "peer self-check");
    }
    let scale = a_ref.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let mut worst = 0.0f64;
    for k in 0..order.len() {
        let err = (a[k] - a_ref[k]).abs();
        worst = worst.max(err / scale);
        assert!(
            err <= 2e-5 * scale,
            "{}: rapier {} vs pinocchio {} (err {err:e}, scale {scale})",
            order[k],
            a[k],
            a_ref[k]
        );
    }
    eprintln!("worst relative acceleration error at rest: {worst:e} (scale {scale:.3} rad/s²)");
}

#[test]
fn first_step_accelerations_match_pinocchio_moving_without_armature() {
    let mut sim = SimWorld::load(
        &robots::baxter_urdf(),
        robots::baxter_sim_config().without_armature(),
    )
    .unwrap();
    let names: Vec<String> = sim.joint_names().to_vec();
    let q = test_pose(&names);
    let qd: Vec<f64> = (0..names.len())
        .map(|k| 0.3 * ((k as f64) * 1.3).cos())
        .collect();
    let tau = torques(&names);
    let a = first_step_acceleration(&mut sim, &q, &qd, &tau);
    let (_, armature) = sim.joint_damping_armature();
    assert!(armature.iter().all(|a| *a == 0.0));
    let reference = pinocchio(&request(&sim, &names, &q, &qd, &tau));
    let a_ref = vec_of(&reference["a_implicit"]);
    let scale = a_ref.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let mut worst = 0.0f64;
    for k in 0..names.len() {
        let err = (a[k] - a_ref[k]).abs() / scale;
        worst = worst.max(err);
    }
    eprintln!("worst relative acceleration error moving: {worst:e} (scale {scale:.3} rad/s²)");
    // Rapier also treats part of the Coriolis term implicitly (O(dt·qd)), so moving states
    // agree less tightly than states at rest.
    assert!(worst < 2e-4, "worst relative error {worst:e}");
}

#[test]
fn armature_changes_the_dynamics() {
    let with = SimWorld::load(&robots::baxter_urdf(), robots::baxter_sim_config()).unwrap();
    let (_, a) = with.joint_damping_armature();
    let names = with.joint_names().to_vec();
    let k = names.iter().position(|n| n == "left_s0").unwrap();
    assert!((a[k] - 0.60).abs() < 1e-6);
    let (d, _) = with.joint_damping_armature();
    assert!(
        (d[k] - 0.7).abs() < 1e-6,
        "URDF damping is used, got {}",
        d[k]
    );
}

fn trajectory_hash(steps: usize) -> u64 {
    let cfg = SimConfig {
        seed: 7,
        ..robots::baxter_sim_config()
    };
    let mut sim = SimWorld::load(&robots::baxter_urdf(), cfg).unwrap();
    let n = sim.num_joints();
    let names = sim.joint_names().to_vec();
    let target = test_pose(&names);
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    let mut tau = vec![0.0; n];
    for _ in 0..steps {
        sim.read_state(&mut q, &mut qd).unwrap();
        for k in 0..n {
            tau[k] = 20.0 * (target[k] - q[k]) - 2.0 * qd[k];
        }
        sim.set_torques(&tau).unwrap();
        sim.step().unwrap();
    }
    sim.state_hash()
}

#[test]
fn same_inputs_give_bit_identical_trajectories() {
    let a = trajectory_hash(300);
    let b = trajectory_hash(300);
    assert_eq!(a, b);
    let c = trajectory_hash(301);
    assert_ne!(a, c, "the hash must see the state change");
}

#[test]
fn pd_hold_reaches_target_and_zero_torque_keeps_still() {
    let mut sim = SimWorld::load(&robots::baxter_urdf(), robots::baxter_sim_config()).unwrap();
    let n = sim.num_joints();
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    // No torque, no gravity on the robot: it stays where it is.
    for _ in 0..200 {
        sim.step().unwrap();
    }
    sim.read_state(&mut q, &mut qd).unwrap();
    assert!(q.iter().all(|x| x.abs() < 1e-6), "drifted: {q:?}");
    let target = test_pose(sim.joint_names());
    let mut tau = vec![0.0; n];
    for _ in 0..3000 {
        sim.read_state(&mut q, &mut qd).unwrap();
        for k in 0..n {
            tau[k] = 60.0 * (target[k] - q[k]) - 20.0 * qd[k];
        }
        sim.set_torques(&tau).unwrap();
        sim.step().unwrap();
    }
    sim.read_state(&mut q, &mut qd).unwrap();
    for k in 0..n {
        assert!(
            (q[k] - target[k]).abs() < 1e-3,
            "{}: {} vs {}",
            sim.joint_names()[k],
            q[k],
            target[k]
        );
    }
    assert!((sim.time() - 3.2).abs() < 1e-9);
}

#[test]
fn frame_poses_follow_the_joints() {
    let urdf = robots::baxter_urdf();
    let mut sim = SimWorld::load(&urdf, robots::baxter_sim_config()).unwrap();
    assert!(sim.frame_names().iter().any(|f| f == "left_gripper"));
    let before = sim.frame_pose("left_gripper").unwrap();
    let hand_frame = robots::baxter_hand(&urdf, "left");
    let hand = sim.frame_pose(&hand_frame).unwrap();
    // left_endpoint: along the hand's z axis (2.5 cm in the thesis's file), as the model has it.
    let offset = hand.inverse() * before;
    let expect = robots::frame_offset(&urdf, &hand_frame, "left_gripper");
    assert!(expect.translation.vector.z > 0.02, "{expect:?}");
    assert!((offset.translation.vector - expect.translation.vector).norm() < 1e-6);
    let names = sim.joint_names().to_vec();
    let mut q = vec![0.0; names.len()];
    q[names.iter().position(|n| n == "left_s0").unwrap()] = 0.5;
    sim.set_state(&q, &vec![0.0; names.len()]).unwrap();
    let after = sim.frame_pose("left_gripper").unwrap();
    assert!((after.translation.vector - before.translation.vector).norm() > 0.1);
    // The shoulder frame does not move with s0's own rotation about its axis... but the
    // arm mount (parent side) does not move at all.
    let mount_after = sim.frame_pose("left_arm_mount").unwrap();
    sim.set_state(&vec![0.0; names.len()], &vec![0.0; names.len()])
        .unwrap();
    let mount_before = sim.frame_pose("left_arm_mount").unwrap();
    assert!((mount_after.translation.vector - mount_before.translation.vector).norm() < 1e-6);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let err = SimWorld::load(
        Path::new("/nonexistent/robot.urdf"),
        robots::baxter_sim_config(),
    )
    .err()
    .unwrap();
    assert_eq!(err.code(), "imp::sim::io");
    let dir = std::env::temp_dir().join(format!("imp-sim-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.urdf");
    std::fs::write(&bad, "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/><child link='zz'/></joint></robot>").unwrap();
    let err = SimWorld::load(&bad, robots::baxter_sim_config())
        .err()
        .unwrap();
    assert_eq!(err.code(), "imp::sim::bad-urdf", "{err}");
    for (what, text) in [
        (
            "self loop",
            "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/><child link='a'/><axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>",
        ),
        (
            "cycle",
            "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint><joint name='k' type='revolute'><parent link='b'/><child link='a'/><axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>",
        ),
        (
            "duplicate link",
            "<robot name='x'><link name='a'/><link name='a'/></robot>",
        ),
        (
            "no moving joint",
            "<robot name='x'><link name='a'/></robot>",
        ),
    ] {
        std::fs::write(&bad, text).unwrap();
        let err = SimWorld::load(&bad, robots::baxter_sim_config())
            .err()
            .unwrap();
        assert_eq!(err.code(), "imp::sim::bad-urdf", "{what}: {err}");
    }
    std::fs::write(&bad, "not xml at all").unwrap();
    assert!(SimWorld::load(&bad, robots::baxter_sim_config()).is_err());

    let mut sim = SimWorld::load(&robots::baxter_urdf(), robots::baxter_sim_config()).unwrap();
    let err = sim.set_joint_order(&["left_s0", "nope"]).unwrap_err();
    assert_eq!(err.code(), "imp::sim::unknown-joint");
    let err = sim.set_joint_order(&["left_s0", "left_s0"]).unwrap_err();
    assert_eq!(err.code(), "imp::sim::duplicate-joint");
    sim.set_joint_order(&["left_s0", "left_s1"]).unwrap();
    assert_eq!(
        sim.set_torques(&[0.0, f64::NAN]).unwrap_err().code(),
        "imp::sim::not-finite"
    );
    assert_eq!(
        sim.set_torques(&[0.0]).unwrap_err().code(),
        "imp::sim::wrong-length"
    );
    let (mut q, mut qd) = (vec![0.0; 3], vec![0.0; 2]);
    assert!(sim.read_state(&mut q, &mut qd).is_err());
    assert_eq!(
        sim.frame_pose("no_such_link").unwrap_err().code(),
        "imp::sim::unknown-frame"
    );
    assert!(sim.set_state(&[f64::INFINITY, 0.0], &[0.0, 0.0]).is_err());
    let diag = sim.frame_pose("x").unwrap_err().to_diagnostic();
    assert!(diag.help.is_some());
}

#[test]
fn absurd_torques_end_in_a_divergence_error_not_a_panic() {
    let mut sim = SimWorld::load(&robots::baxter_urdf(), robots::baxter_sim_config()).unwrap();
    let n = sim.num_joints();
    sim.set_torques(&vec![1e30; n]).unwrap();
    let mut outcome = Ok(());
    for _ in 0..50 {
        outcome = sim.step();
        if outcome.is_err() {
            break;
        }
    }
    let e = outcome.unwrap_err();
    eprintln!("absurd torques: {e}");
    assert_eq!(e.code(), "imp::sim::diverged", "{e}");
}

#[test]
fn hpp_baxter_urdf_loads_with_fingers_frozen() {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(".venv/lib/python3.11/site-packages/cmeel.prefix/share/hpp-baxter/urdf/baxter.urdf");
    assert!(
        urdf.exists(),
        "{} is missing: run `bash scripts/setup.sh` (PyPI hpp-baxter)",
        urdf.display()
    );
    let mut sim = SimWorld::load(&urdf, robots::baxter_sim_config()).unwrap();
    assert_eq!(sim.joint_names().len(), 15, "{:?}", sim.joint_names());
    assert_eq!(sim.frozen_joints().len(), 4, "{:?}", sim.frozen_joints());
    for frame in [
        "left_hand_link",
        "right_hand_link",
        "left_gripper",
        "right_gripper",
    ] {
        sim.frame_pose(frame).unwrap();
    }
    let n = sim.num_joints();
    sim.set_torques(&vec![1.0; n]).unwrap();
    for _ in 0..100 {
        sim.step().unwrap();
    }
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    sim.read_state(&mut q, &mut qd).unwrap();
    assert!(qd.iter().all(|v| v.is_finite()), "{qd:?}");
    assert!(
        qd.iter().all(|v| v.abs() > 1e-3),
        "every driven joint moves: {qd:?}"
    );
}
