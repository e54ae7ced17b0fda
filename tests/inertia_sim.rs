//! The `inertia` element (Eqn 1.27) in the simulator: under a step push on the tip, a Panda's
//! hand moves as a body of the commanded apparent mass would, through the simulated wrist
//! force/torque sensor. The same spring without inertia shaping shows the arm's own, different
//! mass, so the measurement can tell the two apart.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;
#[path = "support/sim_task.rs"]
mod sim_task;

use imp::runtime::run::{RunOptions, run};
use sim_task::{load_text, sim_backend};

const K: f64 = 150.0;
const B: f64 = 3.0;
const F: f64 = 6.0;

fn script(kind: &str, mass: f64) -> String {
    let inertia = if kind == "inertia" {
        format!(
            "inertia diag({mass} kg, {mass} kg, {mass} kg, 0.05 kg*m^2, 0.05 kg*m^2, 0.05 kg*m^2)"
        )
    } else {
        String::new()
    };
    format!(
        r#"robot panda = urdf("{uri}") {{
    arm hand = chain(panda_link0 -> panda_hand_tcp)
    start hand = [0, -0.785, 0, -2.356, 0, 1.571, 0.785] rad
}}
element hold = {kind}(hand) {{
    {inertia}
    stiffness diag({K} N/m, {K} N/m, {K} N/m, 20 Nm/rad, 20 Nm/rad, 20 Nm/rad)
    damping diag({B} Ns/m, {B} Ns/m, {B} Ns/m, 1 Nms/rad, 1 Nms/rad, 1 Nms/rad)
    reference start
}}
element posture = nullspace(hand) {{ stiffness 2 Nm/rad  damping 1 Nms/rad  reference start }}
task t {{
    phase rest for 0.5 s {{ add hold, posture }}
    phase pushed for 4 s {{ push hand with [{F} N, 0, 0] for 4 s }}
}}
"#,
        uri = robots::PANDA_URI,
    )
}

/// The apparent mass along x under the step push, from the period of the damped oscillation:
/// ω_d = 2π / T, ζ = B / (2 √(K m)), m = K (1 − ζ²) / ω_d² (solved by iteration).
fn apparent_mass(kind: &str, mass: f64) -> f64 {
    let loaded = load_text("inertia.imp", script(kind, mass), None);
    let mut backend = sim_backend(&loaded, 0);
    let dir = std::env::temp_dir().join(format!("imp-inertia-{kind}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = RunOptions {
        report_dir: Some(dir.clone()),
        decimate: 1,
        ..RunOptions::default()
    };
    let s = run(&loaded.schedule, &loaded.model, &mut backend, &opts).expect("run");
    assert!(!s.safety.safe_stop, "{:?}", s.safety.reason);
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|c| *c == n).unwrap();
    let (it, ix) = (col("t"), col("hand.x"));
    let rows: Vec<(f64, f64)> = lines
        .map(|l| {
            let r: Vec<&str> = l.split(',').collect();
            (r[it].parse().unwrap(), r[ix].parse().unwrap())
        })
        .collect();
    std::fs::remove_dir_all(&dir).ok();
    let peaks: Vec<f64> = rows
        .windows(3)
        .filter(|w| w[1].0 > 0.5 && w[1].1 > w[0].1 && w[1].1 >= w[2].1)
        .map(|w| w[1].0)
        .collect();
    assert!(
        peaks.len() >= 2,
        "no oscillation to measure: peaks {peaks:?}"
    );
    let wd = 2.0 * std::f64::consts::PI / (peaks[1] - peaks[0]);
    let mut m = K / (wd * wd);
    for _ in 0..20 {
        let zeta = B / (2.0 * (K * m).sqrt());
        m = K * (1.0 - zeta * zeta) / (wd * wd);
    }
    m
}

#[test]
fn issue_12_inertia_shaping_shows_the_commanded_mass_under_a_push() {
    for commanded in [1.5, 4.0] {
        let m = apparent_mass("inertia", commanded);
        eprintln!("inertia {commanded} kg: apparent mass {m:.3} kg");
        assert!(
            (m - commanded).abs() < 0.15 * commanded,
            "commanded {commanded} kg, measured {m:.3} kg"
        );
    }
    // Without inertia shaping the arm shows its own endpoint mass, far from 1.5 kg.
    let own = apparent_mass("cartesian", 0.0);
    eprintln!("cartesian: apparent mass {own:.3} kg");
    assert!(
        (own - 1.5).abs() > 0.3 * 1.5,
        "the arm's own mass is {own:.3} kg"
    );
}
