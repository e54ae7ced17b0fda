//! Lint `imp::force-condition-without-source`: a force threshold compared with something that measures no force.

use super::Lint;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Flags `until X > F` where F is a force but X is not a probe that measures a force (a contact force, a cloth tension or a tip force).
///
/// # Why is this bad?
/// Nothing would ever produce the force, so the phase would only end by its timeout, if it has one.
///
/// # Example
/// ```text
/// phase press until press_depth > 2 N timeout 5 s { ... }
/// ```
/// Use instead:
/// ```text
/// probe shoe_force = contact_force(cloth, shoe).normal
/// phase press until shoe_force > 2 N timeout 5 s { ... }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::force-condition-without-source",
    severity: Severity::Error,
    summary: "a force threshold compared with something that measures no force",
};

/// The payload of this lint: the left side of a force condition, which is no force probe.
pub struct ForceConditionWithoutSource<'a> {
    /// What the left side is, as [`crate::check::value::Value::describe`] says it.
    pub found: &'a str,
}

impl ForceConditionWithoutSource<'_> {
    /// The diagnostic, its label at `span` (the left side).
    pub fn diag(&self, span: Span) -> Diagnostic {
        LINT.diag("this phase waits for a force, but nothing here measures one")
            .with_label(span, format!("{} is not a force probe", self.found))
            .with_help("define `probe NAME = contact_force(a, b).normal` (or `tip_force(arm)`) and compare that")
    }
}
