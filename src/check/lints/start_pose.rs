//! Lint `imp::start-pose`: an arm the simulator would start outside or near a joint limit, or
//! near a singularity while a Cartesian element holds its start pose.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Looks at each arm without a `start ARM = [..]`: the simulator starts it with all joints at
/// zero. It warns when that configuration is outside a joint's limits, when a joint is within 1%
/// of its range from a limit (a zero that is a limit), or when an element added in the first
/// phase holds `reference start` and the arm's Jacobian there is near singular: a condition
/// number above 1000, the angular rows scaled by the arm's reach. A straight arm, the zero pose
/// of many URDFs, is exactly singular (a condition number of 10⁶ or more); Baxter's zero pose,
/// about 120 with its elbow 1.9% of its range from the limit, is not flagged. A `start` line
/// written out says the pose is meant (its limits are checked as `imp::invalid-value`). The help
/// gives the start pose `imp urdf` suggests for the chain.
///
/// # Why is this bad?
/// Out of its limits the simulated arm is pushed back at once, and a real one refuses to move.
/// Near a singularity a Cartesian spring needs large joint motion for small tip motion: the arm
/// moves far and slowly, or stops short. Many URDFs' zero pose is one: the Franka Panda's q = 0
/// stands straight up, outside joint 4's limits.
///
/// # Example
/// ```text
/// robot panda = urdf("package://example-robot-data/robots/panda_description/urdf/panda.urdf") {
///     arm hand = chain(panda_link0 -> panda_hand_tcp)
/// }
/// element hold = cartesian(hand) { stiffness 500 N/m  reference start }
/// ```
/// Use instead:
/// ```text
/// robot panda = urdf("package://example-robot-data/robots/panda_description/urdf/panda.urdf") {
///     arm hand = chain(panda_link0 -> panda_hand_tcp)
///     start hand = [0, -0.785, 0, -2.356, 0, 1.571, 0.785] rad
/// }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::start-pose",
    severity: Severity::Warning,
    summary: "an arm that starts outside or near a joint limit, or near a singularity",
};

/// How close to a limit, as a share of the joint's range, counts as near it.
pub const NEAR_LIMIT: f64 = 0.01;
/// The Jacobian condition number above which a start pose counts as near a singularity.
pub const NEAR_SINGULAR: f64 = 1000.0;

// ---- checks ----

use super::LintContext;
use crate::check::elements::Reference;
use crate::check::program::{Action, Arm, ArmId, Program, RefBase};
use crate::diagnostics::Diagnostic;
use crate::model::Model;
use crate::model::survey::{start_quality, suggest_start};

/// Whether an element on `arm` that the first phase adds holds the tip pose it starts at
/// (`reference start`): it then holds the pose the arm starts in.
fn holds_start(p: &Program, arm: ArmId) -> bool {
    let Some(first) = p.task.phases.first() else {
        return false;
    };
    first.actions.iter().any(|a| {
        let Action::Add(id) = &a.node else {
            return false;
        };
        p.elements.get(id.0).is_some_and(|e| {
            e.kind.arm() == Some(arm)
                && matches!(e.kind.reference(), Reference::Pose(r) if r.base == RefBase::Start)
        })
    })
}

/// The help line: the start pose `imp urdf` suggests for this arm's chain.
fn suggestion(model: &Model, arm: &Arm) -> String {
    let pose = model
        .chain(&arm.base.node, &arm.tip.node)
        .ok()
        .and_then(|c| suggest_start(model, &c));
    match pose {
        Some(s) => {
            let q: Vec<String> = s.q.iter().map(|v| format!("{v:.3}")).collect();
            let p = s.tip_position;
            format!(
                "`imp urdf` suggests `start {} = [{}] rad` (tip at [{:.3}, {:.3}, {:.3}] m, condition number {:.1}); write a `start` line to say which pose is meant",
                arm.name.node,
                q.join(", "),
                p[0],
                p[1],
                p[2],
                s.condition
            )
        }
        None => format!(
            "give arm `{}` a `start` pose inside its limits",
            arm.name.node
        ),
    }
}

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let Some(model) = cx.model else {
        return;
    };
    let p = cx.program;
    for (i, arm) in p.robot.arms.iter().enumerate() {
        // A `start` written out says which pose is meant; its limits are `imp::invalid-value`'s.
        if arm.start_written {
            continue;
        }
        let Ok(chain) = model.chain(&arm.base.node, &arm.tip.node) else {
            continue;
        };
        let q = vec![0.0; chain.num_dofs()];
        let span = arm.span;
        let how = format!(
            "arm `{}` has no `start`, so the simulator starts it at q = 0,",
            arm.name.node
        );
        let quality = start_quality(model, &chain, &q);
        let joint = |k: usize| {
            let j = model.dof_joint(chain.dofs()[k]);
            (j.name.clone(), j.limits.lower, j.limits.upper)
        };
        let message = match quality.closest_joint {
            Some(k) if quality.limit_margin < 0.0 => {
                let (name, lo, hi) = joint(k);
                Some(format!(
                    "{how} outside joint `{name}`'s limits [{lo:.3}, {hi:.3}] (at {:.3})",
                    q[k]
                ))
            }
            Some(k) if quality.limit_margin < NEAR_LIMIT => {
                let (name, lo, hi) = joint(k);
                Some(format!(
                    "{how} next to joint `{name}`'s limit [{lo:.3}, {hi:.3}] (at {:.3})",
                    q[k]
                ))
            }
            _ if holds_start(p, ArmId(i)) && quality.condition > NEAR_SINGULAR => Some(format!(
                "{how} near a singularity (Jacobian condition number {}), where an element holds `reference start`",
                if quality.condition.is_finite() {
                    format!("{:.0}", quality.condition)
                } else {
                    "infinite".to_string()
                }
            )),
            _ => None,
        };
        if let Some(m) = message {
            out.push(
                LINT.diag(m)
                    .with_label(span, "the start configuration")
                    .with_help(suggestion(model, arm)),
            );
        }
    }
}
