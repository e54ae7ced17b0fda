//! Torque saturation and torque-rate limiting applied to every command before it is published.

/// Per-joint limits on commanded torque and on how fast it may change.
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
/// entries in longer slices are ignored.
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
        if tau > max {
            tau = max;
            report.num_saturated += 1;
        } else if tau < -max {
            tau = -max;
            report.num_saturated += 1;
        }
        let prev = if previous[i].is_finite() {
            previous[i]
        } else {
            0.0
        };
        let step = limits.max_rate[i].abs() * dt;
        let delta = tau - prev;
        if delta > step {
            tau = prev + step;
            report.num_rate_limited += 1;
        } else if delta < -step {
            tau = prev - step;
            report.num_rate_limited += 1;
        }
        // A previous torque outside a (new) limit is pulled back inside.
        out[i] = tau.clamp(-max, max);
    }
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturates_then_rate_limits() {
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
    fn non_finite_desired_ramps_towards_zero() {
        let limits = TorqueLimits::uniform(2, 20.0, 100.0);
        let prev = [5.0, -5.0];
        let mut out = [0.0; 2];
        let r = calc_limited_torque(&limits, &prev, &[f64::NAN, f64::INFINITY], 0.01, &mut out);
        assert_eq!(out, [4.0, -4.0]);
        assert_eq!(r.num_non_finite, 2);
        assert!(out.iter().all(|t| t.is_finite()));
    }

    #[test]
    fn unlimited_passes_through() {
        let limits = TorqueLimits::unlimited(2);
        let mut out = [0.0; 2];
        let r = calc_limited_torque(&limits, &[0.0, 0.0], &[123.0, -4.0], 0.001, &mut out);
        assert_eq!(out, [123.0, -4.0]);
        assert_eq!(r, LimitReport::default());
    }
}
