//! The robot model against Pinocchio (the real peer): FK, frame Jacobians, mass matrix, gravity
//! and Coriolis torques on Baxter at 50 random poses and on the planar arms, to within 1e-9.

mod model_support;

use imp::model::{
    Data, Model, ReferenceFrame, calc_coriolis, calc_forward_kinematics, calc_frame_jacobian,
    calc_gravity, calc_mass_matrix,
};
use model_support::*;
use nalgebra::DMatrix;
use std::path::Path;

const TOL: f64 = 1e-9;

fn max_diff_mat(a: &DMatrix<f64>, b: &[Vec<f64>]) -> f64 {
    let mut m: f64 = 0.0;
    assert_eq!(a.nrows(), b.len());
    for (r, row) in b.iter().enumerate() {
        assert_eq!(a.ncols(), row.len());
        for (c, v) in row.iter().enumerate() {
            m = m.max((a[(r, c)] - v).abs());
        }
    }
    m
}

/// Compares every quantity at `num` random poses within the joint limits; returns the worst error.
fn compare(urdf: &Path, frames: &[&str], num: usize, seed: u64) -> f64 {
    compare_with(urdf, frames, num, seed, false)
}

/// Like [`compare`]; with `mimic` Pinocchio also treats `<mimic>` joints as dependent coordinates.
fn compare_with(urdf: &Path, frames: &[&str], num: usize, seed: u64, mimic: bool) -> f64 {
    let model = Model::from_urdf_file(urdf).unwrap();
    let mut data = Data::new(&model);
    let mut rng = Rng(seed);
    let configs: Vec<Vec<f64>> = (0..num)
        .map(|_| {
            (0..model.num_dofs())
                .map(|d| {
                    let l = model.dof_limits(d);
                    let (lo, hi) = if l.lower.is_finite() {
                        (l.lower, l.upper)
                    } else {
                        (-3.1, 3.1)
                    };
                    rng.uniform(lo, hi)
                })
                .collect()
        })
        .collect();
    let req = serde_json::json!({
        "urdf": urdf.to_str().unwrap(),
        "dof_names": model.dof_names(),
        "frames": frames,
        "configs": configs,
        "gravity": [0.0, 0.0, -9.81],
        "mimic": mimic,
    });
    let out = run_peer("pinocchio_model.py", &req);
    let mut worst: f64 = 0.0;
    let mut j = DMatrix::zeros(6, model.num_dofs());
    for (k, (q, peer)) in configs
        .iter()
        .zip(out["configs"].as_array().unwrap())
        .enumerate()
    {
        calc_forward_kinematics(&model, &mut data, q);
        for f in frames {
            let fid = model.find_frame(f).unwrap();
            let pf = &peer["frames"][*f];
            let pose = data.frame_placement(fid);
            let t = vec(&pf["translation"]);
            let r = mat(&pf["rotation"]);
            for i in 0..3 {
                let e = (pose.translation.vector[i] - t[i]).abs();
                assert!(e < TOL, "config {k} frame {f}: translation error {e}");
                worst = worst.max(e);
                for (c, rc) in r[i].iter().enumerate() {
                    let e = (pose.rotation.matrix()[(i, c)] - rc).abs();
                    assert!(e < TOL, "config {k} frame {f}: rotation error {e}");
                    worst = worst.max(e);
                }
            }
            calc_frame_jacobian(
                &model,
                &data,
                fid,
                ReferenceFrame::LocalWorldAligned,
                &mut j,
            );
            let e = max_diff_mat(&j, &mat(&pf["jacobian_world"]));
            assert!(
                e < TOL,
                "config {k} frame {f}: world-aligned Jacobian error {e}"
            );
            worst = worst.max(e);
            calc_frame_jacobian(&model, &data, fid, ReferenceFrame::Local, &mut j);
            let e = max_diff_mat(&j, &mat(&pf["jacobian_local"]));
            assert!(e < TOL, "config {k} frame {f}: local Jacobian error {e}");
            worst = worst.max(e);
        }
        let m = calc_mass_matrix(&model, &mut data).clone();
        let e = max_diff_mat(&m, &mat(&peer["mass_matrix"]));
        assert!(e < TOL, "config {k}: mass matrix error {e}");
        worst = worst.max(e);
        let g = calc_gravity(&model, &mut data).clone();
        let pg = vec(&peer["gravity"]);
        for (d, (a, b)) in g.iter().zip(&pg).enumerate() {
            let e = (a - b).abs();
            assert!(e < TOL, "config {k}: gravity torque {d} error {e}");
            worst = worst.max(e);
        }
        let v = vec(&peer["v"]);
        let c = calc_coriolis(&model, &mut data, &v).clone();
        for (d, (a, b)) in c.iter().zip(&vec(&peer["coriolis"])).enumerate() {
            let e = (a - b).abs();
            assert!(e < TOL, "config {k}: Coriolis torque {d} error {e}");
            worst = worst.max(e);
        }
    }
    worst
}

