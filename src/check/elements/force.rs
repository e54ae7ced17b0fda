//! `force(ELEMENT)`: force tracking. It moves a Cartesian element's reference along one
//! direction so that the force the tip exerts on the world, as its F/T sensor reads it, tracks
//! a target (lowers to `control`'s `force-tracking` law).

use super::lower::{LowerCx, Lowered, RefPlan};
use super::{ElementCx, ElementDef, GainKind, Hold, Prop, Reference, Stability};
use crate::check::lints::invalid_value::InvalidValue;
use crate::check::program::{ArmId, ElementId, Saturation};
use crate::check::units::Dim;
use crate::control::elements::{
    ElementKind as Law, ElementParams, ForceTracking, ForceTrackingParams,
};
use crate::span::Span;
use nalgebra::Vector3;

/// The default bound on the reference's speed along the direction, m/s.
pub const DEFAULT_MAX_SPEED: f64 = 0.02;
/// The default bound on how far it moves the reference, m.
pub const DEFAULT_MAX_TRAVEL: f64 = 0.03;

/// A force-tracking element: the Cartesian element it drives and its law's values (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct ForceElement {
    /// The element whose reference it moves.
    pub element: ElementId,
    /// That element's arm, whose tip force it reads.
    pub arm: ArmId,
    /// Unit vector, base frame.
    pub direction: Vector3<f64>,
    /// N.
    pub target: f64,
    /// m/(s·N).
    pub admittance: f64,
    /// m/s.
    pub max_speed: f64,
    /// m.
    pub max_travel: f64,
    /// Where the target is written (for the limit lint).
    pub target_span: Span,
    /// Where the admittance is written (for the loop lint).
    pub admittance_span: Span,
}

impl ElementDef for ForceElement {
    const KEYWORD: &'static str = "force";
    const PROPS: &'static [Prop] = &[
        Prop::required("target", "number", "N", "target 10 N"),
        Prop::required("direction", "3-vector", "", "direction [0, 0, -1]"),
        Prop::required("admittance", "number", "m/s/N", "admittance 5 mm/s/N"),
        Prop::optional("max_speed", "number", "m/s"),
        Prop::optional("max_travel", "number", "m"),
    ];

    fn resolve(cx: &mut ElementCx<'_, '_, '_>) -> (Self, Saturation) {
        let (element, arm) = match cx.item.args.first() {
            Some(a) => cx.r.force_target(a),
            None => {
                cx.arm();
                (None, ArmId(0))
            }
        };
        let mut target_span = cx.name_span();
        let admittance_span = cx.get("admittance").map_or(cx.name_span(), |x| x.value.span);
        let target = cx.get("target").and_then(|x| {
            target_span = x.value.span;
            let v = cx.r.scalar(&x.value, Dim::FORCE, "target")?;
            if v > 0.0 {
                return Some(v);
            }
            let d = InvalidValue::ForceTarget { value: v }.diag(x.value.span);
            cx.r.diags.push(d);
            None
        });
        let direction = cx.get("direction").and_then(|x| {
            let v = cx.r.vec3(&x.value, Dim::NONE, "direction")?;
            let n = v.norm();
            if n > 1e-9 && n.is_finite() {
                return Some(v / n);
            }
            let d = InvalidValue::ForceDirection.diag(x.value.span);
            cx.r.diags.push(d);
            None
        });
        let mut positive = |name: &str, dim: Dim, default: f64| {
            cx.get(name).map_or(Some(default), |x| {
                let v = cx.r.scalar(&x.value, dim, name)?;
                if v > 0.0 {
                    return Some(v);
                }
                let d = InvalidValue::Bound {
                    what: name,
                    want: "positive",
                }.diag(x.value.span);
                cx.r.diags.push(d);
                None
            })
        };
        let admittance = positive("admittance", Dim::ADMITTANCE, 0.0);
        let max_speed = positive("max_speed", Dim::SPEED, DEFAULT_MAX_SPEED);
        let max_travel = positive("max_travel", Dim::LENGTH, DEFAULT_MAX_TRAVEL);
        let el = ForceElement {
            element: element.unwrap_or(ElementId(usize::MAX)),
            arm,
            direction: direction.unwrap_or_else(|| Vector3::new(0.0, 0.0, -1.0)),
            target: target.unwrap_or(0.0),
            admittance: admittance.unwrap_or(0.0),
            max_speed: max_speed.unwrap_or(DEFAULT_MAX_SPEED),
            max_travel: max_travel.unwrap_or(DEFAULT_MAX_TRAVEL),
            target_span,
            admittance_span,
        };
        (el, Saturation::default())
    }

    fn lower(&self, _: &str, _: &Saturation, cx: &mut dyn LowerCx) -> Result<Lowered, String> {
        Ok(Lowered {
            kind: Law::ForceTracking {
                frame: cx.tip_slot(self.arm),
                element: ForceTracking,
            },
            params: ElementParams::ForceTracking(ForceTrackingParams {
                element: self.element.0,
                direction: self.direction,
                target: self.target,
                admittance: self.admittance,
                max_speed: self.max_speed,
                max_travel: self.max_travel,
                offset: 0.0,
            }),
            reference: RefPlan::None,
            arm: Some(self.arm.0),
        })
    }

    fn arm(&self) -> Option<ArmId> {
        Some(self.arm)
    }

    fn gains(&self) -> GainKind {
        GainKind::Force
    }

    fn reference(&self) -> Reference<'_> {
        Reference::None
    }

    fn stability(&self) -> Stability<'_> {
        Stability::NotApplicable(
            "a force element holds no stiffness of its own; `imp::force-loop` checks its loop",
        )
    }

    fn hold(&self) -> Hold<'_> {
        Hold::Nowhere
    }
}
