//! Lint `imp::unit-mismatch`: a quantity in the wrong unit.

use super::Lint;
use crate::check::units::Dim;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Flags a quantity whose dimension does not fit where it is used, for example N/m where Nm/rad belongs, a missing unit, or adding metres to seconds.
///
/// # Why is this bad?
/// Gains and distances in the wrong unit are off by orders of magnitude or meaningless; on a robot that means violent or limp motion.
///
/// # Example
/// ```text
/// stiffness diag(500 N/m, 500 N/m, 500 N/m, 5 N/m, 5 N/m, 5 N/m)
/// ```
/// Use instead:
/// ```text
/// stiffness diag(500 N/m, 500 N/m, 500 N/m, 5 Nm/rad, 5 Nm/rad, 5 Nm/rad)
/// ```
pub const LINT: Lint = Lint {
    code: "imp::unit-mismatch",
    severity: Severity::Error,
    summary: "a quantity in the wrong unit",
};

/// The cases of this lint; [`UnitMismatch::diag`] writes each one's message, label and help.
pub enum UnitMismatch<'a> {
    /// A unit that does not parse; `message` is the unit parser's.
    UnknownUnit { message: &'a str },
    /// A plain number where `what` needs `expected`.
    NoUnit { what: &'a str, expected: Dim },
    /// `what` is in `found` where `expected` belongs.
    Wrong {
        what: &'a str,
        expected: Dim,
        found: Dim,
    },
    /// Adding or subtracting (`op`) quantities of different units.
    Arith { op: &'a str, a: Dim, b: Dim },
    /// A vector entry with its own unit inside a vector that has one.
    EntryAndVector,
    /// A call's values with units of their own, and a unit after the call.
    ValuesAndCall,
}

impl UnitMismatch<'_> {
    /// The diagnostic of this case, its label at `span`.
    pub fn diag(&self, span: Span) -> Diagnostic {
        let d = |message: String, label: String| LINT.diag(message).with_label(span, label);
        match self {
            UnitMismatch::UnknownUnit { message } => d(message.to_string(), "unknown unit".into()),
            UnitMismatch::NoUnit { what, expected } => d(
                format!("{what} needs a unit: expected {expected}"),
                "no unit".into(),
            )
            .with_help(format!(
                "write the unit after the number, as in `5 {expected}`"
            )),
            UnitMismatch::Wrong {
                what,
                expected,
                found,
            } => {
                let (expected, found) = (*expected, *found);
                let d = d(
                    format!("{what}: expected {expected}, found {found}"),
                    format!("this is in {found}"),
                );
                if (expected == Dim::ROT_STIFFNESS && found == Dim::LIN_STIFFNESS)
                    || (expected == Dim::ROT_DAMPING && found == Dim::LIN_DAMPING)
                {
                    d.with_help("rotational gains are per radian: use Nm/rad and Nms/rad for the last three entries")
                } else if (expected == Dim::LIN_STIFFNESS && found == Dim::ROT_STIFFNESS)
                    || (expected == Dim::LIN_DAMPING && found == Dim::ROT_DAMPING)
                {
                    d.with_help("translational gains are per metre: use N/m and Ns/m for the first three entries")
                } else {
                    d
                }
            }
            UnitMismatch::Arith { op, a, b } => {
                d(format!("cannot {op} {a} and {b}"), "units differ".into())
                    .with_help("both sides must have the same unit")
            }
            UnitMismatch::EntryAndVector => d(
                "this entry has its own unit and the vector has one too".into(),
                "unit given twice".into(),
            )
            .with_help("write the unit once, after `]`, or on every entry"),
            UnitMismatch::ValuesAndCall => d(
                "these values have units of their own and a unit after them".into(),
                "unit given twice".into(),
            )
            .with_help("write the unit once: after the call, or on every entry"),
        }
    }
}
