//! Lint `imp::reference-jump`: a reference that jumps when an element starts or moves.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a `move` with no `over` or `at` on an active element, an element added with a reference that is not where the arm is (a fixed pose, a scene point, or an offset from its start or another reference), and an oscillation with a phase offset but no `ramp` (it starts away from its centre).
///
/// # Why is this bad?
/// A jumping reference is a force step of stiffness × jump; the arm lunges towards the new reference.
///
/// # Example
/// ```text
/// element push_y = cartesian(left) { stiffness 40 N/m  reference start + [0, 10 cm, 0] }
/// ...
/// add push_y
/// ```
/// Use instead:
/// ```text
/// element push_y = cartesian(left) { stiffness 40 N/m  reference start }
/// ...
/// add push_y
/// move push_y.reference by [0, 10 cm, 0] over 2 s
/// ```
pub const LINT: Lint = Lint {
    code: "imp::reference-jump",
    severity: Severity::Warning,
    summary: "a reference that jumps when an element starts or moves",
};

// ---- checks ----

use super::LintContext;
use crate::check::elements::Reference;
use crate::check::program::{Action, RefBase, Timing};
use crate::diagnostics::Diagnostic;

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let active = super::active_at_phase_start(cx.program);
    for (ph, act) in cx.program.task.phases.iter().zip(&active) {
        for a in &ph.actions {
            match &a.node {
                Action::Move { element, motion }
                    if motion.timing == Timing::Instant
                        && act.get(element.0).copied().unwrap_or(false) =>
                {
                    let name = &cx.program.elements[element.0].name.node;
                    out.push(
                        LINT.diag(format!(
                            "the reference of `{name}` jumps in phase `{}`",
                            ph.name.node
                        ))
                        .with_label(a.span, "no `over` or `at`")
                        .with_help("add `over DURATION` or `at SPEED` to the move"),
                    );
                }
                Action::Oscillate {
                    element,
                    oscillation,
                } if oscillation.ramp == 0.0 && oscillation.phase_offset.sin().abs() > 1e-6 => {
                    let name = &cx.program.elements[element.0].name.node;
                    let jump = oscillation.amplitude * oscillation.phase_offset.sin().abs();
                    out.push(
                        LINT.diag(format!(
                            "the oscillation of `{name}` starts {:.1} mm off its centre",
                            jump * 1000.0
                        ))
                        .with_label(a.span, "a phase offset without a ramp jumps at the start")
                        .with_help("add `ramp DURATION` so the amplitude grows from zero"),
                    );
                }
                Action::Add(element) => {
                    let Some(el) = cx.program.elements.get(element.0) else {
                        continue;
                    };
                    // Only pose references are checked; joint references and kinds without a
                    // reference are not.
                    let reference = match el.kind.reference() {
                        Reference::Pose(r) => r,
                        Reference::Joint(_) | Reference::None => continue,
                    };
                    let why = match &reference.base {
                        RefBase::Fixed(_) => {
                            Some("its reference is a fixed pose, not where the arm is")
                        }
                        RefBase::ObjectPoint { .. } => {
                            Some("its reference is a point of a scene object")
                        }
                        _ if reference.offset.norm() > 1e-9 => {
                            Some("its reference is offset from where it starts")
                        }
                        _ => None,
                    };
                    if let Some(why) = why {
                        let mut d = LINT
                            .diag(format!(
                                "adding `{}` makes its reference jump",
                                el.name.node
                            ))
                            .with_label(a.span, why);
                        if let Some(s) = cx.spans.reference.get(&element.0) {
                            d = d.with_label(*s, "reference defined here");
                        }
                        out.push(d.with_help("start from `start` (or the other reference) and `move ... over DURATION` to the target"));
                    }
                }
                _ => {}
            }
        }
    }
}
