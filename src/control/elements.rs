//! Impedance elements that act at a frame or in joint space: the Cartesian 6-D spring-damper (quaternion orientation error), the joint spring-damper, a spring between two frames, a unilateral wall or field, and inertia shaping with force feedback.

use super::error::{ControlError, check_len, check_nonneg};
use super::fixed::{MAX_FIXED_DOF, MatN, calc_spd_inverse};
use super::saturation::{Clamp3, TorqueClamp, WrenchLimit};
use nalgebra::{
    DMatrix, DVector, Dyn, Isometry3, Matrix, Matrix6, Point3, Storage, U6, UnitQuaternion,
    Vector3, Vector6,
};

/// Which operational-space coordinates a task uses, in the order `x, y, z, rx, ry, rz`
/// (rows of the LOCAL_WORLD_ALIGNED Jacobian). A planar arm uses `x,y` or `x,y,rz`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TaskAxes(pub [bool; 6]);

impl TaskAxes {
    /// All six axes.
    pub const ALL: TaskAxes = TaskAxes([true; 6]);
    /// Axis names in row order.
    pub const NAMES: [&'static str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

    /// Reads a comma-separated list such as `x,y,rz`.
    pub fn parse(text: &str) -> Result<Self, ControlError> {
        let mut axes = [false; 6];
        for name in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match Self::NAMES.iter().position(|n| *n == name) {
                Some(i) => axes[i] = true,
                None => return Err(ControlError::BadAxis(name.to_string())),
            }
        }
        if axes.iter().any(|a| *a) {
            Ok(TaskAxes(axes))
        } else {
            Err(ControlError::BadAxis(text.to_string()))
        }
    }

    /// How many axes are used (the task dimension m).
    pub fn num_axes(&self) -> usize {
        self.0.iter().filter(|a| **a).count()
    }
}

/// What the damper of a spring-damper acts against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DampingRef {
    /// Against mechanical ground: `−B·ẋ` (Eqns 1.9, 4.1); the reference velocity is ignored, so the reference need not be differentiable.
    #[default]
    Ground,
    /// Against the reference: `B·(ẋ₀ − ẋ)` (Eqns 1.6, 2.5), using the reference twist.
    Reference,
}

/// The frame twist `J·q̇` (`[v; ω]`, LOCAL_WORLD_ALIGNED).
pub fn calc_twist<S: Storage<f64, U6, Dyn>>(
    j: &Matrix<f64, U6, Dyn, S>,
    qdot: &[f64],
) -> Vector6<f64> {
    let mut v = Vector6::zeros();
    for (c, qd) in qdot.iter().enumerate().take(j.ncols()) {
        v += j.column(c) * *qd;
    }
    v
}

/// Adds `Jᵀ·w` into `tau` (one entry per Jacobian column).
pub fn add_jacobian_transpose<S: Storage<f64, U6, Dyn>>(
    j: &Matrix<f64, U6, Dyn, S>,
    w: &Vector6<f64>,
    tau: &mut [f64],
) {
    for (c, t) in tau.iter_mut().enumerate().take(j.ncols()) {
        *t += j.column(c).dot(w);
    }
}

/// Orientation error of `current` relative to `reference` from the quaternion
/// `δ = q₀ ⊗ q⁻¹` (Caccavale et al.): `2·sgn(η)·ε`, expressed in the base frame. For small
/// errors it equals the rotation vector (axis · angle), so a rotational stiffness in N·m/rad
/// gives the expected torque; it is zero at equal orientations and unchanged by flipping the
/// sign of either quaternion.
pub fn calc_orientation_error(
    reference: &UnitQuaternion<f64>,
    current: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    let d = reference.quaternion() * current.quaternion().conjugate();
    let s = if d.w < 0.0 { -2.0 } else { 2.0 };
    d.imag() * s
}

