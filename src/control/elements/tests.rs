//! Hand-computed checks of the element laws.

use super::*;
use crate::control::saturation::{Clamp3, TorqueClamp, WrenchLimit};
use nalgebra::Point3;
use nalgebra::{Matrix6xX, Translation3};

fn planar2_jacobian(q: [f64; 2]) -> Matrix6xX<f64> {
    // Two unit links in the x-y plane, rotating about z.
    let (s1, c1) = q[0].sin_cos();
    let (s12, c12) = (q[0] + q[1]).sin_cos();
    let mut j = Matrix6xX::zeros(2);
    j[(0, 0)] = -s1 - s12;
    j[(1, 0)] = c1 + c12;
    j[(0, 1)] = -s12;
    j[(1, 1)] = c12;
    j[(5, 0)] = 1.0;
    j[(5, 1)] = 1.0;
    j
}

#[test]
fn issue_3_orientation_error_zero_and_sign_invariant() {
    let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
    assert!(calc_orientation_error(&q, &q).norm() < 1e-15);
    let neg = UnitQuaternion::new_unchecked(-q.into_inner());
    assert!(calc_orientation_error(&q, &neg).norm() < 1e-15);
    let r = UnitQuaternion::from_euler_angles(0.1, 0.4, -0.5);
    let rneg = UnitQuaternion::new_unchecked(-r.into_inner());
    let e1 = calc_orientation_error(&r, &q);
    let e2 = calc_orientation_error(&rneg, &q);
    let e3 = calc_orientation_error(&r, &neg);
    assert!((e1 - e2).norm() < 1e-15 && (e1 - e3).norm() < 1e-15);
}

#[test]
fn issue_3_orientation_error_is_the_rotation_vector_for_a_known_rotation() {
    // Reference rotated 0.3 rad about z from the current orientation, error expressed in base.
    let cur = UnitQuaternion::from_euler_angles(0.0, 0.5, 0.0);
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3);
    let refq = rot * cur;
    let e = calc_orientation_error(&refq, &cur);
    // 2 sin(θ/2) along z.
    assert!((e - Vector3::new(0.0, 0.0, 2.0 * (0.15f64).sin())).norm() < 1e-14);
    // A 350° rotation is a −10° error (shortest way), not +350°.
    let big = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 350f64.to_radians());
    let e = calc_orientation_error(&big, &UnitQuaternion::identity());
    assert!((e.x - 2.0 * (-5f64.to_radians()).sin()).abs() < 1e-14);
}

#[test]
fn issue_3_cartesian_spring_damper_hand_computed() {
    let el = CartesianSpringDamper::default();
    let reference =
        Isometry3::from_parts(Translation3::new(1.0, 2.0, 3.0), UnitQuaternion::identity());
    let mut p =
        CartesianParams::diagonal([100.0, 200.0, 300.0, 5.0, 5.0, 5.0], [10.0; 6], reference);
    p.stiffness[(0, 1)] = 10.0;
    p.stiffness[(1, 0)] = 10.0;
    let pose = Isometry3::translation(0.9, 2.0, 3.05);
    let twist = Vector6::new(0.5, 0.0, 0.0, 0.0, 0.0, 1.0);
    let (w, clamped) = el.calc_wrench(&p, &pose, &twist);
    assert!(!clamped);
    // e = [0.1, 0, -0.05, 0,0,0]; K e = [10, 1, -15, ...]; -B v = [-5, 0,0,0,0,-10]
    let expect = Vector6::new(5.0, 1.0, -15.0, 0.0, 0.0, -10.0);
    assert!((w - expect).norm() < 1e-12, "{w}");
    // Against the reference with ẋ₀ = ẋ the damping vanishes.
    let el_ref = CartesianSpringDamper {
        damping: DampingRef::Reference,
        limit: None,
    };
    p.reference_twist = twist;
    let (w2, _) = el_ref.calc_wrench(&p, &pose, &twist);
    assert!((w2 - Vector6::new(10.0, 1.0, -15.0, 0.0, 0.0, 0.0)).norm() < 1e-12);
    // Saturation on the force norm.
    let el_sat = CartesianSpringDamper {
        damping: DampingRef::Ground,
        limit: Some(WrenchLimit::force_norm(1.0)),
    };
    let (w3, clamped) = el_sat.calc_wrench(&p, &pose, &twist);
    assert!(clamped);
    assert!((w3.fixed_rows::<3>(0).norm() - 1.0).abs() < 1e-12);
    assert!((w3[5] + 10.0).abs() < 1e-12);
}

