//! Lint `imp::indefinite-stiffness`: a stiffness (or inertia) matrix with a negative eigenvalue.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a stiffness matrix that is not positive semi-definite, including negative diagonal entries and negative scalar spring constants; also a shaped inertia that is not positive definite.
///
/// # Why is this bad?
/// Negative stiffness pushes the arm away from its reference: the element is unstable by itself.
///
/// # Example
/// ```text
/// stiffness diag(500 N/m, -50 N/m, 500 N/m)
/// ```
/// Use instead:
/// ```text
/// stiffness diag(500 N/m, 50 N/m, 500 N/m)
/// ```
pub const LINT: Lint = Lint {
    code: "imp::indefinite-stiffness",
    severity: Severity::Error,
    summary: "a stiffness (or inertia) matrix with a negative eigenvalue",
};

// ---- checks ----

use crate::diagnostics::Diagnostic;
use crate::span::Span;
use nalgebra::DMatrix;

/// Reports a stiffness matrix with a negative eigenvalue.
pub fn check(k: &DMatrix<f64>, span: Span, out: &mut Vec<Diagnostic>) {
    check_named(k, span, "stiffness", out);
}

/// Reports a symmetric matrix (`what`: "stiffness", "inertia") with a negative eigenvalue.
pub fn check_named(k: &DMatrix<f64>, span: Span, what: &str, out: &mut Vec<Diagnostic>) {
    if !k.is_square() || k.nrows() == 0 || k.iter().any(|v| !v.is_finite()) {
        return;
    }
    let sym = (k + k.transpose()) * 0.5;
    let min = sym.clone().symmetric_eigenvalues().min();
    let scale = sym.amax().max(1e-12);
    if min < -1e-9 * scale {
        out.push(
            LINT.diag(format!("this {what} is not positive semi-definite"))
                .with_label(span, format!("smallest eigenvalue is {min:.4}"))
                .with_help(format!(
                    "a negative {what} pushes away from the reference; make every eigenvalue ≥ 0"
                )),
        );
    }
}
