//! Lint `imp::unknown-property`: a property that this element, object or limit does not have.

use super::Lint;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Flags a property name that the element kind, scene object or limit does not know, including properties of the other nullspace method.
///
/// # Why is this bad?
/// A misspelt property such as `stifness` would otherwise be ignored and the element would run with a default.
///
/// # Example
/// ```text
/// element hold = cartesian(left) { stifness 300 N/m }
/// ```
/// Use instead:
/// ```text
/// element hold = cartesian(left) { stiffness 300 N/m }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::unknown-property",
    severity: Severity::Error,
    summary: "a property that this element, object or limit does not have",
};

/// The cases of this lint; [`UnknownProperty::diag`] writes each one's message, label and help.
pub enum UnknownProperty<'a> {
    /// A `limit` of a kind that does not exist.
    Limit { kind: &'a str },
    /// A property `name` that `owner` (as "element `e`") does not have; `allowed` are its
    /// properties (already quoted and joined) and `suggestion` the closest of them.
    Property {
        owner: &'a str,
        name: &'a str,
        allowed: &'a str,
        suggestion: Option<&'a str>,
    },
    /// A nullspace property `name` of `method belongs`, given to an element of `method used`.
    OtherMethod {
        name: &'a str,
        belongs: &'a str,
        used: &'a str,
    },
}

impl UnknownProperty<'_> {
    /// The diagnostic of this case, its label at `span`.
    pub fn diag(&self, span: Span) -> Diagnostic {
        match self {
            UnknownProperty::Limit { kind } => LINT
                .diag(format!("unknown limit `{kind}`"))
                .with_label(span, "not a limit kind")
                .with_help("limits are `force`, `torque`, `joint_torque`, `joint_torque_rate` and `force_rate`"),
            UnknownProperty::Property {
                owner,
                name,
                allowed,
                suggestion,
            } => LINT
                .diag(format!("{owner} has no property `{name}`"))
                .with_label(span, "unknown property")
                .with_help(match suggestion {
                    Some(s) => format!("did you mean `{s}`? properties here: {allowed}"),
                    None => format!("properties here: {allowed}"),
                }),
            UnknownProperty::OtherMethod {
                name,
                belongs,
                used,
            } => LINT
                .diag(format!("`{name}` belongs to `method {belongs}`"))
                .with_label(span, format!("not used by `method {used}`")),
        }
    }
}
