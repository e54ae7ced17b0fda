//! Safe stopping: on a fault, Ctrl-C, SIGTERM or SIGHUP the commanded torque ramps from the last good controller output to a damping-only hold.

use crate::control::saturation::calc_damping_hold;

/// Why a run is stopping early.
#[derive(Clone, Debug, PartialEq)]
pub enum StopCause {
    /// The user pressed Ctrl-C.
    Interrupted,
    /// A termination signal arrived (SIGTERM from a process manager, SIGHUP from a closed
    /// terminal): its number.
    Signal { number: i32 },
    /// A NaN or Inf appeared; `what` names the element and the script line.
    NonFinite { what: String },
    /// The backend failed (lost robot, watchdog, simulator error).
    Backend { message: String },
    /// The tick panicked; the panic was caught so that the backend's final stop still ran.
    Panic { message: String },
}

impl StopCause {
    pub fn describe(&self) -> String {
        match self {
            StopCause::Interrupted => "interrupted by Ctrl-C".to_string(),
            StopCause::Signal { number } => format!("stopped by {}", signal_name(*number)),
            StopCause::NonFinite { what } => format!("non-finite value in {what}"),
            StopCause::Backend { message } => message.clone(),
            StopCause::Panic { message } => {
                format!("a panic in the control loop: {message}")
            }
        }
    }
}

/// `SIGTERM`, `SIGHUP`, or `signal N`.
fn signal_name(n: i32) -> String {
    match n {
        1 => "SIGHUP".into(),
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}

/// A ramp from the controller's last finite torque to `τ = −B q̇` over `ramp_s`, then a hold for `hold_s`.
#[derive(Clone, Debug)]
pub struct SafeStop {
    pub ramp_s: f64,
    pub hold_s: f64,
    /// Joint damping of the hold, in N·m·s/rad per joint.
    pub hold_damping: Vec<f64>,
    started_at: Option<f64>,
    last_good: Vec<f64>,
}

impl SafeStop {
    pub fn new(num_joints: usize, hold_damping: f64, ramp_s: f64, hold_s: f64) -> Self {
        SafeStop {
            ramp_s: ramp_s.max(0.0),
            hold_s: hold_s.max(0.0),
            hold_damping: vec![hold_damping; num_joints],
            started_at: None,
            last_good: vec![0.0; num_joints],
        }
    }

    pub fn is_active(&self) -> bool {
        self.started_at.is_some()
    }

    /// Remembers the controller's torque while all is well. Non-finite entries are not kept.
    pub fn record_good(&mut self, tau: &[f64]) {
        if self.started_at.is_none() && tau.iter().all(|v| v.is_finite()) {
            self.last_good.copy_from_slice(tau);
        }
    }

    /// Starts the stop at time `t` (a second trigger keeps the first start).
    pub fn trigger(&mut self, t: f64) {
        self.started_at.get_or_insert(t);
    }

    /// Whether the ramp and the hold are over at time `t`.
    pub fn finished(&self, t: f64) -> bool {
        self.started_at
            .is_some_and(|s| t - s >= self.ramp_s + self.hold_s)
    }

    /// Writes the stop torque for time `t` and joint velocities `qd` into `tau`. Allocates nothing.
    pub fn calc_torque(&self, t: f64, qd: &[f64], tau: &mut [f64]) {
        let Some(start) = self.started_at else { return };
        let alpha = if self.ramp_s > 0.0 {
            ((t - start) / self.ramp_s).clamp(0.0, 1.0)
        } else {
            1.0
        };
        calc_damping_hold(&self.hold_damping, qd, tau);
        for (i, out) in tau.iter_mut().enumerate() {
            let hold = *out;
            *out = (1.0 - alpha) * self.last_good.get(i).copied().unwrap_or(0.0) + alpha * hold;
        }
    }
}

/// The index of the first non-finite value, if any.
pub fn first_non_finite(v: &[f64]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_from_last_good_torque_to_damping_hold() {
        let mut s = SafeStop::new(2, 2.0, 0.2, 0.5);
        s.record_good(&[10.0, -4.0]);
        s.record_good(&[f64::NAN, 1.0]); // ignored: not finite
        assert!(!s.is_active());
        s.trigger(1.0);
        s.trigger(1.1); // keeps the first start
        let qd = [0.5, -1.0];
        let mut tau = [0.0; 2];
        s.calc_torque(1.0, &qd, &mut tau);
        assert_eq!(tau, [10.0, -4.0]);
        s.calc_torque(1.1, &qd, &mut tau);
        assert!((tau[0] - (0.5 * 10.0 - 0.5)).abs() < 1e-12);
        s.calc_torque(1.3, &qd, &mut tau);
        assert_eq!(tau, [-1.0, 2.0]);
        assert!(!s.finished(1.6));
        assert!(s.finished(1.7));
    }

    #[test]
    fn finds_non_finite_values() {
        assert_eq!(first_non_finite(&[1.0, 2.0]), None);
        assert_eq!(first_non_finite(&[1.0, f64::INFINITY, f64::NAN]), Some(1));
    }
}
