//! Lint `imp::invalid-value`: a value of the wrong kind or out of range.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags values that have the wrong shape or kind (a string where a pose belongs), or that are out of range (a negative duration, a zero direction, a non-positive limit).
///
/// # Why is this bad?
/// Such values cannot be turned into a controller; running them would fail later, far from the line that caused it.
///
/// # Example
/// ```text
/// phase wait for -2 s { }
/// ```
/// Use instead:
/// ```text
/// phase wait for 2 s { }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::invalid-value",
    severity: Severity::Error,
    summary: "a value of the wrong kind or out of range",
};
