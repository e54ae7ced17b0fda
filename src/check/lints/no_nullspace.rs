//! Lint `imp::no-nullspace`: a nullspace element on an arm with no joint left over by its task.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a `nullspace(ARM)` element on an arm that has no more joints than the task-space
/// dimensions its Cartesian elements take (six: the nullspace is projected out of the tip's full
/// 6-D task Jacobian).
///
/// # Why is this bad?
/// On such an arm the nullspace of the task is empty (away from singularities), so the element
/// produces no torque at all: the posture it was meant to hold is not held, silently.
///
/// # Example
/// ```text
/// robot ur5 = urdf("package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf") {
///     arm arm1 = chain(base_link -> tool0)
/// }
/// element hold = cartesian(arm1) { stiffness 300 N/m }
/// element posture = nullspace(arm1) { stiffness 1 Nm/rad }
/// ```
/// Use instead:
/// ```text
/// element posture = joint(arm1) { stiffness 1 Nm/rad }
/// ```
/// (a joint spring competes with the task instead of staying out of it), or run the nullspace
/// element on a redundant arm (seven or more joints).
pub const LINT: Lint = Lint {
    code: "imp::no-nullspace",
    severity: Severity::Warning,
    summary: "a nullspace element on an arm with no redundant joint",
};

/// The task-space dimensions a nullspace element projects out (all six tip axes).
pub const TASK_DIMS: usize = 6;

// ---- checks ----

use super::LintContext;
use crate::check::elements::Hold;
use crate::diagnostics::Diagnostic;

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let p = cx.program;
    for e in &p.elements {
        let Hold::Nullspace { arm: ns_arm } = e.kind.hold() else {
            continue;
        };
        let Some(arm) = p.robot.arms.get(ns_arm.0) else {
            continue;
        };
        let n = arm.num_dof;
        if n == 0 || n > TASK_DIMS {
            continue;
        }
        let cartesian: Vec<&str> = p
            .elements
            .iter()
            .filter(|c| matches!(c.kind.hold(), Hold::Tip { arm, .. } if arm == ns_arm))
            .map(|c| c.name.node.as_str())
            .collect();
        let task = match cartesian.first() {
            Some(c) => format!("the {TASK_DIMS}-D task of `{c}`"),
            None => format!("the {TASK_DIMS}-D task at its tip"),
        };
        out.push(
            LINT.diag(format!(
                "`{}` has no nullspace to act in: arm `{}` has {n} joints, all taken by {task}",
                e.name.node, arm.name.node
            ))
            .with_label(e.name.span, "produces no torque on this arm")
            .with_help(format!(
                "use a `joint({})` element for the posture, or a nullspace element on an arm with more than {TASK_DIMS} joints",
                arm.name.node
            )),
        );
    }
}
