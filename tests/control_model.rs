//! Elements against the robot model: Cartesian and two-frame springs are the negative gradient of their potentials on Baxter's arms (checks signs, the quaternion error's frame and the LWA Jacobian together), and J̇q̇ from the binding matches the planar arm's analytic tip acceleration.

mod control_support;

use control_support::*;
use imp::control::*;
use imp::model::{Data, Model, calc_chain_pose, calc_forward_kinematics};
use nalgebra::{Isometry3, Matrix6, Translation3, UnitQuaternion, Vector3, Vector6};

/// Both gripper poses (in `base`) at `q`.
fn hands(model: &Model, d: &mut Data, q: &[f64]) -> (Isometry3<f64>, Isometry3<f64>) {
    let left = model.chain("base", "left_gripper").unwrap();
    let right = model.chain("base", "right_gripper").unwrap();
    calc_forward_kinematics(model, d, q);
    let conv = |p: nalgebra::IsometryMatrix3<f64>| {
        Isometry3::from_parts(
            Translation3::from(p.translation.vector),
            UnitQuaternion::from_rotation_matrix(&p.rotation),
        )
    };
    (
        conv(calc_chain_pose(d, &left)),
        conv(calc_chain_pose(d, &right)),
    )
}

#[test]
fn issue_3_baxter_springs_are_gradients_of_their_potentials() {
    let mut s = shoeshine();
    // A pose away from the references: perturb every arm joint.
    for k in 0..s.cdata.q.len() {
        s.cdata.q[k] += 0.07 * ((k as f64) * 1.3).sin();
    }
    s.cdata.qdot.fill(0.0);
    let (kt, kr) = (
        Matrix6::from_diagonal(&Vector6::new(400.0, 250.0, 300.0, 0.0, 0.0, 0.0)),
        6.0,
    );
    let mut k = kt;
    for i in 3..6 {
        k[(i, i)] = kr;
    }
    k[(0, 1)] = 30.0;
    k[(1, 0)] = 30.0;
    let refs = [
        Isometry3::from_parts(
            Translation3::new(0.75, 0.2, 0.25),
            UnitQuaternion::from_euler_angles(2.9, 0.2, 0.3),
        ),
        Isometry3::from_parts(
            Translation3::new(0.7, -0.25, 0.2),
            UnitQuaternion::from_euler_angles(-2.8, 0.1, -0.4),
        ),
    ];
    for (i, r) in refs.iter().enumerate() {
        s.controller
            .set_params(
                &mut s.cdata,
                i,
                ElementParams::Cartesian(CartesianParams {
                    stiffness: k,
                    damping: Matrix6::zeros(),
                    reference: *r,
                    reference_twist: Vector6::zeros(),
                }),
            )
            .unwrap();
    }
    // Joint springs off; the hand spring at 40 N/m with a rest length.
    for i in [2, 3] {
        let n = 7;
        s.controller
            .set_params(
                &mut s.cdata,
                i,
                ElementParams::Joint(JointParams::diagonal(
                    &[0.0; 7][..n],
                    &[0.0; 7][..n],
                    &[0.0; 7][..n],
                )),
            )
            .unwrap();
    }
    let rest = 0.3;
    s.controller
        .set_params(
            &mut s.cdata,
            4,
            ElementParams::TwoFrame(TwoFrameParams {
                stiffness: 40.0,
                damping: 0.0,
                rest_length: rest,
            }),
        )
        .unwrap();
    // No saturation in the way: rebuild the spec without limits.
    let mut spec = s.controller.spec().clone();
    for f in &mut spec.frames {
        f.limit = None;
    }
    spec.joint_limits = None;
    spec.rate_limit = None;
    if let ElementKind::TwoFrame { element, .. } = &mut spec.elements[4].kind {
        element.limit = None;
    }
    let ctl = Controller::new(spec).unwrap();
    s.binding
        .calc_frames(&s.model, &mut s.mdata, &mut s.cdata)
        .unwrap();
    ctl.calc_torques(&mut s.cdata).unwrap();
    let tau = s.cdata.tau.clone();

    // V = Σ_hands ½ Δpᵀ K_t Δp + 4 k_r (1 − |η|) + ½ k (d − L)².
    let potential = |model: &Model, d: &mut Data, q: &[f64]| -> f64 {
        let (pl, pr) = hands(model, d, q);
        let mut v = 0.0;
        for (pose, r) in [(pl, refs[0]), (pr, refs[1])] {
            let dp = r.translation.vector - pose.translation.vector;
            let kt3 = k.fixed_view::<3, 3>(0, 0);
            v += 0.5 * dp.dot(&(kt3 * dp));
            let eta = (r.rotation.quaternion() * pose.rotation.quaternion().conjugate()).w;
            v += 4.0 * kr * (1.0 - eta.abs());
        }
        let dist = (pl.translation.vector - pr.translation.vector).norm();
        v + 0.5 * 40.0 * (dist - rest).powi(2)
    };
    let mut d = Data::new(&s.model);
    let q = s.cdata.q.clone();
    let h = 1e-6;
    let mut checked = 0;
    for dof in s
        .controller
        .spec()
        .chains
        .iter()
        .flat_map(|c| c.dofs.clone())
    {
        let mut qp = q.clone();
        let mut qm = q.clone();
        qp[dof] += h;
        qm[dof] -= h;
        let grad = (potential(&s.model, &mut d, qp.as_slice())
            - potential(&s.model, &mut d, qm.as_slice()))
            / (2.0 * h);
        assert!(
            (tau[dof] + grad).abs() < 1e-5 * (1.0 + grad.abs()),
            "dof {dof}: tau {} vs -dV/dq {}",
            tau[dof],
            -grad
        );
        checked += 1;
    }
    assert_eq!(checked, 14);
    assert!(tau.amax() > 1.0, "the test pose should load the springs");
}

