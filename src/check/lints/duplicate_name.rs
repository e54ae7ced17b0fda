//! Lint `imp::duplicate-name`: a name, property or clause defined twice.

use super::Lint;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Flags two items with the same name, a constant named after a built-in (`let start = ...`), a property given twice, a second robot or task, or `for`/`timeout` given twice on one phase.
///
/// # Why is this bad?
/// Only one of the two definitions could be used, and which one is a guess.
///
/// # Example
/// ```text
/// let k = 300 N/m
/// let k = 400 N/m
/// ```
/// Use instead:
/// ```text
/// let k_soft = 300 N/m
/// let k_stiff = 400 N/m
/// ```
pub const LINT: Lint = Lint {
    code: "imp::duplicate-name",
    severity: Severity::Error,
    summary: "a name, property or clause defined twice",
};

/// The cases of this lint; [`DuplicateName::diag`] writes each one's message, labels and help.
pub enum DuplicateName<'a> {
    /// A robot, arm, object, element or probe name defined again; `first` is where it was first.
    Name { name: &'a str, first: Span },
    /// A constant whose name is already taken by a robot, arm, object, element or probe.
    ConstantShadows { name: &'a str, first: Span },
    /// A constant named after a built-in name such as `start`.
    Builtin { name: &'a str },
    /// A constant defined twice.
    Constant { name: &'a str, first: Span },
    /// A second `robot` item.
    SecondRobot { first: Span },
    /// A second `task` item.
    SecondTask { first: Span },
    /// A second control rate.
    Rate { first: Span },
    /// A robot setting (`start`, `armature`, `compensate`, `self_collision`) given twice.
    Setting { what: &'a str, first: Span },
    /// A joint listed twice in an arm's joint list.
    Joint { name: &'a str },
    /// A phase defined twice.
    Phase { name: &'a str, first: Span },
    /// A phase clause (`for`, `timeout`) given twice.
    Clause { what: &'a str, first: Span },
    /// A second `until` clause.
    Until,
    /// A property given twice in one element, object or limit.
    Property { name: &'a str, first: Span },
    /// A capture name taken again for a different measurement.
    Capture { name: &'a str, first: Span },
}

impl DuplicateName<'_> {
    /// The diagnostic of this case, its primary label at `span`.
    pub fn diag(&self, span: Span) -> Diagnostic {
        let d = |message: String, label: &str| LINT.diag(message).with_label(span, label);
        match self {
            DuplicateName::Name { name, first } => d(
                format!("the name `{name}` is defined twice"),
                "defined again here",
            )
            .with_label(*first, "first defined here")
            .with_help("give each robot, arm, constant, object, element and probe its own name"),
            DuplicateName::ConstantShadows { name, first } => d(
                format!("the name `{name}` is defined twice"),
                "defined again here",
            )
            .with_label(*first, "first defined here"),
            DuplicateName::Builtin { name } => d(
                format!("`{name}` is a built-in name and cannot be redefined"),
                "shadows the built-in here",
            )
            .with_help(format!(
                "`{name}` always means the pose or joint angles an element starts from; choose another name, such as `{name}_pose`"
            )),
            DuplicateName::Constant { name, first } => d(
                format!("the constant `{name}` is defined twice"),
                "defined again here",
            )
            .with_label(*first, "first defined here"),
            DuplicateName::SecondRobot { first } => {
                d("a script describes one robot".into(), "second robot here")
                    .with_label(*first, "first robot here")
            }
            DuplicateName::SecondTask { first } => {
                d("a script has one task".into(), "second task here")
                    .with_label(*first, "first task here")
                    .with_help("put all phases into one task")
            }
            DuplicateName::Rate { first } => {
                d("the control rate is given twice".into(), "second rate here")
                    .with_label(*first, "first rate here")
            }
            DuplicateName::Setting { what, first } => {
                d(format!("{what} is given twice"), "given again here")
                    .with_label(*first, "first given here")
                    .with_help("keep one of them")
            }
            DuplicateName::Joint { name } => {
                d(format!("joint `{name}` is listed twice"), "listed again")
            }
            DuplicateName::Phase { name, first } => d(
                format!("phase `{name}` is defined twice"),
                "defined again here",
            )
            .with_label(*first, "first defined here"),
            DuplicateName::Clause { what, first } => {
                d(format!("`{what}` is given twice"), "given again here")
                    .with_label(*first, "first given here")
            }
            DuplicateName::Until => d("`until` is given twice".into(), "given again here")
                .with_help("join conditions with `or`"),
            DuplicateName::Property { name, first } => d(
                format!("property `{name}` is given twice"),
                "given again here",
            )
            .with_label(*first, "first given here"),
            DuplicateName::Capture { name, first } => d(
                format!("capture `{name}` is taken again of something else"),
                "measures something else here",
            )
            .with_label(*first, "first taken here")
            .with_help("a name written in several phases is one capture: give each measurement its own name"),
        }
    }
}
