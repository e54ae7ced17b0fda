//! `wrench(ARM)`: a constant force and torque at the arm's tip (feedforward, `τ = Jᵀ [f; m]`).

use super::lower::{LowerCx, Lowered, RefPlan};
use super::{ElementCx, ElementDef, GainKind, Hold, Prop, Reference, Stability};
use crate::check::program::{ArmId, Saturation};
use crate::check::units::Dim;
use crate::control::elements::{ConstantWrench, ElementKind as Law, ElementParams, WrenchParams};
use nalgebra::{Vector3, Vector6};

/// A constant wrench at an arm's tip, in the base frame: force (N) and torque (N·m).
#[derive(Clone, Debug, PartialEq)]
pub struct WrenchElement {
    pub arm: ArmId,
    pub force: Vector3<f64>,
    pub torque: Vector3<f64>,
}

impl ElementDef for WrenchElement {
    const KEYWORD: &'static str = "wrench";
    const PROPS: &'static [Prop] = &[
        Prop::optional("force", "3-vector", "N"),
        Prop::optional("torque", "3-vector", "Nm"),
    ];

    fn resolve(cx: &mut ElementCx<'_, '_, '_>) -> (Self, Saturation) {
        let arm = cx.arm();
        let mut read = |name: &str, dim: Dim| {
            cx.get(name)
                .and_then(|x| cx.r.vec3(&x.value, dim, name))
                .unwrap_or_default()
        };
        let force = read("force", Dim::FORCE);
        let torque = read("torque", Dim::TORQUE);
        (WrenchElement { arm, force, torque }, Saturation::default())
    }

    fn lower(&self, _: &str, _: &Saturation, cx: &mut dyn LowerCx) -> Result<Lowered, String> {
        let (f, m) = (self.force, self.torque);
        Ok(Lowered {
            kind: Law::Wrench {
                frame: cx.tip_slot(self.arm),
                element: ConstantWrench::default(),
            },
            params: ElementParams::Wrench(WrenchParams {
                wrench: Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z),
            }),
            reference: RefPlan::None,
            arm: Some(self.arm.0),
        })
    }

    fn arm(&self) -> Option<ArmId> {
        Some(self.arm)
    }

    fn gains(&self) -> GainKind {
        GainKind::None(
            "a wrench element has no stiffness or damping to retune",
            "wrench element",
        )
    }

    fn reference(&self) -> Reference<'_> {
        Reference::None
    }

    fn stability(&self) -> Stability<'_> {
        Stability::NotApplicable("a constant wrench has no stiffness or damping")
    }

    fn hold(&self) -> Hold<'_> {
        Hold::Nowhere
    }
}
