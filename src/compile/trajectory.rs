//! Reference trajectories of the schedule and their evaluation: holds, linear and minimum-jerk moves, waypoints and ramped oscillations.

use nalgebra::{UnitQuaternion, Vector3};

/// A reference pose with its velocity, in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefState {
    pub position: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    pub linear_velocity: Vector3<f64>,
    pub angular_velocity: Vector3<f64>,
}

impl RefState {
    pub fn at_rest(position: Vector3<f64>, orientation: UnitQuaternion<f64>) -> Self {
        RefState {
            position,
            orientation,
            linear_velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        }
    }
}

/// How a move goes from its start to its target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    Linear,
    MinJerk,
}

impl Profile {
    /// Progress `s(u)` and its derivative `ds/du` for `u` in [0, 1].
    pub fn eval(self, u: f64) -> (f64, f64) {
        let u = u.clamp(0.0, 1.0);
        match self {
            Profile::Linear => (u, 1.0),
            Profile::MinJerk => {
                let u2 = u * u;
                let u3 = u2 * u;
                (
                    u3 * (10.0 - 15.0 * u + 6.0 * u2),
                    30.0 * u2 * (1.0 - 2.0 * u + u2),
                )
            }
        }
    }
}

/// A move from one pose to another over `duration` seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub from_position: Vector3<f64>,
    pub from_orientation: UnitQuaternion<f64>,
    pub to_position: Vector3<f64>,
    pub to_orientation: UnitQuaternion<f64>,
    pub duration: f64,
    pub profile: Profile,
}

impl Segment {
    /// The duration a move at `speed` m/s needs (at least one tick's worth, so it is never zero).
    pub fn duration_at_speed(
        from: &Vector3<f64>,
        to: &Vector3<f64>,
        speed: f64,
        min_duration: f64,
    ) -> f64 {
        if speed > 0.0 && speed.is_finite() {
            ((to - from).norm() / speed).max(min_duration)
        } else {
            min_duration
        }
    }

    /// The state `t` seconds after the segment began (held at the target afterwards).
    pub fn eval(&self, t: f64) -> RefState {
        if self.duration <= 0.0 || t >= self.duration {
            return RefState::at_rest(self.to_position, self.to_orientation);
        }
        let u = (t / self.duration).max(0.0);
        let (s, ds) = self.profile.eval(u);
        let rate = ds / self.duration;
        let dp = self.to_position - self.from_position;
        // Shortest rotation: flip the target into the hemisphere of the start.
        let from = self.from_orientation;
        let mut to = self.to_orientation;
        if from.coords.dot(&to.coords) < 0.0 {
            to = UnitQuaternion::new_unchecked(-to.into_inner());
        }
        let delta = to * from.inverse();
        let axis_angle = delta.scaled_axis();
        let orientation = from.slerp(&to, s);
        RefState {
            position: self.from_position + dp * s,
            orientation,
            linear_velocity: dp * rate,
            angular_velocity: axis_angle * rate,
        }
    }
}

/// An oscillation added on top of a reference: `amplitude · sin(2π f t + phase) · direction`,
/// faded in over `ramp` seconds, and (from `end` on, when its phase has ended) faded out over
/// `ramp` seconds back to the centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillation {
    pub amplitude: f64,
    pub frequency_hz: f64,
    pub phase_rad: f64,
    /// Unit direction in the base frame.
    pub direction: Vector3<f64>,
    pub ramp: f64,
    /// When it starts to fade out, s after it began (`INFINITY`: it runs).
    pub end: f64,
}

impl Oscillation {
    /// Whether it has faded out completely `t` seconds after it began.
    pub fn done(&self, t: f64) -> bool {
        t >= self.end + self.ramp
    }

    /// Offset and velocity `t` seconds after the oscillation began.
    pub fn eval(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        if t < 0.0 {
            return (Vector3::zeros(), Vector3::zeros());
        }
        let w = 2.0 * std::f64::consts::PI * self.frequency_hz;
        let (mut env, mut denv) = if self.ramp > 0.0 && t < self.ramp {
            (t / self.ramp, 1.0 / self.ramp)
        } else {
            (1.0, 0.0)
        };
        if t >= self.end {
            // Fading out: the envelope it had at `end`, down to 0 over `ramp`.
            let at_end = if self.ramp > 0.0 {
                (self.end / self.ramp).min(1.0)
            } else {
                0.0
            };
            let left = if self.ramp > 0.0 {
                (1.0 - (t - self.end) / self.ramp).max(0.0)
            } else {
                0.0
            };
            env = at_end * left;
            denv = if left > 0.0 { -at_end / self.ramp } else { 0.0 };
        }
        let arg = w * t + self.phase_rad;
        let pos = self.amplitude * env * arg.sin();
        let vel = self.amplitude * (denv * arg.sin() + env * w * arg.cos());
        (self.direction * pos, self.direction * vel)
    }
}

