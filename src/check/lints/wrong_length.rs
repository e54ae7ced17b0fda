//! Lint `imp::wrong-length`: a vector or matrix with the wrong number of entries.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags vectors and matrices whose size does not match what they describe: joint gains that do not have one entry per joint of the arm, Cartesian gains that are neither 3 nor 6 entries, positions that are not 3 entries.
///
/// # Why is this bad?
/// Extra or missing entries mean some joint or axis gets an unintended gain.
///
/// # Example
/// ```text
/// element posture = joint(left) { stiffness [0.5, 10, 5] Nm/rad }
/// ```
/// Use instead:
/// ```text
/// element posture = joint(left) { stiffness [0.5, 10, 5, 0.7, 0.7, 0.08, 0.05] Nm/rad }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::wrong-length",
    severity: Severity::Error,
    summary: "a vector or matrix with the wrong number of entries",
};
