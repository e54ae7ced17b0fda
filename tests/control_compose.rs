//! Composition tests over real model Jacobians: superposition equals the sum of the elements, closed chains add their stiffness at the held object, saturation events are counted, and the Ch. 6.2 nullspace identity holds on the planar 3-link URDF.
#![allow(clippy::needless_range_loop)] // index loops read like the matrix maths they check

mod control_support;

use control_support::*;
use imp::control::*;
use nalgebra::{
    DMatrix, DVector, Isometry3, Matrix2, Matrix6, Translation3, UnitQuaternion, Vector2, Vector6,
};

fn to_iso(p: &nalgebra::IsometryMatrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(p.translation.vector),
        UnitQuaternion::from_rotation_matrix(&p.rotation),
    )
}

#[test]
fn issue_3_superposition_equals_sum_of_elements() {
    let (model, chain) = planar(3);
    let q = [0.4, 0.7, -0.3];
    let qd = [0.2, -0.1, 0.05];
    let (j, pose) = planar_kinematics(&model, &chain, &q);
    let pose = to_iso(&pose);
    let cart = CartesianSpringDamper {
        damping: DampingRef::Reference,
        limit: None,
    };
    let cp = CartesianParams {
        reference_twist: Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.2),
        ..CartesianParams::diagonal(
            [200.0, 100.0, 0.0, 0.0, 0.0, 3.0],
            [5.0, 5.0, 0.0, 0.0, 0.0, 0.1],
            Isometry3::translation(1.0, 1.5, 0.0),
        )
    };
    let joint = JointSpringDamper::default();
    let jp = JointParams::diagonal(&[1.0, 2.0, 3.0], &[0.1, 0.2, 0.3], &[0.0, 0.5, 0.0]);
    let spec = ControllerSpec {
        num_dof: 3,
        chains: vec![chain_spec("arm", &chain)],
        frames: vec![FrameSpec {
            name: "tip".into(),
            chain: 0,
            limit: None,
            force_step: None,
        }],
        elements: vec![
            ElementSpec {
                name: "c".into(),
                kind: ElementKind::Cartesian {
                    frame: 0,
                    element: cart.clone(),
                },
            },
            ElementSpec {
                name: "j".into(),
                kind: ElementKind::Joint {
                    chain: 0,
                    element: joint.clone(),
                },
            },
        ],
        ..Default::default()
    };
    let ctl = Controller::new(spec).unwrap();
    let mut data = ctl
        .make_data(vec![
            ElementParams::Cartesian(cp.clone()),
            ElementParams::Joint(jp.clone()),
        ])
        .unwrap();
    data.q.copy_from_slice(&q);
    data.qdot.copy_from_slice(&qd);
    data.frames[0].pose = pose;
    data.frames[0].jacobian.copy_from(&j);
    let report = ctl.calc_torques(&mut data).unwrap();
    assert_eq!(report, TickReport::default());

    let mut expect = [0.0; 3];
    cart.add_torques(&cp, &pose, &j.fixed_rows::<6>(0), &qd, &mut expect);
    let mut tj = [0.0; 3];
    joint.calc_torques(&jp, &q, &qd, &mut tj);
    for k in 0..3 {
        expect[k] += tj[k];
        assert!(
            (data.tau[k] - expect[k]).abs() < 1e-12,
            "joint {k}: {} vs {}",
            data.tau[k],
            expect[k]
        );
    }
    assert!(expect.iter().any(|t| t.abs() > 0.1));
}

/// Two planar 3-link arms, both tips pinned to one object point. Solves the static equilibrium
/// of the composed controller for an imposed object position and returns the net force the
/// arms exert on the object.
struct TwoArms {
    model: imp::model::Model,
    chain: imp::model::Chain,
    ctl: Controller,
    data: ControlData,
    /// Base of arm B in the plane (arm A's base is the origin).
    base_b: Vector2<f64>,
}

impl TwoArms {
    fn set_state(&mut self, q: &[f64]) {
        for arm in 0..2 {
            let qa = &q[3 * arm..3 * arm + 3];
            let (j, pose) = planar_kinematics(&self.model, &self.chain, qa);
            let mut pose = to_iso(&pose);
            if arm == 1 {
                pose.translation.vector.x += self.base_b.x;
                pose.translation.vector.y += self.base_b.y;
            }
            self.data.frames[arm].pose = pose;
            self.data.frames[arm].jacobian.copy_from(&j);
        }
        self.data.q.copy_from_slice(q);
        self.data.qdot.fill(0.0);
    }

