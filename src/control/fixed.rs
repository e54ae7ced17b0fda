//! Fixed-size (stack) linear algebra for chains of up to [`MAX_FIXED_DOF`] joints: padding into 6×N / N×N matrices so SVD, eigen and Cholesky decompositions run without heap allocation (MATLAB's pinv threshold comes from `model::linalg`).

use crate::model::linalg::matlab_pinv_tolerance;
use nalgebra::{Const, Dyn, Matrix, SMatrix, SVD, Storage, SymmetricEigen, U6};

/// Largest chain the nullspace and inertia-shaping elements handle (the model's fixed-size limit; Baxter's arms have 7 joints).
pub const MAX_FIXED_DOF: usize = crate::model::linalg::MAX_FIXED_DOFS;

/// A 6×N matrix: a Jacobian padded with zero columns.
pub type Mat6xN = SMatrix<f64, 6, MAX_FIXED_DOF>;
/// An N×N matrix: a joint-space matrix padded to the fixed size.
pub type MatN = SMatrix<f64, MAX_FIXED_DOF, MAX_FIXED_DOF>;
/// An N×6 matrix: a padded generalised inverse.
pub type MatNx6 = SMatrix<f64, MAX_FIXED_DOF, 6>;

/// Copies the task rows of a 6×n Jacobian into the first rows of a padded 6×N matrix.
/// Rows of axes not in the task, and columns beyond `n`, are zero.
pub fn pad_task_jacobian<S: Storage<f64, U6, Dyn>>(
    j: &Matrix<f64, U6, Dyn, S>,
    axes: &[bool; 6],
) -> Mat6xN {
    let mut out = Mat6xN::zeros();
    let mut r = 0;
    for (axis, used) in axes.iter().enumerate() {
        if *used {
            for c in 0..j.ncols().min(MAX_FIXED_DOF) {
                out[(r, c)] = j[(axis, c)];
            }
            r += 1;
        }
    }
    out
}

/// A thin SVD of a padded 6×N matrix, computed on the stack. Returns `None` if the input has
/// non-finite entries or the iteration does not converge.
pub fn calc_svd_padded(a: &Mat6xN) -> Option<SVD<f64, U6, Const<MAX_FIXED_DOF>>> {
    if !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    SVD::try_new_unordered(*a, true, true, f64::EPSILON, 10_000)
}

/// Moore–Penrose pseudo-inverse of a padded 6×N matrix: singular values `<= tol` count as zero.
/// `tol = None` uses MATLAB's default `max(m, n)·eps(σ_max)` with the matrix's real size `m × n`.
/// Returns the N×6 inverse and the rank kept.
pub fn calc_pinv_padded(
    a: &Mat6xN,
    m: usize,
    n: usize,
    tol: Option<f64>,
) -> Option<(MatNx6, usize)> {
    let svd = calc_svd_padded(a)?;
    let smax = svd.singular_values.iter().cloned().fold(0.0, f64::max);
    let tol = tol.unwrap_or_else(|| matlab_pinv_tolerance(m, n, smax));
    let u = svd.u.as_ref()?;
    let v_t = svd.v_t.as_ref()?;
    let mut pinv = MatNx6::zeros();
    let mut rank = 0;
    for (i, s) in svd.singular_values.iter().enumerate() {
        if *s > tol {
            rank += 1;
            // pinv += v_i (1/s) u_iᵀ
            let vi = v_t.row(i).transpose();
            let ui = u.column(i);
            pinv += (vi / *s) * ui.transpose();
        }
    }
    Some((pinv, rank))
}

/// Eigen-decomposition of a symmetric n×n matrix (n ≤ N) stored in the top-left of `a`,
/// on the stack. The padding block is set to −1 on its diagonal and its eigenpairs are
/// dropped. Returns eigenvalues in ascending order (first `n` entries used) and the matching
/// eigenvectors as columns (top `n` rows used).
pub fn calc_sym_eigen(a: &MatN, n: usize) -> Option<([f64; MAX_FIXED_DOF], MatN)> {
    if n > MAX_FIXED_DOF || !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    let mut m = MatN::zeros();
    for r in 0..n {
        for c in 0..n {
            m[(r, c)] = 0.5 * (a[(r, c)] + a[(c, r)]);
        }
    }
    for k in n..MAX_FIXED_DOF {
        m[(k, k)] = -1.0;
    }
    let eig = SymmetricEigen::try_new(m, f64::EPSILON, 10_000)?;
    // Keep eigenpairs whose vectors live in the real block.
    let mut idx = [0usize; MAX_FIXED_DOF];
    let mut count = 0;
    for i in 0..MAX_FIXED_DOF {
        let v = eig.eigenvectors.column(i);
        let pad: f64 = (n..MAX_FIXED_DOF).map(|r| v[r] * v[r]).sum();
        if pad < 0.5 && count < n {
            idx[count] = i;
            count += 1;
        }
    }
    if count != n {
        return None;
    }
    let used = &mut idx[..n];
    used.sort_unstable_by(|a, b| eig.eigenvalues[*a].total_cmp(&eig.eigenvalues[*b]));
    let mut vals = [0.0; MAX_FIXED_DOF];
    let mut vecs = MatN::zeros();
    for (k, &i) in used.iter().enumerate() {
        vals[k] = eig.eigenvalues[i];
        for r in 0..n {
            vecs[(r, k)] = eig.eigenvectors[(r, i)];
        }
    }
    Some((vals, vecs))
}

