//! Dense linear algebra the controllers need: Moore–Penrose pseudo-inverse with a MATLAB-style
//! zero threshold, condition number, and task-space inverses `(J A⁻¹ Jᵀ)⁻¹` such as the endpoint
//! mass matrix.
//!
//! Allocation: nalgebra's SVD of a dynamically sized matrix allocates, so matrices with at most
//! 6 rows and [`MAX_FIXED_DOFS`] columns (or the transpose) are copied into fixed-size
//! stack matrices and decomposed there: Jacobians of chains up to 8 joints (Baxter's arms have 7)
//! cost no heap allocation. Larger matrices fall back to a heap SVD. Task-space inverses
//! factor the n×n joint matrix with a Cholesky decomposition that reuses the workspace's buffer
//! (`std::mem::take` + `unpack_dirty`) and invert the m×m (m ≤ 6) result with a fixed-size
//! symmetric eigendecomposition, so they allocate nothing either (except after a failed
//! factorisation, when the buffer is rebuilt on the next call).

use nalgebra::{DMatrix, SMatrix, SymmetricEigen};

type Matrix6 = nalgebra::Matrix6<f64>;
type Vector6 = nalgebra::Vector6<f64>;

/// Widest matrix (with ≤ 6 rows) whose SVD is computed without heap allocation.
pub const MAX_FIXED_DOFS: usize = 8;

/// Reciprocal condition number below which a task-space matrix counts as singular.
pub const SINGULAR_RCOND: f64 = 1e-12;

