//! Lint `imp::early-arrival`: a phase that moves a reference and ends when the tip is near it.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a phase that moves an element's reference over a time (`move E.reference ... over T`
/// or `at SPEED`) and ends, or reacts, when the tip is near that reference (`distance(E) < D` or
/// `settled(E)`, alone, or as one side of an `or`, or with only other such conditions).
///
/// # Why is this bad?
/// The reference moves away from where it is, and the tip follows it closely: the distance is
/// small, and the arm settled, from the phase's first tick, so the phase ends at once and the
/// move never happens. What is meant is usually arrival at the end of the move.
///
/// # Example
/// ```text
/// phase lift until distance(hold) < 5 mm timeout 3 s { move hold.reference by [0, 0, 5 cm] over 1 s }
/// ```
/// Use instead:
/// ```text
/// phase lift until time > 1 s and distance(hold) < 5 mm timeout 3 s { move hold.reference by [0, 0, 5 cm] over 1 s }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::early-arrival",
    severity: Severity::Warning,
    summary: "a phase that ends when the tip is near a reference the phase only starts to move",
};

// ---- checks ----

use super::LintContext;
use crate::check::program::{Action, Condition, ElementId, Timing};
use crate::diagnostics::Diagnostic;
use crate::span::Spanned;

/// The element whose nearness makes `c` hold from the first tick, when every way `c` can hold
/// at the start is such nearness to an element in `moved`.
fn at_once(c: &Condition, moved: &[ElementId]) -> Option<ElementId> {
    match c {
        Condition::Distance { element, .. } | Condition::Settled { element, .. } => {
            moved.contains(element).then_some(*element)
        }
        Condition::Any(list) => list.iter().find_map(|c| at_once(&c.node, moved)),
        Condition::All(list) => {
            let all: Option<Vec<ElementId>> =
                list.iter().map(|c| at_once(&c.node, moved)).collect();
            all.and_then(|v| v.first().copied())
        }
        _ => None,
    }
}

fn flag(cx: &LintContext, phase: &str, c: &Spanned<Condition>, e: ElementId) -> Diagnostic {
    let name = cx
        .program
        .elements
        .get(e.0)
        .map_or("the element", |el| el.name.node.as_str());
    LINT.diag(format!(
        "phase `{phase}` moves `{name}`'s reference and waits for the tip to be near it: on a settled arm that holds at its first tick"
    ))
    .with_label(
        c.span,
        "the reference sets off from where it is, and the tip follows it",
    )
    .with_help(format!(
        "to wait for arrival at the end of the move, add the move's time: `until time > T and ...`, or compare the tip with the target (`tip_position(...)`); `# allow({})` if this is meant",
        LINT.code
    ))
}

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    for ph in &cx.program.task.phases {
        let moved: Vec<ElementId> = ph
            .actions
            .iter()
            .filter_map(|a| match &a.node {
                Action::Move { element, motion } if motion.timing != Timing::Instant => {
                    Some(*element)
                }
                _ => None,
            })
            .collect();
        if moved.is_empty() {
            continue;
        }
        for c in ph.conditions() {
            if let Some(e) = at_once(&c.node, &moved) {
                out.push(flag(cx, &ph.name.node, c, e));
            }
        }
    }
}