/// The pose error `[p₀ − p; orientation error]` used by the Cartesian spring.
pub fn calc_pose_error(reference: &Isometry3<f64>, current: &Isometry3<f64>) -> Vector6<f64> {
    let dp = reference.translation.vector - current.translation.vector;
    let dr = calc_orientation_error(&reference.rotation, &current.rotation);
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

fn check_matrix6(what: &str, m: &Matrix6<f64>) -> Result<(), ControlError> {
    if !m.iter().all(|x| x.is_finite()) {
        return Err(ControlError::BadValue {
            what: what.to_string(),
            value: f64::NAN,
        });
    }
    let asym = (m - m.transpose()).amax();
    if asym > 1e-9 * (1.0 + m.amax()) {
        return Err(ControlError::BadValue {
            what: format!("{what} (not symmetric, largest asymmetry)"),
            value: asym,
        });
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Cartesian spring-damper

/// A 6-D spring-damper at a frame: `f = K·e + B·(ẋ₀ − ẋ)` (or `−B·ẋ` against ground),
/// `τ = Jᵀ f` (Eqn 1.29), with the quaternion orientation error of [`calc_orientation_error`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CartesianSpringDamper {
    pub damping: DampingRef,
    /// Saturation of this element's own wrench.
    pub limit: Option<WrenchLimit>,
}

/// Per-tick parameters of a [`CartesianSpringDamper`].
#[derive(Clone, Debug, PartialEq)]
pub struct CartesianParams {
    /// Symmetric 6×6 stiffness, rows/columns `[x y z rx ry rz]` (N/m, N·m/rad, couplings allowed).
    pub stiffness: Matrix6<f64>,
    /// Symmetric 6×6 damping (N·s/m, N·m·s/rad).
    pub damping: Matrix6<f64>,
    /// Reference (virtual) pose x₀ in the base frame.
    pub reference: Isometry3<f64>,
    /// Reference twist ẋ₀ `[v; ω]`, used only with [`DampingRef::Reference`].
    pub reference_twist: Vector6<f64>,
}

impl CartesianParams {
    /// Diagonal gains about a reference pose, zero reference twist.
    pub fn diagonal(k: [f64; 6], b: [f64; 6], reference: Isometry3<f64>) -> Self {
        CartesianParams {
            stiffness: Matrix6::from_diagonal(&Vector6::from(k)),
            damping: Matrix6::from_diagonal(&Vector6::from(b)),
            reference,
            reference_twist: Vector6::zeros(),
        }
    }

    /// Rejects non-finite or non-symmetric gain matrices.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_matrix6("Cartesian stiffness", &self.stiffness)?;
        check_matrix6("Cartesian damping", &self.damping)?;
        Ok(())
    }
}

impl CartesianSpringDamper {
    /// The element's wrench at a frame with this pose and twist, before its own limit.
    pub fn calc_raw_wrench(
        &self,
        p: &CartesianParams,
        pose: &Isometry3<f64>,
        twist: &Vector6<f64>,
    ) -> Vector6<f64> {
        let e = calc_pose_error(&p.reference, pose);
        let v = match self.damping {
            DampingRef::Ground => -twist,
            DampingRef::Reference => p.reference_twist - twist,
        };
        p.stiffness * e + p.damping * v
    }

    /// The element's wrench after its own limit, and whether the limit clamped.
    pub fn calc_wrench(
        &self,
        p: &CartesianParams,
        pose: &Isometry3<f64>,
        twist: &Vector6<f64>,
    ) -> (Vector6<f64>, bool) {
        let mut w = self.calc_raw_wrench(p, pose, twist);
        let clamped = self.limit.as_ref().is_some_and(|l| l.apply(&mut w));
        (w, clamped)
    }

    /// Adds this element's joint torques `Jᵀ f` into `tau`; returns whether its limit clamped.
    pub fn add_torques<S: Storage<f64, U6, Dyn>>(
        &self,
        p: &CartesianParams,
        pose: &Isometry3<f64>,
        j: &Matrix<f64, U6, Dyn, S>,
        qdot: &[f64],
        tau: &mut [f64],
    ) -> bool {
        let twist = calc_twist(j, qdot);
        let (w, clamped) = self.calc_wrench(p, pose, &twist);
        add_jacobian_transpose(j, &w, tau);
        clamped
    }
}

// ---------------------------------------------------------------------------------------------
// Joint spring-damper

/// A joint-space spring-damper `τ = K_q(q₀ − q) − B_q q̇` (Eqn 2.4), or `B_q(q̇₀ − q̇)` against the reference.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointSpringDamper {
    pub damping: DampingRef,
    /// Saturation of this element's own torque vector.
    pub limit: Option<TorqueClamp>,
}

/// Per-tick parameters of a joint spring-damper (also the inner impedance of a nullspace projection).
#[derive(Clone, Debug, PartialEq)]
pub struct JointParams {
    /// n×n stiffness K_q (N·m/rad).
    pub stiffness: DMatrix<f64>,
    /// n×n damping B_q (N·m·s/rad).
    pub damping: DMatrix<f64>,
    /// Reference joint positions q₀.
    pub reference: DVector<f64>,
    /// Reference joint velocities q̇₀, used only with [`DampingRef::Reference`].
    pub reference_velocity: DVector<f64>,
}

