//! The force element in the simulator: `tasks/panda_wipe.imp` reaches its force on a table 2 cm
//! higher and 2 cm lower than the script's approach assumes (the table height is a `param`
//! only the scene reads), and a target step from 5 N to 15 N settles within 1 s.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;
#[path = "support/sim_task.rs"]
mod sim_task;

use imp::pipeline::{LoadOptions, load};
use imp::runtime::run::{RunOptions, run};
use sim_task::{load_text, sim_backend};
use std::path::Path;

fn run_loaded(loaded: &imp::pipeline::Loaded, dir: &Path) -> imp::runtime::summary::Summary {
    let mut backend = sim_backend(loaded, 0);
    let opts = RunOptions {
        report_dir: Some(dir.to_path_buf()),
        decimate: 1,
        ..RunOptions::default()
    };
    run(&loaded.schedule, &loaded.model, &mut backend, &opts).expect("run")
}

#[test]
fn issue_23_the_wipe_reaches_its_force_on_a_table_2_cm_off() {
    for z in ["8 cm", "12 cm"] {
        let opts = LoadOptions {
            packages: robots::package_path(),
            params: vec![("table_z".into(), z.into())],
            ..LoadOptions::default()
        };
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tasks/panda_wipe.imp");
        let loaded = load(&path, &opts).expect("panda_wipe loads");
        let dir = std::env::temp_dir().join(format!("imp-ft-{}-{}", std::process::id(), &z[..2]));
        let s = run_loaded(&loaded, &dir);
        assert!(!s.safety.safe_stop, "{z}: safe stop {:?}", s.safety.reason);
        let f = &s.probes["press"].per_phase["wipe"];
        assert!(
            (f.mean - 10.0).abs() < 0.5,
            "table top at {z}: the wipe held a mean of {:.2} N",
            f.mean
        );
        // `remove f_press` leaves its offset in hold's reference: the lift's 10 cm move starts
        // from the pressed reference, not from where the force element found it.
        let last_z0 = |phase: &str| -> f64 {
            let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
            let mut lines = trace.lines();
            let header: Vec<&str> = lines.next().unwrap().split(',').collect();
            let (ip, iz) = (
                header.iter().position(|c| *c == "phase").unwrap(),
                header.iter().position(|c| *c == "hand.x0.z").unwrap(),
            );
            lines
                .map(|l| l.split(',').collect::<Vec<_>>())
                .filter(|r| r[ip] == phase)
                .map(|r| r[iz].parse::<f64>().unwrap())
                .next_back()
                .unwrap()
        };
        let (pressed, lifted) = (last_z0("wipe"), last_z0("lift"));
        assert!(
            (lifted - pressed - 0.10).abs() < 1e-3,
            "{z}: the reference went from {pressed:.4} m to {lifted:.4} m in the lift"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}

/// The Panda pressing still on a table: the target steps from 5 N to 15 N at 4 s.
const STEP: &str = r#"
robot panda = urdf("package://example-robot-data/robots/panda_description/urdf/panda.urdf") {
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    start hand = [0, -0.785, 0, -2.356, 0, 1.571, 0.785] rad
}
scene { table top { at [0.45, 0, 0.075] m  size [0.5, 0.8, 0.05] m } }
element hold = cartesian(hand) {
    stiffness diag(1500 N/m, 1500 N/m, 800 N/m, 60 Nm/rad, 60 Nm/rad, 60 Nm/rad)
    damping diag(70 Ns/m, 70 Ns/m, 50 Ns/m, 3 Nms/rad, 3 Nms/rad, 3 Nms/rad)
    reference start
}
element press = force(hold) {
    target 5 N  direction [0, 0, -1]  admittance 8 mm/s/N  max_speed 5 cm/s  max_travel 5 cm
}
probe fz = tip_force(hand).z
task step {
    phase approach for 2 s { add hold  move hold.reference to pose([0.45, 0, 0.115] m, quat_xyzw(1, 0, 0, 0)) over 1.5 s min_jerk }
    phase low for 2 s { add press }
    phase high for 2 s { retune press { target 15 N } }
}
"#;

#[test]
fn issue_23_a_target_step_settles_within_a_second() {
    let loaded = load_text("step.imp", STEP.to_string(), None);
    let dir = std::env::temp_dir().join(format!("imp-ft-step-{}", std::process::id()));
    let s = run_loaded(&loaded, &dir);
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|c| *c == n).unwrap();
    let (it, iph, ifz) = (col("t"), col("phase"), col("probe.fz"));
    let rows: Vec<(f64, f64)> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| r[iph] == "high")
        .map(|r| (r[it].parse().unwrap(), r[ifz].parse().unwrap()))
        .collect();
    let t0 = rows[0].0;
    let peak = rows.iter().map(|r| r.1).fold(f64::MIN, f64::max);
    // Settled: within 2% of 15 N from 1 s after the step to the end of the phase.
    let after: Vec<f64> = rows
        .iter()
        .filter(|r| r.0 >= t0 + 1.0)
        .map(|r| r.1)
        .collect();
    let worst = after.iter().map(|f| (f - 15.0).abs()).fold(0.0, f64::max);
    eprintln!("step 5 -> 15 N: peak {peak:.2} N, worst error after 1 s {worst:.3} N");
    assert!(!s.safety.safe_stop, "safe stop {:?}", s.safety.reason);
    assert!(
        worst < 0.3,
        "not within 2% of 15 N 1 s after the step: off by {worst:.3} N"
    );
    assert!(peak < 15.0 + 0.2 * 10.0, "overshoot: peak {peak:.2} N");
    std::fs::remove_dir_all(&dir).ok();
}
