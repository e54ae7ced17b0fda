//! `field(ARM)`: a repulsive sphere the tip is pushed out of.

use super::lower::{LowerCx, Lowered, lower_field};
use super::{ElementCx, ElementDef, GainKind, Hold, Prop, Reference, Stability, read_scalar_gains};
use crate::check::program::{ArmId, LimitKind, Saturation};
use crate::check::units::Dim;
use crate::control::FieldShape;
use nalgebra::{Point3, Vector3};

/// A repulsive field around `center`, active inside `radius`.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    pub arm: ArmId,
    pub center: Vector3<f64>,
    pub radius: f64,
    pub stiffness: f64,
    pub damping: f64,
}

impl ElementDef for Field {
    const KEYWORD: &'static str = "field";
    const LIMITS: &'static [LimitKind] = &[LimitKind::Force];
    const PROPS: &'static [Prop] = &[
        Prop::required("center", "3-vector", "m", "[0.7, 0, 0.2] m"),
        Prop::required("radius", "number (positive)", "m", "10 cm"),
        Prop::required("stiffness", "number", "N/m", "2000 N/m"),
        Prop::optional("damping", "number", "Ns/m"),
        Prop::optional("max_force", "limit: norm or per axis", "N"),
    ];

    fn resolve(cx: &mut ElementCx<'_, '_, '_>) -> (Self, Saturation) {
        let arm = cx.arm();
        let (k, b) = read_scalar_gains(cx, ["stiffness", "damping"]);
        let sat = cx.saturation();
        let center = cx
            .get("center")
            .and_then(|x| cx.r.vec3(&x.value, Dim::LENGTH, "field centre"))
            .unwrap_or_default();
        let radius = cx
            .get("radius")
            .and_then(|x| cx.r.at_least(&x.value, Dim::LENGTH, "field radius", true))
            .unwrap_or(0.0);
        (
            Field {
                arm,
                center,
                radius,
                stiffness: k,
                damping: b,
            },
            sat,
        )
    }

    fn lower(&self, _: &str, sat: &Saturation, cx: &mut dyn LowerCx) -> Result<Lowered, String> {
        let shape = FieldShape::Sphere {
            center: Point3::from(self.center),
            radius: self.radius,
        };
        lower_field(self.arm, shape, self.stiffness, self.damping, sat, cx)
    }

    fn arm(&self) -> Option<ArmId> {
        Some(self.arm)
    }

    fn gains(&self) -> GainKind {
        GainKind::Scalar
    }

    fn reference(&self) -> Reference<'_> {
        Reference::None
    }

    fn stability(&self) -> Stability<'_> {
        Stability::Axis {
            arm: self.arm,
            axis: "radial",
            stiffness: self.stiffness,
            damping: self.damping,
            mass_fraction: 1.0,
        }
    }

    fn hold(&self) -> Hold<'_> {
        Hold::Nowhere
    }
}
