//! `wall(ARM)`: a unilateral plane the tip is pushed back from.

use super::lower::{LowerCx, Lowered, lower_field};
use super::{ElementCx, ElementDef, GainKind, Hold, Prop, Reference, Stability, read_scalar_gains};
use crate::check::lints;
use crate::check::program::{ArmId, LimitKind, Saturation};
use crate::check::units::Dim;
use crate::control::FieldShape;
use nalgebra::{Point3, Vector3};

/// A unilateral virtual wall: pushes the tip back when it crosses the plane through `point`
/// against `normal` (which points to the free side).
#[derive(Clone, Debug, PartialEq)]
pub struct Wall {
    pub arm: ArmId,
    pub point: Vector3<f64>,
    pub normal: Vector3<f64>,
    pub stiffness: f64,
    pub damping: f64,
}

impl ElementDef for Wall {
    const KEYWORD: &'static str = "wall";
    const LIMITS: &'static [LimitKind] = &[LimitKind::Force];
    const PROPS: &'static [Prop] = &[
        Prop::required("point", "3-vector", "m", "[0, 0, 0.1] m"),
        Prop::required("normal", "3-vector (not zero)", "", "[0, 0, 1]"),
        Prop::required("stiffness", "number", "N/m", "2000 N/m"),
        Prop::optional("damping", "number", "Ns/m"),
        Prop::optional("max_force", "limit: norm or per axis", "N"),
    ];

    fn resolve(cx: &mut ElementCx<'_, '_, '_>) -> (Self, Saturation) {
        let arm = cx.arm();
        let (k, b) = read_scalar_gains(cx, ["stiffness", "damping"]);
        let sat = cx.saturation();
        let point = cx
            .get("point")
            .and_then(|x| cx.r.vec3(&x.value, Dim::LENGTH, "wall point"))
            .unwrap_or_default();
        let normal = cx
            .get("normal")
            .and_then(|x| {
                let v = cx.r.vec3(&x.value, Dim::NONE, "wall normal")?;
                if v.norm() < 1e-9 {
                    let d = lints::invalid_value::InvalidValue::ZeroNormal.diag(x.value.span);
                    cx.r.diags.push(d);
                    None
                } else {
                    Some(v.normalize())
                }
            })
            .unwrap_or(Vector3::z());
        (
            Wall {
                arm,
                point,
                normal,
                stiffness: k,
                damping: b,
            },
            sat,
        )
    }

    fn lower(&self, _: &str, sat: &Saturation, cx: &mut dyn LowerCx) -> Result<Lowered, String> {
        let shape = FieldShape::Plane {
            point: Point3::from(self.point),
            normal: self.normal,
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
            axis: "normal",
            stiffness: self.stiffness,
            damping: self.damping,
            mass_fraction: 1.0,
        }
    }

    fn hold(&self) -> Hold<'_> {
        Hold::Nowhere
    }
}
