//! Nullspace terms for redundant chains: the traditional projection `N = I − Jᵀ J#ᵀ` of a joint impedance (Eqns 6.2, 6.3, 6.5) and the impedance-based nullspace stiffness from the eigenvectors of `K_θ = Jᵀ K_x J` (Eqns 6.14–6.21).

use super::{
    CartesianParams, DampingRef, ElementLaw, ElementOutcome, JointParams, JointReference, Layout,
    TaskAxes, Tick,
};
use crate::control::error::{ControlError, check_len, check_nonneg};
use crate::control::fixed::{
    MAX_FIXED_DOF, Mat6xN, MatN, calc_cholesky_factor, calc_pinv_padded, calc_sym_eigen,
    pad_task_jacobian,
};
use crate::control::saturation::TorqueClamp;
use nalgebra::{DMatrix, DVector, Dyn, Matrix, Matrix6, Storage, U6};

/// The zero threshold for singular values in the pseudo-inverse.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum PinvThreshold {
    /// MATLAB's default `max(m, n)·eps(σ_max)`.
    #[default]
    MatlabDefault,
    /// Singular values at or below this count as zero.
    Absolute(f64),
}

impl PinvThreshold {
    fn tol(&self) -> Option<f64> {
        match self {
            PinvThreshold::MatlabDefault => None,
            PinvThreshold::Absolute(t) => Some(*t),
        }
    }
}

