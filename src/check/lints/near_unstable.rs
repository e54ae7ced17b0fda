//! Lint `imp::near-unstable`: a spring-damper close to the discrete-time stability limit.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// For each Cartesian spring-damper (and two-frame spring, wall and field), takes a rough endpoint inertia m of the arm from the URDF (see `check::model_info`) and checks the sampled loop at the control period dt: with ω = √(k/m) and ζ = b / (2√(k m)), the semi-implicit Euler update is stable only while k dt² + 2 b dt < 4 m, i.e. (ω dt)² + 4 ζ ω dt < 4. It warns above half of that limit, and says so when the limit is crossed. Joint-space springs are not checked (that needs the joint-space inertia).
///
/// # Why is this bad?
/// Above the limit the discrete controller adds energy every tick and the arm oscillates with growing amplitude; near it the response rings badly.
///
/// # Example
/// ```text
/// robot r = urdf("...") { arm left = chain(base -> left_gripper)  rate 20 Hz }
/// element hold = cartesian(left) { stiffness 5000 N/m }
/// ```
/// Use instead:
/// ```text
/// robot r = urdf("...") { arm left = chain(base -> left_gripper)  rate 1 kHz }
/// ```
pub const LINT: Lint = Lint {
    code: "imp::near-unstable",
    severity: Severity::Warning,
    summary: "a spring-damper close to the discrete-time stability limit",
};

// ---- checks ----

use super::LintContext;
use crate::check::model_info;
use crate::check::program::{Action, ElementKind};
use crate::diagnostics::Diagnostic;
use crate::span::Span;

/// The stability margin `(k dt² + 2 b dt) / (4 m)` of a sampled mass-spring-damper (stable below 1).
pub fn margin(k: f64, b: f64, m: f64, dt: f64) -> f64 {
    (k * dt * dt + 2.0 * b * dt) / (4.0 * m)
}

fn check_axis(
    name: &str,
    axis: &str,
    (k, b, m): (f64, f64, f64),
    dt: f64,
    span: Span,
    out: &mut Vec<Diagnostic>,
) -> bool {
    if k <= 0.0 && b <= 0.0 || m <= 0.0 {
        return false;
    }
    let s = margin(k, b, m, dt);
    if s <= 0.5 {
        return false;
    }
    let w = (k.max(0.0) / m).sqrt();
    let zeta = if k > 0.0 {
        b / (2.0 * (k * m).sqrt())
    } else {
        f64::INFINITY
    };
    let unit = if axis.starts_with('r') && axis.len() == 2 {
        "kg·m²"
    } else {
        "kg"
    };
    let head = if s >= 1.0 {
        "is unstable"
    } else {
        "is close to the stability limit"
    };
    out.push(
        LINT.diag(format!("`{name}` {head} at this control rate ({axis})"))
            .with_label(span, format!("ω·dt = {:.3}, ζ = {zeta:.2}, margin {:.0}% of the limit (endpoint inertia ≈ {m:.2} {unit})", w * dt, s * 100.0))
            .with_help("lower the stiffness or damping, or raise the control `rate`; the limit is k·dt² + 2·b·dt < 4·m"),
    );
    true
}

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let p = cx.program;
    let dt = 1.0 / p.robot.rate_hz.max(1e-9);
    let inertia_of = |arm: crate::check::program::ArmId| {
        let a = p.robot.arms.get(arm.0)?;
        model_info::endpoint_inertia(cx.model, &a.base.node, &a.tip.node)
    };
    let check_cart = |name: &str,
                      k: &dyn Fn(usize) -> f64,
                      b: &dyn Fn(usize) -> f64,
                      arm,
                      span,
                      out: &mut Vec<Diagnostic>| {
        let Some(inr) = inertia_of(arm) else { return };
        for (i, axis) in ["x", "y", "z", "rx", "ry", "rz"].iter().enumerate() {
            let m = if i < 3 { inr.mass } else { inr.rot_inertia };
            if check_axis(name, axis, (k(i), b(i), m), dt, span, out) {
                return;
            }
        }
    };
    for (idx, el) in p.elements.iter().enumerate() {
        let span = cx
            .spans
            .stiffness
            .get(&idx)
            .copied()
            .unwrap_or(el.name.span);
        match &el.kind {
            ElementKind::Cartesian(c) => check_cart(
                &el.name.node,
                &|i| c.stiffness[(i, i)],
                &|i| c.damping[(i, i)],
                c.arm,
                span,
                out,
            ),
            ElementKind::Spring(s) => {
                if let Some(inr) = inertia_of(s.a.arm) {
                    // Two tips pulled together: the relative motion sees half of one tip's mass.
                    check_axis(
                        &el.name.node,
                        "along the spring",
                        (s.stiffness, s.damping, inr.mass / 2.0),
                        dt,
                        span,
                        out,
                    );
                }
            }
            ElementKind::Wall(w) => {
                if let Some(inr) = inertia_of(w.arm) {
                    check_axis(
                        &el.name.node,
                        "normal",
                        (w.stiffness, w.damping, inr.mass),
                        dt,
                        span,
                        out,
                    );
                }
            }
            ElementKind::Field(f) => {
                if let Some(inr) = inertia_of(f.arm) {
                    check_axis(
                        &el.name.node,
                        "radial",
                        (f.stiffness, f.damping, inr.mass),
                        dt,
                        span,
                        out,
                    );
                }
            }
            _ => {}
        }
    }
    for ph in &p.task.phases {
        for a in &ph.actions {
            let Action::Retune { element, gains, .. } = &a.node else {
                continue;
            };
            let Some(el) = p.elements.get(element.0) else {
                continue;
            };
            if let ElementKind::Cartesian(c) = &el.kind {
                let k = gains.stiffness.clone().filter(|k| k.nrows() == 6);
                let b = gains.damping.clone().filter(|b| b.nrows() == 6);
                check_cart(
                    &el.name.node,
                    &|i| k.as_ref().map_or(c.stiffness[(i, i)], |k| k[(i, i)]),
                    &|i| b.as_ref().map_or(c.damping[(i, i)], |b| b[(i, i)]),
                    c.arm,
                    a.span,
                    out,
                );
            }
        }
    }
}
