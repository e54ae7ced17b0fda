//! Lint `imp::missing-property`: a required property that is not given.

use super::Lint;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Flags an element, scene object or limit that lacks a property it cannot do without, such as a Cartesian element without `stiffness` or a limit without `on`.
///
/// # Why is this bad?
/// There is no sensible default for these values; guessing one would make the robot behave in a way nobody wrote down.
///
/// # Example
/// ```text
/// element hold = cartesian(left) { damping 10 Ns/m }
/// ```
/// Use instead:
/// ```text
/// element hold = cartesian(left) { stiffness 300 N/m  damping 10 Ns/m }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::missing-property",
    severity: Severity::Error,
    summary: "a required property that is not given",
};

/// The cases of this lint; [`MissingProperty::diag`] writes each one's message, label and help.
pub enum MissingProperty<'a> {
    /// A `limit` without `on TARGET`.
    LimitTarget,
    /// `on timeout` in a phase without a `timeout`.
    Timeout { phase: &'a str },
    /// `owner` (as "element `e`") without its required property `name`; `example` is a value
    /// to suggest.
    Property {
        owner: &'a str,
        name: &'a str,
        example: &'a str,
    },
    /// `owner` (as "cartesian element `e`") of keyword `kind` written without its arm.
    Arm { owner: &'a str, kind: &'a str },
}

impl MissingProperty<'_> {
    /// The diagnostic of this case, its label at `span`.
    pub fn diag(&self, span: Span) -> Diagnostic {
        match self {
            MissingProperty::LimitTarget => LINT
                .diag("a limit needs a target")
                .with_label(span, "limit on what?")
                .with_help("add `on sum(ARM)`, `on ELEMENT` or `on ARM`"),
            MissingProperty::Timeout { phase } => LINT
                .diag(format!(
                    "phase `{phase}` reacts to a timeout it does not have"
                ))
                .with_label(span, "this never runs")
                .with_help("add `timeout DURATION` to the phase"),
            MissingProperty::Property {
                owner,
                name,
                example,
            } => LINT
                .diag(format!("{owner} needs a `{name}`"))
                .with_label(span, format!("no `{name}` given"))
                .with_help(format!("add `{name} {example}`")),
            MissingProperty::Arm { owner, kind } => LINT
                .diag(format!("{owner} needs an arm, as in `{kind}(left)`"))
                .with_label(span, "no arm given"),
        }
    }
}
