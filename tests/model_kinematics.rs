//! Internal consistency of the model beyond the Pinocchio comparison: chain Jacobians against
//! finite differences of the chain pose, RNEA against M a + C v + g, and mimic joints as
//! dependent coordinates (J = J_free G, M = Gᵀ M_free G, g = Gᵀ g_free).

mod model_support;

use imp::model::{
    Data, Model, ReferenceFrame, calc_chain_jacobian, calc_chain_placement, calc_chain_pose,
    calc_coriolis, calc_forward_kinematics, calc_frame_jacobian, calc_gravity,
    calc_joint_kinematics, calc_mass_matrix, calc_rnea,
};
use model_support::*;
use nalgebra::{DMatrix, DVector};

#[test]
fn issue_3_chain_jacobian_matches_finite_differences() {
    let path = baxter_urdf();
    let model = Model::from_urdf_file(&path).unwrap();
    let hand = robots::baxter_hand(&path, "left");
    // A moving base (the upper elbow) to the hand: relative motion in base axes.
    for (base, tip) in [
        ("torso", "left_gripper"),
        ("left_upper_elbow", hand.as_str()),
    ] {
        let chain = model.chain(base, tip).unwrap();
        let mut data = Data::new(&model);
        let mut rng = Rng(42);
        let q0: Vec<f64> = (0..model.num_dofs())
            .map(|_| rng.uniform(-1.0, 1.0))
            .collect();
        calc_forward_kinematics(&model, &mut data, &q0);
        let mut j = DMatrix::zeros(0, 0);
        calc_chain_jacobian(
            &model,
            &data,
            &chain,
            ReferenceFrame::LocalWorldAligned,
            &mut j,
        );
        let p0 = calc_chain_pose(&data, &chain);
        assert_eq!(p0, calc_chain_placement(&model, &data, &chain));
        let h = 1e-6;
        for (k, &d) in chain.dofs().iter().enumerate() {
            let mut q = q0.clone();
            q[d] += h;
            calc_joint_kinematics(&model, &mut data, &q);
            let p1 = calc_chain_placement(&model, &data, &chain);
            let dp = (p1.translation.vector - p0.translation.vector) / h;
            // Angular velocity in base axes: the skew part of R1 R0ᵀ over h (exact to O(h²)).
            let rr = (p1.rotation * p0.rotation.inverse()).into_inner();
            let dr = nalgebra::Vector3::new(
                rr[(2, 1)] - rr[(1, 2)],
                rr[(0, 2)] - rr[(2, 0)],
                rr[(1, 0)] - rr[(0, 1)],
            ) / (2.0 * h);
            for r in 0..3 {
                assert!(
                    (j[(r, k)] - dp[r]).abs() < 1e-5,
                    "{base}->{tip} col {k} lin {r}"
                );
                assert!(
                    (j[(r + 3, k)] - dr[r]).abs() < 1e-5,
                    "{base}->{tip} col {k} ang {r}: {} vs {}",
                    j.column(k),
                    dr
                );
            }
        }
        // The local Jacobian is the world-aligned one rotated into tip axes.
        calc_forward_kinematics(&model, &mut data, &q0);
        let mut jl = DMatrix::zeros(0, 0);
        calc_chain_jacobian(&model, &data, &chain, ReferenceFrame::Local, &mut jl);
        let rt = p0.rotation.inverse();
        for k in 0..chain.num_dofs() {
            let lin = rt * j.fixed_view::<3, 1>(0, k).into_owned();
            let ang = rt * j.fixed_view::<3, 1>(3, k).into_owned();
            for r in 0..3 {
                assert!((jl[(r, k)] - lin[r]).abs() < 1e-12);
                assert!((jl[(r + 3, k)] - ang[r]).abs() < 1e-12);
            }
        }
    }
}

/// `analysis::relative_jacobian` (tip minus base motion, for any base) agrees with the chain
/// Jacobian when the base is an ancestor, and is zero for joints off the chain.
#[test]
fn issue_3_relative_jacobian_matches_chain_jacobian() {
    let path = baxter_urdf();
    let model = Model::from_urdf_file(&path).unwrap();
    let hand = robots::baxter_hand(&path, "left");
    let mut data = Data::new(&model);
    let mut rng = Rng(5);
    let q: Vec<f64> = (0..model.num_dofs())
        .map(|_| rng.uniform(-1.0, 1.0))
        .collect();
    calc_forward_kinematics(&model, &mut data, &q);
    let chain = model.chain("left_upper_elbow", &hand).unwrap();
    let (base, tip) = (chain.base(), chain.tip());
    let (pose, jr) = imp::model::analysis::relative_jacobian(&model, &data, base, tip);
    assert!(
        (pose.to_homogeneous() - calc_chain_pose(&data, &chain).to_homogeneous()).amax() < 1e-14
    );
    let mut jc = DMatrix::zeros(0, 0);
    calc_chain_jacobian(
        &model,
        &data,
        &chain,
        ReferenceFrame::LocalWorldAligned,
        &mut jc,
    );
    for d in 0..model.num_dofs() {
        match chain.dofs().iter().position(|&c| c == d) {
            Some(k) => assert!((jr.column(d) - jc.column(k)).amax() < 1e-12, "dof {d}"),
            None => assert!(jr.column(d).amax() < 1e-12, "dof {d} is off the chain"),
        }
    }
}