/// Offset and velocity of a spiral or Lissajous pattern `t` seconds after it began.
pub fn pattern_eval(p: &crate::check::program::Pattern, t: f64) -> (Vector3<f64>, Vector3<f64>) {
    use crate::check::program::Pattern;
    use std::f64::consts::TAU;
    if t < 0.0 {
        return (Vector3::zeros(), Vector3::zeros());
    }
    match p {
        Pattern::Spiral {
            radius,
            turns,
            duration,
            u,
            v,
        } => {
            let d = duration.max(1e-9);
            let s = (t / d).min(1.0);
            let moving = t < d;
            let (r, th) = (radius * s, TAU * turns * s);
            let (dr, dth) = if moving {
                (radius / d, TAU * turns / d)
            } else {
                (0.0, 0.0)
            };
            let (c, sn) = (th.cos(), th.sin());
            let pos = u * (r * c) + v * (r * sn);
            let vel = u * (dr * c - r * sn * dth) + v * (dr * sn + r * c * dth);
            (pos, vel)
        }
        Pattern::Lissajous {
            amplitude,
            frequency,
            u,
            v,
        } => {
            let (w0, w1) = (TAU * frequency[0], TAU * frequency[1]);
            let pos = u * (amplitude[0] * (w0 * t).sin()) + v * (amplitude[1] * (w1 * t).sin());
            let vel =
                u * (amplitude[0] * w0 * (w0 * t).cos()) + v * (amplitude[1] * w1 * (w1 * t).cos());
            (pos, vel)
        }
    }
}

/// The unit direction at `angle` from axis `from` towards the other axis of a coordinate plane, e.g. 85° from y in the z–y plane.
pub fn direction_in_plane(from_axis: usize, other_axis: usize, angle_rad: f64) -> Vector3<f64> {
    let mut d = Vector3::zeros();
    if from_axis < 3 {
        d[from_axis] += angle_rad.cos();
    }
    if other_axis < 3 {
        d[other_axis] += angle_rad.sin();
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn min_jerk_starts_and_ends_at_rest() {
        let (s0, v0) = Profile::MinJerk.eval(0.0);
        let (s1, v1) = Profile::MinJerk.eval(1.0);
        let (sh, vh) = Profile::MinJerk.eval(0.5);
        assert_eq!((s0, v0), (0.0, 0.0));
        assert_relative_eq!(s1, 1.0);
        assert_relative_eq!(v1, 0.0);
        assert_relative_eq!(sh, 0.5);
        assert_relative_eq!(vh, 1.875);
    }

    #[test]
    fn segment_velocity_is_the_derivative_of_position() {
        let seg = Segment {
            from_position: Vector3::new(0.8, 0.135, 0.211),
            from_orientation: UnitQuaternion::identity(),
            to_position: Vector3::new(0.8, 0.135, 0.151),
            to_orientation: UnitQuaternion::from_euler_angles(0.0, 0.3, 0.0),
            duration: 2.0,
            profile: Profile::MinJerk,
        };
        let h = 1e-6;
        for &t in &[0.1, 0.7, 1.3, 1.9] {
            let a = seg.eval(t - h);
            let b = seg.eval(t + h);
            let fd = (b.position - a.position) / (2.0 * h);
            assert_relative_eq!(fd, seg.eval(t).linear_velocity, epsilon = 1e-6);
            let dq = b.orientation * a.orientation.inverse();
            assert_relative_eq!(
                dq.scaled_axis() / (2.0 * h),
                seg.eval(t).angular_velocity,
                epsilon = 1e-5
            );
        }
        let end = seg.eval(5.0);
        assert_eq!(end.position, seg.to_position);
        assert_eq!(end.linear_velocity, Vector3::zeros());
    }

    #[test]
    fn oscillation_ramps_in_and_has_the_commanded_amplitude() {
        // The thesis's buffing stroke: 0.07 m at 1.25 Hz, 85 degrees from y in the z-y plane.
        let dir = direction_in_plane(1, 2, 85f64.to_radians());
        assert_relative_eq!(dir.norm(), 1.0);
        let osc = Oscillation {
            amplitude: 0.07,
            frequency_hz: 1.25,
            phase_rad: 0.0,
            direction: dir,
            ramp: 1.0,
            end: f64::INFINITY,
        };
        let peak = (0..4000)
            .map(|i| osc.eval(2.0 + i as f64 * 1e-3).0.norm())
            .fold(0.0, f64::max);
        assert_relative_eq!(peak, 0.07, epsilon = 1e-5);
        let early = (0..200)
            .map(|i| osc.eval(i as f64 * 1e-3).0.norm())
            .fold(0.0, f64::max);
        assert!(
            early < 0.07 * 0.2 + 1e-9,
            "ramp must limit the early stroke, got {early}"
        );
        let h = 1e-6;
        let fd = (osc.eval(0.5 + h).0 - osc.eval(0.5 - h).0) / (2.0 * h);
        assert_relative_eq!(fd, osc.eval(0.5).1, epsilon = 1e-6);
    }

    #[test]
    fn speed_moves_take_distance_over_speed() {
        let a = Vector3::new(0.8, 0.0, 0.0);
        let b = Vector3::new(0.97, 0.0, 0.0);
        assert_relative_eq!(
            Segment::duration_at_speed(&a, &b, 0.02, 1e-3),
            8.5,
            epsilon = 1e-12
        );
        assert_eq!(Segment::duration_at_speed(&a, &a, 0.02, 1e-3), 1e-3);
    }
}