    fn tip(&self, arm: usize) -> Vector2<f64> {
        let t = self.data.frames[arm].pose.translation.vector;
        Vector2::new(t.x, t.y)
    }

    /// Unknowns: q (6) and the constraint forces on each tip (2 + 2).
    /// Residuals: τ_ctrl + J_iᵀ λ_i = 0 (6), tip_i − p = 0 (4).
    fn residual(&mut self, z: &DVector<f64>, p: &Vector2<f64>) -> DVector<f64> {
        self.set_state(&z.as_slice()[..6]);
        self.ctl.calc_torques(&mut self.data).unwrap();
        let mut r = DVector::zeros(10);
        for arm in 0..2 {
            let j = &self.data.frames[arm].jacobian;
            let lam = Vector2::new(z[6 + 2 * arm], z[7 + 2 * arm]);
            for c in 0..3 {
                r[3 * arm + c] = self.data.tau[3 * arm + c] + j[(0, c)] * lam.x + j[(1, c)] * lam.y;
            }
            let e = self.tip(arm) - p;
            r[6 + 2 * arm] = e.x;
            r[7 + 2 * arm] = e.y;
        }
        r
    }

    /// Newton with a finite-difference Jacobian from `z`; returns the converged unknowns.
    fn solve(&mut self, mut z: DVector<f64>, p: &Vector2<f64>) -> DVector<f64> {
        for _ in 0..50 {
            let r = self.residual(&z, p);
            if r.norm() < 1e-12 {
                break;
            }
            let h = 1e-7;
            let mut jac = DMatrix::zeros(10, 10);
            for k in 0..10 {
                let mut zp = z.clone();
                zp[k] += h;
                let rp = self.residual(&zp, p);
                jac.set_column(k, &((rp - &r) / h));
            }
            let dz = jac.lu().solve(&(-r)).expect("Newton step");
            z += dz;
        }
        assert!(self.residual(&z, p).norm() < 1e-9, "equilibrium not found");
        z
    }

    /// Net force the two arms exert on the object: −(λ_A + λ_B).
    fn object_force(z: &DVector<f64>) -> Vector2<f64> {
        -Vector2::new(z[6] + z[8], z[7] + z[9])
    }
}

/// Endpoint stiffness over x, y of one arm with Cartesian K_x and joint K_q: (J K_θ⁻¹ Jᵀ)⁻¹ with
/// K_θ = Jᵀ K_x J + K_q (which is Eqn 2.10 when J is square).
fn arm_stiffness(j: &DMatrix<f64>, kx: &Matrix2<f64>, kq: &DMatrix<f64>) -> Matrix2<f64> {
    let jxy = j.rows(0, 2).into_owned();
    let kxd = DMatrix::from_fn(2, 2, |r, c| kx[(r, c)]);
    let kth = jxy.transpose() * kxd * &jxy + kq;
    let c = &jxy * kth.try_inverse().unwrap() * jxy.transpose();
    let k = c.try_inverse().unwrap();
    Matrix2::new(k[(0, 0)], k[(0, 1)], k[(1, 0)], k[(1, 1)])
}

