//! Lint `imp::parallel-conflict`: branches of a `parallel` block that act on the same thing.

use super::Lint;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Flags two branches of one `parallel` block that act on the same element (add, remove or
/// retune it) or move the same reference; a `limit` inside a branch (limits change the whole
/// robot's controller, so they belong before the block); a `goto` from one branch into
/// another, or from outside a block into one of its branches; a task-wide guard whose `goto`
/// names a phase inside a block; and a block or branch without phases.
///
/// # Why is this bad?
/// The branches run side by side on their own timelines: which of two moves of one reference
/// wins would depend on how their phases happen to line up, and a branch's phases only make
/// sense started from the branch's own first phase.
///
/// # Example
/// ```text
/// parallel {
///     branch a { phase up for 2 s { move hold_l.reference by [0, 0, 5 cm] over 2 s } }
///     branch b { phase out for 2 s { move hold_l.reference by [0, 5 cm, 0] over 2 s } }
/// }
/// ```
/// Use instead (each branch moves its own arm):
/// ```text
/// parallel {
///     branch a { phase up for 2 s { move hold_l.reference by [0, 0, 5 cm] over 2 s } }
///     branch b { phase out for 2 s { move hold_r.reference by [0, 5 cm, 0] over 2 s } }
/// }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::parallel-conflict",
    severity: Severity::Error,
    summary: "branches of a parallel block that act on the same thing",
};

/// The cases of this lint; [`ParallelConflict::diag`] writes each one's message and help.
pub enum ParallelConflict<'a> {
    /// Two branches act on the same element (`first`: where the other branch does).
    Element {
        element: &'a str,
        branch: &'a str,
        other: &'a str,
        first: Span,
    },
    /// A `limit` in a branch.
    Limit { branch: &'a str },
    /// A `goto` from a branch (or from outside, `from` `None`) into branch `into`.
    Goto {
        phase: &'a str,
        from: Option<&'a str>,
        into: &'a str,
    },
    /// A task-wide guard's `goto` into a block.
    GuardGoto { phase: &'a str },
    /// A branch (or a block, `branch` `None`) with no phases.
    Empty { branch: Option<&'a str> },
}

impl ParallelConflict<'_> {
    /// The diagnostic of this case, its label at `span`.
    pub fn diag(&self, span: Span) -> Diagnostic {
        match self {
            ParallelConflict::Element {
                element,
                branch,
                other,
                first,
            } => LINT
                .diag(format!(
                    "branches `{other}` and `{branch}` both act on `{element}`"
                ))
                .with_label(span, format!("branch `{branch}` acts on `{element}` here"))
                .with_label(*first, format!("branch `{other}` acts on it here"))
                .with_help(
                    "let one branch own each element (give the other arm its own element), or act on it before or after the block",
                ),
            ParallelConflict::Limit { branch } => LINT
                .diag(format!("a `limit` inside branch `{branch}`"))
                .with_label(span, "limits change the controller of every branch")
                .with_help("put the limit in the task, or in a phase before the parallel block"),
            ParallelConflict::Goto { phase, from, into } => {
                let from = match from {
                    Some(b) => format!("from branch `{b}`"),
                    None => "from outside the block".to_string(),
                };
                LINT.diag(format!(
                    "`goto {phase}` {from} reaches into branch `{into}`"
                ))
                .with_label(span, "a phase of another branch")
                .with_help(
                    "a `goto` reaches phases of its own branch, or a phase outside the block (which ends every branch)",
                )
            }
            ParallelConflict::GuardGoto { phase } => LINT
                .diag(format!("the task-wide guard's `goto {phase}` reaches into a parallel block"))
                .with_label(span, "a phase of a branch")
                .with_help("a guard's `goto` names a phase outside every parallel block"),
            ParallelConflict::Empty { branch } => {
                let what = match branch {
                    Some(b) => format!("branch `{b}` has no phases"),
                    None => "this parallel block has no branches".to_string(),
                };
                LINT.diag(what)
                    .with_label(span, "empty")
                    .with_help("give it a `phase` or a `run`, or leave it out")
            }
        }
    }
}
