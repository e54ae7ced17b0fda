//! Lint `imp::inactive-element`: a statement about an element that is not active.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags `move`, `oscillate` and `retune` of an element that is neither active when the phase starts nor added in it, `remove` of an element that is not active, and `add` of one that already is.
///
/// # Why is this bad?
/// Such statements have no effect on the robot, which usually means an `add` is missing or the wrong element is named.
///
/// # Example
/// ```text
/// phase a for 2 s { move hold.reference by [0, 0, 5 cm] over 1 s }
/// ```
/// Use instead:
/// ```text
/// phase a for 2 s {
///     add hold
///     move hold.reference by [0, 0, 5 cm] over 1 s
/// }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::inactive-element",
    severity: Severity::Warning,
    summary: "a statement about an element that is not active",
};

// ---- checks ----

use super::LintContext;
use crate::check::program::Action;
use crate::diagnostics::Diagnostic;

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let p = cx.program;
    let active = super::active_at_phase_start(p);
    for (ph, act) in p.task.phases.iter().zip(&active) {
        let is_active = |e: usize| act.get(e).copied().unwrap_or(false);
        let added = |e: usize| {
            ph.actions
                .iter()
                .any(|a| matches!(a.node, Action::Add(x) if x.0 == e))
        };
        for a in &ph.actions {
            let (e, what) = match &a.node {
                Action::Move { element, .. } => (element.0, "moves the reference of"),
                Action::Oscillate { element, .. } => (element.0, "oscillates the reference of"),
                Action::Pattern { element, .. } => (element.0, "traces a pattern with"),
                Action::Retune { element, .. } => (element.0, "retunes"),
                Action::Remove(element) if !is_active(element.0) => {
                    let name = &p.elements[element.0].name.node;
                    out.push(
                        LINT.diag(format!(
                            "phase `{}` removes `{name}`, which is not active",
                            ph.name.node
                        ))
                        .with_label(a.span, "nothing to remove")
                        .with_help("remove only elements added in an earlier phase"),
                    );
                    continue;
                }
                Action::Add(element) if is_active(element.0) => {
                    let name = &p.elements[element.0].name.node;
                    out.push(
                        LINT.diag(format!(
                            "phase `{}` adds `{name}`, which is already active",
                            ph.name.node
                        ))
                        .with_label(a.span, "already active")
                        .with_help("an element stays active until it is removed"),
                    );
                    continue;
                }
                _ => continue,
            };
            if !is_active(e) && !added(e) {
                let name = &p.elements[e].name.node;
                out.push(
                    LINT.diag(format!(
                        "phase `{}` {what} `{name}`, which is not active",
                        ph.name.node
                    ))
                    .with_label(a.span, "no effect on the robot")
                    .with_help(format!("add `{name}` in this phase or an earlier one")),
                );
            }
        }
    }
}
