//! The stale hold: what the loop commands while the newest state is too old to control with
//! and the watchdog has not tripped yet. A brake that stops the arm as the model sees it at the
//! last state, then the hold torque there (g(q) at the last state, or zero).

use crate::model::{Data, Model, calc_joint_kinematics, calc_mass_matrix};
use std::time::Duration;

/// Control periods the newest state may be old before the loop stops pushing with torques
/// made from it. A controller's torque from an old state is open loop: mid-swing it keeps
/// pushing an arm that has moved on, for as long as the watchdog waits. Shorter stalls of the
/// states (a loaded machine, a robot that itself stalled and then catches up on the last
/// command) keep the controller's torque.
pub const STALE_HOLD_PERIODS: u32 = 20;
/// The brake stops the arm's velocity at the last state in this long.
pub const BRAKE_TIME: Duration = Duration::from_millis(50);

/// The stale hold of one run: its brake, made when the hold starts.
#[derive(Clone, Debug, Default)]
pub struct StaleHold {
    /// −M(q) q̇ / [`BRAKE_TIME`] at the last state (driven order); empty without a model.
    brake: Vec<f64>,
    active: bool,
}

impl StaleHold {
    /// Whether a state `since_fresh` old is too old to control with at control `period`.
    pub fn is_stale(since_fresh: Duration, period: Duration) -> bool {
        since_fresh > period * STALE_HOLD_PERIODS
    }

    /// A fresh state came: the next stale hold makes its brake anew.
    pub fn clear(&mut self) {
        self.active = false;
    }

    /// The command of a tick `since_fresh` after the last fresh state (driven order, into
    /// `out`): `hold` plus, for [`BRAKE_TIME`] after the hold started, the brake. On the hold's
    /// first tick the brake is made from `model` at `q` (model order) with the last state's
    /// driven velocities `qd`: the constant torque that brings the model's arm from `qd` to rest
    /// in [`BRAKE_TIME`] (the joint-space inertia times the deceleration).
    #[allow(clippy::too_many_arguments)]
    pub fn calc(
        &mut self,
        model: Option<(&Model, &mut Data)>,
        q: &[f64],
        dofs: &[usize],
        qd: &[f64],
        hold: &[f64],
        since_fresh: Duration,
        period: Duration,
        out: &mut [f64],
    ) {
        if !self.active {
            self.active = true;
            self.brake.clear();
            if let Some((model, data)) = model
                && q.len() == model.num_dofs()
                && qd.len() == dofs.len()
                && dofs.iter().all(|&d| d < q.len())
            {
                calc_joint_kinematics(model, data, q);
                let m = calc_mass_matrix(model, data);
                let t = BRAKE_TIME.as_secs_f64();
                self.brake.extend(dofs.iter().map(|&i| {
                    let p: f64 = dofs.iter().zip(qd).map(|(&j, v)| m[(i, j)] * v).sum();
                    -p / t
                }));
            }
        }
        out.copy_from_slice(hold);
        let held = since_fresh.saturating_sub(period * STALE_HOLD_PERIODS);
        if held < BRAKE_TIME && self.brake.len() == out.len() {
            for (t, b) in out.iter_mut().zip(&self.brake) {
                if b.is_finite() {
                    *t += b;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::final_stop::tests::PENDULUM;
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    #[test]
    fn stale_after_twenty_periods() {
        assert!(!StaleHold::is_stale(20 * MS, MS));
        assert!(StaleHold::is_stale(21 * MS, MS));
        assert!(!StaleHold::is_stale(30 * MS, 2 * MS));
    }

    #[test]
    fn brakes_the_model_to_rest_then_holds() {
        // M = 0.51 kg·m² about the pendulum's joint.
        let model = Model::from_urdf_str(PENDULUM, "pendulum.urdf").expect("urdf");
        let mut data = Data::new(&model);
        let mut hold = StaleHold::default();
        let mut out = [f64::NAN];
        // 0.4 rad/s: 0.51 · 0.4 / 0.05 s = 4.08 N·m against the motion, on top of the hold.
        let mut at = |hold: &mut StaleHold, since: Duration, qd: f64, data: &mut Data| {
            hold.calc(
                Some((&model, data)),
                &[0.0],
                &[0],
                &[qd],
                &[1.5],
                since,
                MS,
                &mut out,
            );
            out[0]
        };
        let first = at(&mut hold, 21 * MS, 0.4, &mut data);
        assert!((first - (1.5 - 4.08)).abs() < 1e-9, "{first}");
        // The brake is kept from the hold's start (a later velocity does not change it) ...
        let later = at(&mut hold, 69 * MS, -3.0, &mut data);
        assert!((later - first).abs() < 1e-12, "{later}");
        // ... and ends after BRAKE_TIME: the hold alone.
        assert_eq!(at(&mut hold, 71 * MS, 0.4, &mut data), 1.5);
        // A fresh state ends the hold; the next one brakes on its own velocity.
        hold.clear();
        let again = at(&mut hold, 21 * MS, -0.4, &mut data);
        assert!((again - (1.5 + 4.08)).abs() < 1e-9, "{again}");
    }

    #[test]
    fn without_a_model_only_the_hold() {
        let mut hold = StaleHold::default();
        let mut out = [0.0; 2];
        hold.calc(
            None,
            &[0.0, 0.0],
            &[0, 1],
            &[1.0, 1.0],
            &[2.0, -1.0],
            30 * MS,
            MS,
            &mut out,
        );
        assert_eq!(out, [2.0, -1.0]);
    }
}