#[test]
fn issue_3_cartesian_torques_are_jacobian_transpose_of_wrench() {
    let q = [0.3, 0.9];
    let j = planar2_jacobian(q);
    let el = CartesianSpringDamper::default();
    let p = CartesianParams::diagonal(
        [50.0, 80.0, 0.0, 0.0, 0.0, 2.0],
        [0.0; 6],
        Isometry3::translation(1.0, 1.0, 0.0),
    );
    let pose = Isometry3::translation(0.8, 1.1, 0.0);
    let mut tau = [1.0, 1.0];
    el.add_torques(&p, &pose, &j, &[0.0, 0.0], &mut tau);
    let f = [50.0 * 0.2, 80.0 * -0.1];
    for c in 0..2 {
        let expect = 1.0 + j[(0, c)] * f[0] + j[(1, c)] * f[1];
        assert!((tau[c] - expect).abs() < 1e-12);
    }
}

#[test]
fn issue_3_joint_spring_damper_hand_computed() {
    let el = JointSpringDamper::default();
    let mut p = JointParams::diagonal(&[2.0, 3.0], &[0.5, 0.25], &[1.0, -1.0]);
    p.stiffness[(0, 1)] = 1.0;
    p.stiffness[(1, 0)] = 1.0;
    let mut out = [0.0; 2];
    let clamped = el.calc_torques(&p, &[0.5, 0.0], &[2.0, -4.0], &mut out);
    assert!(!clamped);
    // K(q0-q) = [2*0.5 + 1*(-1), 1*0.5 + 3*(-1)] = [0, -2.5]; -B qd = [-1, 1]
    assert!((out[0] + 1.0).abs() < 1e-15 && (out[1] + 1.5).abs() < 1e-15);
    let sat = JointSpringDamper {
        damping: DampingRef::Ground,
        limit: Some(TorqueClamp::PerAxis(vec![0.5, 0.5])),
    };
    assert!(sat.calc_torques(&p, &[0.5, 0.0], &[2.0, -4.0], &mut out));
    assert_eq!(out, [-0.5, -0.5]);
    assert!(p.validate(3).is_err());
    assert!(p.validate(2).is_ok());
}

#[test]
fn issue_3_two_frame_spring_pulls_together_and_pushes_apart() {
    let el = TwoFrameSpring::default();
    let p = TwoFrameParams {
        stiffness: 40.0,
        damping: 2.0,
        rest_length: 0.5,
    };
    let a = Vector3::new(0.0, 0.3, 0.0);
    let b = Vector3::new(0.0, -0.5, 0.0);
    let z = Vector3::zeros();
    // Distance 0.8 > 0.5: force on a points towards b (−y) with 40·0.3 = 12 N.
    let (f, _) = el.calc_force(&p, &a, &z, &b, &z);
    assert!((f - Vector3::new(0.0, -12.0, 0.0)).norm() < 1e-12);
    // Frames separating at 1 m/s add 2 N of damping.
    let (f, _) = el.calc_force(&p, &a, &Vector3::new(0.0, 1.0, 0.0), &b, &z);
    assert!((f - Vector3::new(0.0, -14.0, 0.0)).norm() < 1e-12);
    // Compressed: pushes apart.
    let (f, _) = el.calc_force(&p, &a, &z, &Vector3::new(0.0, 0.1, 0.0), &z);
    assert!((f - Vector3::new(0.0, 12.0, 0.0)).norm() < 1e-12);
    let lim = TwoFrameSpring {
        limit: Some(Clamp3::Norm(5.0)),
    };
    let (f, c) = lim.calc_force(&p, &a, &z, &b, &z);
    assert!(c && (f.norm() - 5.0).abs() < 1e-12);
    assert!(
        TwoFrameParams {
            stiffness: -1.0,
            ..p
        }
        .validate()
        .is_err()
    );
}

