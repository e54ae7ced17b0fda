//! `compensate gravity` on a Franka Panda in the simulator: with it, the simulated links fall
//! and the controller adds g(q), so a Cartesian hold at the ready pose stays within 2 mm of its
//! reference; the same hold with gravity on but no compensation sags, which shows the test can
//! fail. Also: the robot block's `start` is where the simulation begins.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;
#[path = "support/sim_task.rs"]
mod sim_task;

use imp::backends::sim_backend::{SimBackend, sim_config};
use imp::pipeline::Loaded;
use imp::runtime::run::{RunOptions, run};

/// The Panda's ready pose (franka_ros), which the script starts from.
const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

fn script(compensate: bool) -> String {
    let q: Vec<String> = READY.iter().map(|v| v.to_string()).collect();
    format!(
        r#"robot panda = urdf("{uri}") {{
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    rate 1 kHz
    start hand = [{q}] rad
    {gravity}
}}
element hold = cartesian(hand) {{
    stiffness diag(800 N/m, 800 N/m, 800 N/m, 30 Nm/rad, 30 Nm/rad, 30 Nm/rad)
    damping   diag(60 Ns/m, 60 Ns/m, 60 Ns/m, 2 Nms/rad, 2 Nms/rad, 2 Nms/rad)
    reference start
}}
element posture = joint(hand) {{
    stiffness 2 Nm/rad
    damping 1 Nms/rad
    reference start
}}
task hold {{
    phase hold for 2 s {{ add hold, posture }}
}}
"#,
        uri = robots::PANDA_URI,
        q = q.join(", "),
        gravity = if compensate { "compensate gravity" } else { "" },
    )
}

fn load(text: String) -> Loaded {
    sim_task::load_text("gravity.imp", text, None)
}

/// Runs `loaded` with the robot's links under gravity or not; returns the largest distance of
/// the hand from its start position over the run (m), and the hand's start position.
fn max_drift(loaded: &Loaded, robot_gravity: bool) -> (f64, [f64; 3]) {
    let mut config = sim_config(&loaded.schedule, 0, false);
    config.robot_gravity = robot_gravity;
    let mut backend = SimBackend::new(&loaded.urdf_path, config).expect("simulator");
    let dir = std::env::temp_dir().join(format!(
        "imp-gravity-{}-{}-{}",
        std::process::id(),
        robot_gravity,
        loaded.schedule.robot.compensate_gravity
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = RunOptions {
        report_dir: Some(dir.clone()),
        decimate: 10,
        ..RunOptions::default()
    };
    run(&loaded.schedule, &loaded.model, &mut backend, &opts).expect("run");
    let trace = std::fs::read_to_string(dir.join("trace.csv")).expect("trace");
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |n: &str| header.iter().position(|c| *c == n).expect(n);
    let cols = [col("hand.x"), col("hand.y"), col("hand.z")];
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let p0 = [rows[0][cols[0]], rows[0][cols[1]], rows[0][cols[2]]];
    let drift = rows
        .iter()
        .map(|r| {
            (0..3)
                .map(|k| (r[cols[k]] - p0[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    std::fs::remove_dir_all(&dir).ok();
    (drift, p0)
}

#[test]
fn issue_12_compensated_gravity_holds_the_panda_within_2_mm() {
    let loaded = load(script(true));
    assert!(loaded.schedule.robot.compensate_gravity);
    let (drift, p0) = max_drift(&loaded, true);
    eprintln!("compensated: drift {:.3} mm, start {p0:?}", drift * 1e3);
    assert!(
        drift < 2e-3,
        "compensated hold drifted {:.2} mm",
        drift * 1e3
    );
    // The run began at the script's `start`, not at q = 0: the ready pose puts the hand about
    // 0.3 m in front of the base and 0.48 m up (panda_hand_tcp).
    assert!(
        (p0[0] - 0.307).abs() < 0.02 && p0[1].abs() < 0.01 && (p0[2] - 0.48).abs() < 0.03,
        "start position {p0:?}"
    );
    // The default (the robot cancels gravity itself: no gravity on the simulated links, no
    // compensation) holds just as well.
    let (drift, _) = max_drift(&load(script(false)), false);
    eprintln!("no gravity, no compensation: drift {:.3} mm", drift * 1e3);
    assert!(
        drift < 2e-3,
        "hold without gravity drifted {:.2} mm",
        drift * 1e3
    );
}

#[test]
fn issue_12_uncompensated_gravity_makes_the_panda_sag() {
    let loaded = load(script(false));
    assert!(!loaded.schedule.robot.compensate_gravity);
    let (drift, _) = max_drift(&loaded, true);
    eprintln!("gravity, no compensation: drift {:.3} mm", drift * 1e3);
    assert!(
        drift > 5e-3,
        "with gravity on and no compensation the hand should sag, drifted {:.2} mm",
        drift * 1e3
    );
}
