//! Lint `imp::unsupported-limit`: a limit the language accepts but the runtime cannot apply.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a `force_rate` limit, at task level or in a phase. The language accepts it, but the
/// controller has no limit on the rate of change of a Cartesian force.
///
/// # Why is this bad?
/// `imp check` would pass a script that `imp compile` and `imp run` then refuse
/// (`imp::compile-limit`), and a reader would believe the limit protects the robot.
///
/// # Example
/// ```text
/// limit force_rate 200 N/s on sum(left)
/// ```
/// Use instead (a rate limit on the arm's joint torques):
/// ```text
/// limit joint_torque_rate 500 Nm/s on left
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

fn check(limit: &Limit, span: Span, out: &mut Vec<Diagnostic>) {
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
        check(&lim.node, lim.span, out);
    }
    for a in task.phases.iter().flat_map(|ph| &ph.actions) {
        if let Action::Limit(limit) = &a.node {
            check(limit, a.span, out);
        }
    }
}
