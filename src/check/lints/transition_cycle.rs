//! Lint `imp::transition-cycle`: phases that jump back to each other with nothing to stop them.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags a cycle of phases (a `goto` back to an earlier phase, or to itself) in which no phase
/// has a `timeout` whose end leaves the cycle.
///
/// # Why is this bad?
/// Nothing bounds how often the cycle runs: unless a condition happens to hold, the task runs
/// forever.
///
/// # Example
/// ```text
/// phase out for 1 s { move hold.reference by [0, 5 cm, 0] over 1 s }
/// phase back for 1 s { move hold.reference by [0, -5 cm, 0] over 1 s } then goto out
/// ```
/// Use instead (a timeout that leaves the cycle):
/// ```text
/// phase out for 1 s { move hold.reference by [0, 5 cm, 0] over 1 s }
/// phase back until distance(hold) < 1 cm timeout 5 s {
///     move hold.reference by [0, -5 cm, 0] over 1 s
///     on done goto out
///     on timeout fail "the hand did not come back"
/// }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::transition-cycle",
    severity: Severity::Warning,
    summary: "phases that can jump back to each other forever",
};

// ---- checks ----

use super::LintContext;
use super::unreachable_phase::{reachable, starts, successors};
use crate::diagnostics::Diagnostic;

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let phases = &cx.program.task.phases;
    let succ = successors(cx.program);
    let n = succ.len();
    let seen = reachable(&succ, &starts(cx.program));
    // reach[i][j]: phase j can follow phase i (after one or more transitions).
    let mut reach = vec![vec![false; n]; n];
    for i in 0..n {
        let mut stack: Vec<usize> = succ[i].iter().flatten().copied().collect();
        while let Some(j) = stack.pop() {
            if j < n && !reach[i][j] {
                reach[i][j] = true;
                stack.extend(succ[j].iter().flatten().copied());
            }
        }
    }
    let mut done = vec![false; n];
    for i in 0..n {
        if done[i] || !seen[i] || !reach[i][i] {
            continue;
        }
        let cycle: Vec<usize> = (0..n).filter(|&j| reach[i][j] && reach[j][i]).collect();
        cycle.iter().for_each(|&j| done[j] = true);
        let leaves = |k: usize| {
            let ph = &phases[k];
            ph.timeout.is_some() && {
                let to = match ph.end_outcome(true).map(|o| o.0) {
                    Some(crate::check::program::Outcome::Goto(j)) => Some(*j),
                    Some(_) => None,
                    None => cx.program.task.next_phase(k),
                };
                to.is_none_or(|j| !cycle.contains(&j))
            }
        };
        if cycle.iter().any(|&k| leaves(k)) {
            continue;
        }
        let names: Vec<String> = cycle
            .iter()
            .map(|&k| format!("`{}`", phases[k].name.node))
            .collect();
        let mut d = LINT
            .diag(format!("phases {} can repeat forever", names.join(" → ")))
            .with_label(phases[i].name.span, "the cycle starts here");
        for &k in cycle.iter().skip(1) {
            d = d.with_label(phases[k].name.span, "in the cycle");
        }
        out.push(d.with_help(
            "give a phase of the cycle a `timeout` whose end leaves it (`on timeout fail \"...\"`, `on timeout goto PHASE`)",
        ));
    }
}
