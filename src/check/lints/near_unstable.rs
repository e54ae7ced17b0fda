//! Lint `imp::near-unstable`: a spring-damper close to the discrete-time stability limit.

use super::Lint;
#[allow(unused_imports)]
use crate::diagnostics::Severity;

/// # What it does
/// For each spring-damper, takes a rough inertia m from the URDF (see `model::analysis::estimate_endpoint_inertia` and `estimate_joint_inertias`): the arm's endpoint mass and rotational inertia for Cartesian elements, two-frame springs, walls and fields, and the inertia about each joint for joint-space and nullspace elements. It checks the sampled loop at the control period dt: with ω = √(k/m) and ζ = b / (2√(k m)), the semi-implicit Euler update is stable only while k dt² + 2 b dt < 4 m, i.e. (ω dt)² + 4 ζ ω dt < 4. It warns above half of that limit, and says when the limit is crossed. The estimates use link masses only (no reflected motor inertia), so they err on the side of warning.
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
use crate::check::elements::Stability;
use crate::check::program::Action;
use crate::diagnostics::Diagnostic;
use crate::model::analysis::{estimate_endpoint_inertia, estimate_joint_inertias};
use crate::span::Span;

pub use crate::model::analysis::sampled_stability_margin as margin;

/// A positive number with about three significant digits.
fn show(v: f64) -> String {
    if v >= 0.1 {
        format!("{v:.2}")
    } else {
        let digits = (2.0 - v.log10().floor()).clamp(2.0, 9.0) as usize;
        format!("{v:.digits$}")
    }
}

fn check_axis(
    name: &str,
    axis: &str,
    unit: &str,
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
    let head = if s >= 1.0 {
        "is unstable"
    } else {
        "is close to the stability limit"
    };
    out.push(
        LINT.diag(format!("`{name}` {head} at this control rate ({axis})"))
            .with_label(span, format!("ω·dt = {:.3}, ζ = {zeta:.2}, margin {:.0}% of the limit (inertia ≈ {} {unit})", w * dt, s * 100.0, show(m)))
            .with_help("lower the stiffness or damping, or raise the control `rate`; the limit is k·dt² + 2·b·dt < 4·m"),
    );
    true
}

/// Checks each joint of a joint-space spring-damper against the rough inertia about that joint.
#[allow(clippy::too_many_arguments)]
fn check_joints(
    cx: &LintContext,
    name: &str,
    arm: crate::check::program::ArmId,
    k: &nalgebra::DMatrix<f64>,
    b: &nalgebra::DMatrix<f64>,
    dt: f64,
    span: Span,
    out: &mut Vec<Diagnostic>,
) {
    let Some(a) = cx.program.robot.arms.get(arm.0) else {
        return;
    };
    let Some(inertias) = cx
        .model
        .and_then(|m| estimate_joint_inertias(m, &a.base.node, &a.tip.node))
    else {
        return;
    };
    for (i, joint) in a.joints.iter().enumerate() {
        let Some((_, m)) = inertias.iter().find(|(n, _)| n == joint) else {
            continue;
        };
        let ki = if i < k.nrows() && i < k.ncols() {
            k[(i, i)]
        } else {
            0.0
        };
        let bi = if i < b.nrows() && i < b.ncols() {
            b[(i, i)]
        } else {
            0.0
        };
        if check_axis(name, joint, "kg·m²", (ki, bi, *m), dt, span, out) {
            return;
        }
    }
}

pub fn run(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    let p = cx.program;
    let dt = 1.0 / p.robot.rate_hz.max(1e-9);
    let inertia_of = |arm: crate::check::program::ArmId| {
        let a = p.robot.arms.get(arm.0)?;
        estimate_endpoint_inertia(cx.model?, &a.base.node, &a.tip.node)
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
            if check_axis(
                name,
                axis,
                if i < 3 { "kg" } else { "kg·m²" },
                (k(i), b(i), m),
                dt,
                span,
                out,
            ) {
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
        // Every kind says what this lint checks of it (`Stability`), or why it does not apply.
        match el.kind.stability() {
            Stability::Cartesian {
                arm,
                stiffness,
                damping,
            } => check_cart(
                &el.name.node,
                &|i| stiffness[(i, i)],
                &|i| damping[(i, i)],
                arm,
                span,
                out,
            ),
            Stability::Axis {
                arm,
                axis,
                stiffness,
                damping,
                mass_fraction,
            } => {
                if let Some(inr) = inertia_of(arm) {
                    check_axis(
                        &el.name.node,
                        axis,
                        "kg",
                        (stiffness, damping, inr.mass * mass_fraction),
                        dt,
                        span,
                        out,
                    );
                }
            }
            Stability::Joints {
                arm,
                stiffness,
                damping,
            } => check_joints(cx, &el.name.node, arm, stiffness, damping, dt, span, out),
            Stability::NotApplicable(_) => {}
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
            // A retune changes the gains this lint checked: joint-space and Cartesian gains are
            // checked again; single-axis gains (springs, walls, fields) are not re-checked, and
            // the other kinds have no gains to retune.
            match el.kind.stability() {
                Stability::Joints {
                    arm,
                    stiffness,
                    damping,
                } => {
                    let k = gains.stiffness.as_ref().unwrap_or(stiffness);
                    let b = gains.damping.as_ref().unwrap_or(damping);
                    check_joints(cx, &el.name.node, arm, k, b, dt, a.span, out);
                }
                Stability::Cartesian {
                    arm,
                    stiffness,
                    damping,
                } => {
                    let k = gains.stiffness.clone().filter(|k| k.nrows() == 6);
                    let b = gains.damping.clone().filter(|b| b.nrows() == 6);
                    check_cart(
                        &el.name.node,
                        &|i| k.as_ref().map_or(stiffness[(i, i)], |k| k[(i, i)]),
                        &|i| b.as_ref().map_or(damping[(i, i)], |b| b[(i, i)]),
                        arm,
                        a.span,
                        out,
                    );
                }
                Stability::Axis { .. } | Stability::NotApplicable(_) => {}
            }
        }
    }
}