#[test]
fn issue_3_closed_chain_stiffness_is_the_sum_at_the_object() {
    let (model, chain) = planar(3);
    let base_b = Vector2::new(2.0, 0.0);
    // Arm A and arm B reach the same point p from bases 2 m apart.
    let qa = [1.2, -0.6, -0.5];
    let (_, pa) = planar_kinematics(&model, &chain, &qa);
    let p = Vector2::new(pa.translation.vector.x, pa.translation.vector.y);
    // Arm B: find a pose reaching p (two-link IK on the first two links with a fixed third).
    let q3b = 0.4;
    let target = p - base_b;
    let mut qb = [2.0, 0.6, q3b];
    for _ in 0..100 {
        let (j, pb) = planar_kinematics(&model, &chain, &qb);
        let e = target - Vector2::new(pb.translation.vector.x, pb.translation.vector.y);
        if e.norm() < 1e-14 {
            break;
        }
        let j2 = Matrix2::new(j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]);
        let d = j2.try_inverse().unwrap() * e;
        qb[0] += d.x;
        qb[1] += d.y;
    }
    let kx_a = Matrix2::new(300.0, 20.0, 20.0, 200.0);
    let kx_b = Matrix2::new(100.0, 0.0, 0.0, 400.0);
    let kq_a = [1.0, 2.0, 3.0];
    let kq_b = [2.0, 1.0, 1.5];
    let k6 = |k: &Matrix2<f64>| {
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<2, 2>(0, 0).copy_from(k);
        m
    };
    let (ka6, kb6) = (k6(&kx_a), k6(&kx_b));
    let spec = ControllerSpec {
        num_dof: 6,
        chains: vec![
            ChainSpec {
                name: "a".into(),
                dofs: vec![0, 1, 2],
            },
            ChainSpec {
                name: "b".into(),
                dofs: vec![3, 4, 5],
            },
        ],
        frames: vec![
            FrameSpec {
                name: "tip_a".into(),
                chain: 0,
                limit: None,
                force_step: None,
            },
            FrameSpec {
                name: "tip_b".into(),
                chain: 1,
                limit: None,
                force_step: None,
            },
        ],
        elements: vec![
            ElementSpec {
                name: "ca".into(),
                kind: ElementKind::Cartesian {
                    frame: 0,
                    element: CartesianSpringDamper::default(),
                },
            },
            ElementSpec {
                name: "cb".into(),
                kind: ElementKind::Cartesian {
                    frame: 1,
                    element: CartesianSpringDamper::default(),
                },
            },
            ElementSpec {
                name: "ja".into(),
                kind: ElementKind::Joint {
                    chain: 0,
                    element: JointSpringDamper::default(),
                },
            },
            ElementSpec {
                name: "jb".into(),
                kind: ElementKind::Joint {
                    chain: 1,
                    element: JointSpringDamper::default(),
                },
            },
        ],
        ..Default::default()
    };
    let ctl = Controller::new(spec).unwrap();
    let reference = Isometry3::translation(p.x, p.y, 0.0);
    let params = vec![
        ElementParams::Cartesian(CartesianParams {
            stiffness: ka6,
            damping: Matrix6::zeros(),
            reference,
            reference_twist: Vector6::zeros(),
        }),
        ElementParams::Cartesian(CartesianParams {
            stiffness: kb6,
            damping: Matrix6::zeros(),
            reference,
            reference_twist: Vector6::zeros(),
        }),
        ElementParams::Joint(JointParams::diagonal(&kq_a, &[0.0; 3], &qa)),
        ElementParams::Joint(JointParams::diagonal(&kq_b, &[0.0; 3], &qb)),
    ];
    let data = ctl.make_data(params).unwrap();
    let mut sys = TwoArms {
        model,
        chain,
        ctl,
        data,
        base_b,
    };

    let mut z0 = DVector::zeros(10);
    z0.as_mut_slice()[..3].copy_from_slice(&qa);
    z0.as_mut_slice()[3..6].copy_from_slice(&qb);
    // At the reference the arms are in equilibrium with no force.
    let z_eq = sys.solve(z0.clone(), &p);
    assert!(TwoArms::object_force(&z_eq).norm() < 1e-9);

    // Finite-difference stiffness at the object: K = −∂F/∂p.
    let h = 1e-5;
    let mut k_meas = Matrix2::zeros();
    for axis in 0..2 {
        let mut dp = Vector2::zeros();
        dp[axis] = h;
        let fp = TwoArms::object_force(&sys.solve(z_eq.clone(), &(p + dp)));
        let fm = TwoArms::object_force(&sys.solve(z_eq.clone(), &(p - dp)));
        k_meas.set_column(axis, &(-(fp - fm) / (2.0 * h)));
    }
    let (ja, _) = planar_kinematics(&sys.model, &sys.chain, &qa);
    let (jb, _) = planar_kinematics(&sys.model, &sys.chain, &qb);
    let ka = arm_stiffness(
        &ja,
        &kx_a,
        &DMatrix::from_diagonal(&DVector::from_column_slice(&kq_a)),
    );
    let kb = arm_stiffness(
        &jb,
        &kx_b,
        &DMatrix::from_diagonal(&DVector::from_column_slice(&kq_b)),
    );
    let expect = ka + kb;
    let err = (k_meas - expect).abs().max();
    assert!(
        err < 1e-3 * expect.abs().max(),
        "measured {k_meas} expected {expect}"
    );
    // And it is really the sum: each arm alone contributes less than the pair.
    assert!(ka[(0, 0)] < expect[(0, 0)] && kb[(1, 1)] < expect[(1, 1)]);
}

