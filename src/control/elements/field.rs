//! A unilateral wall or spherical repulsive field at a frame: it only ever pushes.

use super::{CartesianParams, ElementLaw, ElementOutcome, JointReference, Layout, Tick};
use crate::control::error::{ControlError, check_nonneg};
use crate::control::saturation::Clamp3;
use nalgebra::{DMatrix, Matrix6, Point3, Vector3};

/// The region a unilateral field keeps a frame out of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FieldShape {
    /// A plane through `point` with unit `normal` pointing to the allowed side; the field acts beyond it.
    Plane {
        point: Point3<f64>,
        normal: Vector3<f64>,
    },
    /// A ball of `radius` around `center`; the field pushes radially outwards inside it.
    Sphere { center: Point3<f64>, radius: f64 },
}

/// A one-way spring-damper: zero outside the region, inside `f = max(0, k·depth − b·(v·n))·n`
/// along the outward direction n, so it only ever pushes (never pulls the frame back in).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UnilateralField {
    pub limit: Option<Clamp3>,
}

/// Per-tick parameters of a [`UnilateralField`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldParams {
    pub shape: FieldShape,
    /// N/m.
    pub stiffness: f64,
    /// N·s/m.
    pub damping: f64,
}

impl FieldParams {
    /// Rejects negative gains, a zero normal or a negative radius.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_nonneg("field stiffness", self.stiffness)?;
        check_nonneg("field damping", self.damping)?;
        match self.shape {
            FieldShape::Plane { normal, .. } => {
                let n = normal.norm();
                if !(n.is_finite() && n > 1e-12) {
                    return Err(ControlError::BadValue {
                        what: "wall normal length".into(),
                        value: n,
                    });
                }
                Ok(())
            }
            FieldShape::Sphere { radius, .. } => check_nonneg("field radius", radius),
        }
    }
}

impl UnilateralField {
    /// The force on a frame at `pos` moving with `vel`, and whether the limit clamped.
    pub fn calc_force(
        &self,
        p: &FieldParams,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
    ) -> (Vector3<f64>, bool) {
        let (depth, n) = match p.shape {
            FieldShape::Plane { point, normal } => {
                let n = normal.normalize();
                (-(pos - point.coords).dot(&n), n)
            }
            FieldShape::Sphere { center, radius } => {
                let d = pos - center.coords;
                let r = d.norm();
                if r < 1e-12 {
                    return (Vector3::zeros(), false);
                }
                (radius - r, d / r)
            }
        };
        if depth <= 0.0 {
            return (Vector3::zeros(), false);
        }
        let mag = (p.stiffness * depth - p.damping * vel.dot(&n)).max(0.0);
        let mut f = n * mag;
        let clamped = self.limit.as_ref().is_some_and(|l| l.apply(&mut f));
        (f, clamped)
    }
}

impl ElementLaw for UnilateralField {
    const NAME: &'static str = "field";
    type At = usize;
    type Params = FieldParams;
    const FORCE_FEEDBACK: bool = false;

    fn validate(&self, frame: usize, layout: &Layout<'_>) -> Result<(), ControlError> {
        layout.frame_dofs(frame)?;
        if let Some(l) = &self.limit {
            l.validate("field force limit")?;
        }
        Ok(())
    }

    fn check_params(&self, _: usize, _: &Layout<'_>, p: &FieldParams) -> Result<(), ControlError> {
        p.validate()
    }

    fn check_sizes(&self, _: usize, _: &Layout<'_>, _: &FieldParams) -> Result<(), ControlError> {
        Ok(())
    }

    fn apply(&self, frame: usize, p: &FieldParams, tick: &mut Tick<'_>) -> ElementOutcome {
        let t = tick.input.frame_twist(frame);
        let pos = tick.input.frames[frame].pose.translation.vector;
        let (f, clamped) = self.calc_force(p, &pos, &t.fixed_rows::<3>(0).into_owned());
        tick.add_force(frame, &f);
        ElementOutcome {
            clamped,
            degenerate: false,
        }
    }

    fn pose_impedance(_: &FieldParams) -> Option<&CartesianParams> {
        None
    }

    fn pose_impedance_mut(_: &mut FieldParams) -> Option<&mut CartesianParams> {
        None
    }

    fn joint_reference_mut(_: &mut FieldParams) -> Option<JointReference<'_>> {
        None
    }

    fn task_stiffness(_: &FieldParams) -> Option<&Matrix6<f64>> {
        None
    }

    fn reflected_task_stiffness_mut(_: &mut FieldParams) -> Option<&mut Matrix6<f64>> {
        None
    }

    fn force_tracking_mut(_: &mut FieldParams) -> Option<&mut super::ForceTrackingParams> {
        None
    }
}

impl_gains!(scalar FieldParams: stiffness, damping);