#[test]
fn issue_3_jdot_qdot_matches_planar_tip_acceleration() {
    let (model, chain) = planar(3);
    let mut mdata = Data::new(&model);
    let spec = ControllerSpec {
        num_dof: 3,
        chains: vec![chain_spec("arm", &chain)],
        frames: vec![FrameSpec {
            name: "tip".into(),
            chain: 0,
            limit: None,
            force_step: None,
        }],
        ..Default::default()
    };
    let ctl = Controller::new(spec).unwrap();
    let binding =
        RobotBinding::new(&model, ctl.spec(), vec![chain.clone()], vec![chain.clone()]).unwrap();
    let mut cdata = ctl.make_data(vec![]).unwrap();
    let mut scratch = binding.make_scratch(&model);
    let q = [0.3, -0.8, 1.1];
    let qd = [0.7, -0.4, 1.5];
    cdata.q.copy_from_slice(&q);
    cdata.qdot.copy_from_slice(&qd);
    binding
        .calc_jdot_qdot(&model, &mut mdata, &mut cdata, &mut scratch)
        .unwrap();
    // Tip p = Σ_k (cos φ_k, sin φ_k) with φ_k = q_1 + … + q_k, so at q̈ = 0:
    // p̈ = −Σ_k φ̇_k² (cos φ_k, sin φ_k); the angular acceleration is zero.
    let (mut phi, mut phid) = (0.0, 0.0);
    let mut acc = Vector3::zeros();
    for k in 0..3 {
        phi += q[k];
        phid += qd[k];
        acc -= Vector3::new(phi.cos(), phi.sin(), 0.0) * phid * phid;
    }
    let jd = cdata.frames[0].jdot_qdot;
    assert!((jd.fixed_rows::<3>(0) - acc).norm() < 1e-6, "{jd} vs {acc}");
    assert!(jd.fixed_rows::<3>(3).norm() < 1e-6);
    // At rest it is exactly zero.
    cdata.qdot.fill(0.0);
    binding
        .calc_jdot_qdot(&model, &mut mdata, &mut cdata, &mut scratch)
        .unwrap();
    assert_eq!(cdata.frames[0].jdot_qdot, Vector6::zeros());
    // Data that does not fit the model is an error, not a panic inside the model.
    cdata.q = nalgebra::DVector::zeros(2);
    assert_eq!(
        binding
            .calc_frames(&model, &mut mdata, &mut cdata)
            .unwrap_err()
            .code(),
        "imp::control::size-mismatch"
    );
    assert!(
        binding
            .calc_dynamics(&model, &mut mdata, &mut cdata)
            .is_err()
    );
}