#[test]
fn issue_3_saturation_events_are_counted_and_torques_limited() {
    let (model, chain) = planar(3);
    let q = [0.4, 0.7, -0.3];
    let (j, pose) = planar_kinematics(&model, &chain, &q);
    let spec = ControllerSpec {
        num_dof: 3,
        chains: vec![chain_spec("arm", &chain)],
        frames: vec![FrameSpec {
            name: "tip".into(),
            chain: 0,
            limit: Some(WrenchLimit::force_norm(5.0)),
            force_step: None,
        }],
        elements: vec![
            ElementSpec {
                name: "c1".into(),
                kind: ElementKind::Cartesian {
                    frame: 0,
                    element: CartesianSpringDamper::default(),
                },
            },
            ElementSpec {
                name: "c2".into(),
                kind: ElementKind::Cartesian {
                    frame: 0,
                    element: CartesianSpringDamper::default(),
                },
            },
        ],
        joint_limits: Some(vec![50.0, 50.0, 1.0]),
        rate_limit: Some(RateLimit::uniform(3, 0.5)),
        ..Default::default()
    };
    let ctl = Controller::new(spec).unwrap();
    // Each spring alone pulls 4 N (under the 5 N limit); together 8 N, so the sum is clamped.
    let r = Isometry3::translation(
        pose.translation.vector.x + 0.04,
        pose.translation.vector.y,
        0.0,
    );
    let p = CartesianParams::diagonal([100.0, 100.0, 0.0, 0.0, 0.0, 0.0], [0.0; 6], r);
    let mut data = ctl
        .make_data(vec![
            ElementParams::Cartesian(p.clone()),
            ElementParams::Cartesian(p),
        ])
        .unwrap();
    data.q.copy_from_slice(&q);
    data.frames[0].pose = to_iso(&pose);
    data.frames[0].jacobian.copy_from(&j);
    let mut last: DVector<f64> = DVector::zeros(3);
    for tick in 0..40 {
        let rep = ctl.calc_torques(&mut data).unwrap();
        assert!(rep.num_clamped >= 1);
        for k in 0..3 {
            assert!(
                (data.tau[k] - last[k]).abs() <= 0.5 + 1e-12,
                "rate limit broken at tick {tick}"
            );
        }
        assert!(data.tau[2].abs() <= 1.0 + 1e-12);
        last.copy_from(&data.tau);
    }
    assert!((data.frame_wrench[0].fixed_rows::<3>(0).norm() - 5.0).abs() < 1e-9);
    assert_eq!(data.counts.frame[0], 40);
    assert_eq!(data.counts.element, vec![0, 0]);
    assert!(data.counts.rate_limit >= 1);
    // After enough ticks the rate limit no longer binds and the output is Jᵀ f of the clamped wrench, joint-limited.
    let mut expect = [0.0; 3];
    for (c, e) in expect.iter_mut().enumerate() {
        *e = (0..3)
            .map(|r| j[(r, c)] * data.frame_wrench[0][r])
            .sum::<f64>()
            .clamp(-50.0, 50.0);
    }
    expect[2] = expect[2].clamp(-1.0, 1.0);
    for k in 0..3 {
        assert!((data.tau[k] - expect[k]).abs() < 1e-9);
    }
}