/// MATLAB's `eps(x)`: the distance from `|x|` to the next larger double.
pub fn eps_of(x: f64) -> f64 {
    let x = x.abs();
    if !x.is_finite() {
        return f64::NAN;
    }
    if x < f64::MIN_POSITIVE {
        return f64::from_bits(1); // 2^-1074, as MATLAB's eps(0)
    }
    let exp = ((x.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    2f64.powi(exp - 52)
}

/// MATLAB's default `pinv` tolerance `max(m, n) * eps(σ_max)`.
pub fn matlab_pinv_tolerance(rows: usize, cols: usize, sigma_max: f64) -> f64 {
    rows.max(cols) as f64 * eps_of(sigma_max)
}

/// What [`calc_pinv`] found: rank and the singular values at the extremes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PinvInfo {
    /// Number of singular values above the tolerance.
    pub rank: usize,
    pub sigma_max: f64,
    /// Smallest of the `min(m, n)` singular values.
    pub sigma_min: f64,
    /// The tolerance used.
    pub tolerance: f64,
}

type Wide = SMatrix<f64, MAX_FIXED_DOFS, 6>;

/// The SVD `B = p diag(s) qᵀ` of the padded matrix B (Aᵀ for a wide A, A for a tall one),
/// singular values sorted largest first.
struct SmallSvd {
    p: Wide,
    q: Matrix6,
    s: Vector6,
    /// Whether `A` is wide (≤ 6 rows): then `p` spans the columns of A and `q` its rows.
    wide: bool,
}

fn small_svd(a: &DMatrix<f64>) -> Option<SmallSvd> {
    let (m, n) = a.shape();
    let wide = m <= 6 && n <= MAX_FIXED_DOFS;
    let tall = n <= 6 && m <= MAX_FIXED_DOFS;
    if !(wide || tall) || m == 0 || n == 0 {
        return None;
    }
    // B is MAX×6: Aᵀ padded for a wide A, A padded for a tall one.
    let mut b = Wide::zeros();
    for r in 0..m {
        for c in 0..n {
            if wide {
                b[(c, r)] = a[(r, c)];
            } else {
                b[(r, c)] = a[(r, c)];
            }
        }
    }
    let svd = nalgebra::SVD::try_new(b, true, true, f64::EPSILON * 5.0, 0)?;
    let (u, vt) = (svd.u?, svd.v_t?);
    // B = U Σ Vᵀ. Wide: A = V Σ Uᵀ, pinv(A) = U Σ⁺ Vᵀ. Tall: pinv(A) = V Σ⁺ Uᵀ.
    Some(SmallSvd {
        p: u,
        q: vt.transpose(),
        s: svd.singular_values,
        wide,
    })
}

/// Singular values of `a`, largest first, into `out` (`min(m, n)` of them); returns how many.
/// Allocation-free for matrices within 6 × [`MAX_FIXED_DOFS`] either way round.
pub fn calc_singular_values(a: &DMatrix<f64>, out: &mut [f64]) -> usize {
    let k = a.nrows().min(a.ncols());
    if let Some(svd) = small_svd(a) {
        for (o, s) in out.iter_mut().zip(svd.s.iter()).take(k) {
            *o = *s;
        }
    } else {
        let s = a.clone().singular_values();
        let mut v: Vec<f64> = s.iter().copied().collect();
        v.sort_by(|x, y| y.total_cmp(x));
        for (o, s) in out.iter_mut().zip(v) {
            *o = s;
        }
    }
    k.min(out.len())
}

/// The 2-norm condition number σ_max / σ_min over the `min(m, n)` singular values
/// (infinite when σ_min is zero).
pub fn calc_condition_number(a: &DMatrix<f64>) -> f64 {
    let mut s = [0.0; 6];
    let k = a.nrows().min(a.ncols());
    if k == 0 {
        return f64::NAN;
    }
    if k <= 6 && small_svd(a).is_some() {
        calc_singular_values(a, &mut s);
        let (hi, lo) = (s[0], s[k - 1]);
        return if lo > 0.0 { hi / lo } else { f64::INFINITY };
    }
    let sv = a.clone().singular_values();
    let hi = sv.max();
    let lo = sv.min();
    if lo > 0.0 { hi / lo } else { f64::INFINITY }
}

/// The Moore–Penrose pseudo-inverse of `a` (m×n) into `out` (n×m, resized only if its shape is
/// wrong). Singular values at or below `tolerance` count as zero; `None` uses MATLAB's default
/// [`matlab_pinv_tolerance`].
pub fn calc_pinv(a: &DMatrix<f64>, tolerance: Option<f64>, out: &mut DMatrix<f64>) -> PinvInfo {
    let (m, n) = a.shape();
    if out.shape() != (n, m) {
        *out = DMatrix::zeros(n, m);
    }
    out.fill(0.0);
    let k = m.min(n);
    if k == 0 {
        return PinvInfo {
            rank: 0,
            sigma_max: 0.0,
            sigma_min: 0.0,
            tolerance: tolerance.unwrap_or(0.0),
        };
    }
    if let Some(svd) = small_svd(a) {
        let smax = svd.s[0];
        let tol = tolerance.unwrap_or_else(|| matlab_pinv_tolerance(m, n, smax));
        let mut rank = 0;
        for kk in 0..6 {
            let s = svd.s[kk];
            if s <= tol || kk >= k {
                continue;
            }
            rank += 1;
            let inv = 1.0 / s;
            for i in 0..n {
                for j in 0..m {
                    // Wide: pinv = U Σ⁺ Vᵀ with U = p (n rows), V = q (m rows).
                    // Tall: pinv = V Σ⁺ Uᵀ with V = q (n rows), U = p (m rows).
                    let (pi, qj) = if svd.wide {
                        (svd.p[(i, kk)], svd.q[(j, kk)])
                    } else {
                        (svd.q[(i, kk)], svd.p[(j, kk)])
                    };
                    out[(i, j)] += pi * inv * qj;
                }
            }
        }
        return PinvInfo {
            rank,
            sigma_max: smax,
            sigma_min: svd.s[k - 1],
            tolerance: tol,
        };
    }
    // Heap fallback for large matrices.
    let Some(svd) = nalgebra::SVD::try_new(a.clone(), true, true, f64::EPSILON * 5.0, 0) else {
        return PinvInfo {
            rank: 0,
            sigma_max: f64::NAN,
            sigma_min: f64::NAN,
            tolerance: f64::NAN,
        };
    };
    let (Some(u), Some(vt)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
        unreachable!("SVD computed with u and v")
    };
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    let tol = tolerance.unwrap_or_else(|| matlab_pinv_tolerance(m, n, smax));
    let mut rank = 0;
    for (kk, &s) in svd.singular_values.iter().enumerate() {
        if s <= tol {
            continue;
        }
        rank += 1;
        for i in 0..n {
            for j in 0..m {
                out[(i, j)] += vt[(kk, i)] * u[(j, kk)] / s;
            }
        }
    }
    PinvInfo {
        rank,
        sigma_max: smax,
        sigma_min: smin,
        tolerance: tol,
    }
}

/// Why a task-space inverse does not exist.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SingularError {
    #[error("the {n}×{n} joint-space matrix is not positive definite")]
    JointNotPositiveDefinite { n: usize },
    #[error(
        "the {m}×{m} task-space matrix J A⁻¹ Jᵀ is singular (reciprocal condition number {rcond:.1e})"
    )]
    TaskSingular { m: usize, rcond: f64 },
    #[error("the task has {m} rows; at most 6 are supported")]
    TooManyRows { m: usize },
}