impl JointParams {
    /// Diagonal gains about `q0`, zero reference velocity.
    pub fn diagonal(k: &[f64], b: &[f64], q0: &[f64]) -> Self {
        JointParams {
            stiffness: DMatrix::from_diagonal(&DVector::from_column_slice(k)),
            damping: DMatrix::from_diagonal(&DVector::from_column_slice(b)),
            reference: DVector::from_column_slice(q0),
            reference_velocity: DVector::zeros(q0.len()),
        }
    }

    /// Checks every size against a chain of `n` joints and that the values are finite.
    pub fn validate(&self, n: usize) -> Result<(), ControlError> {
        check_len("joint stiffness rows", n, self.stiffness.nrows())?;
        check_len("joint stiffness columns", n, self.stiffness.ncols())?;
        check_len("joint damping rows", n, self.damping.nrows())?;
        check_len("joint damping columns", n, self.damping.ncols())?;
        check_len("joint reference", n, self.reference.len())?;
        check_len("joint reference velocity", n, self.reference_velocity.len())?;
        let all = self
            .stiffness
            .iter()
            .chain(self.damping.iter())
            .chain(self.reference.iter())
            .chain(self.reference_velocity.iter());
        for x in all {
            if !x.is_finite() {
                return Err(ControlError::BadValue {
                    what: "joint impedance parameter".into(),
                    value: *x,
                });
            }
        }
        Ok(())
    }

    /// Writes `K(q₀ − q) − B q̇` (or `B(q̇₀ − q̇)`) into `out`. Sizes must already be checked.
    pub fn calc_torques(&self, damping: DampingRef, q: &[f64], qdot: &[f64], out: &mut [f64]) {
        let n = out.len();
        for (r, o) in out.iter_mut().enumerate() {
            let mut t = 0.0;
            for c in 0..n {
                let dq = self.reference[c] - q[c];
                let dv = match damping {
                    DampingRef::Ground => -qdot[c],
                    DampingRef::Reference => self.reference_velocity[c] - qdot[c],
                };
                t += self.stiffness[(r, c)] * dq + self.damping[(r, c)] * dv;
            }
            *o = t;
        }
    }
}

impl JointSpringDamper {
    /// Writes this element's joint torques into `out` (length n) after its own limit; returns whether it clamped.
    pub fn calc_torques(&self, p: &JointParams, q: &[f64], qdot: &[f64], out: &mut [f64]) -> bool {
        p.calc_torques(self.damping, q, qdot, out);
        self.limit.as_ref().is_some_and(|l| l.apply(out))
    }
}

// ---------------------------------------------------------------------------------------------
// Spring between two frames

/// A spring-damper along the line between two frame origins, possibly on two chains:
/// `f_a = (k(‖d‖ − L) + b·d̂·(v_b − v_a))·d̂` with `d = p_b − p_a`, and `f_b = −f_a`.
/// Each chain gets `J_linᵀ f` of its own frame. With frames closer than 1e-12 m the direction
/// is undefined and the force is zero.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TwoFrameSpring {
    /// Saturation of the force magnitude (or per axis).
    pub limit: Option<Clamp3>,
}

/// Per-tick parameters of a [`TwoFrameSpring`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoFrameParams {
    /// N/m.
    pub stiffness: f64,
    /// N·s/m, acting on the rate of change of the distance.
    pub damping: f64,
    /// Rest length L (m): stretched beyond it the spring pulls the frames together, compressed it pushes them apart.
    pub rest_length: f64,
}

impl TwoFrameParams {
    /// Rejects negative or non-finite values.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_nonneg("two-frame stiffness", self.stiffness)?;
        check_nonneg("two-frame damping", self.damping)?;
        check_nonneg("two-frame rest length", self.rest_length)
    }
}

impl TwoFrameSpring {
    /// The force on frame a (frame b gets the negative) and whether the limit clamped.
    pub fn calc_force(
        &self,
        p: &TwoFrameParams,
        pos_a: &Vector3<f64>,
        vel_a: &Vector3<f64>,
        pos_b: &Vector3<f64>,
        vel_b: &Vector3<f64>,
    ) -> (Vector3<f64>, bool) {
        let d = pos_b - pos_a;
        let len = d.norm();
        if len < 1e-12 {
            return (Vector3::zeros(), false);
        }
        let dir = d / len;
        let rate = dir.dot(&(vel_b - vel_a));
        let mut f = dir * (p.stiffness * (len - p.rest_length) + p.damping * rate);
        let clamped = self.limit.as_ref().is_some_and(|l| l.apply(&mut f));
        (f, clamped)
    }
}

