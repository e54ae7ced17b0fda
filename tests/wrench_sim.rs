//! The `wrench` element in the simulator: a free arm under a constant 10 N wrench, opposed by a
//! 500 N/m Cartesian spring, settles 10 N / 500 N/m = 2 cm away (`tests/ui/ok/wrench.imp`).
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn ten_newtons_against_500_n_per_m_settle_2_cm_away() {
    let dir = std::env::temp_dir().join(format!("imp-wrench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = robots::apply_env(&mut Command::new(env!("CARGO_BIN_EXE_imp")))
        .args(["run", "tests/ui/ok/wrench.imp", "--quiet", "--report"])
        .arg(&dir)
        .current_dir(root())
        .output()
        .expect("imp runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "imp run failed: {stderr}");
    let trace = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (it, iz, iz0) = (col("t"), col("left.z"), col("left.x0.z"));
    // The steady offset: the mean of z − z0 over the last half second of the 4 s phase.
    let offsets: Vec<f64> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| r[it].parse::<f64>().unwrap() >= 3.5)
        .map(|r| r[iz].parse::<f64>().unwrap() - r[iz0].parse::<f64>().unwrap())
        .collect();
    assert!(offsets.len() >= 40, "{} rows after 3.5 s", offsets.len());
    let mean = offsets.iter().sum::<f64>() / offsets.len() as f64;
    let expected = -10.0 / 500.0;
    assert!(
        (mean - expected).abs() < 0.03 * expected.abs(),
        "steady offset {:.2} mm, expected {:.2} mm (±3%)",
        mean * 1e3,
        expected * 1e3
    );
    // Settled: no drift left over the last half second.
    let spread = offsets.iter().fold(0.0f64, |m, o| m.max((o - mean).abs()));
    assert!(spread < 2e-4, "still moving: ±{:.3} mm", spread * 1e3);
    std::fs::remove_dir_all(&dir).ok();
}
