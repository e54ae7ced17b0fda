//! Lint `imp::unsupported-limit`: a limit the language accepts but the runtime cannot apply.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a `limit` written inside a phase, and a `force_rate` limit anywhere. The language
/// accepts both, but the controller's limits are fixed when it is built, for the whole task,
/// and it has no limit on the rate of change of a Cartesian force.
///
/// # Why is this bad?
/// `imp check` would pass a script that `imp compile` and `imp run` then refuse
/// (`imp::compile-limit`), and a reader would believe the limit protects the robot.
///
/// # Example
/// ```text
/// phase press for 5 s {
///     add hold
///     limit force 40 N on hold
/// }
/// ```
/// Use instead (at task level, where limits hold throughout):
/// ```text
/// task wipe {
///     limit force 40 N on hold
///     phase press for 5 s { add hold }
/// }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::unsupported-limit",
    severity: Severity::Error,
    summary: "a limit the runtime cannot apply",
};

// ---- checks ----

use super::LintContext;
use crate::check::program::{Action, Limit, LimitKind};
use crate::diagnostics::Diagnostic;
use crate::span::Span;

fn check_rate(limit: &Limit, span: Span, out: &mut Vec<Diagnostic>) {
    if limit.kind == LimitKind::ForceRate {
        out.push(
            LINT.diag("the runtime has no limit on the rate of change of a Cartesian force")
                .with_label(span, "`force_rate` is not applied")
                .with_help(
                    "limit the joint torques' rate instead: `limit joint_torque_rate 500 Nm/s on ARM`",
                ),
        );
    }
}

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let task = &cx.program.task;
    for lim in &task.limits {
        check_rate(&lim.node, lim.span, out);
    }
    for ph in &task.phases {
        for a in &ph.actions {
            let Action::Limit(limit) = &a.node else {
                continue;
            };
            out.push(
                LINT.diag(format!(
                    "limits inside phase `{}` are not supported by the runtime",
                    ph.name.node
                ))
                .with_label(a.span, "a limit in a phase")
                .with_help(format!(
                    "move it to the top of task `{}`, where limits hold throughout the task",
                    task.name.node
                )),
            );
            check_rate(limit, a.span, out);
        }
    }
}
