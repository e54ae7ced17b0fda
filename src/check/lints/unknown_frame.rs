//! Lint `imp::unknown-frame`: a URDF frame or joint that does not exist.

use super::Lint;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Loads the robot's URDF and flags arm base or tip frames (and `ARM.frame("..")` links) that are not in it, or a tip that does not hang below its base; also a joint listed in an arm's `joints(...)` or named in `joint_position(ARM, "JOINT")` that is not a movable joint of that arm's chain.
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

/// Why a listed joint does not fit its arm.
#[derive(Clone, Copy)]
pub enum JointProblem {
    /// The URDF has no joint of that name.
    NotInUrdf,
    /// The joint is not a movable joint of the arm's chain.
    NotOnChain,
}

/// The cases of this lint; [`UnknownFrame::diag`] writes each one's message, labels and help.
pub enum UnknownFrame<'a> {
    /// None of an arm's alternative frames `names` (already quoted, as `a | b`) is in the URDF
    /// `source`; `suggestion` is the closest link.
    Frame {
        arm: &'a str,
        names: &'a str,
        source: &'a str,
        suggestion: Option<&'a str>,
    },
    /// An `ARM.frame("LINK")` whose link is not in the URDF `source`.
    Link { link: &'a str, source: &'a str },
    /// An arm's tip does not hang below its base.
    NotBelow {
        arm: &'a str,
        tip: &'a str,
        base: &'a str,
        base_span: Span,
    },
    /// A listed joint that is not in the URDF or not on the chain; `suggestion` is the closest
    /// joint of the chain.
    Joint {
        arm: &'a str,
        joint: &'a str,
        problem: JointProblem,
        suggestion: Option<&'a str>,
        chain: &'a [String],
    },
}

impl UnknownFrame<'_> {
    /// The diagnostic of this case, its primary label at `span`.
    pub fn diag(&self, span: Span) -> Diagnostic {
        match self {
            UnknownFrame::Frame {
                arm,
                names,
                source,
                suggestion,
            } => LINT
                .diag(format!("arm `{arm}`: frame {names} is not in the URDF `{source}`"))
                .with_label(span, "no such link")
                .with_help(match suggestion {
                    Some(s) => format!(
                        "did you mean `{s}`? (list alternatives as `a | b` to support several URDFs)"
                    ),
                    None => "list alternatives as `a | b` to support several URDFs".into(),
                }),
            UnknownFrame::Link { link, source } => LINT
                .diag(format!("frame `{link}` is not in the URDF `{source}`"))
                .with_label(span, "no such link"),
            UnknownFrame::NotBelow {
                arm,
                tip,
                base,
                base_span,
            } => LINT
                .diag(format!(
                    "arm `{arm}`: `{tip}` does not hang below `{base}` in the URDF"
                ))
                .with_label(span, "not reachable from the base")
                .with_label(*base_span, "base frame")
                .with_help("choose a tip frame below the base in the URDF tree"),
            UnknownFrame::Joint {
                arm,
                joint,
                problem,
                suggestion,
                chain,
            } => {
                let (what, label) = match problem {
                    JointProblem::NotInUrdf => ("is not in the URDF", "no such joint"),
                    JointProblem::NotOnChain => {
                        ("is not a movable joint of this chain", "not on the chain")
                    }
                };
                let d = LINT
                    .diag(format!("arm `{arm}`: joint `{joint}` {what}"))
                    .with_label(span, label);
                if let Some(s) = suggestion {
                    d.with_help(format!("did you mean `{s}`?"))
                } else if !chain.is_empty() {
                    d.with_help(format!("the chain's joints are {}", chain.join(", ")))
                } else {
                    d
                }
            }
        }
    }
}
