//! Inputs from outside and a parallel gripper on the simulator: `tasks/panda_pick.imp` waits
//! for the `go` input, reaches the block where the `target` input says it is, closes the Panda's
//! fingers on it until `grasped`, carries it 20 cm aside and lets go of it there. The inputs come
//! as `imp run --input` gives them. Also the checker's and the flags' diagnostics for inputs and
//! `grip ... width`.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;
#[path = "support/sim_task.rs"]
mod sim_task;
#[path = "support/trace_csv.rs"]
mod trace_csv;

use imp::check::resolve::read_input_flags;
use imp::pipeline::{LoadOptions, load_source};
use imp::runtime::run::{RunOptions, run};
use sim_task::{load_script, sim_backend};
use std::path::Path;
use trace_csv::Trace;

/// Runs the pick with these `--input` flags and returns the summary and the trace's rows by
/// column name.
fn run_pick(flags: &[&str], dir: &Path) -> (imp::runtime::summary::Summary, Trace) {
    let loaded = load_script(Path::new("tasks/panda_pick.imp"));
    let flags: Vec<String> = flags.iter().map(|s| s.to_string()).collect();
    let samples = read_input_flags(&loaded.program, &flags).expect("flags");
    let mut backend = sim_backend(&loaded, 0).with_inputs(samples);
    let opts = RunOptions {
        decimate: 10,
        report_dir: Some(dir.to_path_buf()),
        ..RunOptions::default()
    };
    let s = run(&loaded.schedule, &loaded.model, &mut backend, &opts).expect("run");
    (s, Trace::read(&dir.join("trace.csv")))
}

#[test]
fn panda_pick_waits_for_go_reaches_the_target_grasps_and_places() {
    let dir = std::env::temp_dir().join(format!("imp-pick-{}", std::process::id()));
    // `go` is false at 1 s and true from 4 s: the wait ends at 4 s, not before.
    let (s, trace) = run_pick(
        &["go=false@1s", "target=[0.5,0,0.075]m@1.5s", "go=true@4s"],
        &dir,
    );
    let _ = std::fs::remove_dir_all(&dir);
    assert!(!s.safety.safe_stop, "safe stop: {:?}", s.safety.reason);
    let phase = |name: &str| {
        s.phases
            .iter()
            .find(|p| p.name == name)
            .unwrap_or_else(|| panic!("no phase {name}"))
    };
    let wait = phase("wait");
    assert_eq!(wait.ended_by, Some("condition"));
    assert!(
        (wait.end_s - 4.0).abs() < 2e-3,
        "wait ended at {}",
        wait.end_s
    );
    // Before its time the input has no value; then it has the flag's.
    assert!(trace.at("input.go", 0.9).is_nan());
    assert_eq!(trace.at("input.go", 2.0), 0.0);
    assert_eq!(trace.at("input.go", 4.5), 1.0);
    assert!(trace.at("input.target.x", 1.4).is_nan());
    assert_eq!(trace.at("input.target.x", 1.6), 0.5);
    // The TCP came down over the target: 1.5 cm above the block's centre, where the pads hold.
    let reach_end = phase("descend").end_s;
    let (x, y, z) = (
        trace.at("hand.x", reach_end),
        trace.at("hand.y", reach_end),
        trace.at("hand.z", reach_end),
    );
    println!("over the block at ({x:.4}, {y:.4}, {z:.4}) m");
    assert!((x - 0.5).abs() < 0.005 && y.abs() < 0.005 && (z - 0.09).abs() < 0.005);
    // The grasp: the fingers close from 8 cm at 5 cm/s and stop on the 4 cm block, then squeeze
    // up to 20 N: about 0.8 s + 0.1 s.
    let grasp = phase("grasp");
    assert_eq!(grasp.ended_by, Some("condition"), "never grasped");
    let took = grasp.end_s - grasp.start_s;
    assert!((took - 0.9).abs() < 0.02, "the grasp took {took} s");
    let lifted = phase("lift").end_s;
    assert!((trace.at("probe.width", lifted) - 0.04).abs() < 1e-3);
    assert_eq!(trace.at("probe.held", lifted), 1.0);
    // Carried: off the table while lifted and carried, on it again once let go of.
    let on_table = |p: &str| s.probes["on_table"].per_phase[p].clone();
    assert!(on_table("carry").max < 1e-6, "{:?}", on_table("carry"));
    let after = on_table("retreat");
    assert!((after.mean - 0.981).abs() < 0.05, "{after:?}");
    assert_eq!(trace.at("probe.held", phase("retreat").end_s), 0.0);
    assert!((trace.at("probe.width", phase("retreat").end_s) - 0.08).abs() < 1e-6);
    // summary.json's inputs: the flags' values, when they came, how long each was stale.
    let input = |name: &str| {
        s.inputs
            .iter()
            .find(|i| i.name == name)
            .unwrap_or_else(|| panic!("no input {name} in {:?}", s.inputs))
    };
    let go = input("go");
    assert_eq!((go.kind, go.topic.as_str()), ("bool", "/operator/go"));
    assert_eq!(
        (go.values, go.first_s, go.last_s),
        (2, Some(1.0), Some(4.0))
    );
    let target = input("target");
    assert_eq!((target.kind, target.max_age_s), ("pose", None));
    assert_eq!(
        (target.values, target.first_s, target.last_s),
        (1, Some(1.5), Some(1.5))
    );
    // Without a max_age an input is stale only before its first value: 1 s and 1.5 s of the run.
    for (i, from) in [(go, 1.0), (target, 1.5)] {
        let want = from / s.sim_time_s;
        assert!((i.stale_share - want).abs() < 1e-3, "{i:?}, want {want}");
    }
}