#[test]
fn issue_3_bad_configuration_is_rejected_with_codes() {
    let base = ControllerSpec {
        num_dof: 3,
        chains: vec![ChainSpec {
            name: "a".into(),
            dofs: vec![0, 1, 2],
        }],
        frames: vec![FrameSpec {
            name: "tip".into(),
            chain: 0,
            limit: None,
            force_step: None,
        }],
        elements: vec![ElementSpec {
            name: "j".into(),
            kind: ElementKind::Joint {
                chain: 0,
                element: JointSpringDamper::default(),
            },
        }],
        ..Default::default()
    };
    let mut s = base.clone();
    s.chains[0].dofs = vec![0, 1, 1];
    assert_eq!(
        Controller::new(s).unwrap_err().code(),
        "imp::control::bad-dof"
    );
    let mut s = base.clone();
    s.frames[0].chain = 4;
    assert_eq!(
        Controller::new(s).unwrap_err().code(),
        "imp::control::bad-index"
    );
    let mut s = base.clone();
    s.joint_limits = Some(vec![1.0, 2.0]);
    assert_eq!(
        Controller::new(s).unwrap_err().code(),
        "imp::control::size-mismatch"
    );
    let ctl = Controller::new(base).unwrap();
    let err = ctl
        .make_data(vec![ElementParams::Joint(JointParams::diagonal(
            &[1.0; 2], &[0.0; 2], &[0.0; 2],
        ))])
        .unwrap_err();
    assert_eq!(err.code(), "imp::control::size-mismatch");
    let d = err.to_diagnostic();
    assert!(d.help.is_some());
    let err = ctl
        .make_data(vec![ElementParams::TwoFrame(TwoFrameParams {
            stiffness: 1.0,
            damping: 0.0,
            rest_length: 0.0,
        })])
        .unwrap_err();
    assert_eq!(err.code(), "imp::control::wrong-params");
    let mut data = ctl
        .make_data(vec![ElementParams::Joint(JointParams::diagonal(
            &[1.0; 3], &[0.0; 3], &[0.0; 3],
        ))])
        .unwrap();
    let two = ElementParams::TwoFrame(TwoFrameParams {
        stiffness: 1.0,
        damping: 0.0,
        rest_length: 0.0,
    });
    let good = ElementParams::Joint(JointParams::diagonal(&[1.0; 3], &[0.0; 3], &[0.0; 3]));
    assert_eq!(
        ctl.set_params(&mut data, 0, two).unwrap_err().code(),
        "imp::control::wrong-params"
    );
    assert_eq!(
        ctl.set_params(&mut data, 3, good.clone())
            .unwrap_err()
            .code(),
        "imp::control::bad-index"
    );
    let short = ElementParams::Joint(JointParams::diagonal(&[1.0; 2], &[0.0; 2], &[0.0; 2]));
    assert!(ctl.set_params(&mut data, 0, short.clone()).is_err());
    let mut nan = JointParams::diagonal(&[1.0; 3], &[0.0; 3], &[0.0; 3]);
    nan.reference[1] = f64::NAN;
    assert!(
        ctl.set_params(&mut data, 0, ElementParams::Joint(nan))
            .is_err()
    );
    ctl.set_params(&mut data, 0, good).unwrap();
    // Bypassing set_params with a wrong size gives an error from the tick, not a panic.
    data.params[0] = short;
    assert_eq!(
        ctl.calc_torques(&mut data).unwrap_err().code(),
        "imp::control::size-mismatch"
    );
    // So does a Jacobian of the wrong shape.
    ctl.set_params(
        &mut data,
        0,
        ElementParams::Joint(JointParams::diagonal(&[1.0; 3], &[0.0; 3], &[0.0; 3])),
    )
    .unwrap();
    data.frames[0].jacobian = DMatrix::zeros(6, 2);
    assert!(ctl.calc_torques(&mut data).is_err());
    // A NaN state gives an error and a zero torque, never a NaN torque.
    data.frames[0].jacobian = DMatrix::zeros(6, 3);
    data.q[1] = f64::NAN;
    assert_eq!(
        ctl.calc_torques(&mut data).unwrap_err().code(),
        "imp::control::bad-value"
    );
    assert!(data.tau.iter().all(|t| *t == 0.0));
}

#[test]
fn issue_3_thesis_identity_on_planar3_urdf() {
    // Ch. 6.2: k = 1, W = I, K_q = I ⇒ K_θ,Null = N K_q away from singularity; and N Jᵀ = 0.
    let (model, chain) = planar(3);
    let task = TaskAxes::parse("x,y").unwrap();
    let trad = NullspaceProjection::new(
        3,
        task,
        None,
        PinvThreshold::MatlabDefault,
        DampingRef::Ground,
        None,
    )
    .unwrap();
    let imp_ns = ImpedanceNullspace::new(3, task, None).unwrap();
    let p = ImpedanceNullspaceParams {
        task_stiffness: Matrix6::from_diagonal(&Vector6::new(10.0, 10.0, 0.0, 0.0, 0.0, 0.0)),
        null_stiffness: 1.0,
        null_damping: 0.0,
        singular: None,
        reference: DVector::zeros(3),
    };
    let mut checked = 0;
    for theta in [10.0f64, 7.5, 5.0, 2.0, 1.0, 0.5] {
        let t = theta.to_radians();
        let q = [std::f64::consts::FRAC_PI_2 - t, t, -2.0 * t];
        let (j, _) = planar_kinematics(&model, &chain, &q);
        let jv = j.fixed_rows::<6>(0);
        let (n, rank) = trad.calc_projector(&jv).unwrap();
        assert_eq!(rank, 2);
        let k = imp_ns
            .calc_decomposition(&p, &jv)
            .unwrap()
            .calc_null_stiffness();
        for r in 0..3 {
            for c in 0..3 {
                assert!(
                    (n[(r, c)] - k[(r, c)]).abs() < 1e-8,
                    "θ = {theta}°: N = {n}, K_null = {k}"
                );
            }
            for axis in 0..2 {
                let njt: f64 = (0..3).map(|c| n[(r, c)] * j[(axis, c)]).sum();
                assert!(njt.abs() < 1e-12);
            }
        }
        checked += 1;
    }
    assert_eq!(checked, 6);
}
