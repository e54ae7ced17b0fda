//! The pick of `tasks/panda_pick.imp` end to end on ROS 2, against an independent robot: the
//! MuJoCo Panda (tests/peers/mujoco_robot.py) with the script's table and block as MuJoCo
//! bodies, the URDF's collision boxes on its fingers, and a `control_msgs/action/GripperCommand`
//! server in the same process driving the finger joints with a force-limited servo
//! (tests/peers/mujoco_gripper.py). A Cyclone DDS peer (cyclone_peer.py `inputs`) publishes the
//! operator's `go` and the block's pose as perception would. `imp run --backend ros2
//! --compensate-gravity` must wait for `go`, reach the block, close on it until `grasped` (the
//! action's stalled result), carry it and put it down: MuJoCo's own block must end where the task
//! puts it, at rest and upright on the table.
//!
//! The run is on simulation time (the peer publishes `/clock` and steps once per state;
//! `--use-sim-time`), so that a loaded machine slows the simulation down instead of starving the
//! 1 kHz loop. On the wall clock the pick passes as well when the machine has the cores for it,
//! but with one more busy process beside it the loop ran at 180 Hz and the wrist oscillated.
#![cfg(all(feature = "sim", feature = "ros2"))]

#[path = "support/robots.rs"]
mod robots;

mod ros2_support;

#[path = "support/mujoco_panda.rs"]
mod mujoco_panda;
#[path = "support/sim_task.rs"]
mod sim_task;
#[path = "support/trace_csv.rs"]
mod trace_csv;

use imp::check::program::ObjectKind;
use mujoco_panda::*;
use ros2_support::{reexec_in_netns, stderr_of, wait_bounded};
use std::path::Path;
use std::process::Child;
use std::time::Duration;
use trace_csv::Trace;

const DOMAIN: u16 = 94;
/// The script's `gripper_action hand = ...`.
const ACTION: &str = "/panda_gripper/gripper_action";
/// Where the task puts the block down: the target plus its `aside`, (-10 cm, 20 cm).
const PLACE: [f64; 2] = [0.4, 0.2];
const PHASES: [&str; 10] = [
    "open", "wait", "reach", "descend", "grasp", "lift", "carry", "lower", "let_go", "retreat",
];

/// The script's scene as the MuJoCo peer's flags: `--table` (the fixed `floor`) and `--block`
/// (the loose `block`, with its friction), and the block's centre (where perception sees it).
fn scene_flags(loaded: &imp::pipeline::Loaded) -> (Vec<String>, [f64; 3]) {
    let join = |v: &[f64]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    let (mut flags, mut centre) = (Vec::new(), None);
    for o in &loaded.program.objects {
        match (o.name.node.as_str(), &o.kind) {
            ("floor", ObjectKind::Table { position, size }) => {
                let v = [position.as_slice(), size.as_slice()].concat();
                flags.extend(["--table".to_string(), join(&v)]);
            }
            (
                "block",
                ObjectKind::Box {
                    position,
                    size,
                    mass: Some(mass),
                    friction,
                },
            ) => {
                let v = [position.as_slice(), size.as_slice(), &[*mass][..]].concat();
                flags.extend(["--block".to_string(), join(&v)]);
                flags.extend(["--block-friction".to_string(), friction.to_string()]);
                centre = Some([position.x, position.y, position.z]);
            }
            (name, kind) => panic!("an object the test does not give MuJoCo: {name} {kind:?}"),
        }
    }
    (flags, centre.expect("the script's block"))
}

/// cyclone_peer.py `inputs`: `go` false, then true 1.5 s after the run's first command; the
/// block's pose in panda_link0 from 0.5 s.
fn start_inputs(target: [f64; 3]) -> Child {
    let plan = serde_json::json!([
        {"topic": "/operator/go", "type": "bool", "value": false, "from": 0.0, "until": 1.5},
        {"topic": "/operator/go", "type": "bool", "value": true, "from": 1.5, "until": 12.0},
        {"topic": "/perception/object", "type": "pose", "value": target,
         "frame": "panda_link0", "from": 0.5, "until": 12.0},
    ]);
    ros2_support::start_inputs_peer(DOMAIN, &plan)
}

