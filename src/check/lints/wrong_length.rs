//! Lint `imp::wrong-length`: a vector or matrix with the wrong number of entries.

use super::Lint;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Flags vectors and matrices whose size does not match what they describe: joint gains that do not have one entry per joint of the arm, Cartesian gains that are neither 3 nor 6 entries, positions that are not 3 entries.
///
/// # Why is this bad?
/// Extra or missing entries mean some joint or axis gets an unintended gain.
///
/// # Example
/// ```text
/// element posture = joint(left) { stiffness [0.5, 10, 5] Nm/rad }
/// ```
/// Use instead:
/// ```text
/// element posture = joint(left) { stiffness [0.5, 10, 5, 0.7, 0.7, 0.08, 0.05] Nm/rad }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::wrong-length",
    severity: Severity::Error,
    summary: "a vector or matrix with the wrong number of entries",
};

/// The cases of this lint; [`WrongLength::diag`] writes each one's message, label and help.
/// `found` is always the length written.
pub enum WrongLength<'a> {
    /// `owner` (a spring) given `found` frames instead of two.
    SpringFrames { owner: &'a str, found: usize },
    /// A row of an `n`-row matrix with another number of entries.
    MatrixRow { n: usize, found: usize },
    /// `pose` without exactly a position and a rotation.
    PoseArgs { found: usize },
    /// `sqrt` without exactly one argument.
    SqrtArgs,
    /// A function of `n` arguments, written as `shape`.
    Args {
        n: usize,
        found: usize,
        shape: &'a str,
    },
    /// `what` needs a 3-vector.
    Vec3 { what: &'a str, found: usize },
    /// `what` needs `n` entries, one per axis.
    Axes {
        what: &'a str,
        n: usize,
        found: usize,
    },
    /// `what` needs one angle per joint of an arm with `n` joints.
    JointAngles {
        what: &'a str,
        n: usize,
        found: usize,
    },
    /// A cloth size that is not `[width, depth]`.
    ClothSize { found: usize },
    /// A probe function given `want` arguments.
    ProbeArgs {
        probe: &'a str,
        want: usize,
        found: usize,
    },
    /// A joint limit on arm `arm` with `n` joints.
    JointLimits {
        arm: &'a str,
        n: usize,
        found: usize,
    },
    /// A waypoint that is not `[x, y, z]`.
    Waypoint { found: usize },
    /// `what` (a robot-block setting) needs one value per joint of arm `arm`.
    PerJoint {
        what: &'a str,
        arm: &'a str,
        n: usize,
        found: usize,
    },
}

impl WrongLength<'_> {
    /// The diagnostic of this case, its label at `span`.
    pub fn diag(&self, span: Span) -> Diagnostic {
        let d = |message: String, label: String| LINT.diag(message).with_label(span, label);
        match *self {
            WrongLength::SpringFrames { owner, found } => d(
                format!("{owner} joins two frames, found {found}"),
                "expected `spring(left, right)`".into(),
            ),
            WrongLength::MatrixRow { n, found } => d(
                format!("a matrix with {n} rows needs {n} entries in each row, found {found}"),
                "not square".into(),
            ),
            WrongLength::PoseArgs { found } => d(
                format!("`pose` takes a position and a rotation, found {found} arguments"),
                "expected `pose([x, y, z] m, quat_xyzw(..))`".into(),
            ),
            WrongLength::SqrtArgs => d(
                "`sqrt` takes one number".into(),
                "one argument expected".into(),
            ),
            WrongLength::Args { n, found, shape } => d(
                format!("expected {n} arguments, found {found}"),
                format!("write `{shape}`"),
            ),
            WrongLength::Vec3 { what, found } => d(
                format!("{what}: expected 3 entries (x, y, z), found {found}"),
                format!("{found} entries"),
            ),
            WrongLength::Axes { what, n, found } => d(
                format!("{what}: expected {n} entries, found {found}"),
                format!("{found} entries"),
            )
            .with_help(format!("give one entry per axis ({n})")),
            WrongLength::JointAngles { what, n, found } => d(
                format!("{what}: the arm has {n} joints, found {found} angles"),
                format!("{found} entries"),
            ),
            WrongLength::ClothSize { found } => d(
                format!("cloth size: expected [width, depth], found {found} entries"),
                "expected 2 entries".into(),
            ),
            WrongLength::ProbeArgs { probe, want, found } => d(
                format!("`{probe}` takes {want} argument(s), found {found}"),
                "wrong number of arguments".into(),
            ),
            WrongLength::JointLimits { arm, n, found } => d(
                format!("arm `{arm}` has {n} joints, found {found} limits"),
                format!("{found} entries"),
            ),
            WrongLength::PerJoint {
                what,
                arm,
                n,
                found,
            } => d(
                format!("{what} of arm `{arm}` needs one value per joint: {n}, found {found}"),
                format!("{found} entries"),
            )
            .with_help(format!(
                "give {n} values, in the order of the arm's joints from base to tip"
            )),
            WrongLength::Waypoint { found } => d(
                format!("a waypoint has 3 entries (x, y, z), found {found}"),
                "not a position".into(),
            ),
        }
    }
}
