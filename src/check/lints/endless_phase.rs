//! Lint `imp::endless-phase`: a phase with no way to end.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a phase that has no `for`, no `until`, no `timeout` and no `when`, or whose only end condition waits on an element that is not active in that phase (its distance or settling never changes).
///
/// # Why is this bad?
/// The task gets stuck in this phase; every later phase is dead code.
///
/// # Example
/// ```text
/// phase hold { add hold }
/// ```
/// Use instead:
/// ```text
/// phase hold for 10 s { add hold }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::endless-phase",
    severity: Severity::Warning,
    summary: "a phase with no way to end",
};

// ---- checks ----

use super::LintContext;
use crate::check::program::{Action, Condition, Phase};
use crate::diagnostics::Diagnostic;

/// Whether `phase` can end, given which elements are active while it runs.
pub fn can_end(phase: &Phase, active: &[bool]) -> bool {
    if phase.duration.is_some() || phase.timeout.is_some() {
        return true;
    }
    let mut during = active.to_vec();
    for a in &phase.actions {
        if let Action::Add(e) = &a.node
            && let Some(x) = during.get_mut(e.0)
        {
            *x = true;
        }
    }
    fn possible(c: &Condition, during: &[bool]) -> bool {
        match c {
            Condition::Any(list) => list.iter().any(|c| possible(&c.node, during)),
            Condition::All(list) => list.iter().all(|c| possible(&c.node, during)),
            // `not C` holds while C cannot, and C may later fail: assume it can end.
            Condition::Not(_) | Condition::Elapsed(_) => true,
            Condition::Time(_) | Condition::Probe { .. } => true,
            // What comes from outside can always change.
            Condition::InputTrue(_) | Condition::InputCompare { .. } | Condition::Stale(_) => true,
            Condition::Distance { element, .. } | Condition::Settled { element, .. } => {
                during.get(element.0).copied().unwrap_or(false)
            }
        }
    }
    phase.conditions().any(|c| possible(&c.node, &during))
}

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let active = super::active_at_phase_start(cx.program);
    let task = &cx.program.task;
    for (k, (ph, act)) in task.phases.iter().zip(&active).enumerate() {
        // In a `parallel race` a branch may be endless: another branch ends the block.
        let racing = task
            .branch_of(k)
            .is_some_and(|(bi, _)| task.blocks[bi].race);
        if racing || can_end(ph, act) {
            continue;
        }
        let d = if ph.until.is_some() {
            LINT.diag(format!(
                "phase `{}` waits on an element that is not active",
                ph.name.node
            ))
            .with_label(
                ph.until.as_ref().map_or(ph.name.span, |u| u.span),
                "this can never become true",
            )
            .with_help("add the element in this phase or before it, or give the phase a `timeout`")
        } else {
            LINT.diag(format!("phase `{}` has no way to end", ph.name.node))
                .with_label(ph.name.span, "no `for`, `until` or `timeout`")
                .with_help("add `for DURATION`, `until CONDITION` or `timeout DURATION`")
        };
        out.push(d);
    }
}