#[test]
fn issue_3_wall_is_one_way() {
    let el = UnilateralField::default();
    let p = FieldParams {
        shape: FieldShape::Plane {
            point: Point3::new(0.0, 0.0, 0.1),
            normal: Vector3::new(0.0, 0.0, 2.0),
        },
        stiffness: 1000.0,
        damping: 10.0,
    };
    let z = Vector3::zeros();
    assert_eq!(el.calc_force(&p, &Vector3::new(0.0, 0.0, 0.2), &z).0, z);
    let (f, _) = el.calc_force(&p, &Vector3::new(0.0, 0.0, 0.09), &z);
    assert!((f - Vector3::new(0.0, 0.0, 10.0)).norm() < 1e-9);
    // Moving down into the wall adds damping; moving out fast never pulls.
    let (f, _) = el.calc_force(
        &p,
        &Vector3::new(0.0, 0.0, 0.09),
        &Vector3::new(0.0, 0.0, -1.0),
    );
    assert!((f.z - 20.0).abs() < 1e-9);
    let (f, _) = el.calc_force(
        &p,
        &Vector3::new(0.0, 0.0, 0.09),
        &Vector3::new(0.0, 0.0, 5.0),
    );
    assert_eq!(f, z);
    let ball = FieldParams {
        shape: FieldShape::Sphere {
            center: Point3::origin(),
            radius: 0.5,
        },
        stiffness: 100.0,
        damping: 0.0,
    };
    let (f, _) = el.calc_force(&ball, &Vector3::new(0.3, 0.0, 0.0), &z);
    assert!((f - Vector3::new(20.0, 0.0, 0.0)).norm() < 1e-12);
}

#[test]
fn issue_3_inertia_shaping_reduces_to_plain_impedance_when_md_equals_mx() {
    let q = [0.4, 1.2];
    let j = planar2_jacobian(q);
    let m = DMatrix::from_row_slice(2, 2, &[3.0, 0.7, 0.7, 1.0]);
    let task = TaskAxes::parse("x,y").unwrap();
    // M_x = (J M⁻¹ Jᵀ)⁻¹ on x,y.
    let jt = nalgebra::Matrix2::new(j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]);
    let m2 = nalgebra::Matrix2::new(3.0, 0.7, 0.7, 1.0);
    let mx = (jt * m2.try_inverse().unwrap() * jt.transpose())
        .try_inverse()
        .unwrap();
    let mut md = Matrix6::identity();
    md.fixed_view_mut::<2, 2>(0, 0).copy_from(&mx);
    let imp = CartesianParams::diagonal(
        [100.0, 100.0, 0.0, 0.0, 0.0, 0.0],
        [5.0, 5.0, 0.0, 0.0, 0.0, 0.0],
        Isometry3::translation(1.0, 1.0, 0.0),
    );
    let p = InertiaShapingParams {
        impedance: imp.clone(),
        desired_inertia: md,
    };
    let el = InertiaShaping {
        task,
        damping: DampingRef::Ground,
        use_bias: false,
        use_jdot: false,
        limit: None,
    };
    let pose = Isometry3::translation(0.9, 1.05, 0.0);
    let qd = [0.1, -0.2];
    let fext = Vector6::new(3.0, -2.0, 0.0, 0.0, 0.0, 0.0);
    let inputs = InertiaInputs {
        mass_matrix: &m,
        bias: None,
        jdot_qdot: None,
        wrench_ext: fext,
    };
    let mut out = [0.0; 2];
    let o = el.calc_torques(&p, &pose, &j, &qd, &inputs, &mut out);
    assert!(!o.degenerate);
    let mut plain = [0.0; 2];
    CartesianSpringDamper::default().add_torques(&imp, &pose, &j, &qd, &mut plain);
    // Only x,y of the plain law (rz stiffness is zero anyway).
    assert!(
        (out[0] - plain[0]).abs() < 1e-9 && (out[1] - plain[1]).abs() < 1e-9,
        "{out:?} {plain:?}"
    );
    // Halving the desired inertia doubles the impedance part and feeds back f_ext.
    let p2 = InertiaShapingParams {
        impedance: imp,
        desired_inertia: md * 0.5
            + Matrix6::from_diagonal(&Vector6::new(0.0, 0.0, 0.5, 0.5, 0.5, 0.5)),
    };
    el.calc_torques(&p2, &pose, &j, &qd, &inputs, &mut out);
    let mut expect = [0.0; 2];
    for c in 0..2 {
        expect[c] = 2.0 * plain[c] + j[(0, c)] * fext[0] + j[(1, c)] * fext[1];
    }
    assert!(
        (out[0] - expect[0]).abs() < 1e-9 && (out[1] - expect[1]).abs() < 1e-9,
        "{out:?} {expect:?}"
    );
}

