//! Lint `imp::unit-mismatch`: a quantity in the wrong unit.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a quantity whose dimension does not fit where it is used, for example N/m where Nm/rad belongs, a missing unit, or adding metres to seconds.
///
/// # Why is this bad?
/// Gains and distances in the wrong unit are off by orders of magnitude or meaningless; on a robot that means violent or limp motion.
///
/// # Example
/// ```text
/// stiffness diag(500 N/m, 500 N/m, 500 N/m, 5 N/m, 5 N/m, 5 N/m)
/// ```
/// Use instead:
/// ```text
/// stiffness diag(500 N/m, 500 N/m, 500 N/m, 5 Nm/rad, 5 Nm/rad, 5 Nm/rad)
/// ```
pub const LINT: Lint = Lint {
    code: "imp::unit-mismatch",
    severity: Severity::Error,
    summary: "a quantity in the wrong unit",
};
