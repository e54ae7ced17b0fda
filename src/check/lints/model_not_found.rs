//! Lint `imp::model-not-found`: no URDF candidate could be loaded.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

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
