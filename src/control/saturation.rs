//! Saturation: norm or per-axis clamps on forces, torques and joint-torque vectors, joint torque limits, a torque-rate limit per tick or per second, non-finite handling and the damping-only hold, each reporting whether it clamped. The controller and the ROS 2 bridge share them.

use super::error::{ControlError, check_len, check_nonneg};
use nalgebra::{Vector3, Vector6};

/// A clamp on a 3-vector (a force in N or a torque in N·m).
#[derive(Clone, Debug, PartialEq)]
pub enum Clamp3 {
    /// Scale the vector down so its Euclidean norm is at most this value (direction kept).
    Norm(f64),
    /// Clamp each component `i` into `[-max[i], max[i]]`.
    PerAxis([f64; 3]),
}

impl Clamp3 {
    /// Moves `v` to within this clamp of `prev` (the clamp then bounds the change per tick, as a
    /// norm or per axis); returns true if it changed.
    pub fn apply_step(&self, v: &mut Vector3<f64>, prev: &Vector3<f64>) -> bool {
        let mut step = *v - prev;
        if self.apply(&mut step) {
            *v = prev + step;
            true
        } else {
            false
        }
    }

    /// Rejects negative or non-finite limits.
    pub fn validate(&self, what: &str) -> Result<(), ControlError> {
        match self {
            Clamp3::Norm(m) => check_nonneg(what, *m),
            Clamp3::PerAxis(ms) => ms.iter().try_for_each(|m| check_nonneg(what, *m)),
        }
    }

    /// Clamps `v` in place; returns true if it changed.
    pub fn apply(&self, v: &mut Vector3<f64>) -> bool {
        match self {
            Clamp3::Norm(max) => clamp_norm(v.as_mut_slice(), *max),
            Clamp3::PerAxis(max) => clamp_per_axis(v.as_mut_slice(), max),
        }
    }
}

/// A clamp on a wrench `[force; torque]`: the force and torque parts are limited separately
/// (their units differ, so one norm over all six makes no sense).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WrenchLimit {
    pub force: Option<Clamp3>,
    pub torque: Option<Clamp3>,
}

impl WrenchLimit {
    /// A limit on the force norm only.
    pub fn force_norm(max: f64) -> Self {
        WrenchLimit {
            force: Some(Clamp3::Norm(max)),
            torque: None,
        }
    }

    /// Rejects negative or non-finite limits.
    pub fn validate(&self) -> Result<(), ControlError> {
        if let Some(c) = &self.force {
            c.validate("force limit")?;
        }
        if let Some(c) = &self.torque {
            c.validate("torque limit")?;
        }
        Ok(())
    }

    /// Clamps the wrench in place; returns true if any part changed.
    pub fn apply(&self, w: &mut Vector6<f64>) -> bool {
        let mut clamped = false;
        if let Some(c) = &self.force {
            let mut f = w.fixed_rows::<3>(0).into_owned();
            if c.apply(&mut f) {
                w.fixed_rows_mut::<3>(0).copy_from(&f);
                clamped = true;
            }
        }
        if let Some(c) = &self.torque {
            let mut t = w.fixed_rows::<3>(3).into_owned();
            if c.apply(&mut t) {
                w.fixed_rows_mut::<3>(3).copy_from(&t);
                clamped = true;
            }
        }
        clamped
    }
}

/// A clamp on a joint-torque vector of a fixed length.
#[derive(Clone, Debug, PartialEq)]
pub enum TorqueClamp {
    /// Scale the whole vector down so its norm is at most this value.
    Norm(f64),
    /// Clamp joint `i` into `[-max[i], max[i]]` (joint torque limits, e.g. URDF `effort`).
    PerAxis(Vec<f64>),
}

impl TorqueClamp {
    /// Rejects negative or non-finite limits and a per-axis list of the wrong length.
    pub fn validate(&self, what: &str, n: usize) -> Result<(), ControlError> {
        match self {
            TorqueClamp::Norm(m) => check_nonneg(what, *m),
            TorqueClamp::PerAxis(ms) => {
                check_len(what, n, ms.len())?;
                ms.iter().try_for_each(|m| check_nonneg(what, *m))
            }
        }
    }

    /// Clamps `tau` in place; returns true if it changed.
    pub fn apply(&self, tau: &mut [f64]) -> bool {
        match self {
            TorqueClamp::Norm(max) => clamp_norm(tau, *max),
            TorqueClamp::PerAxis(max) => clamp_per_axis(tau, max),
        }
    }
}

/// Limits how much each joint torque may change from one tick to the next.
#[derive(Clone, Debug, PartialEq)]
pub struct RateLimit {
    /// Largest allowed `|τ_i(t) − τ_i(t−1)|` per tick, one value per joint.
    pub max_step: Vec<f64>,
}

impl RateLimit {
    /// The same step limit on every one of `n` joints.
    pub fn uniform(n: usize, max_step: f64) -> Self {
        RateLimit {
            max_step: vec![max_step; n],
        }
    }

