//! Lint `imp::capture-before-set`: a captured value used where it may not have been taken yet.

use super::Lint;
use crate::diagnostics::Severity;

/// # What it does
/// Follows every way the task can go from its first phase (the next phase, `goto`, `then`,
/// `when` reactions, timeouts, the passes of `repeat` and the exits of `repeat until`) and
/// flags a use of a capture in a phase that some path reaches before any phase on it took the
/// capture. A capture written plainly is taken when its phase ends; `at start` when it starts,
/// so the same phase may use it.
///
/// # Why is this bad?
/// The value does not exist yet on that path: a move would go to the tip's current pose and a
/// condition would never hold, silently.
///
/// # Example
/// ```text
/// phase touch until tip_force(hand).z > 3 N timeout 6 s {
///     move hold.reference to touched + [0, 0, 2 cm] over 1 s
///     capture touched = tip_pose(hand)
/// }
/// ```
/// Use instead:
/// ```text
/// phase touch until tip_force(hand).z > 3 N timeout 6 s {
///     move hold.reference by [0, 0, -5 cm] over 5 s
///     capture touched = tip_pose(hand)
/// }
/// phase hover for 2 s { move hold.reference to touched + [0, 0, 2 cm] over 1 s }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::capture-before-set",
    severity: Severity::Error,
    summary: "a captured value used where it may not have been taken yet",
};

// ---- checks ----

use super::LintContext;
use crate::check::program::{Action, CaptureId, Condition, MoveTarget, Phase, PoseRef, RefBase};
use crate::diagnostics::Diagnostic;
use crate::span::Span;

/// The captures `phase` takes: (at start, at end).
fn taken(phase: &Phase, n: usize) -> (Vec<bool>, Vec<bool>) {
    let (mut start, mut end) = (vec![false; n], vec![false; n]);
    for a in &phase.actions {
        if let Action::Capture { capture, at_start } = a.node
            && capture.0 < n
        {
            if at_start {
                start[capture.0] = true;
            } else {
                end[capture.0] = true;
            }
        }
    }
    (start, end)
}

fn in_ref(r: &PoseRef, span: Span, out: &mut Vec<(CaptureId, Span)>) {
    if let RefBase::Capture { capture, .. } = r.base {
        out.push((capture, span));
    }
}

fn in_condition(c: &Condition, span: Span, out: &mut Vec<(CaptureId, Span)>) {
    match c {
        Condition::Any(cs) | Condition::All(cs) => {
            cs.iter().for_each(|c| in_condition(&c.node, c.span, out))
        }
        Condition::Not(c) => in_condition(&c.node, c.span, out),
        Condition::Probe {
            relative: Some(r), ..
        } => out.push((r.capture, span)),
        _ => {}
    }
}

/// Every use of a capture in `phase`, with its span.
fn uses(phase: &Phase) -> Vec<(CaptureId, Span)> {
    let mut out = Vec::new();
    for a in &phase.actions {
        if let Action::Move { motion, .. } = &a.node
            && let MoveTarget::To(r) = &motion.target
        {
            in_ref(r, a.span, &mut out);
        }
    }
    for c in phase.conditions() {
        in_condition(&c.node, c.span, &mut out);
    }
    if let Some(x) = &phase.loop_exit {
        in_condition(&x.until.node, x.until.span, &mut out);
    }
    out
}

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let task = &cx.program.task;
    let n = task.captures.len();
    let phases = &task.phases;
    if n == 0 || phases.is_empty() {
        return;
    }
    let mut succ = super::unreachable_phase::successors(cx.program);
    for (k, ph) in phases.iter().enumerate() {
        if let Some(x) = &ph.loop_exit {
            succ[k].push((x.to < phases.len()).then_some(x.to));
        }
    }
    let takes: Vec<_> = phases.iter().map(|p| taken(p, n)).collect();
    // Must-be-set analysis: what is set on entry to each phase on every path from the first.
    let mut entry: Vec<Option<Vec<bool>>> = vec![None; phases.len()];
    entry[0] = Some(vec![false; n]);
    let mut work = vec![0];
    while let Some(k) = work.pop() {
        let Some(inn) = entry[k].clone() else {
            continue;
        };
        let exit: Vec<bool> = (0..n)
            .map(|i| inn[i] || takes[k].0[i] || takes[k].1[i])
            .collect();
        for j in succ[k].iter().flatten().copied() {
            let Some(slot) = entry.get_mut(j) else {
                continue;
            };
            let merged = match slot {
                None => exit.clone(),
                Some(old) => old.iter().zip(&exit).map(|(a, b)| *a && *b).collect(),
            };
            if slot.as_ref() != Some(&merged) {
                *slot = Some(merged);
                work.push(j);
            }
        }
    }
    let mut seen = Vec::new();
    for (k, ph) in phases.iter().enumerate() {
        let Some(inn) = &entry[k] else { continue };
        for (c, span) in uses(ph) {
            if inn[c.0] || takes[k].0[c.0] || seen.contains(&span) {
                continue;
            }
            seen.push(span);
            let name = &task.captures[c.0].name;
            out.push(
                LINT.diag(format!(
                    "capture `{}` may not have been taken when phase `{}` uses it",
                    name.node, ph.name.node
                ))
                .with_label(span, "used here")
                .with_label(name.span, "taken here, when its phase ends")
                .with_help(
                    "take it in a phase that every path passes through first, or write `at start` to take it when its own phase starts",
                ),
            );
        }
    }
}
