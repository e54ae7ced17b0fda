//! Lint `imp::force-loop`: a force element whose discrete admittance loop is too fast for the
//! control rate.

use super::Lint;
use crate::diagnostics::Severity;

/// # What it does
/// A force element moves its Cartesian element's reference at `admittance × (target − f)`.
/// Against a rigid surface the force follows `f = k · offset`, where `k` is the Cartesian
/// element's stiffness along the force direction, so the force error decays by the factor
/// `1 − admittance · k · dt` each tick: with the time constant `1 / (admittance · k)`. The lint
/// warns when `admittance · k · dt` reaches 0.5 (the loop then settles in under two ticks and,
/// once the surface, the damping and the sensor's filter add their own lag, rings or diverges;
/// above 2 the sampled loop itself is unstable). It reads the element's `admittance` and
/// every `retune` of it against the stiffness the Cartesian element was defined with.
///
/// # Why is this bad?
/// The reference chatters along the direction and the contact force oscillates, or the arm is
/// thrown off the surface.
///
/// # Example
/// ```text
/// element hold = cartesian(hand) { stiffness diag(1500 N/m, 1500 N/m, 800 N/m, 60 Nm/rad, 60 Nm/rad, 60 Nm/rad) }
/// element press = force(hold) { target 10 N  direction [0, 0, -1]  admittance 1 m/s/N }
/// ```
/// Use instead:
/// ```text
/// element press = force(hold) { target 10 N  direction [0, 0, -1]  admittance 5 mm/s/N }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::force-loop",
    severity: Severity::Warning,
    summary: "a force element's admittance loop too fast for the control rate",
};

// ---- checks ----

use super::LintContext;
use crate::check::elements::Hold;
use crate::check::program::{Action, ElementKind};
use crate::diagnostics::Diagnostic;
use crate::span::Span;

/// The loop gain `admittance · k · dt` from which the lint warns.
pub const WARN_AT: f64 = 0.5;

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let p = cx.program;
    let dt = 1.0 / p.robot.rate_hz.max(1e-9);
    let mut check = |f: usize, admittance: f64, span: Span| {
        let Some(ElementKind::ForceTracking(fe)) = p.elements.get(f).map(|e| &e.kind) else {
            return;
        };
        let Some(Hold::Tip { stiffness, .. }) = p.elements.get(fe.element.0).map(|e| e.kind.hold())
        else {
            return;
        };
        let d = fe.direction;
        let k = (d.transpose() * stiffness.fixed_view::<3, 3>(0, 0) * d)[(0, 0)];
        let gain = admittance * k * dt;
        if gain >= WARN_AT && gain.is_finite() {
            out.push(diag(
                &p.elements[f].name.node,
                admittance,
                k,
                dt,
                gain,
                span,
            ));
        }
    };
    for (i, e) in p.elements.iter().enumerate() {
        if let ElementKind::ForceTracking(fe) = &e.kind {
            check(i, fe.admittance, fe.admittance_span);
        }
    }
    for ph in &p.task.phases {
        for a in &ph.actions {
            if let Action::Retune { element, gains, .. } = &a.node
                && let Some(b) = &gains.damping
                && b.len() == 1
            {
                check(element.0, b[(0, 0)], a.span);
            }
        }
    }
}

fn diag(name: &str, admittance: f64, k: f64, dt: f64, gain: f64, span: Span) -> Diagnostic {
    let unstable = if gain >= 2.0 {
        " (the sampled loop is unstable above 2)"
    } else {
        ""
    };
    LINT.diag(format!(
        "force element `{name}`: admittance × stiffness × dt = {:.3} m/s/N × {k:.0} N/m × {dt:.4} s = {gain:.2}, at or above {WARN_AT}{unstable}",
        admittance
    ))
    .with_label(span, format!("time constant {:.1} ms", 1e3 / (admittance * k)))
    .with_help(format!(
        "keep admittance below {:.4} m/s/N at this rate and stiffness: the force then settles in about 4 / (admittance × k)",
        WARN_AT / (k * dt)
    ))
}
