//! Lint `imp::missing-item`: a script without a robot or a task.

use super::Lint;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Flags a script that has no `robot` item or no `task` item.
///
/// # Why is this bad?
/// Without a robot there is nothing to control, and without a task nothing happens.
///
/// # Example
/// ```text
/// element hold = cartesian(left) { stiffness 300 N/m }
/// ```
/// Use instead:
/// ```text
/// robot baxter = urdf("package://baxter_description/urdf/baxter.urdf") {
///     arm left = chain(base -> left_gripper)
/// }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::missing-item",
    severity: Severity::Error,
    summary: "a script without a robot or a task",
};

/// The cases of this lint; [`MissingItem::diag`] writes each one's message, label and help.
pub enum MissingItem {
    /// The script has no `robot` item.
    Robot,
    /// The script has no `task` item.
    Task,
}

impl MissingItem {
    /// The diagnostic of this case, its label at `span` (the file's first character).
    pub fn diag(&self, span: Span) -> Diagnostic {
        match self {
            MissingItem::Robot => LINT
                .diag("this script has no `robot`")
                .with_label(span, "expected a robot in this file")
                .with_help("start with `robot NAME = urdf(\"package://...\") { arm left = chain(base -> left_gripper) }`"),
            MissingItem::Task => LINT
                .diag("this script has no `task`")
                .with_label(span, "expected a task in this file")
                .with_help("add `task NAME { phase NAME for 5 s { add ELEMENT } }`"),
        }
    }
}
