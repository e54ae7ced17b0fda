//! Shared builders for the control tests and the tick bench: the Baxter shoeshine composition and planar-arm controllers over the model's test URDFs.
#![allow(dead_code)]

#[path = "../support/robots.rs"]
pub mod robots;

use imp::control::*;
use imp::model::{Data, Model};
use nalgebra::{DMatrix, Isometry3, Matrix6, Vector6};
use std::path::PathBuf;

pub fn baxter_path() -> PathBuf {
    robots::baxter_urdf()
}

/// Right and left arm joint angles of Table 4.2 (actual), order s0 s1 e0 e1 w0 w1 w2.
pub const Q0_RIGHT: [f64; 7] = [0.0993, 0.2848, 1.3352, 1.7702, -0.4039, -1.1449, 1.7374];
pub const Q0_LEFT: [f64; 7] = [-0.0842, 0.2911, -1.3311, 1.7685, 0.4081, -1.1381, -1.7512];

/// Everything one shoeshine tick needs.
pub struct Shoeshine {
    pub model: Model,
    pub mdata: Data,
    pub controller: Controller,
    pub binding: RobotBinding,
    pub cdata: ControlData,
    /// Index of the left Cartesian element in `cdata.params`.
    pub left_cartesian: usize,
}

/// Eqn 5.1/5.2 gains as full symmetric 6×6 matrices (with small couplings so the full-matrix path runs).
pub fn shoeshine_gains() -> (Matrix6<f64>, Matrix6<f64>) {
    let mut k = Matrix6::from_diagonal(&Vector6::new(500.0, 300.0, 500.0, 5.0, 5.0, 5.0));
    let mut b = Matrix6::from_diagonal(&Vector6::new(10.0, 10.0, 10.0, 0.3, 0.5, 0.8));
    k[(0, 2)] = 20.0;
    k[(2, 0)] = 20.0;
    b[(1, 2)] = 1.0;
    b[(2, 1)] = 1.0;
    (k, b)
}

