//! Lint `imp::gain-jump`: a gain change at a phase boundary without interpolation.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a `retune` of an element that is already active and has no `over DURATION`.
///
/// # Why is this bad?
/// A sudden stiffness change with a non-zero spring deflection is a force step: the arm jerks, and on hardware this excites the joint elasticity.
///
/// # Example
/// ```text
/// retune hold { stiffness 200 N/m }
/// ```
/// Use instead:
/// ```text
/// retune hold { stiffness 200 N/m } over 1 s
/// ```
pub const LINT: Lint = Lint {
    code: "imp::gain-jump",
    severity: Severity::Warning,
    summary: "a gain change at a phase boundary without interpolation",
};

// ---- checks ----

use super::LintContext;
use crate::check::elements::GainKind;
use crate::check::program::Action;
use crate::diagnostics::Diagnostic;

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let active = super::active_at_phase_start(cx.program);
    for (ph, act) in cx.program.task.phases.iter().zip(&active) {
        for a in &ph.actions {
            if let Action::Retune {
                element,
                over: None,
                ..
            } = &a.node
                && act.get(element.0).copied().unwrap_or(false)
                // A force element's target is no gain: its admittance loop smooths a step.
                && cx.program.elements[element.0].kind.gains() != GainKind::Force
            {
                let name = &cx.program.elements[element.0].name.node;
                out.push(
                        LINT.diag(format!("the gains of `{name}` change at once at the start of phase `{}`", ph.name.node))
                            .with_label(a.span, "no interpolation")
                            .with_help("add `over DURATION` to blend the gains, as in `retune hold { ... } over 1 s`"),
                    );
            }
        }
    }
}
