//! Lint `imp::force-unreachable`: a force element whose target cannot be sensed or reached.

use super::Lint;
use crate::diagnostics::Severity;

/// # What it does
/// Flags a force element that cannot do its job:
/// - its arm has no force reading where the script says where the run's readings come from: a
///   `bridge ros2 { ... }` block that names no `wrench_topic` for the arm (the simulator always
///   has a tip sensor; a run on a backend without one stops before anything moves);
/// - its target is beyond a force limit on the arm's sum (`limit force N on sum(ARM)`) or on the
///   element it drives, along its direction.
///
/// # Why is this bad?
/// Without a reading the element would move the reference at its full speed until `max_travel`,
/// pressing as hard as the spring allows; beyond the limit, the saturation clips the force
/// and the target is never reached, so the reference runs to `max_travel` instead.
///
/// # Example
/// ```text
/// limit force 8 N on sum(hand)
/// element press = force(hold) { target 10 N  direction [0, 0, -1]  admittance 5 mm/s/N }
/// ```
/// Use instead:
/// ```text
/// limit force 20 N on sum(hand)
/// ```
pub const LINT: Lint = Lint {
    code: "imp::force-unreachable",
    severity: Severity::Error,
    summary: "a force element with no force reading, or a target beyond a force limit",
};

// ---- checks ----

use super::LintContext;
use crate::check::program::{Action, ElementKind, LimitKind, LimitTarget, LimitValue};
use crate::diagnostics::Diagnostic;
use nalgebra::Vector3;

/// The largest force along unit `d` that `v` allows.
fn bound_along(v: &LimitValue, d: &Vector3<f64>) -> f64 {
    match v {
        LimitValue::Norm(n) => *n,
        LimitValue::PerAxis(a) if a.len() == 3 => (0..3)
            .filter(|i| d[*i].abs() > 1e-12)
            .map(|i| a[i] / d[i].abs())
            .fold(f64::INFINITY, f64::min),
        LimitValue::PerAxis(_) => f64::INFINITY,
    }
}

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let p = cx.program;
    let limits =
        p.task
            .limits
            .iter()
            .map(|l| (&l.node, l.span))
            .chain(p.task.phases.iter().flat_map(|ph| {
                ph.actions.iter().filter_map(|a| match &a.node {
                    Action::Limit(l) => Some((l, a.span)),
                    _ => None,
                })
            }));
    let limits: Vec<_> = limits.filter(|(l, _)| l.kind == LimitKind::Force).collect();
    for e in &p.elements {
        let ElementKind::ForceTracking(fe) = &e.kind else {
            continue;
        };
        let arm = p
            .robot
            .arms
            .get(fe.arm.0)
            .map_or("", |a| a.name.node.as_str());
        if let Some(b) = &p.robot.bridge
            && !b.wrench_topics.iter().any(|(a, _)| a == arm)
        {
            out.push(
                LINT.diag(format!(
                    "force element `{}` reads arm `{arm}`'s tip force, but the bridge block names no wrench topic for it",
                    e.name.node
                ))
                .with_label(e.name.span, "needs a force/torque reading")
                .with_help(format!(
                    "add `wrench_topic {arm} = \"/TOPIC\"` (a geometry_msgs/WrenchStamped) to the bridge block"
                )),
            );
        }
        for (l, span) in &limits {
            let on_it = match l.target {
                LimitTarget::Sum(a) => a == fe.arm,
                LimitTarget::Element(x) => x == fe.element,
                LimitTarget::Arm(_) => false,
            };
            let bound = bound_along(&l.value, &fe.direction);
            if on_it && fe.target > bound + 1e-9 {
                out.push(
                    LINT.diag(format!(
                        "force element `{}` aims for {} N, but a force limit allows {bound:.3} N along its direction",
                        e.name.node, fe.target
                    ))
                    .with_label(fe.target_span, "beyond the limit")
                    .with_label(*span, "the limit")
                    .with_help("lower the target, or raise the limit"),
                );
            }
        }
    }
}
