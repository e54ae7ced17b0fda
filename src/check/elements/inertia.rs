//! `inertia(ARM)`: inertia shaping with force feedback (Eqn 1.27).

use super::lower::{LowerCx, Lowered};
use super::{ElementCx, ElementDef, GainKind, Prop, Reference, Stability};
use crate::check::lints;
use crate::check::program::{ArmId, Saturation};
use crate::check::units::Dim;
use nalgebra::Matrix6;

/// Inertia shaping with force feedback (Eqn 1.27): the tip should feel `inertia`; the measured
/// external wrench is fed back with `force_gain`.
#[derive(Clone, Debug, PartialEq)]
pub struct InertiaShaping {
    pub arm: ArmId,
    pub inertia: Matrix6<f64>,
    pub force_gain: f64,
}

impl ElementDef for InertiaShaping {
    const KEYWORD: &'static str = "inertia";
    const PROPS: &'static [Prop] = &[
        Prop::required(
            "inertia",
            "6×6 matrix (or diagonal)",
            "kg, kg·m²",
            "diag(2 kg, 2 kg, 2 kg, 0.05 kg*m^2, 0.05 kg*m^2, 0.05 kg*m^2)",
        ),
        Prop::optional("force_gain", "number", ""),
    ];

    fn resolve(cx: &mut ElementCx<'_, '_, '_>) -> (Self, Saturation) {
        let arm = cx.arm();
        let inertia = cx
            .get("inertia")
            .and_then(|x| {
                let m =
                    cx.r.cart_gain(&x.value, Dim::MASS, Dim::INERTIA, "inertia")?;
                let mut out = Vec::new();
                lints::indefinite_stiffness::check_named(&m, x.value.span, "inertia", &mut out);
                cx.r.diags.extend(out);
                Some(m)
            })
            .map(|m| Matrix6::from_iterator(m.iter().copied()))
            .unwrap_or_else(Matrix6::zeros);
        let force_gain = cx
            .get("force_gain")
            .and_then(|x| cx.r.scalar(&x.value, Dim::NONE, "force_gain"))
            .unwrap_or(0.0);
        (
            InertiaShaping {
                arm,
                inertia,
                force_gain,
            },
            Saturation::default(),
        )
    }

    fn lower(&self, _: &str, _: &Saturation, _: &mut dyn LowerCx) -> Result<Lowered, String> {
        Err("inertia shaping compiles in the element library but the runtime does not feed it measured forces yet".into())
    }

    fn arm(&self) -> Option<ArmId> {
        Some(self.arm)
    }

    fn gains(&self) -> GainKind {
        GainKind::None(
            "an inertia element has no stiffness or damping to retune",
            "inertia element",
        )
    }

    fn reference(&self) -> Reference<'_> {
        Reference::None
    }

    fn stability(&self) -> Stability<'_> {
        Stability::NotApplicable("inertia shaping sets an inertia, not a stiffness")
    }
}
