//! `joint(ARM)`: a joint-space spring-damper, and the joint gains and reference it shares with
//! `nullspace`.

use super::lower::{LowerCx, Lowered, RefPlan, damping_ref, torque_clamp};
use super::{ElementCx, ElementDef, GainKind, Hold, Prop, Reference, Stability};
use crate::check::program::{ArmId, LimitKind, DampingMode, JointRef, LimitValue, Saturation};
use crate::check::units::Dim;
use crate::control::{ElementKind as Law, ElementParams, JointParams, JointSpringDamper};
use nalgebra::{DMatrix, DVector};

/// A joint-space spring-damper: `τ = K (q0 − q) − B q̇` (or `B (q̇0 − q̇)` against the reference).
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpring {
    pub arm: ArmId,
    /// `num_dof × num_dof`.
    pub stiffness: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    pub damping_mode: DampingMode,
    pub reference: JointRef,
}

/// What `joint` and `nullspace` read alike: the arm, the n×n gains, the joint reference and
/// `max_torque`.
pub(super) struct JointGains {
    pub arm: ArmId,
    pub n: usize,
    pub stiffness: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    pub reference: JointRef,
    pub max_torque: Option<LimitValue>,
}

impl JointGains {
    pub(super) fn read(cx: &mut ElementCx<'_, '_, '_>) -> JointGains {
        let arm = cx.arm();
        let idx = cx.idx;
        let stiffness = cx.get("stiffness").and_then(|x| {
            cx.r.spans.stiffness.insert(idx, x.value.span);
            let n = cx.r.arm_dof(arm, &x.value);
            cx.r.gain(&x.value, n, &|_| Dim::ROT_STIFFNESS, "joint stiffness")
                .map(|m| (m, x.value.span))
        });
        let damping = cx.get("damping").and_then(|x| {
            let n = cx.r.arm_dof(arm, &x.value);
            cx.r.gain(&x.value, n, &|_| Dim::ROT_DAMPING, "joint damping")
                .map(|m| (m, x.value.span))
        });
        cx.r.lint_gains(
            stiffness.as_ref().map(|s| &s.0),
            stiffness.as_ref().map(|s| s.1),
            damping.as_ref().map(|s| &s.0),
            damping.as_ref().map(|s| s.1),
        );
        let n = cx.r.known_dof(arm);
        let reference = cx
            .get("reference")
            .and_then(|x| cx.r.joint_ref(&x.value, n, "joint reference"))
            .unwrap_or(JointRef::Start);
        let stiffness = stiffness
            .map(|s| s.0)
            .unwrap_or_else(|| DMatrix::zeros(n, n));
        let damping = damping.map(|s| s.0).unwrap_or_else(|| DMatrix::zeros(n, n));
        let max_torque = cx
            .get("max_torque")
            .and_then(|x| cx.r.limit_value(&x.value, Dim::TORQUE, "max_torque"));
        JointGains {
            arm,
            n,
            stiffness,
            damping,
            reference,
            max_torque,
        }
    }

    /// The saturation of `max_torque` alone.
    pub(super) fn saturation(&mut self) -> Saturation {
        Saturation {
            force: None,
            torque: self.max_torque.take(),
        }
    }
}

pub(super) const STIFFNESS: Prop = Prop::required(
    "stiffness",
    "joint gain (one entry per joint, or a matrix)",
    "Nm/rad",
    "[0.5, 10, 5, 0.7, 0.7, 0.08, 0.05] Nm/rad",
);
pub(super) const DAMPING: Prop = Prop::optional(
    "damping",
    "joint gain (one entry per joint, or a matrix)",
    "Nms/rad",
);
pub(super) const REFERENCE: Prop = Prop::optional("reference", "joint reference", "rad");
pub(super) const MAX_TORQUE: Prop = Prop::optional("max_torque", "limit: norm or per joint", "Nm");

impl ElementDef for JointSpring {
    const KEYWORD: &'static str = "joint";
    const LIMITS: &'static [LimitKind] = &[LimitKind::JointTorque];
    const PROPS: &'static [Prop] = &[
        STIFFNESS,
        DAMPING,
        Prop::optional("relative", "word: `ground` or `reference`", ""),
        REFERENCE,
        MAX_TORQUE,
    ];

    fn resolve(cx: &mut ElementCx<'_, '_, '_>) -> (Self, Saturation) {
        let mut g = JointGains::read(cx);
        let sat = g.saturation();
        let mode = cx.damping_mode();
        (
            JointSpring {
                arm: g.arm,
                stiffness: g.stiffness,
                damping: g.damping,
                damping_mode: mode,
                reference: g.reference,
            },
            sat,
        )
    }

    fn lower(&self, _: &str, sat: &Saturation, cx: &mut dyn LowerCx) -> Result<Lowered, String> {
        let n = cx.num_dof(self.arm);
        let limit = sat
            .torque
            .as_ref()
            .map(|v| torque_clamp(v, n))
            .transpose()?;
        Ok(Lowered {
            kind: Law::Joint {
                chain: cx.chain(self.arm),
                element: JointSpringDamper {
                    damping: damping_ref(self.damping_mode),
                    limit,
                },
            },
            params: ElementParams::Joint(JointParams {
                stiffness: self.stiffness.clone(),
                damping: self.damping.clone(),
                reference: DVector::zeros(n),
                reference_velocity: DVector::zeros(n),
            }),
            reference: RefPlan::Joint(self.reference.clone()),
            arm: Some(self.arm.0),
        })
    }

    fn arm(&self) -> Option<ArmId> {
        Some(self.arm)
    }

    fn gains(&self) -> GainKind {
        GainKind::Joint(self.stiffness.nrows())
    }

    fn reference(&self) -> Reference<'_> {
        Reference::Joint(&self.reference)
    }

    fn stability(&self) -> Stability<'_> {
        Stability::Joints {
            arm: self.arm,
            stiffness: &self.stiffness,
            damping: &self.damping,
        }
    }

    fn hold(&self) -> Hold<'_> {
        Hold::Joints {
            arm: self.arm,
            stiffness: &self.stiffness,
        }
    }
}