// ---------------------------------------------------------------------------------------------
// Unilateral wall / repulsive field

/// The region a unilateral field keeps a frame out of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FieldShape {
    /// A plane through `point` with unit `normal` pointing to the allowed side; the field acts beyond it.
    Plane {
        point: Point3<f64>,
        normal: Vector3<f64>,
    },
    /// A ball of `radius` around `center`; the field pushes radially outwards inside it.
    Sphere { center: Point3<f64>, radius: f64 },
}

/// A one-way spring-damper: zero outside the region, inside `f = max(0, k·depth − b·(v·n))·n`
/// along the outward direction n, so it only ever pushes (never pulls the frame back in).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UnilateralField {
    pub limit: Option<Clamp3>,
}

/// Per-tick parameters of a [`UnilateralField`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldParams {
    pub shape: FieldShape,
    /// N/m.
    pub stiffness: f64,
    /// N·s/m.
    pub damping: f64,
}

impl FieldParams {
    /// Rejects negative gains, a zero normal or a negative radius.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_nonneg("field stiffness", self.stiffness)?;
        check_nonneg("field damping", self.damping)?;
        match self.shape {
            FieldShape::Plane { normal, .. } => {
                let n = normal.norm();
                if !(n.is_finite() && n > 1e-12) {
                    return Err(ControlError::BadValue {
                        what: "wall normal length".into(),
                        value: n,
                    });
                }
                Ok(())
            }
            FieldShape::Sphere { radius, .. } => check_nonneg("field radius", radius),
        }
    }
}

impl UnilateralField {
    /// The force on a frame at `pos` moving with `vel`, and whether the limit clamped.
    pub fn calc_force(
        &self,
        p: &FieldParams,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
    ) -> (Vector3<f64>, bool) {
        let (depth, n) = match p.shape {
            FieldShape::Plane { point, normal } => {
                let n = normal.normalize();
                (-(pos - point.coords).dot(&n), n)
            }
            FieldShape::Sphere { center, radius } => {
                let d = pos - center.coords;
                let r = d.norm();
                if r < 1e-12 {
                    return (Vector3::zeros(), false);
                }
                (radius - r, d / r)
            }
        };
        if depth <= 0.0 {
            return (Vector3::zeros(), false);
        }
        let mag = (p.stiffness * depth - p.damping * vel.dot(&n)).max(0.0);
        let mut f = n * mag;
        let clamped = self.limit.as_ref().is_some_and(|l| l.apply(&mut f));
        (f, clamped)
    }
}

// ---------------------------------------------------------------------------------------------
// Inertia shaping (Eqn 1.27)

/// Cartesian impedance with a desired endpoint inertia M_x,d, using force feedback (Eqn 1.27):
/// `τ = Jᵀ M_x M_x,d⁻¹ [K e + B(ẋ₀ − ẋ)] + Jᵀ M_x [J M_q⁻¹ h − J̇q̇] + Jᵀ [M_x M_x,d⁻¹ − I] f_ext`
/// over the task axes, where `h = C q̇ + g`. The bias and `J̇q̇` terms are optional. Chains up to
/// [`MAX_FIXED_DOF`] joints (fixed-size decompositions, no allocation). If `J M_q⁻¹ Jᵀ` or
/// M_x,d cannot be inverted (a singular pose) it falls back to the plain impedance `Jᵀ f`
/// (M_x,d = M_x) and reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct InertiaShaping {
    pub task: TaskAxes,
    pub damping: DampingRef,
    /// Include `J M_q⁻¹ (C q̇ + g)` (needs the bias input).
    pub use_bias: bool,
    /// Include `−J̇ q̇` (needs that input).
    pub use_jdot: bool,
    pub limit: Option<TorqueClamp>,
}

/// Per-tick parameters of [`InertiaShaping`].
#[derive(Clone, Debug, PartialEq)]
pub struct InertiaShapingParams {
    pub impedance: CartesianParams,
    /// Desired endpoint inertia M_x,d (6×6, task block used), symmetric positive definite.
    pub desired_inertia: Matrix6<f64>,
}