#[test]
fn an_input_flag_for_a_name_the_script_lacks_stops_imp_run() {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut cmd);
    let out = cmd
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", "tasks/panda_pick.imp", "--quiet"])
        .args(["--input", "goo=true@3s", "--max-time", "0.1"])
        .output()
        .expect("imp run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("imp::unknown-input"), "{stderr}");
    assert!(
        stderr.contains("`--input goo=true@3s`: the script has no input `goo`"),
        "{stderr}"
    );
    assert!(stderr.contains("did you mean `go`?"), "{stderr}");
}

fn check_text(text: &str) -> Vec<imp::diagnostics::Diagnostic> {
    let opts = LoadOptions {
        packages: robots::package_path(),
        ..LoadOptions::default()
    };
    match load_source("t.imp", text.to_string(), None, &opts) {
        Ok(l) => l.warnings,
        Err(d) => d,
    }
}

const PANDA: &str = r#"
robot panda = urdf("package://example-robot-data/robots/panda_description/urdf/panda.urdf") {
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    start hand = [0, -0.785, 0, -2.356, 0, 1.571, 0.785] rad
}
input go = ros2 bool "/go"
input target = ros2 pose "/target"
input knob = ros2 float "/knob"
element hold = cartesian(hand) {
    stiffness diag(1500 N/m, 1500 N/m, 1500 N/m, 60 Nm/rad, 60 Nm/rad, 60 Nm/rad)
    damping diag(80 Ns/m, 80 Ns/m, 80 Ns/m, 3 Nms/rad, 3 Nms/rad, 3 Nms/rad)
    reference start
}
"#;

fn codes(body: &str) -> Vec<String> {
    let text = format!("{PANDA}task t {{ phase a for 1 s {{ add hold }} {body} }}");
    check_text(&text)
        .iter()
        .filter(|d| d.is_error())
        .map(|d| d.code.to_string())
        .collect()
}

#[test]
fn inputs_of_the_wrong_type_are_reported_with_a_code() {
    assert!(codes("phase b until go and not stale(target) timeout 1 s { }").is_empty());
    assert!(codes("phase b until knob > 0.5 or target.z < 10 cm timeout 1 s { }").is_empty());
    let kx = "diag(1500 N/m, 1500 N/m, 1500 N/m, 60 Nm/rad, 60 Nm/rad, 60 Nm/rad)";
    assert!(
        codes(&format!(
            "phase b for 1 s {{ retune hold {{ stiffness knob * {kx} }} over 1 s }}"
        ))
        .is_empty()
    );
    // A float input or a pose input is not a condition.
    assert_eq!(
        codes("phase b until knob timeout 1 s { }"),
        ["imp::input-type"]
    );
    assert_eq!(
        codes("phase b until target timeout 1 s { }"),
        ["imp::input-type"]
    );
    // A bool input compared with a number.
    assert_eq!(
        codes("phase b until go > 1 timeout 1 s { }"),
        ["imp::input-type"]
    );
    // A pose input used as a number.
    assert_eq!(
        codes("phase b until target > 1 timeout 1 s { }"),
        ["imp::input-type"]
    );
    assert_eq!(
        codes("phase b for 1 s { retune hold { stiffness target * 500 N/m } }"),
        ["imp::input-type"]
    );
    assert_eq!(
        codes("phase b for 1 s { move hold.reference to start + [target * 2, 0, 0] over 1 s }")
            .first()
            .map(String::as_str),
        Some("imp::input-type")
    );
    // `stale` of something that is not an input.
    assert_eq!(
        codes("phase b until stale(hold) timeout 1 s { }"),
        ["imp::input-type"]
    );
}

