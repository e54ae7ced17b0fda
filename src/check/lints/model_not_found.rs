//! Lint `imp::model-not-found`: no URDF candidate could be loaded.

use super::Lint;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Warns when none of the robot's URDF candidates resolves (through ROS_PACKAGE_PATH, AMENT_PREFIX_PATH or `--urdf`) or the file does not parse. Checks that need the model are then skipped.
///
/// # Why is this bad?
/// Frames, joint counts and the endpoint inertia cannot be checked, so mistakes there will show up only when the script runs.
///
/// # Example
/// ```text
/// robot r = urdf("package://no_such_package/robot.urdf") { arm left = chain(base -> tip) }
/// ```
/// Use instead:
/// ```text
/// robot r = urdf("package://no_such_package/robot.urdf", "package://baxter_description/urdf/baxter.urdf") {
///     arm left = chain(base -> left_gripper)
/// }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::model-not-found",
    severity: Severity::Warning,
    summary: "no URDF candidate could be loaded",
};

/// The payload of this lint: what was tried, and whether the model came from `--urdf`.
pub struct ModelNotFound<'a> {
    /// One line per candidate tried: its source and why it failed.
    pub tried: &'a [String],
    /// The model was given with `--urdf`.
    pub from_flag: bool,
}

impl ModelNotFound<'_> {
    /// The diagnostic, its label at `span` (the robot's sources).
    pub fn diag(&self, span: Span) -> Diagnostic {
        let help = if self.from_flag {
            "check the file given with --urdf"
        } else {
            "set ROS_PACKAGE_PATH or AMENT_PREFIX_PATH so a candidate resolves, or pass the file with --urdf"
        };
        LINT.diag(format!(
            "robot model not found, so frames, joints and stability are not checked ({})",
            self.tried.join("; ")
        ))
        .with_label(span, "no candidate could be loaded")
        .with_help(help)
    }
}
