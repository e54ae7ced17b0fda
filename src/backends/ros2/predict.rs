//! Dead reckoning for the final stop when the states have stopped: the arm's state predicted
//! from the last fresh state and the torques sent since, by the model's forward dynamics.
//!
//! A watchdog trip or a lost robot leaves the final stop no measured velocity to damp. The
//! robot meanwhile kept applying the commands made from the last state, for the watchdog's
//! whole wait. The predictor integrates M(q) q̈ = τ − C(q, q̇) q̇ − g(q) (g only for a robot that
//! does not cancel gravity itself) over the driven joints, the other joints held, so that the
//! final stop can damp the predicted arm to rest before it hands over or holds. It is open
//! loop: friction, contact and model error are not in it, so its use is bounded in time
//! ([`PREDICT_MAX`]).

use super::driven::Driven;
use crate::model::{
    Data, Model, calc_coriolis, calc_joint_kinematics, calc_mass_matrix, calc_rnea,
};
use nalgebra::{DMatrix, DVector};
use std::time::{Duration, Instant};

/// The longest a prediction is used, from the last fresh state. Beyond it the final stop is
/// blind (the robot's own hold at once, or g(q) at the predicted pose).
pub const PREDICT_MAX: Duration = Duration::from_millis(800);
/// The integration step: semi-implicit Euler, at most this long.
pub const STEP: Duration = Duration::from_millis(1);

/// The predicted state of the driven joints, made allocation-free per step.
#[derive(Clone, Debug)]
pub struct Predictor {
    dofs: Vec<usize>,
    /// The robot does not cancel gravity itself: g(q) is in its dynamics.
    gravity: bool,
    data: Data,
    /// Model-order position and velocity (non-driven joints keep their position, zero speed).
    q: Vec<f64>,
    v: Vec<f64>,
    zeros: Vec<f64>,
    /// The driven block of M (its buffer reused by the Cholesky factorisation) and the
    /// right-hand side.
    m: DMatrix<f64>,
    rhs: DVector<f64>,
    /// Time of the last fresh state, and of the prediction.
    origin: Option<Instant>,
    at: Instant,
    /// The prediction went non-finite or the model's mass matrix was not positive definite.
    failed: bool,
}

impl Predictor {
    /// A predictor for `driven`'s joints of `model`; `gravity`: the robot's dynamics include
    /// g(q) (it does not cancel gravity itself).
    pub fn new(model: &Model, driven: &Driven, gravity: bool) -> Option<Predictor> {
        let n = model.num_dofs();
        if driven.dofs.iter().any(|&d| d >= n) {
            return None;
        }
        let k = driven.dofs.len();
        Some(Predictor {
            dofs: driven.dofs.clone(),
            gravity,
            data: Data::new(model),
            q: vec![0.0; n],
            v: vec![0.0; n],
            zeros: vec![0.0; n],
            m: DMatrix::zeros(k, k),
            rhs: DVector::zeros(k),
            origin: None,
            at: Instant::now(),
            failed: false,
        })
    }

    /// A fresh state at `t`: `q` in model order, `qd` of the driven joints.
    pub fn reset(&mut self, q: &[f64], qd: &[f64], t: Instant) {
        if q.len() != self.q.len() || qd.len() != self.dofs.len() {
            self.origin = None;
            return;
        }
        self.q.copy_from_slice(q);
        self.v.fill(0.0);
        for (&d, &w) in self.dofs.iter().zip(qd) {
            self.v[d] = w;
        }
        self.origin = Some(t);
        self.at = t;
        self.failed = false;
    }

    /// Integrates to `t` with the driven joints' torque `tau` acting all along (the command
    /// the robot kept since the last step).
    pub fn advance_to(&mut self, model: &Model, tau: &[f64], t: Instant) {
        if self.origin.is_none() || self.failed || tau.len() != self.dofs.len() {
            return;
        }
        while self.at < t {
            let dt = (t - self.at).min(STEP);
            self.step(model, tau, dt.as_secs_f64());
            self.at += dt;
            if self.failed {
                return;
            }
        }
    }

