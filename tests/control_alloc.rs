//! Proves that control ticks allocate nothing: a counting global allocator wraps the system one and counts allocations made by this test's thread while a tick runs.

mod control_support;

use control_support::*;
use imp::control::*;
use nalgebra::{DMatrix, DVector, Matrix6, Vector3, Vector6};
#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::count_allocs;

#[test]
fn issue_3_counting_allocator_sees_allocations() {
    // The harness itself must be able to fail: a Vec allocation is counted.
    let n = count_allocs(|| {
        let v: Vec<u8> = Vec::with_capacity(std::hint::black_box(16));
        std::hint::black_box(v);
    });
    assert!(n >= 1);
}

#[test]
fn issue_3_shoeshine_tick_allocates_nothing() {
    let mut s = shoeshine();
    s.tick();
    let left = s.left_cartesian;
    let n = count_allocs(|| {
        for i in 0..200 {
            // Move the joints and the reference a little each tick, as a running task does.
            let t = i as f64 * 0.002;
            for k in 0..s.cdata.q.len() {
                s.cdata.q[k] += 1e-4 * (t + k as f64).sin();
                s.cdata.qdot[k] = 0.05 * (t * 3.0 + k as f64).cos();
            }
            if let ElementParams::Cartesian(p) = &mut s.cdata.params[left] {
                p.reference.translation.vector.z -= 1e-4;
                p.stiffness[(1, 1)] = 300.0 + 50.0 * t;
            }
            let r = s.tick();
            std::hint::black_box(r);
        }
    });
    assert_eq!(n, 0, "shoeshine ticks allocated {n} times");
    assert!(
        s.cdata.tau.iter().any(|t| t.abs() > 1e-3),
        "torques are not all zero"
    );
}

#[test]
fn issue_3_nullspace_field_and_inertia_ticks_allocate_nothing() {
    let (model, chain) = planar(3);
    let mut mdata = imp::model::Data::new(&model);
    let task = TaskAxes::parse("x,y").unwrap();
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
                name: "proj".into(),
                kind: ElementKind::NullspaceProjection {
                    frame: 0,
                    element: NullspaceProjection::new(
                        3,
                        task,
                        Some(&DMatrix::from_diagonal(&DVector::from_column_slice(&[
                            1.0, 2.0, 3.0,
                        ]))),
                        PinvThreshold::MatlabDefault,
                        DampingRef::Ground,
                        None,
                    )
                    .unwrap(),
                },
            },
            ElementSpec {
                name: "imp".into(),
                kind: ElementKind::ImpedanceNullspace {
                    frame: 0,
                    element: ImpedanceNullspace::new(3, task, Some(TorqueClamp::Norm(5.0)))
                        .unwrap(),
                },
            },
            ElementSpec {
                name: "shape".into(),
                kind: ElementKind::InertiaShaping {
                    frame: 0,
                    element: InertiaShaping {
                        task,
                        damping: DampingRef::Ground,
                        use_bias: true,
                        use_jdot: true,
                        limit: None,
                    },
                },
            },
            ElementSpec {
                name: "wall".into(),
                kind: ElementKind::Field {
                    frame: 0,
                    element: UnilateralField::default(),
                },
            },
        ],
        torque_limit: Some(TorqueClamp::Norm(100.0)),
        joint_limits: None,
        rate_limit: None,
    };
    let controller = Controller::new(spec).unwrap();
    let binding = RobotBinding::new(
        &model,
        controller.spec(),
        vec![chain.clone()],
        vec![chain.clone()],
    )
    .unwrap();
    let kx = Matrix6::from_diagonal(&Vector6::new(10.0, 10.0, 0.0, 0.0, 0.0, 0.0));
    let q0 = [80f64.to_radians(), 10f64.to_radians(), -20f64.to_radians()];
    let params = vec![
        ElementParams::NullspaceProjection(JointParams::diagonal(&[1.0; 3], &[0.1; 3], &q0)),
        ElementParams::ImpedanceNullspace(ImpedanceNullspaceParams {
            task_stiffness: kx,
            null_stiffness: 1.0,
            null_damping: 0.1,
            singular: Some(SingularFill {
                threshold: 3e-4,
                stiffness: 1.0,
                ramp_full: Some(1e-4),
            }),
            reference: DVector::from_column_slice(&q0),
        }),
        ElementParams::InertiaShaping(InertiaShapingParams {
            impedance: CartesianParams::diagonal(
                [100.0, 100.0, 0.0, 0.0, 0.0, 0.0],
                [5.0, 5.0, 0.0, 0.0, 0.0, 0.0],
                nalgebra::Isometry3::translation(0.5, 2.0, 0.0),
            ),
            desired_inertia: Matrix6::identity() * 2.0,
        }),
        ElementParams::Field(FieldParams {
            shape: FieldShape::Plane {
                point: nalgebra::Point3::new(0.0, 2.0, 0.0),
                normal: Vector3::new(0.0, -1.0, 0.0),
            },
            stiffness: 100.0,
            damping: 1.0,
        }),
    ];
    let mut cdata = controller.make_data(params).unwrap();
    let mut scratch = binding.make_scratch(&model);
    let mut tick = |cdata: &mut ControlData, theta: f64| {
        let t = theta.to_radians();
        cdata.q[0] = std::f64::consts::FRAC_PI_2 - t;
        cdata.q[1] = t;
        cdata.q[2] = -2.0 * t;
        cdata.qdot.fill(0.01);
        binding
            .calc_jdot_qdot(&model, &mut mdata, cdata, &mut scratch)
            .unwrap();
        binding.calc_frames(&model, &mut mdata, cdata).unwrap();
        binding.calc_dynamics(&model, &mut mdata, cdata).unwrap();
        controller.calc_torques(cdata).unwrap()
    };
    tick(&mut cdata, 10.0);
    let mut total_clamped = 0;
    let n = count_allocs(|| {
        for i in 0..=100 {
            let r = tick(&mut cdata, 10.0 - 0.1 * i as f64);
            total_clamped += r.num_clamped;
        }
    });
    assert_eq!(n, 0, "nullspace/inertia/field ticks allocated {n} times");
    assert!(cdata.tau.iter().all(|t| t.is_finite()));
    std::hint::black_box(total_clamped);
}
