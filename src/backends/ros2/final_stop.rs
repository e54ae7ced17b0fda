//! The bridge's final stop, the same on every exit path (task end, `fail`, a fault, a signal,
//! a caught panic): damp the arm to rest from fresh states, then leave one command that holds
//! it there, g(q) at the rest pose for a robot that does not cancel gravity itself, zero torque
//! for one that does. A forward effort controller keeps that last command. With the bridge
//! block's `hold_controller`, the damping goes on until ros2_control's controller manager has
//! switched to that controller instead (the robot's own hold); g(q) is the fallback. Without
//! fresh states (a watchdog trip, a lost robot) the damping acts on the model's prediction of
//! the arm from the last state and the commands sent since ([`super::predict`]), for as long
//! as that prediction may be used.

use super::bridge::Bridge;
use super::driven::Driven;
use super::fault::{TestFault, write_fails};
use super::handover::{HOLD_SWITCH, Handover};
use super::predict::Predictor;
use crate::model::{Data, Model, calc_gravity, calc_joint_kinematics, calc_mass_matrix};
use crate::runtime::backend::FinalStop;
use std::time::{Duration, Instant};

/// Joint speed below which the arm counts as at rest, rad/s (every driven joint).
pub const REST_SPEED: f64 = 0.05;
/// How long the speeds must stay below [`REST_SPEED`].
pub const REST_FOR: Duration = Duration::from_millis(100);
/// The damping lasts at least this long, so that the last commands of the run are superseded.
pub const DAMP_MIN: Duration = Duration::from_millis(200);
/// The damping ends after this long even if the arm is not at rest (or no state came).
pub const DAMP_MAX: Duration = Duration::from_millis(1500);
/// On a prediction the damping is at least M_ii / this (a time constant, s): the predicted
/// arm is stopped soon, before its error grows, and no measurement delay bounds the gain.
pub const PREDICTED_DAMPING_TIME: f64 = 0.1;
/// Attempts at publishing the last command.
pub const LAST_TRIES: u32 = 5;
/// How long the participant stays up after the last command (no acknowledgement wait in
/// ros2-client: give the reliable writers a moment to deliver it).
pub const DELIVERY: Duration = Duration::from_millis(50);

/// What the final stop works with.
pub struct StopPlan<'a> {
    pub driven: &'a Driven,
    /// The script's model: it bounds each joint's damping by its inertia.
    pub model: Option<&'a Model>,
    /// The robot does not cancel gravity itself (`compensate gravity`): hold with g(q).
    pub gravity: bool,
    /// The loop's newest state in model order (joints the bridge does not drive keep theirs).
    pub q: Vec<f64>,
    /// Damping, N·m·s/rad per joint.
    pub damping: f64,
    /// A state older than this is not damped on.
    pub fresh_for: Duration,
    pub period: Duration,
    /// The test hook's fault, and the task time now (for its window).
    pub fault: Option<TestFault>,
    pub task_time: &'a dyn Fn() -> f64,
    /// Injected write failures so far (the hook's count).
    pub injected: &'a mut u64,
    /// The hand-over to the robot's own hold after the damping (`hold_controller`).
    pub handover: Option<&'a Handover>,
    /// The loop's prediction of the arm since the last fresh state (with a model, on the
    /// wall clock).
    pub predictor: Option<&'a mut Predictor>,
}

/// Publishes the final stop's commands: counts failed publishes (injected or real).
struct Sender<'a> {
    fault: Option<TestFault>,
    task_time: &'a dyn Fn() -> f64,
    injected: &'a mut u64,
    write_errors: u64,
}

impl Sender<'_> {
    fn send(&mut self, bridge: &mut Bridge, tau: &[f64]) -> bool {
        if write_fails(self.fault, (self.task_time)(), *self.injected) {
            *self.injected += 1;
            self.write_errors += 1;
            return false;
        }
        match bridge.send_final(tau) {
            Ok(r) => r.published,
            Err(_) => {
                self.write_errors += 1;
                false
            }
        }
    }
}

