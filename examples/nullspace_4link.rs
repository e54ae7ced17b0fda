//! Ch. 6.1, Figs 6-2 and 6-3: the 4-link planar arm at q = [90−θ/2, θ, −θ, θ]° as θ goes from 30° to 0° at 16-bit encoder resolution; writes ‖J⁺‖ (MATLAB default threshold) and cond(J) for the x, y, φ task as CSV and SVG.
//!
//! Run: `cargo run --example nullspace_4link [OUT_DIR]` (default `target/examples-out/`).

#[path = "nullspace_common/mod.rs"]
mod common;

use common::*;
use imp::control::fixed::calc_matlab_pinv_tol;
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

fn run() -> Result<(), String> {
    let out = out_dir()?;
    let mut arm = Planar::load(4)?;
    let mut rows = Vec::new();
    let (mut peak, mut peak_theta) = (0.0f64, f64::NAN);
    for theta in theta_samples(30.0) {
        let q: Vec<f64> = [90.0 - theta / 2.0, theta, -theta, theta]
            .iter()
            .map(|d: &f64| d.to_radians())
            .collect();
        let j = task_rows(arm.calc_jacobian(&q), &[0, 1, 5]);
        let svd = j.clone().svd(false, false);
        let s = &svd.singular_values;
        let smax = s.max();
        let smin = s.min();
        let tol = calc_matlab_pinv_tol(j.nrows(), j.ncols(), smax);
        // ‖J⁺‖₂ is 1/σ of the smallest singular value kept by the threshold.
        let kept_min = s
            .iter()
            .cloned()
            .filter(|x| *x > tol)
            .fold(f64::INFINITY, f64::min);
        let norm_pinv = if kept_min.is_finite() {
            1.0 / kept_min
        } else {
            0.0
        };
        let cond = if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        };
        if norm_pinv > peak {
            peak = norm_pinv;
            peak_theta = theta;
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
        let q: Vec<f64> = [90.0 - theta / 2.0, theta, -theta, theta]
            .iter()
            .map(|d: &f64| d.to_radians())
            .collect();
        let j = task_rows(arm.calc_jacobian(&q), &[0, 1, 5]);
        let s = j.clone().svd(false, false).singular_values;
        let tol = calc_matlab_pinv_tol(j.nrows(), j.ncols(), s.max());
        let kept_min = s
            .iter()
            .cloned()
            .filter(|x| *x > tol)
            .fold(f64::INFINITY, f64::min);
        let norm_pinv = if kept_min.is_finite() {
            1.0 / kept_min
        } else {
            0.0
        };
        if norm_pinv > fine_peak.0 {
            fine_peak = (norm_pinv, theta);
        }
        fine.push(vec![theta, norm_pinv, s.min(), tol]);
    }
    write_csv(
        &out.join("nullspace_4link_fine.csv"),
        &["theta_deg", "norm_pinv", "sigma_min", "pinv_tol"],
        &fine,
    )?;
    let last = rows.last().ok_or("no samples")?;
    let first = &rows[0];
    println!(
        "samples: {} (theta 30 deg to 0 at {ENCODER_STEP_DEG} deg)",
        rows.len()
    );
    println!("||J+|| at theta = {:.4} deg: {:.4e}", first[0], first[1]);
    println!("peak ||J+|| = {peak:.4e} at theta = {peak_theta:.6} deg (thesis: 8.379e6)");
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