/// Buffers for [`calc_task_inverse`], sized for an n-joint, m-row problem (grown on demand).
#[derive(Clone, Debug, Default)]
pub struct TaskWorkspace {
    chol: DMatrix<f64>,
    x: DMatrix<f64>,
}

impl TaskWorkspace {
    pub fn new(num_joints: usize, num_rows: usize) -> Self {
        TaskWorkspace {
            chol: DMatrix::zeros(num_joints, num_joints),
            x: DMatrix::zeros(num_joints, num_rows),
        }
    }
}

/// `(J A⁻¹ Jᵀ)⁻¹` into `out` (m×m) for a symmetric positive-definite n×n `a` and an m×n `j`
/// (m ≤ 6), plus `added_diagonal` on A's diagonal if given (e.g. reflected inertias, Eqn 4.7).
/// With A = M this is the endpoint mass matrix M_x (Eqn 4.5); with A = K_q the joint stiffness
/// seen at the endpoint (Eqn 4.2). Allocates nothing once `ws` and `out` have the right sizes.
pub fn calc_task_inverse(
    a: &DMatrix<f64>,
    added_diagonal: Option<&[f64]>,
    j: &DMatrix<f64>,
    ws: &mut TaskWorkspace,
    out: &mut DMatrix<f64>,
) -> Result<(), SingularError> {
    let (m, n) = j.shape();
    assert_eq!(a.shape(), (n, n), "A must be n×n for an m×n J");
    if m > 6 {
        return Err(SingularError::TooManyRows { m });
    }
    if ws.chol.shape() != (n, n) {
        ws.chol = DMatrix::zeros(n, n);
    }
    if ws.x.shape() != (n, m) {
        ws.x = DMatrix::zeros(n, m);
    }
    ws.chol.copy_from(a);
    if let Some(d) = added_diagonal {
        for (i, v) in d.iter().enumerate().take(n) {
            ws.chol[(i, i)] += v;
        }
    }
    let Some(chol) = nalgebra::Cholesky::new(std::mem::take(&mut ws.chol)) else {
        return Err(SingularError::JointNotPositiveDefinite { n });
    };
    j.transpose_to(&mut ws.x);
    chol.solve_mut(&mut ws.x);
    ws.chol = chol.unpack_dirty();
    // G = J A⁻¹ Jᵀ, padded to 6×6 with its mean eigenvalue so the extremes are unchanged.
    let mut g = Matrix6::zeros();
    for r in 0..m {
        for c in 0..m {
            let mut s = 0.0;
            for i in 0..n {
                s += j[(r, i)] * ws.x[(i, c)];
            }
            g[(r, c)] = s;
        }
    }
    let trace: f64 = (0..m).map(|i| g[(i, i)]).sum();
    if trace.is_nan() || trace <= 0.0 {
        return Err(SingularError::TaskSingular { m, rcond: 0.0 });
    }
    for i in m..6 {
        g[(i, i)] = trace / m as f64;
    }
    // Symmetrise against rounding before the eigendecomposition.
    let g = (g + g.transpose()) * 0.5;
    let eig = SymmetricEigen::new(g);
    let lmax = eig.eigenvalues.max();
    let lmin = eig.eigenvalues.min();
    let rcond = lmin / lmax;
    if rcond.is_nan() || rcond <= SINGULAR_RCOND {
        return Err(SingularError::TaskSingular {
            m,
            rcond: rcond.max(0.0),
        });
    }
    if out.shape() != (m, m) {
        *out = DMatrix::zeros(m, m);
    }
    let v = &eig.eigenvectors;
    for r in 0..m {
        for c in 0..m {
            let mut s = 0.0;
            for k in 0..6 {
                s += v[(r, k)] * v[(c, k)] / eig.eigenvalues[k];
            }
            out[(r, c)] = s;
        }
    }
    Ok(())
}

