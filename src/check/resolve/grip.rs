//! Resolving `grip ARM width W [speed V] [force F]` against the arm's parallel gripper in the
//! URDF: an arm without finger joints, or a width or force beyond what the fingers allow, is
//! reported here.

use super::Resolver;
use crate::check::program::{ArmId, GripCommand, Robot, num};
use crate::check::units::Dim;
use crate::diagnostics::Diagnostic;
use crate::model::fingers::Fingers;
use crate::span::{Span, Spanned};
use crate::syntax::ast::Expr;

/// How fast the fingers move when `speed` is not written, m/s.
const DEFAULT_SPEED: f64 = 0.05;

type GripValues<'e> = (
    &'e Spanned<Expr>,
    Option<&'e Spanned<Expr>>,
    Option<&'e Spanned<Expr>>,
);

impl Resolver<'_> {
    /// The command of a `grip ARM width …`, checked against the arm's fingers (without a
    /// model, against nothing but the units).
    pub(super) fn grip_command(
        &mut self,
        arm: ArmId,
        robot: &Robot,
        (width, speed, force): GripValues<'_>,
        span: Span,
    ) -> Option<GripCommand> {
        let w = self.scalar(width, Dim::LENGTH, "gripper width");
        let v = match speed {
            Some(e) => self.scalar(e, Dim::SPEED, "gripper speed"),
            None => Some(DEFAULT_SPEED),
        };
        let f = match force {
            Some(e) => self.scalar(e, Dim::FORCE, "gripper force").map(Some),
            None => Some(None),
        };
        let (w, v, f) = (w?, v?, f?);
        let arm_decl = robot.arms.get(arm.0)?;
        let Some(model) = self.model else {
            return Some(GripCommand {
                width: w,
                speed: v,
                force: f.unwrap_or(f64::INFINITY),
            });
        };
        let Some(fingers) = Fingers::find(&model.model, &arm_decl.tip.node) else {
            let d = Diagnostic::error(
                "imp::no-fingers",
                format!(
                    "arm `{}` has no finger joints: the URDF has no prismatic joint on the body of `{}`",
                    arm_decl.name.node, arm_decl.tip.node
                ),
            )
            .with_label(span, "needs a parallel gripper")
            .with_help("`grip ARM width …` drives a gripper's prismatic finger joints (such as the Panda's `panda_finger_joint1` and `panda_finger_joint2`); without them, use `grip ARM close` or `grip ARM open`");
            self.push(d);
            return None;
        };
        let range = |what: &str, at: Span, message: String, help: String| {
            Diagnostic::error("imp::grip-out-of-range", message)
                .with_label(at, what.to_string())
                .with_help(help)
        };
        let joints = fingers.joint_names().join("`, `");
        if !(fingers.min_width - 1e-9..=fingers.max_width + 1e-9).contains(&w) {
            let d = range(
                "the width",
                width.span,
                format!(
                    "a width of {} m is beyond the fingers of arm `{}`, which open from {} to {} m",
                    num(w),
                    arm_decl.name.node,
                    num(fingers.min_width),
                    num(fingers.max_width)
                ),
                format!("the limits of `{joints}` in the URDF bound the width"),
            );
            self.push(d);
            return None;
        }
        if v <= 0.0 {
            let d = range(
                "the speed",
                speed.map_or(span, |s| s.span),
                "a gripper's speed must be more than zero".into(),
                "write how fast the fingers move, such as `speed 5 cm/s`".into(),
            );
            self.push(d);
            return None;
        }
        let force = match f {
            Some(x) if x <= 0.0 || x > fingers.max_force => {
                let d = range(
                    "the force",
                    force.map_or(span, |s| s.span),
                    format!(
                        "a gripper force of {} N is outside (0, {}] N, what `{}`'s effort limit allows",
                        num(x),
                        num(fingers.max_force),
                        fingers.driver
                    ),
                    "write a force within the finger joint's effort limit".into(),
                );
                self.push(d);
                return None;
            }
            Some(x) => x,
            None if fingers.max_force.is_finite() => fingers.max_force,
            None => {
                let d = range(
                    "no force",
                    span,
                    format!(
                        "`{}` has no effort limit in the URDF, so the grip needs a force",
                        fingers.driver
                    ),
                    "write the most the fingers may squeeze with, such as `force 20 N`".into(),
                );
                self.push(d);
                return None;
            }
        };
        Some(GripCommand {
            width: w,
            speed: v,
            force,
        })
    }
}