    /// Rejects negative or non-finite limits and a list of the wrong length.
    pub fn validate(&self, n: usize) -> Result<(), ControlError> {
        check_len("torque-rate limit", n, self.max_step.len())?;
        self.max_step
            .iter()
            .try_for_each(|m| check_nonneg("torque-rate limit", *m))
    }

    /// Moves `tau` to within `max_step` of `prev`; returns true if it changed.
    pub fn apply(&self, tau: &mut [f64], prev: &[f64]) -> bool {
        let mut clamped = false;
        for ((t, p), m) in tau.iter_mut().zip(prev).zip(&self.max_step) {
            clamped |= limit_step(t, *p, *m);
        }
        clamped
    }
}

/// Per-joint limits on commanded torque and on how fast it may change per second (the ROS 2
/// bridge applies them to every command before it is published).
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueLimits {
    /// Largest |τ| per joint (N·m or N); `f64::INFINITY` means unlimited.
    pub max_torque: Vec<f64>,
    /// Largest |dτ/dt| per joint (N·m/s or N/s); `f64::INFINITY` means unlimited.
    pub max_rate: Vec<f64>,
}

impl TorqueLimits {
    /// No limits on `num_joints` joints.
    pub fn unlimited(num_joints: usize) -> TorqueLimits {
        TorqueLimits {
            max_torque: vec![f64::INFINITY; num_joints],
            max_rate: vec![f64::INFINITY; num_joints],
        }
    }

    /// The same torque and rate limit on every joint.
    pub fn uniform(num_joints: usize, max_torque: f64, max_rate: f64) -> TorqueLimits {
        TorqueLimits {
            max_torque: vec![max_torque; num_joints],
            max_rate: vec![max_rate; num_joints],
        }
    }

    pub fn num_joints(&self) -> usize {
        self.max_torque.len()
    }
}

/// What [`calc_limited_torque`] had to change, for the run summary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LimitReport {
    /// Joints whose torque was clipped to `max_torque`.
    pub num_saturated: usize,
    /// Joints whose change was clipped to `max_rate · dt`.
    pub num_rate_limited: usize,
    /// Joints whose desired torque was NaN or infinite (commanded as 0 before the rate limit).
    pub num_non_finite: usize,
}

/// Writes into `out` the torque to publish: `desired` clipped to ±`max_torque`, then moved from
/// `previous` (the last published torque) by at most `max_rate · dt` per joint. A non-finite
/// desired value is treated as zero. All slices must have `limits.num_joints()` entries; extra
/// entries in longer slices are ignored. Allocates nothing.
pub fn calc_limited_torque(
    limits: &TorqueLimits,
    previous: &[f64],
    desired: &[f64],
    dt: f64,
    out: &mut [f64],
) -> LimitReport {
    let mut report = LimitReport::default();
    let n = limits
        .num_joints()
        .min(previous.len())
        .min(desired.len())
        .min(out.len());
    let dt = if dt.is_finite() && dt > 0.0 { dt } else { 0.0 };
    for i in 0..n {
        let mut tau = desired[i];
        if !tau.is_finite() {
            report.num_non_finite += 1;
            tau = 0.0;
        }
        let max = limits.max_torque[i].abs();
        if clamp_one(&mut tau, max) {
            report.num_saturated += 1;
        }
        let prev = finite_or_zero(previous[i]);
        if limit_step(&mut tau, prev, limits.max_rate[i].abs() * dt) {
            report.num_rate_limited += 1;
        }
        // A previous torque outside a (new) limit is pulled back inside.
        out[i] = tau.clamp(-max, max);
    }
    report
}