/// The shoeshine composition on Baxter: per arm a Cartesian spring-damper at the gripper
/// (Eqns 5.1, 5.2) and a joint spring-damper (5.3, 5.4); a 40 N/m spring between the hands
/// stretched 0.2 m beyond their distance; a 60 N / 8 N·m limit on each hand's summed wrench,
/// URDF effort limits and a 1 N·m per tick rate limit on the robot torque.
pub fn shoeshine() -> Shoeshine {
    let model = Model::from_urdf_file(&baxter_path()).expect("Baxter URDF");
    let mut mdata = Data::new(&model);
    let left = model.chain("base", "left_gripper").unwrap();
    let right = model.chain("base", "right_gripper").unwrap();
    let num_dof = model.num_dofs();
    let hand_limit = WrenchLimit {
        force: Some(Clamp3::Norm(60.0)),
        torque: Some(Clamp3::Norm(8.0)),
    };
    let spec = ControllerSpec {
        num_dof,
        chains: vec![chain_spec("left", &left), chain_spec("right", &right)],
        frames: vec![
            FrameSpec {
                name: "left_gripper".into(),
                chain: 0,
                limit: Some(hand_limit.clone()),
                force_step: None,
            },
            FrameSpec {
                name: "right_gripper".into(),
                chain: 1,
                limit: Some(hand_limit),
                force_step: None,
            },
        ],
        elements: vec![
            ElementSpec {
                name: "left_hand".into(),
                kind: ElementKind::Cartesian {
                    frame: 0,
                    element: CartesianSpringDamper::default(),
                },
            },
            ElementSpec {
                name: "right_hand".into(),
                kind: ElementKind::Cartesian {
                    frame: 1,
                    element: CartesianSpringDamper::default(),
                },
            },
            ElementSpec {
                name: "left_joints".into(),
                kind: ElementKind::Joint {
                    chain: 0,
                    element: JointSpringDamper::default(),
                },
            },
            ElementSpec {
                name: "right_joints".into(),
                kind: ElementKind::Joint {
                    chain: 1,
                    element: JointSpringDamper::default(),
                },
            },
            ElementSpec {
                name: "tension".into(),
                kind: ElementKind::TwoFrame {
                    frame_a: 0,
                    frame_b: 1,
                    element: TwoFrameSpring {
                        limit: Some(Clamp3::Norm(30.0)),
                    },
                },
            },
        ],
        torque_limit: None,
        joint_limits: Some(
            model
                .effort_limits()
                .iter()
                .map(|e| if e.is_finite() { *e } else { 1e3 })
                .collect(),
        ),
        rate_limit: Some(RateLimit::uniform(num_dof, 1.0)),
    };
    let controller = Controller::new(spec).unwrap();
    let binding = RobotBinding::new(
        &model,
        controller.spec(),
        vec![left.clone(), right.clone()],
        vec![left.clone(), right.clone()],
    )
    .unwrap();

    // Start at Table 4.2 and take the references from the forward kinematics there.
    let (k, b) = shoeshine_gains();
    let placeholder = vec![
        ElementParams::Cartesian(CartesianParams {
            stiffness: k,
            damping: b,
            reference: Isometry3::identity(),
            reference_twist: Vector6::zeros(),
        }),
        ElementParams::Cartesian(CartesianParams {
            stiffness: k,
            damping: b,
            reference: Isometry3::identity(),
            reference_twist: Vector6::zeros(),
        }),
        ElementParams::Joint(JointParams::diagonal(
            &[0.5, 10.0, 5.0, 0.7, 0.7, 0.08, 0.05],
            &[1.0, 4.0, 2.0, 1.0, 0.5, 0.6, 0.5],
            &Q0_LEFT,
        )),
        ElementParams::Joint(JointParams::diagonal(
            &[0.5, 10.0, 5.0, 0.7, 0.7, 0.08, 0.05],
            &[1.0, 4.0, 2.0, 1.0, 0.5, 0.6, 0.5],
            &Q0_RIGHT,
        )),
        ElementParams::TwoFrame(TwoFrameParams {
            stiffness: 40.0,
            damping: 0.0,
            rest_length: 0.0,
        }),
    ];
    let mut cdata = controller.make_data(placeholder).unwrap();
    left.scatter_add(&Q0_LEFT, cdata.q.as_mut_slice());
    right.scatter_add(&Q0_RIGHT, cdata.q.as_mut_slice());
    binding.calc_frames(&model, &mut mdata, &mut cdata).unwrap();
    let (pl, pr) = (cdata.frames[0].pose, cdata.frames[1].pose);
    if let ElementParams::Cartesian(p) = &mut cdata.params[0] {
        p.reference = pl;
    }
    if let ElementParams::Cartesian(p) = &mut cdata.params[1] {
        p.reference = pr;
    }
    let dist = (pl.translation.vector - pr.translation.vector).norm();
    if let ElementParams::TwoFrame(p) = &mut cdata.params[4] {
        p.rest_length = dist + 0.2;
    }
    Shoeshine {
        model,
        mdata,
        controller,
        binding,
        cdata,
        left_cartesian: 0,
    }
}

impl Shoeshine {
    /// One full tick: model kinematics for both arms, then the composed torques.
    pub fn tick(&mut self) -> TickReport {
        self.binding
            .calc_frames(&self.model, &mut self.mdata, &mut self.cdata)
            .expect("frames");
        self.controller.calc_torques(&mut self.cdata).expect("tick")
    }
}

/// Planar arm model with its tip chain.
pub fn planar(n: usize) -> (Model, imp::model::Chain) {
    let model = Model::from_urdf_file(&robots::planar_urdf(n)).expect("planar URDF");
    let chain = model.chain("base", "tip").expect("planar chain");
    (model, chain)
}

/// The chain Jacobian (6×n, LWA) and tip pose of a planar arm at `q` (radians).
pub fn planar_kinematics(
    model: &Model,
    chain: &imp::model::Chain,
    q: &[f64],
) -> (DMatrix<f64>, nalgebra::IsometryMatrix3<f64>) {
    let mut d = Data::new(model);
    imp::model::calc_forward_kinematics(model, &mut d, q);
    let mut j = DMatrix::zeros(6, chain.num_dofs());
    imp::model::calc_chain_jacobian(
        model,
        &d,
        chain,
        imp::model::ReferenceFrame::LocalWorldAligned,
        &mut j,
    );
    (j, imp::model::calc_chain_pose(&d, chain))
}
