//! Lint `imp::duplicate-name`: a name, property or clause defined twice.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags two items with the same name, a property given twice, a second robot or task, or `for`/`timeout` given twice on one phase.
///
/// # Why is this bad?
/// Only one of the two definitions could be used, and which one is a guess.
///
/// # Example
/// ```text
/// let k = 300 N/m
/// let k = 400 N/m
/// ```
/// Use instead:
/// ```text
/// let k_soft = 300 N/m
/// let k_stiff = 400 N/m
/// ```
pub const LINT: Lint = Lint {
    code: "imp::duplicate-name",
    severity: Severity::Error,
    summary: "a name, property or clause defined twice",
};
