//! Lint `imp::unknown-name`: a name that is not defined.

use super::Lint;
use crate::diagnostics::{Diagnostic, Severity};
use crate::span::Span;

/// # What it does
/// Flags a name, function, element kind or scene-object kind that the script never defines.
///
/// # Why is this bad?
/// A misspelt name would otherwise silently mean nothing; the checker suggests the closest defined name.
///
/// # Example
/// ```text
/// element hold = cartesian(lefft) { stiffness 300 N/m }
/// ```
/// Use instead:
/// ```text
/// element hold = cartesian(left) { stiffness 300 N/m }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::unknown-name",
    severity: Severity::Error,
    summary: "a name that is not defined",
};

/// The cases of this lint; [`UnknownName::diag`] writes each one's message, label and help.
pub enum UnknownName<'a> {
    /// A name that nothing defines; `suggestion` is the closest defined name.
    Name {
        name: &'a str,
        suggestion: Option<&'a str>,
    },
    /// A phase name (in a bar's `from`) that the task does not have.
    Phase { name: &'a str },
    /// A `goto` to a phase the task does not have.
    GotoPhase {
        name: &'a str,
        suggestion: Option<&'a str>,
    },
    /// A `run` of a sequence that the script does not define.
    Sequence {
        name: &'a str,
        suggestion: Option<&'a str>,
    },
    /// A call to a function that does not exist.
    Function { name: &'a str },
    /// A scene object of an unknown kind.
    ObjectKind { kind: &'a str },
    /// A probe of an unknown kind.
    Probe { name: &'a str },
    /// A `contact_force` side that is neither a scene object nor a link of the model.
    Contactor {
        name: &'a str,
        suggestion: Option<&'a str>,
    },
    /// An element of an unknown kind; the help lists the registered kinds.
    ElementKind { kind: &'a str },
}

impl UnknownName<'_> {
    /// The diagnostic of this case, its label at `span`.
    pub fn diag(&self, span: Span) -> Diagnostic {
        let d = |message: String, label: &str| LINT.diag(message).with_label(span, label);
        match self {
            UnknownName::Name { name, suggestion } => {
                let d = d(format!("unknown name `{name}`"), "not defined");
                match suggestion {
                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                    None => d.with_help(
                        "define it with `let`, `element`, `probe`, `arm` or in the `scene`",
                    ),
                }
            }
            UnknownName::Contactor { name, suggestion } => {
                let d = d(
                    format!("`{name}` is neither a scene object nor a link of the robot"),
                    "not an object or a link",
                );
                match suggestion {
                    Some(s) => d.with_help(format!("did you mean the link `{s}`?")),
                    None => d.with_help("name a scene object or a URDF link"),
                }
            }
            UnknownName::Phase { name } => {
                d(format!("there is no phase `{name}`"), "not a phase of the task")
            }
            UnknownName::GotoPhase { name, suggestion } => {
                let d = d(format!("`goto {name}`: there is no phase `{name}`"), "not a phase of the task");
                match suggestion {
                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                    None => d.with_help("`goto` names a phase of the task"),
                }
            }
            UnknownName::Sequence { name, suggestion } => {
                let d = d(format!("`run {name}`: there is no sequence `{name}`"), "not a sequence");
                match suggestion {
                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                    None => d.with_help(
                        "define it with `sequence NAME(PARAM: UNIT, ...) { phase ... }` (or `include` the file that does)",
                    ),
                }
            }
            UnknownName::Function { name } => d(format!("unknown function `{name}`"), "not a function")
                .with_help("functions are `diag`, `matrix`, `identity`, `quat_xyzw`, `rpy`, `pose` and `sqrt`; probes use `contact_force`, `tension`, `stroke`, `tip_force`, `tip_torque`, `grip_force`, `tip_position`, `joint_torque` and `joint_position`"),
            UnknownName::ObjectKind { kind } => d(
                format!("unknown kind of scene object `{kind}`"),
                "not an object kind",
            )
            .with_help("scene objects are `table`, `box`, `cylinder`, `plate`, `peg`, `shoe`, `cloth` and `bar`"),
            UnknownName::ElementKind { kind } => d(
                format!("unknown kind of element `{kind}`"),
                "not an element kind",
            )
            .with_help(crate::check::elements::kinds_help()),
            UnknownName::Probe { name } => d(format!("unknown probe `{name}`"), "not a probe")
                .with_help("probes are `contact_force(a, b)`, `tension(cloth)`, `stroke(arm)`, `tip_force(arm)`, `tip_torque(arm)`, `grip_force(arm)`, `tip_position(arm)`, `joint_torque(arm)` and `joint_position(arm, \"JOINT\")`"),
        }
    }
}