fn check_chain(what: &str, n: usize, task: &TaskAxes) -> Result<(), ControlError> {
    if n > MAX_FIXED_DOF {
        return Err(ControlError::TooManyDofs {
            what: what.to_string(),
            max: MAX_FIXED_DOF,
            got: n,
        });
    }
    if n == 0 || task.num_axes() == 0 {
        return Err(ControlError::SizeMismatch {
            what: format!("{what} chain or task"),
            expected: 1,
            got: 0,
        });
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Traditional projection

/// A joint impedance projected into the nullspace of the task Jacobian (Eqn 6.5):
/// `τ = N (K_q(q₀ − q) − B_q q̇)` with `N = I − Jᵀ J#ᵀ` (6.3) and the weighted generalised inverse
/// `J# = W Jᵀ (J W Jᵀ)⁻¹` (6.2). J# is computed as `L (J L)⁺` with `W = L Lᵀ` (equal to 6.2 at full
/// rank, bounded at singularities), the pseudo-inverse by SVD with the given threshold.
/// Chains up to [`MAX_FIXED_DOF`] joints, no allocation.
#[derive(Clone, Debug, PartialEq)]
pub struct NullspaceProjection {
    num_dof: usize,
    task: TaskAxes,
    threshold: PinvThreshold,
    damping: DampingRef,
    /// Cholesky factor of W, padded.
    weight_factor: MatN,
    limit: Option<TorqueClamp>,
}

impl NullspaceProjection {
    /// `weighting = None` is W = I (J# = J⁺). W must be symmetric positive definite, n×n.
    pub fn new(
        num_dof: usize,
        task: TaskAxes,
        weighting: Option<&DMatrix<f64>>,
        threshold: PinvThreshold,
        damping: DampingRef,
        limit: Option<TorqueClamp>,
    ) -> Result<Self, ControlError> {
        check_chain("nullspace projection", num_dof, &task)?;
        if let PinvThreshold::Absolute(t) = threshold {
            check_nonneg("pseudo-inverse threshold", t)?;
        }
        if let Some(l) = &limit {
            l.validate("nullspace torque limit", num_dof)?;
        }
        let weight_factor = match weighting {
            None => MatN::identity(),
            Some(w) => {
                check_len("weighting rows", num_dof, w.nrows())?;
                check_len("weighting columns", num_dof, w.ncols())?;
                let mut m = MatN::zeros();
                for r in 0..num_dof {
                    for c in 0..num_dof {
                        m[(r, c)] = w[(r, c)];
                    }
                }
                calc_cholesky_factor(&m, num_dof).ok_or_else(|| ControlError::BadValue {
                    what:
                        "weighting matrix (must be symmetric positive definite; smallest diagonal)"
                            .into(),
                    value: w.diagonal().min(),
                })?
            }
        };
        Ok(NullspaceProjection {
            num_dof,
            task,
            threshold,
            damping,
            weight_factor,
            limit,
        })
    }

    pub fn num_dof(&self) -> usize {
        self.num_dof
    }

    /// The projector N (padded N×N, top-left n×n used) and the rank of `J L` kept by the threshold.
    /// `None` if the Jacobian has non-finite entries or the SVD fails.
    pub fn calc_projector<S: Storage<f64, U6, Dyn>>(
        &self,
        j: &Matrix<f64, U6, Dyn, S>,
    ) -> Option<(MatN, usize)> {
        let jp: Mat6xN = pad_task_jacobian(j, &self.task.0);
        let a = jp * self.weight_factor;
        let m = self.task.num_axes();
        let (apinv, rank) = calc_pinv_padded(&a, m, self.num_dof, self.threshold.tol())?;
        let jsharp = self.weight_factor * apinv; // N×6
        let n = MatN::identity() - jp.transpose() * jsharp.transpose();
        Some((n, rank))
    }

    /// Writes the projected torques into `out` (length n). If the projector cannot be computed
    /// the output is zero and `degenerate` is reported.
    pub fn calc_torques<S: Storage<f64, U6, Dyn>>(
        &self,
        p: &JointParams,
        j: &Matrix<f64, U6, Dyn, S>,
        q: &[f64],
        qdot: &[f64],
        out: &mut [f64],
    ) -> ElementOutcome {
        let mut outcome = ElementOutcome::default();
        let n = self.num_dof;
        let mut inner = [0.0; MAX_FIXED_DOF];
        p.calc_torques(self.damping, q, qdot, &mut inner[..n]);
        match self.calc_projector(j) {
            Some((proj, _)) => {
                for (r, o) in out.iter_mut().enumerate().take(n) {
                    *o = (0..n).map(|c| proj[(r, c)] * inner[c]).sum();
                }
            }
            None => {
                out.iter_mut().for_each(|o| *o = 0.0);
                outcome.degenerate = true;
            }
        }
        outcome.clamped = self.limit.as_ref().is_some_and(|l| l.apply(out));
        outcome
    }
}

// ---------------------------------------------------------------------------------------------
// Impedance-based nullspace

/// Filling eigenvalues of `K_θ` that vanish at a singularity (beyond the n − m redundant ones).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingularFill {
    /// Eigenvalues among the m task ones below this count as zero and get `stiffness`.
    pub threshold: f64,
    /// The substituted stiffness k (N·m/rad).
    pub stiffness: f64,
    /// Optional linear ramp: the substituted stiffness grows linearly from 0 at
    /// `λ = threshold` to `stiffness` at `λ = ramp_full` (< threshold), and stays there below it.
    pub ramp_full: Option<f64>,
}

impl SingularFill {
    /// The fraction of `stiffness` substituted for an eigenvalue λ (0 if not substituted).
    pub fn calc_factor(&self, lambda: f64) -> f64 {
        if lambda >= self.threshold {
            return 0.0;
        }
        match self.ramp_full {
            None => 1.0,
            Some(full) if full >= self.threshold => 1.0,
            Some(full) => ((self.threshold - lambda) / (self.threshold - full)).clamp(0.0, 1.0),
        }
    }
}

/// Per-tick parameters of [`ImpedanceNullspace`].
#[derive(Clone, Debug, PartialEq)]
pub struct ImpedanceNullspaceParams {
    /// The task stiffness K_x reflected into joint space (6×6; the task rows/columns are used). Symmetric.
    pub task_stiffness: Matrix6<f64>,
    /// Stiffness k substituted for the n − m redundancy eigenvalues (k₁…k_{n−m}).
    pub null_stiffness: f64,
    /// Damping along the same nullspace directions (N·m·s/rad), `−B_θ,Null q̇`; scaled like the stiffness for filled singular directions.
    pub null_damping: f64,
    /// Substitution of eigenvalues vanishing at singularity; `None` leaves them at zero.
    pub singular: Option<SingularFill>,
    /// Reference joint positions q₀.
    pub reference: DVector<f64>,
}

/// The eigen-structure behind one evaluation, for plots and tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NullspaceDecomposition {
    pub num_dof: usize,
    /// Eigenvalues of K_θ, ascending (first n used).
    pub eigenvalues: [f64; MAX_FIXED_DOF],
    /// Matching unit eigenvectors as columns (top-left n×n used).
    pub eigenvectors: MatN,
    /// Stiffness substituted along each eigenvector (0 where not).
    pub stiffness: [f64; MAX_FIXED_DOF],
    /// Damping along each eigenvector.
    pub damping: [f64; MAX_FIXED_DOF],
}