/// Writes the damping-only hold `τ = −B·q̇` for joint velocities `qd` into `tau`, one damping
/// coefficient per joint (N·m·s/rad). A missing or non-finite velocity or coefficient counts as
/// zero, so the hold never commands a non-finite torque. Allocates nothing.
pub fn calc_damping_hold(damping: &[f64], qd: &[f64], tau: &mut [f64]) {
    for (i, t) in tau.iter_mut().enumerate() {
        let v = finite_or_zero(qd.get(i).copied().unwrap_or(0.0));
        let b = finite_or_zero(damping.get(i).copied().unwrap_or(0.0));
        *t = -b * v;
    }
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

/// Clamps `x` into `[-max, max]`; returns true if it changed.
fn clamp_one(x: &mut f64, max: f64) -> bool {
    if *x > max {
        *x = max;
        true
    } else if *x < -max {
        *x = -max;
        true
    } else {
        false
    }
}

/// Moves `x` to within `max_step` of `prev`; returns true if it changed.
fn limit_step(x: &mut f64, prev: f64, max_step: f64) -> bool {
    let d = *x - prev;
    if d > max_step {
        *x = prev + max_step;
        true
    } else if d < -max_step {
        *x = prev - max_step;
        true
    } else {
        false
    }
}

/// Scales `v` so its norm is at most `max`; returns true if it changed.
pub fn clamp_norm(v: &mut [f64], max: f64) -> bool {
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > max {
        let s = if norm > 0.0 { max / norm } else { 0.0 };
        v.iter_mut().for_each(|x| *x *= s);
        true
    } else {
        false
    }
}

/// Clamps `v[i]` into `[-max[i], max[i]]`; returns true if any changed.
pub fn clamp_per_axis(v: &mut [f64], max: &[f64]) -> bool {
    let mut clamped = false;
    for (x, m) in v.iter_mut().zip(max) {
        clamped |= clamp_one(x, *m);
    }
    clamped
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_3_norm_clamp_keeps_direction() {
        let mut v = Vector3::new(3.0, 4.0, 0.0);
        assert!(Clamp3::Norm(2.5).apply(&mut v));
        assert!((v - Vector3::new(1.5, 2.0, 0.0)).norm() < 1e-12);
        let mut w = Vector3::new(0.3, 0.4, 0.0);
        assert!(!Clamp3::Norm(2.5).apply(&mut w));
        assert_eq!(w, Vector3::new(0.3, 0.4, 0.0));
    }

    #[test]
    fn issue_3_per_axis_clamp_clips_each_component() {
        let mut v = Vector3::new(3.0, -4.0, 0.5);
        assert!(Clamp3::PerAxis([1.0, 2.0, 1.0]).apply(&mut v));
        assert_eq!(v, Vector3::new(1.0, -2.0, 0.5));
    }

    #[test]
    fn issue_3_wrench_limit_treats_force_and_torque_apart() {
        let mut w = Vector6::new(30.0, 40.0, 0.0, 0.1, 0.0, 0.0);
        let lim = WrenchLimit {
            force: Some(Clamp3::Norm(10.0)),
            torque: Some(Clamp3::Norm(1.0)),
        };
        assert!(lim.apply(&mut w));
        assert!((w.fixed_rows::<3>(0).norm() - 10.0).abs() < 1e-12);
        assert!((w[3] - 0.1).abs() < 1e-15);
        let mut small = Vector6::new(1.0, 0.0, 0.0, 0.1, 0.0, 0.0);
        assert!(!lim.apply(&mut small));
    }

    #[test]
    fn issue_3_torque_clamp_and_rate_limit() {
        let mut tau = [10.0, -60.0, 3.0];
        assert!(TorqueClamp::PerAxis(vec![50.0, 50.0, 15.0]).apply(&mut tau));
        assert_eq!(tau, [10.0, -50.0, 3.0]);
        let prev = [9.0, -49.5, 0.0];
        let mut t2 = tau;
        assert!(RateLimit::uniform(3, 0.5).apply(&mut t2, &prev));
        assert_eq!(t2, [9.5, -50.0, 0.5]);
        assert!(
            TorqueClamp::PerAxis(vec![1.0])
                .validate("limits", 3)
                .is_err()
        );
        assert!(TorqueClamp::Norm(-1.0).validate("limits", 3).is_err());
        assert!(RateLimit::uniform(3, f64::NAN).validate(3).is_err());
    }

    #[test]
    fn bridge_limiter_saturates_then_rate_limits() {
        let limits = TorqueLimits {
            max_torque: vec![10.0, 10.0, 10.0],
            max_rate: vec![1000.0, 1000.0, f64::INFINITY],
        };
        let prev = [0.0, 9.5, 0.0];
        let desired = [50.0, 9.0, -50.0];
        let mut out = [0.0; 3];
        let r = calc_limited_torque(&limits, &prev, &desired, 0.001, &mut out);
        assert_eq!(out, [1.0, 9.0, -10.0]);
        assert_eq!(r.num_saturated, 2);
        assert_eq!(r.num_rate_limited, 1);
        assert_eq!(r.num_non_finite, 0);
    }

    #[test]
    fn bridge_limiter_non_finite_desired_ramps_towards_zero() {
        let limits = TorqueLimits::uniform(2, 20.0, 100.0);
        let prev = [5.0, -5.0];
        let mut out = [0.0; 2];
        let r = calc_limited_torque(&limits, &prev, &[f64::NAN, f64::INFINITY], 0.01, &mut out);
        assert_eq!(out, [4.0, -4.0]);
        assert_eq!(r.num_non_finite, 2);
        assert!(out.iter().all(|t| t.is_finite()));
    }

    #[test]
    fn bridge_limiter_unlimited_passes_through() {
        let limits = TorqueLimits::unlimited(2);
        let mut out = [0.0; 2];
        let r = calc_limited_torque(&limits, &[0.0, 0.0], &[123.0, -4.0], 0.001, &mut out);
        assert_eq!(out, [123.0, -4.0]);
        assert_eq!(r, LimitReport::default());
    }

    #[test]
    fn damping_hold_ignores_non_finite_inputs() {
        let mut out = [9.0; 4];
        calc_damping_hold(
            &[2.0, 0.5, 1.0, f64::NAN],
            &[1.0, -2.0, f64::NAN, 3.0],
            &mut out,
        );
        assert_eq!(out, [-2.0, 1.0, 0.0, 0.0]);
    }
}
