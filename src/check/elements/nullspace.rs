//! `nullspace(ARM)`: a joint impedance kept out of the task space, by projection or from the
//! kernel of the reflected stiffness.

use super::joint::{DAMPING, JointGains, MAX_TORQUE, REFERENCE, STIFFNESS};
use super::lower::{LowerCx, Lowered, RefPlan, torque_clamp};
use super::{ElementCx, ElementDef, GainKind, Hold, Prop, Reference, Stability};
use crate::check::lints;
use crate::check::program::{ArmId, JointRef, Saturation};
use crate::check::units::Dim;
use crate::control::{
    DampingRef, ElementKind as Law, ElementParams, ImpedanceNullspace, ImpedanceNullspaceParams,
    JointParams, NullspaceProjection, PinvThreshold, SingularFill, TaskAxes,
};
use nalgebra::{DMatrix, DVector, Matrix6};

/// How a nullspace joint impedance is kept out of the task space.
#[derive(Clone, Debug, PartialEq)]
pub enum NullspaceMethod {
    /// `N = I − Jᵀ J#ᵀ` with a weighted pseudo-inverse (Eqn 6.5); singular values below
    /// `pinv_threshold` are dropped.
    Projected {
        weight: DMatrix<f64>,
        pinv_threshold: f64,
    },
    /// Stiffness filling the kernel of `Jᵀ Kx J` (Eqn 6.21); eigenvalues below `eigen_threshold`
    /// count as kernel; the term ramps in over `ramp` seconds.
    ImpedanceBased { eigen_threshold: f64, ramp: f64 },
}

/// A joint impedance acting only in the nullspace of the arm's task.
#[derive(Clone, Debug, PartialEq)]
pub struct NullspaceSpring {
    pub arm: ArmId,
    pub stiffness: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    pub reference: JointRef,
    pub method: NullspaceMethod,
}

/// Reports each property of `bad` given although it belongs to the other method.
fn misplaced(cx: &mut ElementCx<'_, '_, '_>, bad: [&str; 2], belongs: &str, used: &str) {
    for name in bad {
        if let Some(x) = cx.get(name) {
            let d = lints::unknown_property::UnknownProperty::OtherMethod {
                name,
                belongs,
                used,
            }
            .diag(x.name.span);
            cx.r.diags.push(d);
        }
    }
}

fn method(cx: &mut ElementCx<'_, '_, '_>, n: usize) -> NullspaceMethod {
    let method = cx
        .get("method")
        .and_then(|x| {
            cx.r.word(&x.value, &["projected", "impedance"], "nullspace method")
        })
        .unwrap_or_else(|| "projected".into());
    if method == "impedance" {
        misplaced(cx, ["weight", "pinv_threshold"], "projected", "impedance");
        return NullspaceMethod::ImpedanceBased {
            eigen_threshold: cx
                .get("eigen_threshold")
                .and_then(|x| cx.r.at_least(&x.value, Dim::NONE, "eigen_threshold", true))
                .unwrap_or(1e-6),
            ramp: cx
                .get("ramp")
                .and_then(|x| cx.r.scalar(&x.value, Dim::TIME, "ramp"))
                .unwrap_or(0.0),
        };
    }
    misplaced(cx, ["eigen_threshold", "ramp"], "impedance", "projected");
    let weight = cx
        .get("weight")
        .and_then(|x| {
            let w = cx.r.gain(&x.value, n, &|_| Dim::NONE, "nullspace weight")?;
            let mut out = Vec::new();
            lints::indefinite_stiffness::check_named(&w, x.value.span, "weight", &mut out);
            cx.r.diags.extend(out);
            Some(w)
        })
        .unwrap_or_else(|| DMatrix::identity(n, n));
    NullspaceMethod::Projected {
        weight,
        pinv_threshold: cx
            .get("pinv_threshold")
            .and_then(|x| cx.r.at_least(&x.value, Dim::NONE, "pinv_threshold", true))
            .unwrap_or(1e-3),
    }
}

impl ElementDef for NullspaceSpring {
    const KEYWORD: &'static str = "nullspace";
    const PROPS: &'static [Prop] = &[
        STIFFNESS,
        DAMPING,
        REFERENCE,
        Prop::optional("method", "word: `projected` or `impedance`", ""),
        Prop::optional("weight", "joint matrix (method projected)", ""),
        Prop::optional("pinv_threshold", "number (method projected)", ""),
        Prop::optional("eigen_threshold", "number (method impedance)", ""),
        Prop::optional("ramp", "duration (method impedance)", "s"),
        MAX_TORQUE,
    ];

    fn resolve(cx: &mut ElementCx<'_, '_, '_>) -> (Self, Saturation) {
        let mut g = JointGains::read(cx);
        let sat = g.saturation();
        let method = method(cx, g.n);
        (
            NullspaceSpring {
                arm: g.arm,
                stiffness: g.stiffness,
                damping: g.damping,
                reference: g.reference,
                method,
            },
            sat,
        )
    }

    fn lower(&self, _: &str, sat: &Saturation, cx: &mut dyn LowerCx) -> Result<Lowered, String> {
        let n = cx.num_dof(self.arm);
        let limit = match sat.torque.as_ref().map(|v| torque_clamp(v, n)).transpose() {
            Ok(l) => l,
            Err(m) => {
                cx.report(m);
                None
            }
        };
        let frame = cx.tip_slot(self.arm);
        let (kind, params) = match &self.method {
            NullspaceMethod::Projected {
                weight,
                pinv_threshold,
            } => {
                let threshold = if *pinv_threshold > 0.0 {
                    PinvThreshold::Absolute(*pinv_threshold)
                } else {
                    PinvThreshold::MatlabDefault
                };
                let w = (weight.nrows() > 0).then_some(weight);
                let element = NullspaceProjection::new(
                    n,
                    TaskAxes([true; 6]),
                    w,
                    threshold,
                    DampingRef::Ground,
                    limit,
                )
                .map_err(|e| e.to_string())?;
                (
                    Law::NullspaceProjection { frame, element },
                    ElementParams::NullspaceProjection(JointParams {
                        stiffness: self.stiffness.clone(),
                        damping: self.damping.clone(),
                        reference: DVector::zeros(n),
                        reference_velocity: DVector::zeros(n),
                    }),
                )
            }
            NullspaceMethod::ImpedanceBased {
                eigen_threshold,
                ramp,
            } => {
                if *ramp > 0.0 {
                    return Err("a time ramp on the impedance-based nullspace is not supported by the runtime yet; leave `ramp` out".into());
                }
                let k = self.stiffness.diagonal().mean();
                let b = self.damping.diagonal().mean();
                let element = ImpedanceNullspace::new(n, TaskAxes([true; 6]), limit)
                    .map_err(|e| e.to_string())?;
                (
                    Law::ImpedanceNullspace { frame, element },
                    ElementParams::ImpedanceNullspace(ImpedanceNullspaceParams {
                        task_stiffness: Matrix6::zeros(),
                        null_stiffness: k,
                        null_damping: b,
                        singular: (*eigen_threshold > 0.0).then_some(SingularFill {
                            threshold: *eigen_threshold,
                            stiffness: k,
                            ramp_full: None,
                        }),
                        reference: DVector::zeros(n),
                    }),
                )
            }
        };
        Ok(Lowered {
            kind,
            params,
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
        Hold::Nullspace { arm: self.arm }
    }
}