/// The damping of the final stop: each [`Damper::step`] reads the newest state and makes the
/// command τ = g(q) − B q̇ from it (g(q) alone without a fresh state).
struct Damper<'a> {
    driven: &'a Driven,
    model: Option<&'a Model>,
    gravity: Option<&'a Model>,
    data: Option<Data>,
    effort: Option<Vec<f64>>,
    q: Vec<f64>,
    damping: f64,
    fresh_for: Duration,
    period: Duration,
    tau: Vec<f64>,
    g: Vec<f64>,
    gains: Vec<f64>,
    /// The longest recent delay between a state and the command made from it, s: the loop's
    /// own period when it keeps up, more on a loaded machine.
    delay: f64,
    last_iter: Instant,
    last_fresh: Instant,
    start: Instant,
    rest_since: Option<Instant>,
    /// Time since `start` of the last step with a fresh state.
    damped: Duration,
    at_rest: bool,
    /// The last step had a fresh state.
    fresh: bool,
    predictor: Option<&'a mut Predictor>,
    /// The predicted velocities of the driven joints, and whether the last step used them.
    qd_pred: Vec<f64>,
    predicted: bool,
    /// Time since `start` of the last step on a prediction, and the longest the prediction
    /// ran past the last fresh state.
    predicted_for: Duration,
    dead_reckoned: Duration,
}