impl NullspaceDecomposition {
    /// K_θ,Null = Σ vᵢ kᵢ vᵢᵀ (Eqn 6.20, first sum), padded.
    pub fn calc_null_stiffness(&self) -> MatN {
        let mut k = MatN::zeros();
        for i in 0..self.num_dof {
            if self.stiffness[i] != 0.0 {
                let v = self.eigenvectors.column(i);
                k += v * v.transpose() * self.stiffness[i];
            }
        }
        k
    }
}

/// Joint stiffness that fills only the nullspace of the reflected task stiffness (Eqn 6.21):
/// `τ = K_θ,Null (q₀ − q) − B_θ,Null q̇`, from the eigen-decomposition of `K_θ = Jᵀ K_x J`
/// (Eqns 6.14–6.20). The n − m smallest eigenvalues are the redundancy ones and get the
/// null stiffness; the other m get the [`SingularFill`] when they fall below its threshold.
/// Chains up to [`MAX_FIXED_DOF`] joints, no allocation.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpedanceNullspace {
    num_dof: usize,
    task: TaskAxes,
    limit: Option<TorqueClamp>,
}

impl ImpedanceNullspace {
    pub fn new(
        num_dof: usize,
        task: TaskAxes,
        limit: Option<TorqueClamp>,
    ) -> Result<Self, ControlError> {
        check_chain("impedance nullspace", num_dof, &task)?;
        if task.num_axes() > num_dof {
            return Err(ControlError::SizeMismatch {
                what: "task axes (more than the chain's joints)".into(),
                expected: num_dof,
                got: task.num_axes(),
            });
        }
        if let Some(l) = &limit {
            l.validate("nullspace torque limit", num_dof)?;
        }
        Ok(ImpedanceNullspace {
            num_dof,
            task,
            limit,
        })
    }

    pub fn num_dof(&self) -> usize {
        self.num_dof
    }

    /// Checks the parameters against this element.
    pub fn validate_params(&self, p: &ImpedanceNullspaceParams) -> Result<(), ControlError> {
        check_len("nullspace reference", self.num_dof, p.reference.len())?;
        check_nonneg("null stiffness", p.null_stiffness)?;
        check_nonneg("null damping", p.null_damping)?;
        if let Some(s) = &p.singular {
            check_nonneg("singular threshold", s.threshold)?;
            check_nonneg("singular stiffness", s.stiffness)?;
            if let Some(f) = s.ramp_full {
                check_nonneg("ramp end", f)?;
            }
        }
        if !p.task_stiffness.iter().all(|x| x.is_finite())
            || (p.task_stiffness - p.task_stiffness.transpose()).amax()
                > 1e-9 * (1.0 + p.task_stiffness.amax())
        {
            return Err(ControlError::BadValue {
                what: "nullspace task stiffness (must be finite and symmetric)".into(),
                value: f64::NAN,
            });
        }
        Ok(())
    }