#[test]
fn issue_3_baxter_matches_pinocchio_at_50_random_poses() {
    let path = baxter_urdf();
    let (left, right) = (
        robots::baxter_hand(&path, "left"),
        robots::baxter_hand(&path, "right"),
    );
    let frames = [
        left.as_str(),
        right.as_str(),
        "left_gripper",
        "right_gripper",
        "head",
        "left_lower_elbow",
        "torso",
    ];
    // hpp-baxter's mimic fingers are dependent coordinates on both sides.
    let mimic = Model::from_urdf_file(&path).unwrap().has_mimic();
    let worst = compare_with(&path, &frames, 50, 0x5eed_ba55, mimic);
    eprintln!("Baxter vs Pinocchio: worst absolute difference {worst:e}");
}

/// hpp-baxter (prismatic gripper fingers) with its `<mimic>` tags removed, so that both sides
/// treat the fingers as independent joints (Pinocchio ignores mimic tags by default).
#[test]
fn issue_3_hpp_baxter_with_prismatic_fingers_matches_pinocchio() {
    let src = hpp_baxter_urdf();
    let text = std::fs::read_to_string(&src).unwrap();
    let stripped: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("<mimic"))
        .collect::<Vec<_>>()
        .join("\n");
    assert!(stripped.len() < text.len(), "expected mimic tags to strip");
    let path = std::env::temp_dir().join(format!("imp-hpp-baxter-{}.urdf", std::process::id()));
    std::fs::write(&path, stripped).unwrap();
    let frames = [
        "left_hand_link",
        "right_gripper",
        "l_gripper_r_finger",
        "r_gripper_l_finger",
    ];
    let worst = compare(&path, &frames, 20, 0xbeef);
    std::fs::remove_file(&path).ok();
    eprintln!("hpp-baxter vs Pinocchio: worst absolute difference {worst:e}");
}

/// hpp-baxter as is: our mimic fingers (dependent coordinates) against Pinocchio's mimic joints.
#[test]
fn issue_3_hpp_baxter_mimic_fingers_match_pinocchio_mimic_joints() {
    let path = hpp_baxter_urdf();
    let frames = [
        "left_hand_link",
        "l_gripper_r_finger",
        "l_gripper_l_finger",
        "r_gripper_r_finger",
    ];
    let worst = compare_with(&path, &frames, 20, 0xabc, true);
    eprintln!("hpp-baxter (mimic) vs Pinocchio mimic joints: worst absolute difference {worst:e}");
}

#[test]
fn issue_3_planar_arms_match_pinocchio() {
    for n in [3, 4] {
        let worst = compare(&planar_urdf(n), &["tip", "link2"], 20, 7 + n as u64);
        eprintln!("planar{n} vs Pinocchio: worst absolute difference {worst:e}");
    }
}
