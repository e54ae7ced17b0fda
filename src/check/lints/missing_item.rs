//! Lint `imp::missing-item`: a script without a robot or a task.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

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
