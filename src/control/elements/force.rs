//! Force tracking: an element that adds no torque of its own but moves another Cartesian
//! element's reference along one direction so that the sensed tip force tracks a target
//! (force-tracking impedance control: the spring stays, its reference follows the force error).
//!
//! Each tick the sequencer calls [`ForceTrackingParams::step`] with the force the world exerts
//! on the tip (the F/T sensor's reading): the offset along `direction` changes at
//! `admittance × (target − f_exerted)`, bounded by `max_speed`, and stays within `max_travel`
//! of where the reference was when the element was switched on. With a spring of stiffness `k`
//! along the direction against a rigid surface the force error decays with the time constant
//! `1 / (admittance · k)`.

use super::{CartesianParams, ElementLaw, ElementOutcome, JointReference, Layout, Tick};
use crate::control::error::ControlError;
use nalgebra::{DMatrix, Matrix6, Vector3};

/// A force-tracking element: where it acts is its arm's tip frame (for the layout checks); the
/// element whose reference it moves and its bounds are in its parameters.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ForceTracking;

/// The parameters and the running state of a [`ForceTracking`] element.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceTrackingParams {
    /// The Cartesian element whose reference it moves (its index in the schedule).
    pub element: usize,
    /// Unit vector, base frame: the direction along which the tip pushes on the world.
    pub direction: Vector3<f64>,
    /// The force to exert along `direction`, N (retuned and ramped like a gain).
    pub target: f64,
    /// Reference speed per newton of error, m/(s·N) (a gain too).
    pub admittance: f64,
    /// Bound on the reference's speed along the direction, m/s.
    pub max_speed: f64,
    /// Bound on the offset from where the reference was when the element was added, m.
    pub max_travel: f64,
    /// The offset built so far along `direction`, m (state; zero when switched on).
    pub offset: f64,
}

impl ForceTrackingParams {
    /// The force the tip exerts on the world along the direction, from what the sensor reads
    /// (the force the world exerts on the tip, base frame), N.
    pub fn exerted(&self, sensed: &Vector3<f64>) -> f64 {
        -sensed.dot(&self.direction)
    }

    /// One tick of `dt` seconds against the sensed force: moves the offset and returns it.
    /// A non-finite reading leaves the offset where it is.
    pub fn step(&mut self, sensed: &Vector3<f64>, dt: f64) -> f64 {
        let f = self.exerted(sensed);
        if f.is_finite() {
            let rate = (self.admittance * (self.target - f)).clamp(-self.max_speed, self.max_speed);
            self.offset = (self.offset + rate * dt).clamp(-self.max_travel, self.max_travel);
        }
        self.offset
    }
}

impl ElementLaw for ForceTracking {
    const NAME: &'static str = "force-tracking";
    type At = usize;
    type Params = ForceTrackingParams;
    const FORCE_FEEDBACK: bool = false;

    fn validate(&self, frame: usize, layout: &Layout<'_>) -> Result<(), ControlError> {
        layout.frame_dofs(frame).map(|_| ())
    }

    fn check_params(
        &self,
        _: usize,
        _: &Layout<'_>,
        p: &ForceTrackingParams,
    ) -> Result<(), ControlError> {
        let values = [
            ("force target", p.target),
            ("admittance", p.admittance),
            ("max_speed", p.max_speed),
            ("max_travel", p.max_travel),
        ];
        for (what, value) in values {
            if !value.is_finite() || (what != "force target" && value < 0.0) {
                return Err(ControlError::BadValue {
                    what: what.into(),
                    value,
                });
            }
        }
        if (p.direction.norm() - 1.0).abs() > 1e-9 {
            return Err(ControlError::BadValue {
                what: "force direction length".into(),
                value: p.direction.norm(),
            });
        }
        Ok(())
    }

    fn check_sizes(&self, _: usize, _: &Layout<'_>, _: &ForceTrackingParams) -> Result<(), ControlError> {
        Ok(())
    }

    /// No torque of its own: it acts through the reference of the element it drives.
    fn apply(&self, _: usize, _: &ForceTrackingParams, _: &mut Tick<'_>) -> ElementOutcome {
        ElementOutcome::default()
    }

    fn pose_impedance(_: &ForceTrackingParams) -> Option<&CartesianParams> {
        None
    }

    fn pose_impedance_mut(_: &mut ForceTrackingParams) -> Option<&mut CartesianParams> {
        None
    }

    fn joint_reference_mut(_: &mut ForceTrackingParams) -> Option<JointReference<'_>> {
        None
    }

    fn task_stiffness(_: &ForceTrackingParams) -> Option<&Matrix6<f64>> {
        None
    }

    fn reflected_task_stiffness_mut(_: &mut ForceTrackingParams) -> Option<&mut Matrix6<f64>> {
        None
    }

    fn force_tracking_mut(p: &mut ForceTrackingParams) -> Option<&mut ForceTrackingParams> {
        Some(p)
    }
}

// Its two gains, retuned and ramped like a spring's: the target force and the admittance.
impl_gains!(scalar ForceTrackingParams: target, admittance);

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> ForceTrackingParams {
        ForceTrackingParams {
            element: 0,
            direction: Vector3::new(0.0, 0.0, -1.0),
            target: 10.0,
            admittance: 0.005,
            max_speed: 0.05,
            max_travel: 0.04,
            offset: 0.0,
        }
    }

    #[test]
    fn reaches_the_target_against_a_spring_with_the_stated_time_constant() {
        // A spring of 800 N/m against a rigid surface: f = k · offset.
        let (k, dt) = (800.0, 1e-3);
        let mut p = params();
        let tau = 1.0 / (p.admittance * k);
        let mut t = 0.0;
        while t < tau {
            let f = k * p.offset;
            p.step(&Vector3::new(0.0, 0.0, f), dt);
            t += dt;
        }
        // One time constant: 63% of the way (the speed bound does not bind at 10 N × 5 mm/s/N).
        let frac = k * p.offset / p.target;
        assert!((frac - 0.632).abs() < 0.01, "{frac}");
        for _ in 0..5000 {
            let f = k * p.offset;
            p.step(&Vector3::new(0.0, 0.0, f), dt);
        }
        assert!((k * p.offset - 10.0).abs() < 1e-6);
    }

    #[test]
    fn without_contact_it_moves_at_max_speed_and_stops_at_max_travel() {
        let mut p = params();
        p.admittance = 1.0;
        p.step(&Vector3::zeros(), 0.1);
        assert!((p.offset - 0.005).abs() < 1e-12);
        for _ in 0..100 {
            p.step(&Vector3::zeros(), 0.1);
        }
        assert_eq!(p.offset, 0.04);
        p.step(&Vector3::new(f64::NAN, 0.0, 0.0), 0.1);
        assert_eq!(p.offset, 0.04);
    }

    #[test]
    fn bad_values_are_errors() {
        let layout = Layout {
            chains: &[],
            frames: &[],
        };
        let mut p = params();
        p.direction = Vector3::new(0.0, 0.0, 2.0);
        assert!(ForceTracking.check_params(0, &layout, &p).is_err());
        let mut p = params();
        p.max_speed = f64::NAN;
        assert!(ForceTracking.check_params(0, &layout, &p).is_err());
        assert!(ForceTracking.check_params(0, &layout, &params()).is_ok());
        let (k, b) = super::super::Gains::gains(&params());
        assert_eq!((k[(0, 0)], b[(0, 0)]), (10.0, 0.005));
    }
}
