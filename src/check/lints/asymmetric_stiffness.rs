//! Lint `imp::asymmetric-stiffness`: a stiffness matrix that is not symmetric.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a full stiffness matrix K with K ≠ Kᵀ.
///
/// # Why is this bad?
/// A non-symmetric stiffness is not the Hessian of any potential: the element can inject energy along closed paths and the passivity argument for stable interaction no longer holds.
///
/// # Example
/// ```text
/// stiffness matrix([300, 50, 0], [0, 300, 0], [0, 0, 300]) N/m
/// ```
/// Use instead:
/// ```text
/// stiffness matrix([300, 50, 0], [50, 300, 0], [0, 0, 300]) N/m
/// ```
pub const LINT: Lint = Lint {
    code: "imp::asymmetric-stiffness",
    severity: Severity::Error,
    summary: "a stiffness matrix that is not symmetric",
};

// ---- checks ----

use crate::diagnostics::Diagnostic;
use crate::span::Span;
use nalgebra::DMatrix;

/// Reports `k` if it is not symmetric (relative tolerance 1e-9).
pub fn check(k: &DMatrix<f64>, span: Span, out: &mut Vec<Diagnostic>) {
    if !k.is_square() || k.nrows() < 2 {
        return;
    }
    let scale = k.amax().max(1e-12);
    let n = k.nrows();
    for i in 0..n {
        for j in (i + 1)..n {
            if (k[(i, j)] - k[(j, i)]).abs() > 1e-9 * scale {
                out.push(
                    LINT.diag("this stiffness matrix is not symmetric")
                        .with_label(
                            span,
                            format!(
                                "entry ({}, {}) is {} but ({}, {}) is {}",
                                i + 1,
                                j + 1,
                                k[(i, j)],
                                j + 1,
                                i + 1,
                                k[(j, i)]
                            ),
                        )
                        .with_help("make K equal to its transpose; a non-symmetric stiffness can add energy"),
                );
                return;
            }
        }
    }
}
