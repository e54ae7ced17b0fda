//! Lint `imp::negative-damping`: a damping matrix with a negative eigenvalue.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags damping that is negative along some direction.
///
/// # Why is this bad?
/// Negative damping adds energy to the motion instead of removing it, so oscillations grow.
///
/// # Example
/// ```text
/// damping diag(10 Ns/m, -1 Ns/m, 10 Ns/m)
/// ```
/// Use instead:
/// ```text
/// damping diag(10 Ns/m, 1 Ns/m, 10 Ns/m)
/// ```
pub const LINT: Lint = Lint {
    code: "imp::negative-damping",
    severity: Severity::Error,
    summary: "a damping matrix with a negative eigenvalue",
};

// ---- checks ----

use crate::diagnostics::Diagnostic;
use crate::span::Span;
use nalgebra::DMatrix;

/// Reports a damping matrix whose symmetric part has a negative eigenvalue.
pub fn check(b: &DMatrix<f64>, span: Span, out: &mut Vec<Diagnostic>) {
    if !b.is_square() || b.nrows() == 0 || b.iter().any(|v| !v.is_finite()) {
        return;
    }
    let sym = (b + b.transpose()) * 0.5;
    let min = sym.clone().symmetric_eigenvalues().min();
    let scale = sym.amax().max(1e-12);
    if min < -1e-9 * scale {
        out.push(
            LINT.diag("this damping is negative along some direction")
                .with_label(span, format!("smallest eigenvalue is {min:.4}"))
                .with_help("negative damping adds energy; make every damping value ≥ 0"),
        );
    }
}
