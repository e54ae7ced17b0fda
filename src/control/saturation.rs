//! Saturation: norm or per-axis clamps on forces, torques and joint-torque vectors, joint torque limits and a torque-rate limit, each reporting whether it clamped.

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
            let d = *t - *p;
            if d > *m {
                *t = *p + *m;
                clamped = true;
            } else if d < -*m {
                *t = *p - *m;
                clamped = true;
            }
        }
        clamped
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
        if *x > *m {
            *x = *m;
            clamped = true;
        } else if *x < -*m {
            *x = -*m;
            clamped = true;
        }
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
}