    fn step(&mut self, model: &Model, tau: &[f64], dt: f64) {
        let k = self.dofs.len();
        calc_joint_kinematics(model, &mut self.data, &self.q);
        let mm = calc_mass_matrix(model, &mut self.data);
        for (r, &i) in self.dofs.iter().enumerate() {
            for (c, &j) in self.dofs.iter().enumerate() {
                self.m[(r, c)] = mm[(i, j)];
            }
        }
        let bias = if self.gravity {
            calc_rnea(model, &mut self.data, &self.v, &self.zeros)
        } else {
            calc_coriolis(model, &mut self.data, &self.v)
        };
        for (r, &i) in self.dofs.iter().enumerate() {
            self.rhs[r] = tau[r] - bias[i];
        }
        // As model::linalg's task inverses: nalgebra's Cholesky on the taken buffer, given back.
        let Some(chol) = nalgebra::Cholesky::new(std::mem::take(&mut self.m)) else {
            self.m = DMatrix::zeros(k, k);
            self.failed = true;
            return;
        };
        chol.solve_mut(&mut self.rhs);
        self.m = chol.unpack_dirty();
        for (r, &i) in self.dofs.iter().enumerate() {
            self.v[i] += dt * self.rhs[r];
            self.q[i] += dt * self.v[i];
        }
        if !self.q.iter().chain(&self.v).all(|x| x.is_finite()) {
            self.failed = true;
        }
    }

    /// The prediction at its time, model-order `q` and the driven joints' velocities into
    /// `qd`, while it is usable (made from a fresh state no more than [`PREDICT_MAX`] ago).
    pub fn state(&self, qd: &mut [f64]) -> Option<&[f64]> {
        let origin = self.origin?;
        if self.failed || self.at - origin > PREDICT_MAX || qd.len() != self.dofs.len() {
            return None;
        }
        for (slot, &d) in qd.iter_mut().zip(&self.dofs) {
            *slot = self.v[d];
        }
        Some(&self.q)
    }

    /// How long the prediction runs past the last fresh state.
    pub fn horizon(&self) -> Duration {
        self.origin.map_or(Duration::ZERO, |o| self.at - o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // One revolute joint about y carrying 2 kg at 0.5 m along x (horizontal at 0).
    use super::super::final_stop::tests::pendulum;

    #[test]
    fn a_coasting_arm_keeps_its_speed_and_a_torque_accelerates_it() {
        let (model, driven) = pendulum();
        // The robot cancels gravity itself: no torque, constant speed.
        let mut p = Predictor::new(&model, &driven, false).expect("predictor");
        let t0 = Instant::now();
        p.reset(&[0.0], &[0.4], t0);
        p.advance_to(&model, &[0.0], t0 + Duration::from_millis(100));
        let mut qd = [0.0];
        let q = p.state(&mut qd).expect("usable")[0];
        assert!((qd[0] - 0.4).abs() < 1e-9, "{qd:?}");
        assert!((q - 0.04).abs() < 1e-3, "{q}");
        // M = 0.01 + 2 · 0.25 = 0.51 kg·m²: 1.02 N·m gives 2 rad/s² about y.
        p.reset(&[0.0], &[0.0], t0);
        p.advance_to(&model, &[1.02], t0 + Duration::from_millis(100));
        p.state(&mut qd).expect("usable");
        assert!((qd[0] - 0.2).abs() < 1e-6, "{qd:?}");
    }

    #[test]
    fn gravity_pulls_an_uncompensated_arm_and_g_of_q_holds_it() {
        let (model, driven) = pendulum();
        let mut p = Predictor::new(&model, &driven, true).expect("predictor");
        let t0 = Instant::now();
        let mut data = Data::new(&model);
        calc_joint_kinematics(&model, &mut data, &[0.0]);
        let g = crate::model::calc_gravity(&model, &mut data)[0];
        p.reset(&[0.0], &[0.0], t0);
        p.advance_to(&model, &[g], t0 + Duration::from_millis(50));
        let mut qd = [0.0];
        p.state(&mut qd).expect("usable");
        assert!(qd[0].abs() < 1e-6, "held: {qd:?}");
        // Without the hold it falls: 2 · 9.81 · 0.5 / 0.51 = 19.2 rad/s² at first.
        p.reset(&[0.0], &[0.0], t0);
        p.advance_to(&model, &[0.0], t0 + Duration::from_millis(10));
        p.state(&mut qd).expect("usable");
        assert!((qd[0].abs() - 0.192).abs() < 0.01, "{qd:?}");
    }

    #[test]
    fn a_prediction_is_not_used_past_its_bound_or_before_a_state() {
        let (model, driven) = pendulum();
        let mut p = Predictor::new(&model, &driven, false).expect("predictor");
        let mut qd = [0.0];
        assert!(p.state(&mut qd).is_none(), "no state yet");
        let t0 = Instant::now();
        p.reset(&[0.0], &[0.1], t0);
        p.advance_to(&model, &[0.0], t0 + PREDICT_MAX);
        assert!(p.state(&mut qd).is_some());
        p.advance_to(&model, &[0.0], t0 + PREDICT_MAX + STEP);
        assert!(p.state(&mut qd).is_none(), "past the bound");
        assert_eq!(p.horizon(), PREDICT_MAX + STEP);
    }
}
