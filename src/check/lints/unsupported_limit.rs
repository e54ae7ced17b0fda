//! Lint `imp::unsupported-limit`: a limit whose kind does not apply to its target.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a `limit`, at task level or in a phase, whose kind the runtime cannot apply to what it
/// names: `force`, `torque` and `force_rate` limit the summed wrench at an arm's tip
/// (`sum(ARM)`); `joint_torque` and `joint_torque_rate` limit an arm's joint torques (`ARM`); a
/// limit on one element must be one its law has (`force` or `torque` on a `cartesian`, `force`
/// on a `spring`, `wall` or `field`, `joint_torque` on a `joint`).
///
/// # Why is this bad?
/// `imp check` would pass a script that `imp compile` and `imp run` then refuse, and a reader
/// would believe the limit protects the robot.
///
/// # Example
/// ```text
/// limit force_rate 200 N/s on hold      # hold is a cartesian element
/// ```
/// Use instead (the rate of change of the force the whole arm exerts at its tip):
/// ```text
/// limit force_rate 200 N/s on sum(left)
/// ```
pub const LINT: Lint = Lint {
    code: "imp::unsupported-limit",
    severity: Severity::Error,
    summary: "a limit whose kind does not apply to its target",
};

// ---- checks ----

use super::LintContext;
use crate::check::program::{Action, Limit, LimitKind, LimitTarget, Program};
use crate::diagnostics::Diagnostic;
use crate::span::Span;

/// The script keyword of a limit kind.
fn keyword(kind: LimitKind) -> &'static str {
    match kind {
        LimitKind::Force => "force",
        LimitKind::Torque => "torque",
        LimitKind::JointTorque => "joint_torque",
        LimitKind::JointTorqueRate => "joint_torque_rate",
        LimitKind::ForceRate => "force_rate",
    }
}

fn list(kinds: &[LimitKind]) -> String {
    if kinds.is_empty() {
        return "no limits".into();
    }
    let words: Vec<String> = kinds.iter().map(|k| format!("`{}`", keyword(*k))).collect();
    words.join(", ")
}

const ON_SUM: &[LimitKind] = &[LimitKind::Force, LimitKind::Torque, LimitKind::ForceRate];
const ON_ARM: &[LimitKind] = &[LimitKind::JointTorque, LimitKind::JointTorqueRate];

fn check(program: &Program, limit: &Limit, span: Span, out: &mut Vec<Diagnostic>) {
    let arm = |a: usize| {
        program
            .robot
            .arms
            .get(a)
            .map_or("?", |x| x.name.node.as_str())
    };
    let (accepted, what) = match limit.target {
        LimitTarget::Sum(a) => (ON_SUM, format!("`sum({})`", arm(a.0))),
        LimitTarget::Arm(a) => (ON_ARM, format!("arm `{}`", arm(a.0))),
        LimitTarget::Element(e) => match program.elements.get(e.0) {
            Some(el) => (
                el.kind.limits(),
                format!("the `{}` element `{}`", el.kind.keyword(), el.name.node),
            ),
            None => return,
        },
    };
    if accepted.contains(&limit.kind) {
        return;
    }
    let suggestion = match limit.kind {
        LimitKind::Force | LimitKind::Torque | LimitKind::ForceRate => "`on sum(ARM)`",
        LimitKind::JointTorque | LimitKind::JointTorqueRate => "`on ARM`",
    };
    out.push(
        LINT.diag(format!(
            "a `{}` limit does not apply to {what}",
            keyword(limit.kind)
        ))
        .with_label(span, format!("{what} takes {}", list(accepted)))
        .with_help(format!(
            "put the `{}` limit {suggestion}, or use a limit kind its target has",
            keyword(limit.kind)
        )),
    );
}

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let task = &cx.program.task;
    for lim in &task.limits {
        check(cx.program, &lim.node, lim.span, out);
    }
    for a in task.phases.iter().flat_map(|ph| &ph.actions) {
        if let Action::Limit(limit) = &a.node {
            check(cx.program, limit, a.span, out);
        }
    }
}
