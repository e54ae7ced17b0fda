//! `cartesian(ARM)`: a 6-D spring-damper on the arm's tip.

use super::lower::{LowerCx, Lowered, RefPlan, damping_ref, wrench_limit};
use super::{ElementCx, ElementDef, GainKind, Hold, Prop, Reference, Stability};
use crate::check::program::{ArmId, LimitKind, DampingMode, PoseRef, RefBase, Saturation};
use crate::check::units::Dim;
use crate::control::{CartesianParams, CartesianSpringDamper, ElementKind as Law, ElementParams};
use crate::span::Span;
use nalgebra::{DMatrix, Isometry3, Matrix6, Vector3, Vector6};

/// A 6-D spring-damper on an arm's tip; orientation error is taken with quaternions.
/// Row/column order: x, y, z (N/m, Ns/m), then rotations about x, y, z (Nm/rad, Nms/rad).
#[derive(Clone, Debug, PartialEq)]
pub struct CartesianSpring {
    pub arm: ArmId,
    pub stiffness: Matrix6<f64>,
    pub damping: Matrix6<f64>,
    pub damping_mode: DampingMode,
    pub reference: PoseRef,
}

impl ElementDef for CartesianSpring {
    const KEYWORD: &'static str = "cartesian";
    const LIMITS: &'static [LimitKind] = &[LimitKind::Force, LimitKind::Torque];
    const PROPS: &'static [Prop] = &[
        Prop::required(
            "stiffness",
            "6×6 gain (or 3 translational entries)",
            "N/m, Nm/rad",
            "diag(500 N/m, 500 N/m, 500 N/m, 5 Nm/rad, 5 Nm/rad, 5 Nm/rad)",
        ),
        Prop::optional(
            "damping",
            "6×6 gain (or 3 translational entries)",
            "Ns/m, Nms/rad",
        ),
        Prop::optional("relative", "word: `ground` or `reference`", ""),
        Prop::optional("reference", "pose reference", "m"),
        Prop::optional("max_force", "limit: norm or per axis", "N"),
        Prop::optional("max_torque", "limit: norm or per axis", "Nm"),
    ];

    fn resolve(cx: &mut ElementCx<'_, '_, '_>) -> (Self, Saturation) {
        let arm = cx.arm();
        let idx = cx.idx;
        let stiffness = cx.get("stiffness").and_then(|x| {
            cx.r.spans.stiffness.insert(idx, x.value.span);
            cx.r.cart_gain(
                &x.value,
                Dim::LIN_STIFFNESS,
                Dim::ROT_STIFFNESS,
                "stiffness",
            )
            .map(|m| (m, x.value.span))
        });
        let damping = cx.get("damping").and_then(|x| {
            cx.r.cart_gain(&x.value, Dim::LIN_DAMPING, Dim::ROT_DAMPING, "damping")
                .map(|m| (m, x.value.span))
        });
        cx.r.lint_gains(
            stiffness.as_ref().map(|s| &s.0),
            stiffness.as_ref().map(|s| s.1),
            damping.as_ref().map(|s| &s.0),
            damping.as_ref().map(|s| s.1),
        );
        let reference = match cx.get("reference") {
            Some(x) => {
                cx.r.spans.reference.insert(idx, x.value.span);
                cx.r.pose_ref(&x.value, "reference")
            }
            None => None,
        }
        .unwrap_or(PoseRef {
            base: RefBase::Start,
            offset: Vector3::zeros(),
        });
        let to6 = |m: Option<(DMatrix<f64>, Span)>| -> Matrix6<f64> {
            m.map(|(m, _)| Matrix6::from_iterator(m.iter().copied()))
                .unwrap_or_else(Matrix6::zeros)
        };
        let mode = cx.damping_mode();
        (
            CartesianSpring {
                arm,
                stiffness: to6(stiffness),
                damping: to6(damping),
                damping_mode: mode,
                reference,
            },
            cx.saturation(),
        )
    }

    fn lower(&self, _: &str, sat: &Saturation, cx: &mut dyn LowerCx) -> Result<Lowered, String> {
        let limit = wrench_limit(sat)?;
        Ok(Lowered {
            kind: Law::Cartesian {
                frame: cx.tip_slot(self.arm),
                element: CartesianSpringDamper {
                    damping: damping_ref(self.damping_mode),
                    limit,
                },
            },
            params: ElementParams::Cartesian(CartesianParams {
                stiffness: self.stiffness,
                damping: self.damping,
                reference: Isometry3::identity(),
                reference_twist: Vector6::zeros(),
            }),
            reference: RefPlan::Pose(self.reference.clone()),
            arm: Some(self.arm.0),
        })
    }

    fn arm(&self) -> Option<ArmId> {
        Some(self.arm)
    }

    fn gains(&self) -> GainKind {
        GainKind::Cartesian
    }

    fn reference(&self) -> Reference<'_> {
        Reference::Pose(&self.reference)
    }

    fn stability(&self) -> Stability<'_> {
        Stability::Cartesian {
            arm: self.arm,
            stiffness: &self.stiffness,
            damping: &self.damping,
        }
    }

    fn hold(&self) -> Hold<'_> {
        Hold::Tip {
            arm: self.arm,
            stiffness: &self.stiffness,
        }
    }
}