    /// Reflected stiffness `K_θ = Jᵀ K_x J` over the task axes (padded N×N).
    pub fn calc_reflected_stiffness<S: Storage<f64, U6, Dyn>>(
        &self,
        p: &ImpedanceNullspaceParams,
        j: &Matrix<f64, U6, Dyn, S>,
    ) -> MatN {
        let mut jm = Mat6xN::zeros();
        let mut kx = Matrix6::zeros();
        for r in 0..6 {
            if self.task.0[r] {
                for c in 0..self.num_dof {
                    jm[(r, c)] = j[(r, c)];
                }
                for c in 0..6 {
                    if self.task.0[c] {
                        kx[(r, c)] = p.task_stiffness[(r, c)];
                    }
                }
            }
        }
        jm.transpose() * kx * jm
    }

    /// Eigen-decomposition of K_θ and the stiffness/damping substituted along each eigenvector.
    pub fn calc_decomposition<S: Storage<f64, U6, Dyn>>(
        &self,
        p: &ImpedanceNullspaceParams,
        j: &Matrix<f64, U6, Dyn, S>,
    ) -> Option<NullspaceDecomposition> {
        let n = self.num_dof;
        let kt = self.calc_reflected_stiffness(p, j);
        let (vals, vecs) = calc_sym_eigen(&kt, n)?;
        let redundant = n - self.task.num_axes();
        let mut stiffness = [0.0; MAX_FIXED_DOF];
        let mut damping = [0.0; MAX_FIXED_DOF];
        for i in 0..n {
            if i < redundant {
                stiffness[i] = p.null_stiffness;
                damping[i] = p.null_damping;
            } else if let Some(fill) = &p.singular {
                let f = fill.calc_factor(vals[i]);
                stiffness[i] = f * fill.stiffness;
                damping[i] = f * p.null_damping;
            }
        }
        Some(NullspaceDecomposition {
            num_dof: n,
            eigenvalues: vals,
            eigenvectors: vecs,
            stiffness,
            damping,
        })
    }

    /// Writes the nullspace torques into `out` (length n). If the decomposition fails the
    /// output is zero and `degenerate` is reported.
    pub fn calc_torques<S: Storage<f64, U6, Dyn>>(
        &self,
        p: &ImpedanceNullspaceParams,
        j: &Matrix<f64, U6, Dyn, S>,
        q: &[f64],
        qdot: &[f64],
        out: &mut [f64],
    ) -> ElementOutcome {
        let mut outcome = ElementOutcome::default();
        let n = self.num_dof;
        out.iter_mut().for_each(|o| *o = 0.0);
        match self.calc_decomposition(p, j) {
            Some(d) => {
                for i in 0..n {
                    let (k, b) = (d.stiffness[i], d.damping[i]);
                    if k == 0.0 && b == 0.0 {
                        continue;
                    }
                    let v = d.eigenvectors.column(i);
                    // vᵢ (k vᵢᵀ(q₀ − q) − b vᵢᵀ q̇)
                    let mut s = 0.0;
                    for c in 0..n {
                        s += v[c] * (k * (p.reference[c] - q[c]) - b * qdot[c]);
                    }
                    for (r, o) in out.iter_mut().enumerate().take(n) {
                        *o += v[r] * s;
                    }
                }
            }
            None => outcome.degenerate = true,
        }
        outcome.clamped = self.limit.as_ref().is_some_and(|l| l.apply(out));
        outcome
    }
}

// ---------------------------------------------------------------------------------------------
// Both nullspace kinds as elements

/// Runs a nullspace law on the chain of `frame` with that frame's task Jacobian, and adds its
/// torques into the chain (the one tick body both nullspace kinds share).
fn apply_nullspace(
    frame: usize,
    n: usize,
    tick: &mut Tick<'_>,
    law: impl FnOnce(&DMatrix<f64>, &[f64], &[f64], &mut [f64]) -> ElementOutcome,
) -> ElementOutcome {
    let chain = tick.input.frame_chain(frame);
    tick.add_chain_torques(chain, n, |input, out| {
        law(
            &input.frames[frame].jacobian,
            input.chain_q[chain].as_slice(),
            input.chain_qdot[chain].as_slice(),
            out,
        )
    })
}