/// Per-tick model quantities the inertia-shaping law needs.
#[derive(Clone, Copy, Debug)]
pub struct InertiaInputs<'a> {
    /// Joint-space mass matrix of the chain, n×n.
    pub mass_matrix: &'a DMatrix<f64>,
    /// `C q̇ + g` for the chain (RNEA), if `use_bias`.
    pub bias: Option<&'a [f64]>,
    /// `J̇ q̇` at the frame, if `use_jdot`.
    pub jdot_qdot: Option<Vector6<f64>>,
    /// Measured external wrench at the frame (force feedback).
    pub wrench_ext: Vector6<f64>,
}

/// What happened in one evaluation of an element.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ElementOutcome {
    /// Its own saturation clamped.
    pub clamped: bool,
    /// A decomposition failed or a matrix was singular and a documented fallback was used.
    pub degenerate: bool,
}

impl InertiaShaping {
    /// Rejects chains longer than [`MAX_FIXED_DOF`].
    pub fn validate(&self, n: usize) -> Result<(), ControlError> {
        if n > MAX_FIXED_DOF {
            return Err(ControlError::TooManyDofs {
                what: "inertia shaping".into(),
                max: MAX_FIXED_DOF,
                got: n,
            });
        }
        if let Some(l) = &self.limit {
            l.validate("inertia-shaping torque limit", n)?;
        }
        Ok(())
    }

    /// Writes the chain torques into `out` (length n).
    #[allow(clippy::too_many_arguments)]
    pub fn calc_torques<S: Storage<f64, U6, Dyn>>(
        &self,
        p: &InertiaShapingParams,
        pose: &Isometry3<f64>,
        j: &Matrix<f64, U6, Dyn, S>,
        qdot: &[f64],
        inputs: &InertiaInputs<'_>,
        out: &mut [f64],
    ) -> ElementOutcome {
        let n = out.len();
        let mask = Vector6::from_fn(|r, _| if self.task.0[r] { 1.0 } else { 0.0 });
        let twist = calc_twist(j, qdot);
        let e = calc_pose_error(&p.impedance.reference, pose);
        let v = match self.damping {
            DampingRef::Ground => -twist,
            DampingRef::Reference => p.impedance.reference_twist - twist,
        };
        let f_imp = (p.impedance.stiffness * e + p.impedance.damping * v).component_mul(&mask);
        out.iter_mut().for_each(|t| *t = 0.0);
        let mut outcome = ElementOutcome::default();

        let shaped = (|| {
            let mut mq = MatN::zeros();
            for r in 0..n {
                for c in 0..n {
                    mq[(r, c)] = inputs.mass_matrix[(r, c)];
                }
            }
            let minv = calc_spd_inverse(&mq, n)?;
            // Task-masked Jacobian, 6×N.
            let mut jt = super::fixed::Mat6xN::zeros();
            for r in 0..6 {
                if self.task.0[r] {
                    for c in 0..n {
                        jt[(r, c)] = j[(r, c)];
                    }
                }
            }
            let unused = Matrix6::from_diagonal(&mask.map(|m| 1.0 - m));
            let a = jt * minv * jt.transpose() + unused;
            let mx = a.try_inverse()? - unused;
            let mxd_inv = (p.desired_inertia.component_mul(&(mask * mask.transpose())) + unused)
                .try_inverse()?
                - unused;
            let ratio = mx * mxd_inv;
            let mut f = ratio * f_imp;
            if self.use_bias
                && let Some(h) = inputs.bias
            {
                let mut hv = nalgebra::SVector::<f64, MAX_FIXED_DOF>::zeros();
                for (k, x) in h.iter().enumerate().take(n) {
                    hv[k] = *x;
                }
                f += mx * (jt * (minv * hv));
            }
            if self.use_jdot
                && let Some(jd) = inputs.jdot_qdot
            {
                f -= mx * jd.component_mul(&mask);
            }
            let fext = inputs.wrench_ext.component_mul(&mask);
            f += ratio * fext - fext;
            Some(f)
        })();
        let f = match shaped {
            Some(f) if f.iter().all(|x| x.is_finite()) => f,
            _ => {
                outcome.degenerate = true;
                f_imp
            }
        };
        add_jacobian_transpose(j, &f, out);
        outcome.clamped = self.limit.as_ref().is_some_and(|l| l.apply(out));
        outcome
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
        assert!(
            (out[0] - (h[0] - corr.x)).abs() < 1e-10 && (out[1] - (h[1] - corr.y)).abs() < 1e-10
        );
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
}
