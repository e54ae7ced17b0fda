//! Lint `imp::reference-cycle`: references that follow each other in a loop.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// Flags Cartesian elements whose references are defined through each other's `.reference`, directly or through a chain, so that none of them has a starting point.
///
/// # Why is this bad?
/// The reference cannot be computed: following the chain never reaches a pose.
///
/// # Example
/// ```text
/// element a = cartesian(left) { stiffness 100 N/m  reference b.reference }
/// element b = cartesian(left) { stiffness 100 N/m  reference a.reference }
/// ```
/// Use instead:
/// ```text
/// element a = cartesian(left) { stiffness 100 N/m  reference start }
/// element b = cartesian(left) { stiffness 100 N/m  reference a.reference }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::reference-cycle",
    severity: Severity::Error,
    summary: "references that follow each other in a loop",
};

// ---- checks ----

use super::LintContext;
use crate::check::elements::Reference;
use crate::check::program::RefBase;
use crate::diagnostics::Diagnostic;

/// The element whose reference `e`'s reference follows, if any.
fn follows(cx: &LintContext, e: usize) -> Option<usize> {
    // Only a pose reference can follow another element's reference.
    match cx.program.elements.get(e)?.kind.reference() {
        Reference::Pose(r) => match r.base {
            RefBase::Element(x) => Some(x.0),
            _ => None,
        },
        Reference::Joint(_) | Reference::None => None,
    }
}

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let n = cx.program.elements.len();
    // Report each cycle once, at its first element in source order.
    let mut reported = vec![false; n];
    for start in 0..n {
        let mut path = vec![start];
        let mut cur = start;
        while let Some(next) = follows(cx, cur) {
            if next == start {
                if path.iter().any(|&e| reported[e]) {
                    break;
                }
                for &e in &path {
                    reported[e] = true;
                }
                let names: Vec<String> = path
                    .iter()
                    .map(|&e| format!("`{}`", cx.program.elements[e].name.node))
                    .collect();
                let el = &cx.program.elements[start];
                let span = cx
                    .spans
                    .reference
                    .get(&start)
                    .copied()
                    .unwrap_or(el.name.span);
                let mut d = LINT
                    .diag(format!(
                        "the references of {} follow each other in a loop",
                        names.join(" → ")
                    ))
                    .with_label(span, "this reference is part of the loop");
                for &e in path.iter().skip(1) {
                    if let Some(s) = cx.spans.reference.get(&e) {
                        d = d.with_label(*s, "and this one");
                    }
                }
                out.push(d.with_help("start one of them from `start` or a fixed pose"));
                break;
            }
            if path.contains(&next) || path.len() > n {
                break;
            }
            path.push(next);
            cur = next;
        }
    }
}
