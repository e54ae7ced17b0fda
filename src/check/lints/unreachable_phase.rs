//! Lint `imp::unreachable-phase`: a phase that can never start.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags phases that no run of the task can start: it follows the phases in order and every
/// jump (`when ... goto`, `on timeout`, `on done`, `then`, a task-wide guard's `goto`), from
/// the first phase; a parallel block starts the first phase of each branch, and the last phase
/// of a branch goes on to the phase after the block. A phase after
/// one that cannot end, or after a phase that always jumps elsewhere, is never reached.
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
use crate::check::program::{Outcome, Program, Trigger};
use crate::diagnostics::Diagnostic;

/// Where the task can go from each phase: `Some(k)` a phase, `None` the end of the task.
pub fn successors(program: &Program) -> Vec<Vec<Option<usize>>> {
    let active = super::active_at_phase_start(program);
    let phases = &program.task.phases;
    let n = phases.len();
    let task = &program.task;
    let exit = |k: usize, o: Option<&Outcome>| match o {
        Some(Outcome::Goto(j)) => Some(*j),
        Some(Outcome::Succeed | Outcome::Fail(_)) => None,
        None => task.next_phase(k).filter(|j| *j < n),
    };
    phases
        .iter()
        .zip(&active)
        .enumerate()
        .map(|(k, (ph, act))| {
            // A task-wide guard can end any phase.
            let mut out: Vec<Option<usize>> = task
                .guards
                .iter()
                .map(|g| exit(k, Some(&g.outcome)))
                .collect();
            for r in &ph.reactions {
                if let Trigger::When(_) = r.trigger {
                    out.push(exit(k, Some(&r.outcome)));
                }
            }
            if super::endless_phase::can_end(ph, act) {
                if ph.timeout.is_some() {
                    out.push(exit(k, ph.end_outcome(true).map(|o| o.0)));
                }
                if ph.duration.is_some() || ph.until.is_some() {
                    out.push(exit(k, ph.end_outcome(false).map(|o| o.0)));
                }
            }
            // Starting a parallel block starts the first phase of each of its branches.
            out.into_iter()
                .flat_map(|j| match j {
                    Some(j) => task.starting_with(j).into_iter().map(Some).collect(),
                    None => vec![None],
                })
                .collect()
        })
        .collect()
}

/// The phases the task starts with: the first, or every branch's first when the task opens
/// with a parallel block.
pub fn starts(program: &Program) -> Vec<usize> {
    if program.task.phases.is_empty() {
        Vec::new()
    } else {
        program.task.starting_with(0)
    }
}

/// Which phases a run of the task can start (from the first one).
pub fn reachable(succ: &[Vec<Option<usize>>], starts: &[usize]) -> Vec<bool> {
    let mut seen = vec![false; succ.len()];
    let mut stack = Vec::new();
    for &k in starts {
        if let Some(s) = seen.get_mut(k) {
            *s = true;
            stack.push(k);
        }
    }
    while let Some(k) = stack.pop() {
        for j in succ[k].iter().flatten() {
            if let Some(s) = seen.get_mut(*j)
                && !*s
            {
                *s = true;
                stack.push(*j);
            }
        }
    }
    seen
}

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let active = super::active_at_phase_start(cx.program);
    let phases = &cx.program.task.phases;
    let succ = successors(cx.program);
    let seen = reachable(&succ, &starts(cx.program));
    let stuck = phases
        .iter()
        .zip(&active)
        .position(|(p, a)| !super::endless_phase::can_end(p, a));
    for (k, ph) in phases.iter().enumerate() {
        if seen[k] {
            continue;
        }
        let d = LINT
            .diag(format!("phase `{}` can never start", ph.name.node))
            .with_label(ph.name.span, "unreachable");
        let d = match stuck.filter(|s| *s < k && seen[*s]) {
            Some(s) => d
                .with_label(phases[s].name.span, "this earlier phase never ends")
                .with_help("give the earlier phase a duration, an end condition or a timeout"),
            None => d.with_help(
                "no phase goes on to it: the phase before it always jumps elsewhere (`goto`, `succeed`, `fail`) and no `goto` names it",
            ),
        };
        out.push(d);
    }
}
