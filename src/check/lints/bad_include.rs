//! Lint `imp::bad-include`: an `include` that cannot be read, that includes itself (directly or
//! through other files), or whose file has syntax errors of its own.

use super::Lint;
use crate::diagnostics::Diagnostic;
use crate::diagnostics::Severity;
use crate::span::Span;

/// # What it does
/// Flags an `include "FILE"` whose file cannot be read, an include cycle (a file that includes
/// itself, directly or through other files), and an included file with syntax errors (its items
/// are then not brought in).
///
/// # Why is this bad?
/// The items of the file would be missing, or be brought in forever.
///
/// # Example
/// ```text
/// # lib/a.imp
/// include "b.imp"
/// # lib/b.imp
/// include "a.imp"
/// ```
/// Use instead: move what both need into a third file that includes neither.
pub const LINT: Lint = Lint {
    code: "imp::bad-include",
    severity: Severity::Error,
    summary: "an include that cannot be read or that includes itself",
};

/// The cases of this lint; [`BadInclude::diag`] writes each one's message, label and help.
pub enum BadInclude<'a> {
    /// The file cannot be read.
    Unreadable { path: &'a str, error: &'a str },
    /// The file is already being included: `chain` is the files from the first to this one.
    Cycle { chain: &'a str },
    /// The included file has syntax errors (reported in that file).
    Broken { path: &'a str },
}

impl BadInclude<'_> {
    /// The diagnostic of this case, its label at `span` (the included file's name).
    pub fn diag(&self, span: Span) -> Diagnostic {
        let d = |message: String, label: &str| LINT.diag(message).with_label(span, label);
        match self {
            BadInclude::Unreadable { path, error } => d(
                format!("cannot read the included file `{path}`: {error}"),
                "not readable",
            )
            .with_help("the path is relative to the including file's folder"),
            BadInclude::Cycle { chain } => d(
                format!("include cycle: {chain}"),
                "includes a file that is being included",
            )
            .with_help("move what the files share into a file that includes neither"),
            BadInclude::Broken { path } => d(
                format!(
                    "the included file `{path}` has syntax errors; its items are not brought in"
                ),
                "included here",
            )
            .with_help("fix the errors reported in that file"),
        }
    }
}