impl ElementLaw for NullspaceProjection {
    const NAME: &'static str = "nullspace-projection";
    type At = usize;
    type Params = JointParams;
    const FORCE_FEEDBACK: bool = false;

    fn validate(&self, frame: usize, layout: &Layout<'_>) -> Result<(), ControlError> {
        check_len(
            "nullspace projection joints",
            layout.frame_dofs(frame)?,
            self.num_dof(),
        )
    }

    fn check_params(&self, _: usize, _: &Layout<'_>, p: &JointParams) -> Result<(), ControlError> {
        p.validate(self.num_dof())
    }

    fn check_sizes(&self, _: usize, _: &Layout<'_>, p: &JointParams) -> Result<(), ControlError> {
        p.check_sizes(self.num_dof())
    }

    fn apply(&self, frame: usize, p: &JointParams, tick: &mut Tick<'_>) -> ElementOutcome {
        apply_nullspace(frame, self.num_dof(), tick, |j, q, qdot, out| {
            self.calc_torques(p, &j.fixed_rows::<6>(0), q, qdot, out)
        })
    }

    fn pose_impedance(_: &JointParams) -> Option<&CartesianParams> {
        None
    }

    fn pose_impedance_mut(_: &mut JointParams) -> Option<&mut CartesianParams> {
        None
    }

    fn joint_reference_mut(p: &mut JointParams) -> Option<JointReference<'_>> {
        Some(p.joint_reference())
    }

    fn task_stiffness(_: &JointParams) -> Option<&Matrix6<f64>> {
        None
    }

    fn reflected_task_stiffness_mut(_: &mut JointParams) -> Option<&mut Matrix6<f64>> {
        None
    }

    fn force_tracking_mut(_: &mut JointParams) -> Option<&mut super::ForceTrackingParams> {
        None
    }
}

impl ElementLaw for ImpedanceNullspace {
    const NAME: &'static str = "impedance-nullspace";
    type At = usize;
    type Params = ImpedanceNullspaceParams;
    const FORCE_FEEDBACK: bool = false;

    fn validate(&self, frame: usize, layout: &Layout<'_>) -> Result<(), ControlError> {
        check_len(
            "impedance nullspace joints",
            layout.frame_dofs(frame)?,
            self.num_dof(),
        )
    }

    fn check_params(
        &self,
        _: usize,
        _: &Layout<'_>,
        p: &ImpedanceNullspaceParams,
    ) -> Result<(), ControlError> {
        self.validate_params(p)
    }

    fn check_sizes(
        &self,
        _: usize,
        _: &Layout<'_>,
        p: &ImpedanceNullspaceParams,
    ) -> Result<(), ControlError> {
        check_len("nullspace reference", self.num_dof(), p.reference.len())
    }

    fn apply(
        &self,
        frame: usize,
        p: &ImpedanceNullspaceParams,
        tick: &mut Tick<'_>,
    ) -> ElementOutcome {
        apply_nullspace(frame, self.num_dof(), tick, |j, q, qdot, out| {
            self.calc_torques(p, &j.fixed_rows::<6>(0), q, qdot, out)
        })
    }

    fn pose_impedance(_: &ImpedanceNullspaceParams) -> Option<&CartesianParams> {
        None
    }

    fn pose_impedance_mut(_: &mut ImpedanceNullspaceParams) -> Option<&mut CartesianParams> {
        None
    }

    fn joint_reference_mut(p: &mut ImpedanceNullspaceParams) -> Option<JointReference<'_>> {
        Some(JointReference {
            position: &mut p.reference,
            velocity: None,
        })
    }

    fn task_stiffness(_: &ImpedanceNullspaceParams) -> Option<&Matrix6<f64>> {
        None
    }

    fn reflected_task_stiffness_mut(p: &mut ImpedanceNullspaceParams) -> Option<&mut Matrix6<f64>> {
        Some(&mut p.task_stiffness)
    }

    fn force_tracking_mut(_: &mut ImpedanceNullspaceParams) -> Option<&mut super::ForceTrackingParams> {
        None
    }
}

