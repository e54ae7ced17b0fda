//! Ch. 6.1, Figs 6-2 and 6-3: the 4-link planar arm at q = [90−θ/2, θ, −θ, θ]° as θ goes from 30° to 0° at 16-bit encoder resolution; writes ‖J⁺‖ (MATLAB default threshold) and cond(J) for the x, y, φ task as CSV and SVG, plus a log sweep below one encoder count.
//!
//! Run: `cargo run --example nullspace_4link [OUT_DIR]` (default `target/examples-out/`).

#[path = "nullspace_common/mod.rs"]
mod common;

use common::*;
use imp::model::linalg::{calc_condition_number, calc_pinv, calc_singular_values};
use nalgebra::DMatrix;
use std::process::ExitCode;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// At q = [90−θ/2, θ, −θ, θ]°: ‖J⁺‖₂ of the x, y, φ Jacobian with MATLAB's default threshold
/// (the model's `calc_pinv`), cond(J), σ_min and the threshold used.
fn calc_pinv_norm(arm: &mut Planar, pinv: &mut DMatrix<f64>, theta: f64) -> [f64; 4] {
    let q: Vec<f64> = [90.0 - theta / 2.0, theta, -theta, theta]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect();
    let j = task_rows(arm.calc_jacobian(&q), &[0, 1, 5]);
    let info = calc_pinv(&j, None, pinv);
    let mut s = [0.0; 3];
    calc_singular_values(pinv, &mut s);
    [
        s[0],
        calc_condition_number(&j),
        info.sigma_min,
        info.tolerance,
    ]
}

fn run() -> Result<(), String> {
    let out = out_dir()?;
    let mut arm = Planar::load(4)?;
    let mut pinv = DMatrix::zeros(4, 3);
    let mut rows = Vec::new();
    let mut peak = (0.0f64, f64::NAN);
    for theta in theta_samples(30.0) {
        let [norm_pinv, cond, smin, tol] = calc_pinv_norm(&mut arm, &mut pinv, theta);
        if norm_pinv > peak.0 {
            peak = (norm_pinv, theta);
        }
        rows.push(vec![theta, norm_pinv, cond, smin, tol]);
    }
    write_csv(
        &out.join("nullspace_4link.csv"),
        &["theta_deg", "norm_pinv", "cond", "sigma_min", "pinv_tol"],
        &rows,
    )?;
    let series = |col: usize, name: &str| Series {
        name: name.into(),
        points: rows.iter().map(|r| (r[0], r[col])).collect(),
    };
    plot(
        &out.join("nullspace_4link_cond.svg"),
        "Fig 6-2: cond(J), 4-link arm",
        "theta [deg]",
        "cond(J)",
        &[series(2, "cond(J)")],
        true,
    )?;
    plot(
        &out.join("nullspace_4link_pinv_norm.svg"),
        "Fig 6-3: ||J+|| (MATLAB default threshold), 4-link arm",
        "theta [deg]",
        "||J+||",
        &[series(1, "||J+||")],
        true,
    )?;

    // Below one encoder count: a log sweep of θ shows ‖J⁺‖ growing as 1/σ_min until σ_min
    // falls under the threshold and the pseudo-inverse drops it.
    let mut fine = Vec::new();
    let mut fine_peak = (0.0f64, f64::NAN);
    for k in 0..=300 {
        let theta = ENCODER_STEP_DEG * 10f64.powf(-(k as f64) * 0.05);
        let [norm_pinv, _, smin, tol] = calc_pinv_norm(&mut arm, &mut pinv, theta);
        if norm_pinv > fine_peak.0 {
            fine_peak = (norm_pinv, theta);
        }
        fine.push(vec![theta, norm_pinv, smin, tol]);
    }
    write_csv(
        &out.join("nullspace_4link_fine.csv"),
        &["theta_deg", "norm_pinv", "sigma_min", "pinv_tol"],
        &fine,
    )?;

    let first = rows.first().ok_or("no samples")?;
    let last = rows.last().ok_or("no samples")?;
    println!(
        "samples: {} (theta 30 deg to 0 at {ENCODER_STEP_DEG} deg)",
        rows.len()
    );
    println!("||J+|| at theta = {:.4} deg: {:.4e}", first[0], first[1]);
    println!(
        "peak ||J+|| = {:.4e} at theta = {:.6} deg (thesis: 8.379e6)",
        peak.0, peak.1
    );
    println!(
        "||J+|| at theta = 0: {:.4e} (sigma_min {:.3e} <= tol {:.3e})",
        last[1], last[3], last[4]
    );
    println!(
        "below one count: peak ||J+|| = {:.4e} at theta = {:.3e} deg, where sigma_min reaches the threshold",
        fine_peak.0, fine_peak.1
    );
    println!("wrote {}", out.display());
    Ok(())
}