#[test]
fn issue_3_inertia_shaping_bias_term_compensates_exactly_for_a_square_jacobian() {
    // n = m = 2: Jᵀ M_x J M⁻¹ h = h, so the bias term alone reproduces C q̇ + g; J̇q̇ adds −Jᵀ M_x J̇q̇.
    let j = planar2_jacobian([0.5, 0.9]);
    let m = DMatrix::from_row_slice(2, 2, &[2.5, 0.4, 0.4, 0.8]);
    let task = TaskAxes::parse("x,y").unwrap();
    let zero_gain = CartesianParams::diagonal([0.0; 6], [0.0; 6], Isometry3::identity());
    let p = InertiaShapingParams {
        impedance: zero_gain,
        desired_inertia: Matrix6::identity(),
    };
    let h = [1.3, -0.7];
    let el = InertiaShaping {
        task,
        damping: DampingRef::Ground,
        use_bias: true,
        use_jdot: false,
        limit: None,
    };
    let inputs = InertiaInputs {
        mass_matrix: &m,
        bias: Some(&h),
        jdot_qdot: Some(Vector6::new(0.2, -0.1, 0.0, 0.0, 0.0, 0.0)),
        wrench_ext: Vector6::zeros(),
    };
    let mut out = [0.0; 2];
    let o = el.calc_torques(
        &p,
        &Isometry3::identity(),
        &j,
        &[0.0, 0.0],
        &inputs,
        &mut out,
    );
    assert!(!o.degenerate);
    assert!(
        (out[0] - h[0]).abs() < 1e-10 && (out[1] - h[1]).abs() < 1e-10,
        "{out:?}"
    );
    // Turning on J̇q̇: τ = h − Jᵀ M_x a with M_x = J⁻ᵀ M J⁻¹, i.e. h − M J⁻¹ a.
    let el2 = InertiaShaping {
        use_jdot: true,
        ..el.clone()
    };
    el2.calc_torques(
        &p,
        &Isometry3::identity(),
        &j,
        &[0.0, 0.0],
        &inputs,
        &mut out,
    );
    let j2 = nalgebra::Matrix2::new(j[(0, 0)], j[(0, 1)], j[(1, 0)], j[(1, 1)]);
    let m2 = nalgebra::Matrix2::new(2.5, 0.4, 0.4, 0.8);
    let corr = m2 * j2.try_inverse().unwrap() * nalgebra::Vector2::new(0.2, -0.1);
    assert!((out[0] - (h[0] - corr.x)).abs() < 1e-10 && (out[1] - (h[1] - corr.y)).abs() < 1e-10);
    // A singular mass matrix falls back to the plain law and says so.
    let bad = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
    let o = el.calc_torques(
        &p,
        &Isometry3::identity(),
        &j,
        &[0.0, 0.0],
        &InertiaInputs {
            mass_matrix: &bad,
            ..inputs
        },
        &mut out,
    );
    assert!(o.degenerate);
    assert_eq!(out, [0.0, 0.0]);
}

#[test]
fn issue_3_task_axes_parse() {
    assert_eq!(TaskAxes::parse("x,y,rz").unwrap().num_axes(), 3);
    assert!(TaskAxes::parse("x,w").is_err());
    assert!(TaskAxes::parse("").is_err());
}
