//! Ch. 6.3, Figs 6-5 to 6-12: nullspace torques of the 3-link planar arm (task x, y) at q = [90−θ, θ, −2θ]° as θ goes from 10° to 0°, with q₀ = [80, 10, −20]°, K_q = I and K_x = diag(10, 10): the traditional projection with MATLAB's default and a 0.005 threshold, and the impedance-based nullspace without filling λ₁, filling it below 1e-13 and below 3e-4, and with a linear ramp of k₂. Writes CSV and SVG.
//!
//! Torques are in N·m for joint angles in radians. Run:
//! `cargo run --example nullspace_3link [OUT_DIR]` (default `target/examples-out/`).

#[path = "nullspace_common/mod.rs"]
mod common;

use common::*;
use imp::control::*;
use nalgebra::{DVector, Matrix6, Vector6};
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

/// One configuration of a nullspace law to sweep.
enum Law {
    Traditional(Box<NullspaceProjection>),
    Impedance(Option<SingularFill>),
}

struct Case {
    file: &'static str,
    title: &'static str,
    law: Law,
}

fn run() -> Result<(), String> {
    let out = out_dir()?;
    let mut arm = Planar::load(3)?;
    let task = TaskAxes::parse("x,y").map_err(|e| e.to_string())?;
    let err = |e: ControlError| e.to_string();
    let q0: Vec<f64> = [80.0f64, 10.0, -20.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let joint = JointParams::diagonal(&[1.0; 3], &[0.0; 3], &q0);
    let imp = ImpedanceNullspace::new(3, task, None).map_err(err)?;
    let mut ip = ImpedanceNullspaceParams {
        task_stiffness: Matrix6::from_diagonal(&Vector6::new(10.0, 10.0, 0.0, 0.0, 0.0, 0.0)),
        null_stiffness: 1.0,
        null_damping: 0.0,
        singular: None,
        reference: DVector::from_column_slice(&q0),
    };
    let trad =
        |t| NullspaceProjection::new(3, task, None, t, DampingRef::Ground, None).map_err(err);
    let cases = vec![
        Case {
            file: "fig6_5_traditional_default",
            title: "Fig 6-5: traditional projection, default threshold",
            law: Law::Traditional(Box::new(trad(PinvThreshold::MatlabDefault)?)),
        },
        Case {
            file: "fig6_6_traditional_0.005",
            title: "Fig 6-6: traditional projection, threshold 0.005",
            law: Law::Traditional(Box::new(trad(PinvThreshold::Absolute(0.005))?)),
        },
        Case {
            file: "fig6_8_impedance_no_fill",
            title: "Fig 6-8: impedance nullspace, lambda1 not replaced",
            law: Law::Impedance(None),
        },
        Case {
            file: "fig6_9_impedance_fill_1e-13",
            title: "Fig 6-9: impedance nullspace, lambda1 replaced below 1e-13",
            law: Law::Impedance(Some(SingularFill {
                threshold: 1e-13,
                stiffness: 1.0,
                ramp_full: None,
            })),
        },
        Case {
            file: "fig6_10_impedance_fill_3e-4",
            title: "Fig 6-10: impedance nullspace, lambda1 replaced below 3e-4",
            law: Law::Impedance(Some(SingularFill {
                threshold: 3e-4,
                stiffness: 1.0,
                ramp_full: None,
            })),
        },
        Case {
            file: "fig6_12_impedance_ramp",
            title: "Fig 6-12: impedance nullspace, k2 ramped from lambda1 = 3e-4 to 1e-5",
            law: Law::Impedance(Some(SingularFill {
                threshold: 3e-4,
                stiffness: 1.0,
                ramp_full: Some(1e-5),
            })),
        },
    ];
    let thetas = theta_samples(10.0);
    let zero = [0.0; 3];
    let mut eig_rows = Vec::new();
    let mut contrib_rows = Vec::new();
    println!(
        "{} samples, theta 10 deg to 0 at {ENCODER_STEP_DEG} deg",
        thetas.len()
    );
    // MATLAB's default pseudo-inverse threshold at the start and at the singular pose.
    for theta in [10.0f64, 0.0] {
        let q: Vec<f64> = [90.0 - theta, theta, -2.0 * theta]
            .iter()
            .map(|d| d.to_radians())
            .collect();
        let jxy = task_rows(arm.calc_jacobian(&q), &[0, 1]);
        let mut pinv = nalgebra::DMatrix::zeros(3, 2);
        let info = imp::model::linalg::calc_pinv(&jxy, None, &mut pinv);
        println!(
            "default threshold at theta = {theta} deg: {:.3e} (sigma_max {:.4}, rank {})",
            info.tolerance, info.sigma_max, info.rank
        );
    }
    for case in &cases {
        let mut rows = Vec::new();
        for &theta in &thetas {
            let q: Vec<f64> = [90.0 - theta, theta, -2.0 * theta]
                .iter()
                .map(|d: &f64| d.to_radians())
                .collect();
            let j = arm.calc_jacobian(&q).clone();
            let jv = j.fixed_rows::<6>(0);
            let mut tau = [0.0; 3];
            let outcome = match &case.law {
                Law::Traditional(el) => el.calc_torques(&joint, &jv, &q, &zero, &mut tau),
                Law::Impedance(fill) => {
                    ip.singular = *fill;
                    let o = imp.calc_torques(&ip, &jv, &q, &zero, &mut tau);
                    if case.file.starts_with("fig6_10") {
                        // Fig 6-7 eigenvalues and Fig 6-11 per-eigenvector contributions.
                        let d = imp
                            .calc_decomposition(&ip, &jv)
                            .ok_or("eigen-decomposition failed")?;
                        eig_rows.push(vec![
                            theta,
                            d.eigenvalues[0],
                            d.eigenvalues[1],
                            d.eigenvalues[2],
                        ]);
                        let mut row = vec![theta];
                        for i in 0..2 {
                            let v = d.eigenvectors.column(i);
                            let s: f64 =
                                (0..3).map(|c| v[c] * d.stiffness[i] * (q0[c] - q[c])).sum();
                            row.extend((0..3).map(|r| v[r] * s));
                        }
                        row.extend_from_slice(&tau);
                        contrib_rows.push(row);
                    }
                    o
                }
            };
            if outcome.degenerate {
                return Err(format!(
                    "{}: decomposition failed at theta = {theta}",
                    case.file
                ));
            }
            rows.push(vec![theta, tau[0], tau[1], tau[2]]);
        }
        write_csv(
            &out.join(format!("nullspace_3link_{}.csv", case.file)),
            &["theta_deg", "tau1", "tau2", "tau3"],
            &rows,
        )?;
        let series: Vec<Series> = (1..4)
            .map(|c| Series {
                name: format!("joint {c}"),
                points: rows.iter().map(|r| (r[0], r[c])).collect(),
            })
            .collect();
        plot(
            &out.join(format!("nullspace_3link_{}.svg", case.file)),
            case.title,
            "theta [deg]",
            "torque [N m]",
            &series,
            false,
        )?;
        // The thesis plots only the last degree of θ.
        let zoom: Vec<Series> = series
            .iter()
            .map(|s| Series {
                name: s.name.clone(),
                points: s
                    .points
                    .iter()
                    .cloned()
                    .filter(|(t, _)| *t <= 1.0)
                    .collect(),
            })
            .collect();
        plot(
            &out.join(format!("nullspace_3link_{}_last_degree.svg", case.file)),
            case.title,
            "theta [deg]",
            "torque [N m]",
            &zoom,
            false,
        )?;
        // Where does the torque jump? The largest change between neighbouring samples.
        let (mut jump, mut at) = (0.0f64, 0.0f64);
        for w in rows.windows(2) {
            let d = (1..4)
                .map(|c| (w[1][c] - w[0][c]).abs())
                .fold(0.0, f64::max);
            if d > jump {
                jump = d;
                at = w[1][0];
            }
        }
        let last = rows.last().ok_or("no samples")?;
        println!(
            "{:<30} largest step {jump:.4} N m reaching theta = {at:.4} deg; tau(0) = [{:.4}, {:.4}, {:.4}]",
            case.file, last[1], last[2], last[3]
        );
    }
    write_csv(
        &out.join("nullspace_3link_fig6_7_eigenvalues.csv"),
        &["theta_deg", "lambda0", "lambda1", "lambda2"],
        &eig_rows,
    )?;
    let eig_series: Vec<Series> = (1..4)
        .map(|c| Series {
            name: format!("lambda{}", c - 1),
            points: eig_rows.iter().map(|r| (r[0], r[c].abs())).collect(),
        })
        .collect();
    plot(
        &out.join("nullspace_3link_fig6_7_eigenvalues.svg"),
        "Fig 6-7: |eigenvalues| of K_theta",
        "theta [deg]",
        "|lambda|",
        &eig_series,
        true,
    )?;
    write_csv(
        &out.join("nullspace_3link_fig6_11_contributions.csv"),
        &[
            "theta_deg",
            "v0_tau1",
            "v0_tau2",
            "v0_tau3",
            "v1_tau1",
            "v1_tau2",
            "v1_tau3",
            "tau1",
            "tau2",
            "tau3",
        ],
        &contrib_rows,
    )?;
    for joint in 0..3 {
        let series = vec![
            Series {
                name: "lambda0 eigenvector".into(),
                points: contrib_rows.iter().map(|r| (r[0], r[1 + joint])).collect(),
            },
            Series {
                name: "lambda1 eigenvector".into(),
                points: contrib_rows.iter().map(|r| (r[0], r[4 + joint])).collect(),
            },
            Series {
                name: "total".into(),
                points: contrib_rows.iter().map(|r| (r[0], r[7 + joint])).collect(),
            },
        ];
        plot(
            &out.join(format!("nullspace_3link_fig6_11_joint{}.svg", joint + 1)),
            &format!(
                "Fig 6-11: eigenvector contributions, joint {} (fill below 3e-4)",
                joint + 1
            ),
            "theta [deg]",
            "torque [N m]",
            &series,
            false,
        )?;
    }
    // Where λ₁ crosses the thresholds.
    let cross = |thr: f64| eig_rows.iter().find(|r| r[2] < thr).map(|r| r[0]);
    println!(
        "lambda1 falls below 3e-4 at theta = {:?} deg, below 1e-13 at {:?} deg",
        cross(3e-4),
        cross(1e-13)
    );
    println!("wrote {}", out.display());
    Ok(())
}
