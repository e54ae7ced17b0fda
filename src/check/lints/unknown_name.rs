//! Lint `imp::unknown-name`: a name that is not defined.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a name, function, element kind or scene-object kind that the script never defines.
///
/// # Why is this bad?
/// A misspelt name would otherwise silently mean nothing; the checker suggests the closest defined name.
///
/// # Example
/// ```text
/// element hold = cartesian(lefft) { stiffness 300 N/m }
/// ```
/// Use instead:
/// ```text
/// element hold = cartesian(left) { stiffness 300 N/m }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::unknown-name",
    severity: Severity::Error,
    summary: "a name that is not defined",
};
