//! Lint `imp::unknown-frame`: a URDF frame or joint that does not exist.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Loads the robot's URDF and flags arm base or tip frames (and `ARM.frame("..")` links) that are not in it, or a tip that does not hang below its base.
///
/// # Why is this bad?
/// The chain cannot be built, so no Jacobian or joint list exists for the arm. Listing alternatives `a | b` lets one script run on several URDFs.
///
/// # Example
/// ```text
/// arm left = chain(base -> left_hand_link)
/// ```
/// Use instead:
/// ```text
/// arm left = chain(base -> left_gripper | left_hand_link)
/// ```
pub const LINT: Lint = Lint {
    code: "imp::unknown-frame",
    severity: Severity::Error,
    summary: "a URDF frame or joint that does not exist",
};
