//! `inertia(ARM)`: Cartesian impedance with a desired endpoint inertia, by force feedback (Eqn 1.27).

use super::cartesian::CartesianSpring;
use super::lower::{LowerCx, Lowered, RefPlan, damping_ref};
use super::{ElementCx, ElementDef, GainKind, Hold, Prop, Reference, Stability};
use crate::check::lints;
use crate::check::program::{ArmId, Saturation};
use crate::check::units::Dim;
use crate::control::{
    CartesianParams, ElementKind as Law, ElementParams, InertiaShaping as ShapingLaw,
    InertiaShapingParams, TaskAxes,
};
use nalgebra::{Isometry3, Matrix6, Vector6};

/// A Cartesian spring-damper whose tip should feel the desired endpoint inertia `inertia`
/// (Eqn 1.27): the measured external wrench at the tip (a force/torque sensor) is fed back so
/// that the tip answers a push as a body of that inertia would.
#[derive(Clone, Debug, PartialEq)]
pub struct InertiaShaping {
    /// Stiffness, damping and reference, as for `cartesian`.
    pub impedance: CartesianSpring,
    /// The desired endpoint inertia M_x,d (kg for x, y, z; kg·m² for the rotations).
    pub inertia: Matrix6<f64>,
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
    ];

    fn resolve(cx: &mut ElementCx<'_, '_, '_>) -> (Self, Saturation) {
        let inertia = cx
            .get("inertia")
            .and_then(|x| {
                let m =
                    cx.r.cart_gain(&x.value, Dim::MASS, Dim::INERTIA, "inertia")?;
                let mut out = Vec::new();
                lints::indefinite_stiffness::check_named(&m, x.value.span, "inertia", &mut out);
                let bad = !out.is_empty();
                cx.r.diags.extend(out);
                (!bad).then(|| Matrix6::from_iterator(m.iter().copied()))
            })
            .unwrap_or_else(Matrix6::identity);
        let (impedance, saturation) = CartesianSpring::resolve(cx);
        (InertiaShaping { impedance, inertia }, saturation)
    }

    fn lower(&self, _: &str, _: &Saturation, cx: &mut dyn LowerCx) -> Result<Lowered, String> {
        let c = &self.impedance;
        Ok(Lowered {
            kind: Law::InertiaShaping {
                frame: cx.tip_slot(c.arm),
                element: ShapingLaw {
                    task: TaskAxes::ALL,
                    damping: damping_ref(c.damping_mode),
                    // The robot (or `compensate gravity`) cancels gravity; the Coriolis part of
                    // the bias and J̇q̇ are fed in by the runtime.
                    use_bias: true,
                    use_jdot: true,
                    limit: None,
                },
            },
            params: ElementParams::InertiaShaping(InertiaShapingParams {
                impedance: CartesianParams {
                    stiffness: c.stiffness,
                    damping: c.damping,
                    reference: Isometry3::identity(),
                    reference_twist: Vector6::zeros(),
                },
                desired_inertia: self.inertia,
            }),
            reference: RefPlan::Pose(c.reference.clone()),
            arm: Some(c.arm.0),
        })
    }

    fn arm(&self) -> Option<ArmId> {
        Some(self.impedance.arm)
    }

    fn gains(&self) -> GainKind {
        GainKind::Cartesian
    }

    fn reference(&self) -> Reference<'_> {
        Reference::Pose(&self.impedance.reference)
    }

    fn stability(&self) -> Stability<'_> {
        Stability::Cartesian {
            arm: self.impedance.arm,
            stiffness: &self.impedance.stiffness,
            damping: &self.impedance.damping,
        }
    }

    fn hold(&self) -> Hold<'_> {
        Hold::Nowhere
    }
}
