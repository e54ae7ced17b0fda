//! `spring(A, B)`: a translational spring-damper between two frames.

use super::lower::{LowerCx, Lowered, RefPlan, clamp3};
use super::{ElementCx, ElementDef, GainKind, Hold, Prop, Reference, Stability, read_scalar_gains};
use crate::check::lints;
use crate::check::program::{ArmId, LimitKind, Saturation};
use crate::check::units::Dim;
use crate::control::{ElementKind as Law, ElementParams, TwoFrameParams, TwoFrameSpring};

/// A point on an arm: its tip (`left`) or a URDF frame on it (`left.frame("left_hand")`).
#[derive(Clone, Debug, PartialEq)]
pub struct FrameRef {
    pub arm: ArmId,
    /// `None` means the arm's tip.
    pub frame: Option<String>,
}

/// A translational spring between two frames with a rest length: `f = k (|d| − L) d̂ + b ḋ`.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSpring {
    pub a: FrameRef,
    pub b: FrameRef,
    /// N/m.
    pub stiffness: f64,
    /// Ns/m.
    pub damping: f64,
    /// m.
    pub rest_length: f64,
}

impl ElementDef for FrameSpring {
    const KEYWORD: &'static str = "spring";
    const LIMITS: &'static [LimitKind] = &[LimitKind::Force];
    const PROPS: &'static [Prop] = &[
        Prop::required("stiffness", "number", "N/m", "40 N/m"),
        Prop::optional("damping", "number", "Ns/m"),
        Prop::optional("rest_length", "number", "m"),
        Prop::optional("max_force", "limit: norm or per axis", "N"),
    ];

    fn resolve(cx: &mut ElementCx<'_, '_, '_>) -> (Self, Saturation) {
        let item = cx.item;
        let mut frames = Vec::new();
        for a in item.args.iter().take(2) {
            frames.push(cx.r.frame_ref(a));
        }
        if item.args.len() != 2 {
            let d = lints::wrong_length::WrongLength::SpringFrames {
                owner: &cx.owner,
                found: item.args.len(),
            }
            .diag(item.kind.span);
            cx.r.diags.push(d);
        }
        let fr = |i: usize, f: &Vec<FrameRef>| {
            f.get(i).cloned().unwrap_or(FrameRef {
                arm: ArmId(0),
                frame: None,
            })
        };
        let (k, b) = read_scalar_gains(cx, ["spring stiffness", "spring damping"]);
        let rest = cx
            .get("rest_length")
            .and_then(|x| cx.r.at_least(&x.value, Dim::LENGTH, "rest_length", false))
            .unwrap_or(0.0);
        (
            FrameSpring {
                a: fr(0, &frames),
                b: fr(1, &frames),
                stiffness: k,
                damping: b,
                rest_length: rest,
            },
            cx.saturation(),
        )
    }

    fn lower(&self, name: &str, sat: &Saturation, cx: &mut dyn LowerCx) -> Result<Lowered, String> {
        let fa = cx.frame_slot(&self.a);
        let fb = cx.frame_slot(&self.b);
        let (Some(frame_a), Some(frame_b)) = (fa, fb) else {
            return Err(format!(
                "element `{name}` names a frame the robot does not have"
            ));
        };
        let limit = sat.force.as_ref().map(|v| clamp3(v, "force")).transpose()?;
        Ok(Lowered {
            kind: Law::TwoFrame {
                frame_a,
                frame_b,
                element: TwoFrameSpring { limit },
            },
            params: ElementParams::TwoFrame(TwoFrameParams {
                stiffness: self.stiffness,
                damping: self.damping,
                rest_length: self.rest_length,
            }),
            reference: RefPlan::None,
            arm: Some(self.a.arm.0),
        })
    }

    fn arm(&self) -> Option<ArmId> {
        Some(self.a.arm)
    }

    fn gains(&self) -> GainKind {
        GainKind::Scalar
    }

    fn reference(&self) -> Reference<'_> {
        Reference::None
    }

    /// Two tips pulled together: the relative motion sees half of one tip's mass.
    fn stability(&self) -> Stability<'_> {
        Stability::Axis {
            arm: self.a.arm,
            axis: "along the spring",
            stiffness: self.stiffness,
            damping: self.damping,
            mass_fraction: 0.5,
        }
    }

    fn hold(&self) -> Hold<'_> {
        Hold::Nowhere
    }
}
