//! Lint `imp::syntax-error`: text that does not follow the grammar.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags text that the parser cannot read: a missing value, an unclosed brace, a misspelt keyword.
///
/// # Why is this bad?
/// The script cannot be checked or run until it parses. Every piece of the file that does not parse is reported, not only the first.
///
/// # Example
/// ```text
/// let k = 500 N/
/// ```
/// Use instead:
/// ```text
/// let k = 500 N/m
/// ```
pub const LINT: Lint = Lint {
    code: "imp::syntax-error",
    severity: Severity::Error,
    summary: "text that does not follow the grammar",
};