fn phase<'a>(summary: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    summary["phases"]
        .as_array()
        .and_then(|p| p.iter().find(|p| p["name"] == name))
        .unwrap_or_else(|| panic!("no phase `{name}`: {}", summary["phases"]))
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn panda_pick_over_dds_grasps_the_mujoco_block_and_places_it() {
    let _one = one_robot_at_a_time();
    if reexec_in_netns(
        "panda_pick_over_dds_grasps_the_mujoco_block_and_places_it",
        Duration::from_secs(240),
    ) {
        return;
    }
    let py = python();
    let dir = tmp("pick");
    let loaded = sim_task::load_script(Path::new("tasks/panda_pick.imp"));
    let (mut flags, block) = scene_flags(&loaded);
    flags.extend(["--gripper-action".to_string(), ACTION.to_string()]);
    flags.push("--publish-clock".to_string());
    let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
    let robot = spawn_robot(&py, DOMAIN, &dir, &flags);
    let inputs = start_inputs(block);
    let report = dir.join("report");
    let run = start_run(
        Path::new("tasks/panda_pick.imp"),
        DOMAIN,
        &report,
        &[
            "--compensate-gravity",
            "--use-sim-time",
            "--watchdog-ms",
            "150",
            "--max-state-age-ms",
            "150",
        ],
    );
    let out = wait_bounded(run, Duration::from_secs(120), "imp run");
    let stderr = stderr_of(&out);
    let sent = wait_bounded(inputs, Duration::from_secs(60), "cyclone_peer.py inputs");
    let served = stop_robot(robot, &dir);
    let summary = read_json(&report.join("summary.json"));
    let trace = Trace::read(&report.join("trace.csv"));
    println!("{stderr}");
    println!("inputs sent: {}", String::from_utf8_lossy(&sent.stdout));
    println!("gripper: {}", served["gripper"]);
    println!(
        "block: {}, highest z {}",
        served["block"], served["block_max_z"]
    );
    let spans: Vec<String> = PHASES
        .iter()
        .map(|p| {
            let s = phase(&summary, p);
            format!(
                "{p} {:.3}-{:.3} {}",
                f(&s["start_s"]),
                f(&s["end_s"]),
                s["ended_by"]
            )
        })
        .collect();
    println!("phases: {spans:?}; wall {} s", summary["wall_time_s"]);

    // The task succeeded, each phase in turn; the wait ended on `go`, the grasp on `grasped`.
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert_eq!(summary["outcome"]["status"], "succeeded", "{summary}");
    assert_eq!(summary["safety"]["safe_stop"], false, "{summary}");
    // The task's `on_table` probe reads the simulator's contacts: on a robot it is NaN, which
    // the run says before it starts, and the report keeps.
    assert!(
        stderr.contains("imp::ros2-sim-only-probe") && stderr.contains("probe `on_table`"),
        "{stderr}"
    );
    assert!(
        summary["warnings"]
            .as_array()
            .is_some_and(|w| w.iter().any(|w| w
                .as_str()
                .is_some_and(|w| w.starts_with("imp::ros2-sim-only-probe: probe `on_table`")))),
        "{summary}"
    );
    let names: Vec<&str> = summary["phases"]
        .as_array()
        .expect("phases")
        .iter()
        .map(|p| p["name"].as_str().expect("name"))
        .collect();
    assert_eq!(names, PHASES, "{summary}");
    assert_eq!(phase(&summary, "wait")["ended_by"], "condition");
    let grasp = phase(&summary, "grasp");
    assert_eq!(grasp["ended_by"], "condition", "never grasped: {summary}");

    // The action's goals and results, from MuJoCo's finger state: open to 8 cm (reached), close
    // to 1 cm (stalled on the 4 cm block with the 20 N, short of the goal: aborted, as
    // gripper_action_controller does without allow_stalling), open again.
    let results = served["gripper"]["results_sim"]
        .as_array()
        .expect("results");
    let goals: Vec<f64> = results.iter().map(|r| f(&r["goal"])).collect();
    assert_eq!(goals, [0.08, 0.01, 0.08], "{results:?}");
    for k in [0, 2] {
        assert_eq!(results[k]["reached_goal"], true, "{results:?}");
        assert_eq!(results[k]["status"], 4, "{results:?}");
    }
    let close = &results[1];
    assert_eq!(close["status"], 6, "{close}");
    assert_eq!(close["stalled"], true, "{close}");
    assert_eq!(close["reached_goal"], false, "{close}");
    assert!((f(&close["effort"]) - 20.0).abs() < 0.2, "{close}");
    let grasped_width = f(&close["position"]);
    assert!((grasped_width - 0.04).abs() < 0.002, "{close}");

    // trace.csv says the same: the width the fingers stopped at and `grasped` while it is
    // carried; let go of, open again.
    let lifted = f(&phase(&summary, "lift")["end_s"]);
    let carried = f(&phase(&summary, "carry")["end_s"]);
    let end = f(&phase(&summary, "retreat")["end_s"]);
    for t in [lifted, carried] {
        assert_eq!(trace.at("probe.held", t), 1.0, "held at {t} s");
        assert!((trace.at("probe.width", t) - grasped_width).abs() < 1e-9);
    }
    assert_eq!(trace.at("probe.held", end), 0.0);
    assert!((trace.at("probe.width", end) - 0.08).abs() < 0.002);
    // The finger's own column is the robot's finger state (not driven, but read), not the start
    // pose: the gap it holds the block with, then open (panda_finger_joint2 mimics it).
    let gap = |t: f64| 2.0 * trace.at("q.panda_finger_joint1", t);
    for t in [lifted, carried] {
        assert!(
            (gap(t) - grasped_width).abs() < 0.002,
            "finger gap {} at {t} s",
            gap(t)
        );
    }
    assert!(
        (gap(end) - 0.08).abs() < 0.003,
        "finger gap {} at the end",
        gap(end)
    );

    // MuJoCo's block: lifted off the table, then at rest and upright on it where the task puts
    // it down (the table's top is at 5 cm: the block's centre at 7.5 cm).
    let b = &served["block"];
    let p: Vec<f64> = b["position"]
        .as_array()
        .expect("position")
        .iter()
        .map(f)
        .collect();
    let miss = ((p[0] - PLACE[0]).powi(2) + (p[1] - PLACE[1]).powi(2)).sqrt();
    println!(
        "the block ended {:.1} mm from ({}, {})",
        miss * 1e3,
        PLACE[0],
        PLACE[1]
    );
    assert!(f(&served["block_max_z"]) > block[2] + 0.1, "{served}");
    assert!(miss < 0.015, "the block ended at {p:?}");
    assert!((p[2] - block[2]).abs() < 0.002, "the block ended at {p:?}");
    assert!(f(&b["tilt_deg"]) < 3.0, "{b}");
    assert!(f(&b["speed"]) < 0.005, "{b}");
    assert!((f(&b["table_force"]) - 0.1 * 9.81).abs() < 0.1, "{b}");
    std::fs::remove_dir_all(&dir).ok();
}