#[test]
fn a_bad_input_declaration_is_reported() {
    let text = PANDA.replace("ros2 float \"/knob\"", "ros2 string \"/knob\"");
    let text = format!("{text}task t {{ phase a for 1 s {{ add hold }} }}");
    let d = check_text(&text);
    assert!(d.iter().any(|d| d.code == "imp::bad-input"), "{d:?}");
    // `start` is the language's own name (`reference start`): an input cannot take it.
    let text = PANDA.replace("input go =", "input start =");
    let text = format!("{text}task t {{ phase a for 1 s {{ add hold }} }}");
    let d = check_text(&text);
    assert!(
        d.iter()
            .any(|d| d.code == "imp::duplicate-name" && d.message.contains("start")),
        "{d:?}"
    );
}

#[test]
fn input_flags_that_do_not_fit_are_reported() {
    let loaded = load_script(Path::new("tasks/panda_pick.imp"));
    let code = |flag: &str| {
        read_input_flags(&loaded.program, &[flag.to_string()])
            .err()
            .map(|d| d[0].code.to_string())
    };
    assert_eq!(code("go=true@3s"), None);
    assert_eq!(code("target=[0.5,0,0.2]m@1s"), None);
    assert_eq!(code("goo=true@3s").as_deref(), Some("imp::unknown-input"));
    assert_eq!(code("go=yes@3s").as_deref(), Some("imp::bad-input-value"));
    assert_eq!(code("go=true@3").as_deref(), Some("imp::bad-input-value"));
    assert_eq!(code("go").as_deref(), Some("imp::bad-input-value"));
    assert_eq!(
        code("target=[0.5,0]m@1s").as_deref(),
        Some("imp::bad-input-value")
    );
    assert_eq!(
        code("target=[0.5,0,0.2]N@1s").as_deref(),
        Some("imp::bad-input-value")
    );
}

#[test]
fn grip_width_is_checked_against_the_fingers() {
    let grip = |w: &str| codes(&format!("phase b for 1 s {{ grip hand {w} }}"));
    assert!(grip("width 4 cm speed 5 cm/s force 20 N").is_empty());
    assert!(grip("width 8 cm").is_empty());
    assert_eq!(grip("width 9 cm force 20 N"), ["imp::grip-out-of-range"]);
    assert_eq!(grip("width 4 cm force 500 N"), ["imp::grip-out-of-range"]);
    assert_eq!(grip("width 4 cm speed 0 cm/s"), ["imp::grip-out-of-range"]);
    // An arm whose tip has no finger joints: the UR5.
    let ur5 = r#"
robot ur = urdf("package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf") {
    arm tool = chain(base_link -> tool0)
}
element hold = cartesian(tool) {
    stiffness diag(1000 N/m, 1000 N/m, 1000 N/m, 50 Nm/rad, 50 Nm/rad, 50 Nm/rad)
    damping diag(60 Ns/m, 60 Ns/m, 60 Ns/m, 2 Nms/rad, 2 Nms/rad, 2 Nms/rad)
    reference start
}
task t { phase a for 1 s { add hold  grip tool width 4 cm force 10 N } }
"#;
    let d = check_text(ur5);
    let nf: Vec<_> = d.iter().filter(|d| d.code == "imp::no-fingers").collect();
    assert_eq!(nf.len(), 1, "{d:?}");
    assert!(nf[0].message.contains("tool0"), "{}", nf[0].message);
}