// The gains a phase change blends are the null stiffness and damping (1×1).
impl_gains!(scalar ImpedanceNullspaceParams: null_stiffness, null_damping);

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix6xX;

    /// Planar arm with unit links, rows x, y and rz of the LWA Jacobian.
    fn planar_jacobian(q: &[f64]) -> Matrix6xX<f64> {
        let n = q.len();
        let mut j = Matrix6xX::zeros(n);
        let mut angles = vec![0.0; n];
        let mut a = 0.0;
        for i in 0..n {
            a += q[i];
            angles[i] = a;
        }
        for c in 0..n {
            for a in &angles[c..] {
                j[(0, c)] -= a.sin();
                j[(1, c)] += a.cos();
            }
            j[(5, c)] = 1.0;
        }
        j
    }

    #[test]
    fn issue_3_projected_torques_produce_no_endpoint_force() {
        let q = [0.3, 0.8, -0.4];
        let j = planar_jacobian(&q);
        let task = TaskAxes::parse("x,y").unwrap();
        let w = DMatrix::from_diagonal(&DVector::from_column_slice(&[1.0, 2.0, 0.5]));
        for weighting in [None, Some(&w)] {
            let el = NullspaceProjection::new(
                3,
                task,
                weighting,
                PinvThreshold::MatlabDefault,
                DampingRef::Ground,
                None,
            )
            .unwrap();
            let p = JointParams::diagonal(&[1.0, 2.0, 3.0], &[0.1, 0.1, 0.1], &[0.5, 0.5, 0.5]);
            let mut out = [0.0; 3];
            let o = el.calc_torques(&p, &j, &q, &[0.1, 0.2, 0.3], &mut out);
            assert!(!o.degenerate);
            assert!(out.iter().any(|t| t.abs() > 1e-3));
            // f = J#ᵀ τ must vanish: equivalently τ lies in the range of N, and N Jᵀ = 0.
            let (proj, rank) = el.calc_projector(&j).unwrap();
            assert_eq!(rank, 2);
            for r in 0..3 {
                for axis in 0..2 {
                    let njt: f64 = (0..3).map(|c| proj[(r, c)] * j[(axis, c)]).sum();
                    assert!(njt.abs() < 1e-12, "N Jᵀ != 0");
                }
            }
            // J# = W Jᵀ (J W Jᵀ)⁻¹ explicitly; f = J#ᵀ τ.
            let jd = DMatrix::from_fn(2, 3, |r, c| j[(r, c)]);
            let wd = weighting
                .cloned()
                .unwrap_or_else(|| DMatrix::identity(3, 3));
            let jsharp = &wd * jd.transpose() * (&jd * &wd * jd.transpose()).try_inverse().unwrap();
            let f = jsharp.transpose() * DVector::from_column_slice(&out);
            assert!(f.norm() < 1e-12, "endpoint force {f}");
        }
    }

    #[test]
    fn issue_3_thesis_identity_k1_w_identity_kq_identity() {
        // Ch. 6.2: with k = 1, W = I, K_q = I, K_θ,Null equals N K_q away from singularity.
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
        let imp = ImpedanceNullspace::new(3, task, None).unwrap();
        let p = ImpedanceNullspaceParams {
            task_stiffness: Matrix6::from_diagonal(&nalgebra::Vector6::new(
                10.0, 10.0, 0.0, 0.0, 0.0, 0.0,
            )),
            null_stiffness: 1.0,
            null_damping: 0.0,
            singular: None,
            reference: DVector::zeros(3),
        };
        for theta in [10.0f64, 5.0, 1.0] {
            let t = theta.to_radians();
            let q = [std::f64::consts::FRAC_PI_2 - t, t, -2.0 * t];
            let j = planar_jacobian(&q);
            let (nproj, _) = trad.calc_projector(&j).unwrap();
            let knull = imp
                .calc_decomposition(&p, &j)
                .unwrap()
                .calc_null_stiffness();
            for r in 0..3 {
                for c in 0..3 {
                    assert!(
                        (nproj[(r, c)] - knull[(r, c)]).abs() < 1e-9,
                        "θ={theta}: {nproj} vs {knull}"
                    );
                }
            }
        }
    }

    #[test]
    fn issue_3_singular_fill_and_ramp() {
        let f = SingularFill {
            threshold: 3e-4,
            stiffness: 2.0,
            ramp_full: Some(1e-4),
        };
        assert_eq!(f.calc_factor(4e-4), 0.0);
        assert!((f.calc_factor(2e-4) - 0.5).abs() < 1e-12);
        assert_eq!(f.calc_factor(0.0), 1.0);
        let step = SingularFill {
            ramp_full: None,
            ..f
        };
        assert_eq!(step.calc_factor(2.9e-4), 1.0);
    }

    #[test]
    fn issue_3_impedance_nullspace_at_singularity_fills_both_directions() {
        let task = TaskAxes::parse("x,y").unwrap();
        let imp = ImpedanceNullspace::new(3, task, None).unwrap();
        let q = [std::f64::consts::FRAC_PI_2, 0.0, 0.0];
        let j = planar_jacobian(&q);
        let mut p = ImpedanceNullspaceParams {
            task_stiffness: Matrix6::from_diagonal(&nalgebra::Vector6::new(
                10.0, 10.0, 0.0, 0.0, 0.0, 0.0,
            )),
            null_stiffness: 1.0,
            null_damping: 0.0,
            singular: None,
            reference: DVector::from_column_slice(&[
                80f64.to_radians(),
                10f64.to_radians(),
                -20f64.to_radians(),
            ]),
        };
        let d = imp.calc_decomposition(&p, &j).unwrap();
        assert!(
            d.eigenvalues[1].abs() < 1e-12,
            "second eigenvalue vanishes at singularity"
        );
        assert_eq!(d.stiffness[1], 0.0);
        p.singular = Some(SingularFill {
            threshold: 1e-13,
            stiffness: 1.0,
            ramp_full: None,
        });
        let d = imp.calc_decomposition(&p, &j).unwrap();
        assert_eq!(d.stiffness[1], 1.0);
        // Then K_θ,Null is the projector onto the 2-D nullspace of J, same as N with the default threshold.
        let trad = NullspaceProjection::new(
            3,
            task,
            None,
            PinvThreshold::MatlabDefault,
            DampingRef::Ground,
            None,
        )
        .unwrap();
        let (nproj, rank) = trad.calc_projector(&j).unwrap();
        assert_eq!(rank, 1);
        let k = d.calc_null_stiffness();
        for r in 0..3 {
            for c in 0..3 {
                assert!((nproj[(r, c)] - k[(r, c)]).abs() < 1e-9, "{nproj} vs {k}");
            }
        }
    }

    #[test]
    fn issue_3_rejects_bad_configuration() {
        let task = TaskAxes::parse("x,y").unwrap();
        assert!(
            NullspaceProjection::new(
                MAX_FIXED_DOF + 1,
                task,
                None,
                PinvThreshold::MatlabDefault,
                DampingRef::Ground,
                None
            )
            .is_err()
        );
        let bad_w = DMatrix::from_diagonal(&DVector::from_column_slice(&[1.0, -1.0, 1.0]));
        assert!(
            NullspaceProjection::new(
                3,
                task,
                Some(&bad_w),
                PinvThreshold::MatlabDefault,
                DampingRef::Ground,
                None
            )
            .is_err()
        );
        assert!(
            NullspaceProjection::new(
                3,
                task,
                None,
                PinvThreshold::Absolute(-1.0),
                DampingRef::Ground,
                None
            )
            .is_err()
        );
        assert!(ImpedanceNullspace::new(1, task, None).is_err());
    }
}