impl<'a> Damper<'a> {
    fn new(bridge: &Bridge, plan: &mut StopPlan<'a>) -> Damper<'a> {
        let model = plan.model.filter(|m| m.num_dofs() == plan.q.len());
        let n = plan.driven.names.len();
        let now = Instant::now();
        Damper {
            driven: plan.driven,
            model,
            gravity: model.filter(|_| plan.gravity),
            data: model.map(Data::new),
            effort: model.map(Model::effort_limits),
            q: plan.q.clone(),
            damping: plan.damping,
            fresh_for: plan.fresh_for,
            period: plan.period,
            tau: vec![0.0; n],
            g: vec![0.0; n],
            gains: vec![plan.damping; n],
            delay: plan.period.as_secs_f64(),
            last_iter: now,
            last_fresh: now.checked_sub(bridge.since_fresh()).unwrap_or(now),
            start: now,
            rest_since: None,
            damped: Duration::ZERO,
            at_rest: false,
            fresh: false,
            predictor: plan.predictor.take().filter(|_| model.is_some()),
            qd_pred: vec![0.0; n],
            predicted: false,
            predicted_for: Duration::ZERO,
            dead_reckoned: Duration::ZERO,
        }
    }

    fn elapsed(&self) -> Duration {
        self.start.elapsed()
    }

    /// Reads the newest state and fills `tau` (damping) and `g` (the hold at this pose).
    fn step(&mut self, bridge: &mut Bridge) {
        // The watchdog stops counting fresh states once latched: count them here.
        if bridge.read_state().is_ok_and(|r| r.fresh) {
            self.last_fresh = Instant::now();
        }
        let now = Instant::now();
        let age = now - self.last_fresh;
        let fresh = bridge.state().is_some() && age <= self.fresh_for;
        self.fresh = fresh;
        if let Some(s) = bridge.state() {
            for (k, &dof) in self.driven.dofs.iter().enumerate() {
                if let Some(slot) = self.q.get_mut(dof) {
                    *slot = s.q[k];
                }
            }
        }
        self.predicted = false;
        if let (Some(p), Some(model)) = (self.predictor.as_deref_mut(), self.model) {
            match bridge.state().filter(|_| fresh) {
                Some(s) => p.reset(&self.q, &s.qd, now),
                None => {
                    // The robot kept the last command sent since the previous step.
                    p.advance_to(model, bridge.last_torque(), now);
                    if let Some(q) = p.state(&mut self.qd_pred) {
                        for &dof in &self.driven.dofs {
                            self.q[dof] = q[dof];
                        }
                        self.predicted = true;
                        self.dead_reckoned = self.dead_reckoned.max(p.horizon());
                    }
                }
            }
        }
        let iter = now - self.last_iter;
        self.last_iter = now;
        // A prediction is of now: only the step's own lag delays its command.
        let lag = if self.predicted { Duration::ZERO } else { age };
        self.delay = (0.95 * self.delay)
            .max(iter.as_secs_f64() + lag.as_secs_f64())
            .max(self.period.as_secs_f64());
        let (driven, effort) = (self.driven, self.effort.as_deref());
        calc_hold(
            self.gravity,
            self.data.as_mut(),
            &self.q,
            driven,
            effort,
            &mut self.g,
        );
        calc_gains(
            self.model,
            self.data.as_mut(),
            &self.q,
            driven,
            self.damping,
            self.delay,
            &mut self.gains,
        );
        if self.predicted
            && let Some(data) = self.data.as_ref()
        {
            // calc_gains left M(q) at this pose in `data`.
            for (b, &dof) in self.gains.iter_mut().zip(&driven.dofs) {
                let m = data.mass_matrix[(dof, dof)];
                if m.is_finite() {
                    *b = b.max(m / PREDICTED_DAMPING_TIME);
                }
            }
        }
        let measured = bridge.state().filter(|_| fresh).map(|s| s.qd.as_slice());
        let velocity = measured.or(self.predicted.then_some(self.qd_pred.as_slice()));
        match velocity {
            Some(qd) => {
                if measured.is_some() {
                    self.damped = now - self.start;
                } else {
                    self.predicted_for = now - self.start;
                }
                let speed = qd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                self.rest_since = if speed < REST_SPEED {
                    Some(self.rest_since.unwrap_or(now))
                } else {
                    None
                };
                self.at_rest = self.rest_since.is_some_and(|r| now - r >= REST_FOR);
                let parts = self.g.iter().zip(qd).zip(&self.gains);
                for (t, ((g, qd), b)) in self.tau.iter_mut().zip(parts) {
                    *t = g - b * qd;
                }
                clamp(&mut self.tau, driven, effort);
            }
            // No damping on a velocity nobody updates or predicts: hold against gravity and
            // wait for the states to come back.
            None => {
                self.rest_since = None;
                self.tau.copy_from_slice(&self.g);
            }
        }
    }

    /// One period of damping: a step, its command, and the wait for the next period.
    fn damp_once(&mut self, bridge: &mut Bridge, sender: &mut Sender<'_>) {
        self.step(bridge);
        sender.send(bridge, &self.tau);
        std::thread::sleep(self.period.min(Duration::from_millis(2)));
    }
}

/// Sends the final sequence on `bridge`. A write error is counted and the next period tries
/// again; the last command is tried up to [`LAST_TRIES`] times. With a hand-over, the damping
/// goes on until the controller manager answers the switch; a refused or unanswered switch
/// falls back to the last command.
pub fn run_final_stop(bridge: &mut Bridge, mut plan: StopPlan<'_>) -> FinalStop {
    let mut damper = Damper::new(bridge, &mut plan);
    let StopPlan {
        fault,
        task_time,
        injected,
        handover,
        ..
    } = plan;
    let mut sender = Sender {
        fault,
        task_time,
        injected,
        write_errors: 0,
    };
    loop {
        damper.step(bridge);
        let elapsed = damper.elapsed();
        // Without states or a usable prediction there is nothing to damp with: the robot's own
        // hold, which reads its own encoders, takes over at once rather than a blind g(q) (the
        // effort controller it replaces needs no superseding command).
        let blind = handover.is_some() && !damper.fresh && !damper.predicted;
        if blind || (elapsed >= DAMP_MIN && damper.at_rest) || elapsed >= DAMP_MAX {
            break;
        }
        sender.send(bridge, &damper.tau);
        std::thread::sleep(damper.period.min(Duration::from_millis(2)));
    }
    let switch = handover.map(|h| {
        let outcome = h.switch(|| damper.damp_once(bridge, &mut sender));
        (h, outcome)
    });
    let switched = switch.as_ref().is_some_and(|(_, o)| o.is_switched());
    // The last command, which the robot's controller keeps: g(q) at the rest pose (or zero).
    // After a switch the effort controller is inactive and nothing more is sent.
    let mut last_delivered = switched;
    for _ in 0..LAST_TRIES {
        if switched {
            break;
        }
        damper.step(bridge);
        if sender.send(bridge, &damper.g) {
            last_delivered = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(DELIVERY);
    let hold = if damper.gravity.is_some() {
        "g(q) at the rest pose"
    } else {
        "zero torque (the robot cancels gravity itself)"
    };
    let (damped, predicted) = (damper.damped, damper.predicted_for);
    let horizon = damper.dead_reckoned.as_secs_f64() * 1e3;
    let end = if damper.at_rest {
        "to rest"
    } else {
        "without reaching rest"
    };
    let how = if damped.is_zero() && predicted.is_zero() {
        "no fresh state to damp with".to_string()
    } else if damped > predicted && !predicted.is_zero() {
        format!(
            "no fresh state for {:.2} s: damped the model's prediction of the arm (dead reckoning {horizon:.0} ms past the last state), then the measured arm {end} in {:.2} s",
            predicted.as_secs_f64(),
            damped.as_secs_f64()
        )
    } else if !predicted.is_zero() {
        format!(
            "no fresh state: damped the model's prediction of the arm {end} in {:.2} s (dead reckoning {horizon:.0} ms past the last state)",
            predicted.as_secs_f64()
        )
    } else if damper.at_rest {
        format!("damped to rest in {:.2} s", damped.as_secs_f64())
    } else {
        format!(
            "damped for {:.2} s without reaching rest",
            damped.as_secs_f64()
        )
    };
    let left = match &switch {
        Some((h, o)) if o.is_switched() => h.describe_switched(o),
        Some((h, o)) => format!("{}, so left {hold}", h.describe_failed(o)),
        None => format!("left {hold}"),
    };
    let delivered = if last_delivered {
        String::new()
    } else {
        format!(
            "; the last command could not be published in {LAST_TRIES} tries, the robot keeps an earlier one"
        )
    };
    let errors = match sender.write_errors {
        0 => String::new(),
        n => format!(" ({n} commands failed to publish and were retried)"),
    };
    FinalStop {
        description: format!("{how}, then {left}{errors}{delivered}"),
        damped_s: damped.as_secs_f64(),
        predicted_s: predicted.as_secs_f64(),
        at_rest: damper.at_rest,
        write_errors: sender.write_errors,
        last_delivered,
        hold_controller: switch
            .as_ref()
            .filter(|(_, o)| o.is_switched())
            .map(|(h, _)| h.controller().to_string()),
        warning: switch
            .as_ref()
            .filter(|(_, o)| !o.is_switched())
            .map(|(h, o)| {
                format!(
                    "{HOLD_SWITCH}: {}; the final stop left {hold} instead",
                    h.describe_failed(o)
                )
            }),
    }
}

/// g(q) of the driven joints at `q` (zeros without a model), within the effort limits.
fn calc_hold(
    gravity: Option<&Model>,
    data: Option<&mut Data>,
    q: &[f64],
    driven: &Driven,
    effort: Option<&[f64]>,
    out: &mut [f64],
) {
    out.fill(0.0);
    if let (Some(model), Some(data)) = (gravity, data)
        && q.len() == model.num_dofs()
    {
        calc_joint_kinematics(model, data, q);
        let full = calc_gravity(model, data);
        for (slot, &dof) in out.iter_mut().zip(&driven.dofs) {
            *slot = full[dof];
        }
    }
    clamp(out, driven, effort);
}

/// Each driven joint's damping: `damping`, but at most `0.5 M_ii / delay`, so that a light
/// joint (a wrist) is not pushed past rest by a command made from a state `delay` old (the
/// discrete damping `b Δt / M` must stay well below 2). Without a model, `damping` for all.
fn calc_gains(
    model: Option<&Model>,
    data: Option<&mut Data>,
    q: &[f64],
    driven: &Driven,
    damping: f64,
    delay: f64,
    out: &mut [f64],
) {
    out.fill(damping);
    let (Some(model), Some(data)) = (model, data) else {
        return;
    };
    calc_joint_kinematics(model, data, q);
    let m = calc_mass_matrix(model, data);
    for (b, &dof) in out.iter_mut().zip(&driven.dofs) {
        let bound = 0.5 * m[(dof, dof)] / delay.max(1e-4);
        if bound.is_finite() {
            *b = b.min(bound);
        }
    }
}

fn clamp(tau: &mut [f64], driven: &Driven, effort: Option<&[f64]>) {
    let Some(effort) = effort else { return };
    for (t, &dof) in tau.iter_mut().zip(&driven.dofs) {
        let limit = effort.get(dof).copied().unwrap_or(f64::INFINITY);
        *t = t.clamp(-limit, limit);
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// One revolute joint about y carrying 2 kg at 0.5 m along x: g = m g l cos q.
    const PENDULUM: &str = r#"<robot name="pendulum">
  <link name="base"/>
  <link name="rod">
    <inertial><origin xyz="0.5 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="rod"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="12" velocity="2"/></joint>
</robot>"#;

    /// The pendulum and its one driven joint (also the predictor's tests' robot).
    pub(in crate::backends::ros2) fn pendulum() -> (Model, Driven) {
        let model = Model::from_urdf_str(PENDULUM, "pendulum.urdf").expect("urdf");
        let driven = Driven {
            names: vec!["j".into()],
            dofs: vec![0],
            arms: vec![],
        };
        (model, driven)
    }

    #[test]
    fn the_hold_is_g_of_q_within_the_effort_limits() {
        let (model, driven) = pendulum();
        let mut data = Data::new(&model);
        let mut out = [f64::NAN];
        let effort = model.effort_limits();
        calc_hold(
            Some(&model),
            Some(&mut data),
            &[0.0],
            &driven,
            Some(&effort),
            &mut out,
        );
        assert!((out[0].abs() - 2.0 * 9.81 * 0.5).abs() < 1e-6, "{out:?}");
        let horizontal = out[0];
        calc_hold(
            Some(&model),
            Some(&mut data),
            &[std::f64::consts::FRAC_PI_2],
            &driven,
            Some(&effort),
            &mut out,
        );
        assert!(
            out[0].abs() < 1e-9,
            "straight down or up needs none: {out:?}"
        );
        calc_hold(
            Some(&model),
            Some(&mut data),
            &[0.0],
            &driven,
            Some(&[4.0]),
            &mut out,
        );
        assert_eq!(out[0], 4.0 * horizontal.signum(), "clamped to the limit");
        // A robot that cancels gravity itself (no gravity model), or no model: zero.
        calc_hold(None, Some(&mut data), &[0.0], &driven, None, &mut out);
        assert_eq!(out, [0.0]);
        calc_hold(Some(&model), None, &[0.0], &driven, None, &mut out);
        assert_eq!(out, [0.0]);
        // A state of the wrong length is not used.
        calc_hold(
            Some(&model),
            Some(&mut data),
            &[0.0, 0.0],
            &driven,
            None,
            &mut out,
        );
        assert_eq!(out, [0.0]);
    }

    #[test]
    fn damping_is_bounded_by_the_inertia_over_the_delay() {
        let (model, driven) = pendulum();
        let mut data = Data::new(&model);
        let mut gains = [0.0];
        // M = 0.01 + 2 · 0.5² = 0.51 kg·m²: 0.5 M / 0.1 s = 2.55 < 5.
        calc_gains(
            Some(&model),
            Some(&mut data),
            &[0.0],
            &driven,
            5.0,
            0.1,
            &mut gains,
        );
        assert!((gains[0] - 2.55).abs() < 1e-9, "{gains:?}");
        // 0.5 M / 1 ms = 255 > 5: the setting.
        calc_gains(
            Some(&model),
            Some(&mut data),
            &[0.0],
            &driven,
            5.0,
            1e-3,
            &mut gains,
        );
        assert_eq!(gains, [5.0]);
        // A zero delay is taken as 0.1 ms, not a division by zero.
        calc_gains(
            Some(&model),
            Some(&mut data),
            &[0.0],
            &driven,
            1e9,
            0.0,
            &mut gains,
        );
        assert!((gains[0] - 0.5 * 0.51 / 1e-4).abs() < 1e-6, "{gains:?}");
        calc_gains(None, None, &[0.0], &driven, 5.0, 0.1, &mut gains);
        assert_eq!(gains, [5.0], "without a model the setting");
    }

    #[test]
    fn clamp_uses_each_driven_joints_own_limit() {
        let driven = Driven {
            names: vec!["a".into(), "b".into()],
            dofs: vec![2, 0],
            arms: vec![],
        };
        let mut tau = [50.0, -50.0];
        clamp(&mut tau, &driven, Some(&[3.0, 99.0, 10.0]));
        assert_eq!(tau, [10.0, -3.0], "dof 2's limit for a, dof 0's for b");
        let mut tau = [50.0, -50.0];
        clamp(&mut tau, &driven, Some(&[3.0]));
        assert_eq!(tau, [50.0, -3.0], "a joint without a limit is not clamped");
        clamp(&mut tau, &driven, None);
        assert_eq!(tau, [50.0, -3.0]);
    }
}