/// Inverse of a symmetric positive-definite n×n matrix (n ≤ N) stored in the top-left of `a`,
/// by Cholesky on the stack. The result's padding block is zero. `None` if not positive definite.
pub fn calc_spd_inverse(a: &MatN, n: usize) -> Option<MatN> {
    if n > MAX_FIXED_DOF {
        return None;
    }
    let mut m = MatN::identity();
    for r in 0..n {
        for c in 0..n {
            m[(r, c)] = a[(r, c)];
        }
    }
    let inv = nalgebra::Cholesky::new(m)?.inverse();
    let mut out = MatN::zeros();
    for r in 0..n {
        for c in 0..n {
            out[(r, c)] = inv[(r, c)];
        }
    }
    Some(out)
}

/// The lower Cholesky factor of a symmetric positive-definite n×n matrix (n ≤ N) stored in
/// the top-left of `a`; the padding block is the identity.
pub fn calc_cholesky_factor(a: &MatN, n: usize) -> Option<MatN> {
    let mut m = MatN::identity();
    for r in 0..n {
        for c in 0..n {
            m[(r, c)] = a[(r, c)];
        }
    }
    Some(nalgebra::Cholesky::new(m)?.l())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, Matrix6xX};

    #[test]
    fn issue_3_padded_pinv_matches_dynamic_pinv() {
        let j = Matrix6xX::from_fn(3, |r, c| {
            if r < 2 {
                (r as f64 + 1.0) * (c as f64 - 0.7) + 0.3 * (r * c) as f64
            } else {
                0.0
            }
        });
        let axes = [true, true, false, false, false, false];
        let a = pad_task_jacobian(&j, &axes);
        let (p, rank) = calc_pinv_padded(&a, 2, 3, None).unwrap();
        assert_eq!(rank, 2);
        let jd = DMatrix::from_fn(2, 3, |r, c| j[(r, c)]);
        let pd = jd.clone().pseudo_inverse(1e-12).unwrap();
        for r in 0..3 {
            for c in 0..2 {
                assert!((p[(r, c)] - pd[(r, c)]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn issue_3_padded_eigen_matches_dynamic_eigen() {
        let b = DMatrix::from_fn(4, 4, |r, c| ((r + 2 * c) as f64).sin());
        let s = &b * b.transpose();
        let mut a = MatN::zeros();
        for r in 0..4 {
            for c in 0..4 {
                a[(r, c)] = s[(r, c)];
            }
        }
        let (vals, vecs) = calc_sym_eigen(&a, 4).unwrap();
        let mut expect: Vec<f64> = s
            .clone()
            .symmetric_eigen()
            .eigenvalues
            .iter()
            .cloned()
            .collect();
        expect.sort_by(f64::total_cmp);
        for k in 0..4 {
            assert!((vals[k] - expect[k]).abs() < 1e-12);
            let v = vecs.column(k).rows(0, 4).into_owned();
            let sv = DMatrix::from_fn(4, 1, |r, _| (0..4).map(|c| s[(r, c)] * v[c]).sum::<f64>());
            for r in 0..4 {
                assert!((sv[(r, 0)] - vals[k] * v[r]).abs() < 1e-12);
            }
            assert!((v.norm() - 1.0).abs() < 1e-12);
        }
        assert!(vals[0] <= vals[1] && vals[1] <= vals[2] && vals[2] <= vals[3]);
    }

    #[test]
    fn issue_3_spd_inverse_pads_correctly() {
        let mut a = MatN::zeros();
        a[(0, 0)] = 2.0;
        a[(1, 1)] = 4.0;
        a[(0, 1)] = 1.0;
        a[(1, 0)] = 1.0;
        let inv = calc_spd_inverse(&a, 2).unwrap();
        assert!((inv[(0, 0)] - 4.0 / 7.0).abs() < 1e-14);
        assert!((inv[(0, 1)] + 1.0 / 7.0).abs() < 1e-14);
        assert_eq!(inv[(2, 2)], 0.0);
        a[(1, 1)] = -4.0;
        assert!(calc_spd_inverse(&a, 2).is_none());
    }
}
