//! Lint `imp::unknown-property`: a property that this element, object or limit does not have.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a property name that the element kind, scene object or limit does not know, including properties of the other nullspace method.
///
/// # Why is this bad?
/// A misspelt property such as `stifness` would otherwise be ignored and the element would run with a default.
///
/// # Example
/// ```text
/// element hold = cartesian(left) { stifness 300 N/m }
/// ```
/// Use instead:
/// ```text
/// element hold = cartesian(left) { stiffness 300 N/m }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::unknown-property",
    severity: Severity::Error,
    summary: "a property that this element, object or limit does not have",
};