#[test]
fn issue_3_rnea_is_mass_matrix_times_a_plus_coriolis_plus_gravity() {
    let model = Model::from_urdf_file(&baxter_urdf()).unwrap();
    let mut data = Data::new(&model);
    let mut rng = Rng(9);
    let n = model.num_dofs();
    let q: Vec<f64> = (0..n).map(|_| rng.uniform(-1.5, 1.5)).collect();
    let v: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let a: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
    calc_forward_kinematics(&model, &mut data, &q);
    let tau = calc_rnea(&model, &mut data, &v, &a).clone();
    let m = calc_mass_matrix(&model, &mut data).clone();
    let c = calc_coriolis(&model, &mut data, &v).clone();
    let g = calc_gravity(&model, &mut data).clone();
    let expect = &m * DVector::from_vec(a) + c + g;
    assert!((tau - expect).amax() < 1e-10);
    // M is symmetric positive definite.
    assert!((&m - m.transpose()).amax() == 0.0);
    assert!(m.clone().cholesky().is_some());
}

/// Removes the `<mimic>` tags so the fingers become independent joints.
fn without_mimic(text: &str) -> String {
    text.lines()
        .filter(|l| !l.trim_start().starts_with("<mimic"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn issue_3_mimic_joints_are_dependent_coordinates() {
    let path = hpp_baxter_urdf();
    let text = std::fs::read_to_string(&path).unwrap();
    let dep = Model::from_urdf_str(&text, "hpp-baxter").unwrap();
    let free = Model::from_urdf_str(&without_mimic(&text), "hpp-baxter-free").unwrap();
    assert_eq!(free.num_dofs(), dep.num_dofs() + 2);
    // G maps dependent coordinates to free ones: q_free = G q (offsets are zero here).
    let mut gmat = DMatrix::zeros(free.num_dofs(), dep.num_dofs());
    for (fi, name) in free.dof_names().iter().enumerate() {
        match dep.dof_index(name) {
            Some(d) => gmat[(fi, d)] = 1.0,
            None => {
                let j = dep.joints().iter().find(|j| &j.name == name).unwrap();
                let m = j.mimic.unwrap();
                gmat[(fi, m.dof)] = m.multiplier;
            }
        }
    }
    let mut rng = Rng(77);
    let mut dd = Data::new(&dep);
    let mut df = Data::new(&free);
    for _ in 0..5 {
        let q: Vec<f64> = (0..dep.num_dofs())
            .map(|d| {
                let l = dep.dof_limits(d);
                if l.lower.is_finite() {
                    rng.uniform(l.lower, l.upper)
                } else {
                    rng.uniform(-1.0, 1.0)
                }
            })
            .collect();
        let qf: Vec<f64> = (&gmat * DVector::from_column_slice(&q))
            .iter()
            .copied()
            .collect();
        calc_forward_kinematics(&dep, &mut dd, &q);
        calc_forward_kinematics(&free, &mut df, &qf);
        for frame in [
            "l_gripper_r_finger",
            "l_gripper_l_finger",
            "right_hand_link",
        ] {
            let (a, b) = (
                dep.find_frame(frame).unwrap(),
                free.find_frame(frame).unwrap(),
            );
            assert!(
                (dd.frame_placement(a).translation.vector
                    - df.frame_placement(b).translation.vector)
                    .norm()
                    < 1e-12
            );
            let mut ja = DMatrix::zeros(0, 0);
            let mut jb = DMatrix::zeros(0, 0);
            calc_frame_jacobian(&dep, &dd, a, ReferenceFrame::LocalWorldAligned, &mut ja);
            calc_frame_jacobian(&free, &df, b, ReferenceFrame::LocalWorldAligned, &mut jb);
            assert!((ja - jb * &gmat).amax() < 1e-12, "{frame}");
        }
        let md = calc_mass_matrix(&dep, &mut dd).clone();
        let mf = calc_mass_matrix(&free, &mut df).clone();
        assert!((md - gmat.transpose() * mf * &gmat).amax() < 1e-12);
        let gd = calc_gravity(&dep, &mut dd).clone();
        let gf = calc_gravity(&free, &mut df).clone();
        assert!((gd - gmat.transpose() * gf).amax() < 1e-12);
    }
}

#[test]
fn issue_3_planar_arm_closed_form() {
    // Two unit links of 1 kg at mid-length: x = c1 + c12 + c123 and the gravity torque about z is
    // zero because gravity is along -z, parallel to the joint axes.
    let model = Model::from_urdf_file(&planar_urdf(3)).unwrap();
    let mut data = Data::new(&model);
    let q = [0.4, -0.3, 1.1];
    calc_forward_kinematics(&model, &mut data, &q);
    let tip = model.find_frame("tip").unwrap();
    let p = data.frame_placement(tip).translation.vector;
    let (a, b, c) = (q[0], q[0] + q[1], q[0] + q[1] + q[2]);
    assert!((p.x - (a.cos() + b.cos() + c.cos())).abs() < 1e-14);
    assert!((p.y - (a.sin() + b.sin() + c.sin())).abs() < 1e-14);
    assert!(calc_gravity(&model, &mut data).amax() < 1e-14);
    // M[2][2] of the last rod about its joint: m l²/3 = 1/3 (izz about the centre 1/12 + m (l/2)²).
    let m = calc_mass_matrix(&model, &mut data);
    assert!((m[(2, 2)] - 1.0 / 3.0).abs() < 1e-14);
}