/// The endpoint mass matrix `M_x = (J M⁻¹ Jᵀ)⁻¹` (Eqn 4.5), or with reflected inertias
/// `I_r` added to M's diagonal, `M_x,total = (J (M + I_r)⁻¹ Jᵀ)⁻¹` (Eqn 4.7).
pub fn calc_endpoint_mass_matrix(
    mass_matrix: &DMatrix<f64>,
    reflected_inertia: Option<&[f64]>,
    jacobian: &DMatrix<f64>,
    ws: &mut TaskWorkspace,
    out: &mut DMatrix<f64>,
) -> Result<(), SingularError> {
    calc_task_inverse(mass_matrix, reflected_inertia, jacobian, ws, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference_pinv(a: &DMatrix<f64>) -> DMatrix<f64> {
        a.clone().pseudo_inverse(1e-12).unwrap()
    }

    #[test]
    fn issue_3_eps_matches_matlab() {
        assert_eq!(eps_of(1.0), f64::EPSILON);
        assert_eq!(eps_of(2.0), 2.0 * f64::EPSILON);
        assert_eq!(eps_of(1.5), f64::EPSILON);
        assert_eq!(eps_of(0.5), f64::EPSILON / 2.0);
    }

    #[test]
    fn issue_3_pinv_matches_nalgebra_wide_tall_and_large() {
        let shapes = [
            (6, 7),
            (3, 4),
            (7, 6),
            (2, 5),
            (6, 6),
            (6, 12),
            (12, 6),
            (1, 1),
        ];
        let mut seed = 1u64;
        for (m, n) in shapes {
            let a = DMatrix::from_fn(m, n, |_, _| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            });
            let mut p = DMatrix::zeros(0, 0);
            let info = calc_pinv(&a, None, &mut p);
            let r = reference_pinv(&a);
            assert_eq!(p.shape(), (n, m));
            assert!((&p - &r).amax() < 1e-10, "{m}x{n}: {}", (&p - &r).amax());
            assert_eq!(info.rank, m.min(n));
            // Penrose identity A A⁺ A = A.
            assert!((&a * &p * &a - &a).amax() < 1e-10);
            let c = calc_condition_number(&a);
            let sv = a.clone().singular_values();
            assert!((c - sv.max() / sv.min()).abs() < 1e-8 * c, "{m}x{n}");
        }
    }

    #[test]
    fn issue_3_pinv_threshold_drops_small_singular_values() {
        // diag(1, 1e-20) padded: default tolerance drops the second value.
        let mut a = DMatrix::zeros(2, 3);
        a[(0, 0)] = 1.0;
        a[(1, 1)] = 1e-20;
        let mut p = DMatrix::zeros(3, 2);
        let info = calc_pinv(&a, None, &mut p);
        assert_eq!(info.rank, 1);
        assert_eq!(p[(1, 1)], 0.0);
        assert!((info.tolerance - 3.0 * f64::EPSILON).abs() < 1e-30);
        // A raised-but-small explicit threshold keeps it.
        let info = calc_pinv(&a, Some(1e-25), &mut p);
        assert_eq!(info.rank, 2);
        assert!((p[(1, 1)] - 1e20).abs() < 1e6);
        assert!(calc_condition_number(&a) > 1e19);
    }

    #[test]
    fn issue_3_task_inverse_is_endpoint_mass_and_detects_singular() {
        let m = DMatrix::from_row_slice(3, 3, &[3.0, 1.0, 0.5, 1.0, 2.0, 0.2, 0.5, 0.2, 1.0]);
        let j = DMatrix::from_row_slice(2, 3, &[1.0, 0.5, 0.0, 0.0, 1.0, 1.0]);
        let mut ws = TaskWorkspace::new(3, 2);
        let mut out = DMatrix::zeros(2, 2);
        calc_task_inverse(&m, None, &j, &mut ws, &mut out).unwrap();
        let expect = (&j * m.clone().try_inverse().unwrap() * j.transpose())
            .try_inverse()
            .unwrap();
        assert!((&out - &expect).amax() < 1e-12);
        // With a reflected inertia on the diagonal.
        calc_endpoint_mass_matrix(&m, Some(&[0.6, 0.6, 0.044]), &j, &mut ws, &mut out).unwrap();
        let mi = &m + DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![0.6, 0.6, 0.044]));
        let expect = (&j * mi.try_inverse().unwrap() * j.transpose())
            .try_inverse()
            .unwrap();
        assert!((&out - &expect).amax() < 1e-12);
        // A zero row in J makes the task matrix singular.
        let j0 = DMatrix::from_row_slice(2, 3, &[1.0, 0.5, 0.0, 0.0, 0.0, 0.0]);
        assert!(matches!(
            calc_task_inverse(&m, None, &j0, &mut ws, &mut out),
            Err(SingularError::TaskSingular { .. })
        ));
        // A non-positive-definite A is reported, and the workspace recovers.
        let bad = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        assert!(matches!(
            calc_task_inverse(&bad, None, &j, &mut ws, &mut out),
            Err(SingularError::JointNotPositiveDefinite { n: 3 })
        ));
        calc_task_inverse(&m, None, &j, &mut ws, &mut out).unwrap();
    }
}
