//! Lint `imp::oscillation-cut`: an oscillation without a `ramp` in a phase that another phase
//! can follow, so that it stops at once when its phase ends.

use super::Lint;
use crate::diagnostics::Severity;

/// # What it does
/// Flags an `oscillate` with no `ramp` (or `ramp 0 s`) in a phase that is followed by another
/// phase (it is not the last one, or it jumps with `goto`). When a phase ends, an oscillation
/// fades out over its `ramp` back to its centre; without a ramp it stops at once.
///
/// # Why is this bad?
/// Stopping at once, the reference jumps from wherever the oscillation is (up to its amplitude
/// off centre, at full speed) back to the centre: the hand is yanked.
///
/// # Example
/// ```text
/// phase buff for 10 s { oscillate hold.reference amplitude 5 cm at 1 Hz along [0, 1, 0] }
/// phase lift for 2 s { move hold.reference by [0, 0, 10 cm] over 2 s }
/// ```
/// Use instead:
/// ```text
/// phase buff for 10 s { oscillate hold.reference amplitude 5 cm at 1 Hz along [0, 1, 0] ramp 1 s }
/// phase lift for 2 s { move hold.reference by [0, 0, 10 cm] over 2 s }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::oscillation-cut",
    severity: Severity::Warning,
    summary: "an oscillation without a ramp that its phase's end cuts off",
};

// ---- checks ----

use super::LintContext;
use crate::check::program::{Action, Outcome};
use crate::diagnostics::Diagnostic;

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let phases = &cx.program.task.phases;
    let mut seen = Vec::new();
    for (k, ph) in phases.iter().enumerate() {
        let jumps = ph
            .reactions
            .iter()
            .map(|r| &r.outcome)
            .chain(ph.then.as_ref().map(|t| &t.node))
            .any(|o| matches!(o, Outcome::Goto(_)));
        if k + 1 == phases.len() && !jumps {
            continue;
        }
        for a in &ph.actions {
            let Action::Oscillate {
                element,
                oscillation,
            } = &a.node
            else {
                continue;
            };
            // A phase of a `repeat` block stands once per pass: report it once.
            if oscillation.ramp > 0.0 || seen.contains(&a.span) {
                continue;
            }
            seen.push(a.span);
            let name = cx
                .program
                .elements
                .get(element.0)
                .map_or("", |e| e.name.node.as_str());
            out.push(
                LINT.diag(format!(
                    "the oscillation of `{name}` stops at once when phase `{}` ends: it has no ramp",
                    ph.name.node
                ))
                .with_label(a.span, "no `ramp`")
                .with_help(
                    "add `ramp 1 s`: it ramps in over that time and, when the phase ends, fades out back to its centre",
                ),
            );
        }
    }
}
