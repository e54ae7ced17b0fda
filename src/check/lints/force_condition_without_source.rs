//! Lint `imp::force-condition-without-source`: a force threshold compared with something that measures no force.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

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
