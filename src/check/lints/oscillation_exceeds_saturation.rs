//! Lint `imp::oscillation-exceeds-saturation`: an oscillation whose spring force exceeds the element's force limit.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Estimates the peak spring force of an oscillating reference as amplitude × stiffness along the oscillation direction and compares it with the element's `max_force` and with `limit force` on the element or on the sum of its arm.
///
/// # Why is this bad?
/// When the force saturates the arm no longer follows the commanded oscillation: the stroke is clipped and the behaviour is not the one designed.
///
/// # Example
/// ```text
/// element hold = cartesian(left) { stiffness 500 N/m  max_force 20 N }
/// ...
/// oscillate hold.reference amplitude 7 cm at 1 Hz along [0, 1, 0]
/// ```
/// Use instead:
/// ```text
/// element hold = cartesian(left) { stiffness 500 N/m  max_force 40 N }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::oscillation-exceeds-saturation",
    severity: Severity::Warning,
    summary: "an oscillation whose spring force exceeds the element's force limit",
};

// ---- checks ----

use super::LintContext;
use crate::check::elements::Stability;
use crate::check::program::{Action, LimitKind, LimitTarget};
use crate::diagnostics::Diagnostic;
use nalgebra::Matrix3;

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let p = cx.program;
    let mut stiffness: Vec<Option<Matrix3<f64>>> = p
        .elements
        .iter()
        .map(|e| match e.kind.stability() {
            // Only a Cartesian element's reference oscillates (in translation).
            Stability::Cartesian { stiffness, .. } => {
                Some(stiffness.fixed_view::<3, 3>(0, 0).into_owned())
            }
            Stability::Joints { .. } | Stability::Axis { .. } | Stability::NotApplicable(_) => None,
        })
        .collect();
    let mut limits: Vec<&crate::check::program::Limit> =
        p.task.limits.iter().map(|l| &l.node).collect();
    for ph in &p.task.phases {
        for a in &ph.actions {
            match &a.node {
                Action::Limit(l) => limits.push(l),
                Action::Retune { element, gains, .. } => {
                    if let (Some(slot), Some(k)) = (stiffness.get_mut(element.0), &gains.stiffness)
                        && slot.is_some()
                        && k.nrows() == 6
                    {
                        *slot = Some(k.fixed_view::<3, 3>(0, 0).into_owned());
                    }
                }
                Action::Oscillate {
                    element,
                    oscillation,
                } => {
                    let Some(Some(k)) = stiffness.get(element.0) else {
                        continue;
                    };
                    let el = &p.elements[element.0];
                    let d = oscillation.direction;
                    let force = oscillation.amplitude * (d.transpose() * k * d)[(0, 0)];
                    let arm = el.arm();
                    let mut bounds: Vec<(f64, String)> = Vec::new();
                    if let Some(f) = &el.saturation.force {
                        bounds.push((f.min_bound(), format!("`max_force` of `{}`", el.name.node)));
                    }
                    for l in &limits {
                        if l.kind != LimitKind::Force {
                            continue;
                        }
                        let hit = match l.target {
                            LimitTarget::Element(e) => e == *element,
                            LimitTarget::Sum(a) => Some(a) == arm,
                            LimitTarget::Arm(_) => false,
                        };
                        if hit {
                            bounds.push((l.value.min_bound(), "a `limit force`".to_string()));
                        }
                    }
                    if let Some((b, what)) = bounds.into_iter().min_by(|x, y| x.0.total_cmp(&y.0))
                        && force > b
                    {
                        out.push(
                                LINT.diag(format!(
                                    "oscillating `{}` needs about {force:.1} N but {what} is {b:.1} N",
                                    el.name.node
                                ))
                                .with_label(a.span, format!("amplitude × stiffness ≈ {force:.1} N"))
                                .with_help("lower the amplitude or the stiffness along the stroke, or raise the limit"),
                            );
                    }
                }
                _ => {}
            }
        }
    }
}
