//! Lint `imp::unreachable-phase`: a phase that can never start.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags phases that come after a phase that cannot end.
///
/// # Why is this bad?
/// Their statements never run, which usually means the task does not do what it says.
///
/// # Example
/// ```text
/// phase hold { add hold }
/// phase leave for 2 s { remove hold }
/// ```
/// Use instead:
/// ```text
/// phase hold for 5 s { add hold }
/// phase leave for 2 s { remove hold }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::unreachable-phase",
    severity: Severity::Warning,
    summary: "a phase that can never start",
};

// ---- checks ----

use super::LintContext;
use crate::diagnostics::Diagnostic;

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let active = super::active_at_phase_start(cx.program);
    let phases = &cx.program.task.phases;
    let Some(stuck) = phases
        .iter()
        .zip(&active)
        .position(|(p, a)| !super::endless_phase::can_end(p, a))
    else {
        return;
    };
    for ph in &phases[stuck + 1..] {
        out.push(
            LINT.diag(format!("phase `{}` can never start", ph.name.node))
                .with_label(ph.name.span, "unreachable")
                .with_label(phases[stuck].name.span, "this earlier phase never ends")
                .with_help("give the earlier phase a duration, an end condition or a timeout"),
        );
    }
}
