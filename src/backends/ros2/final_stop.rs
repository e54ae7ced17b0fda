//! The bridge's final stop, the same on every exit path (task end, `fail`, a fault, a signal,
//! a caught panic): damp the arm to rest from fresh states, then leave one command that holds
//! it there, g(q) at the rest pose for a robot that does not cancel gravity itself, zero torque
//! for one that does. A forward effort controller keeps that last command.

use super::bridge::Bridge;
use super::driven::Driven;
use super::fault::{TestFault, write_fails};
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
}

/// Sends the final sequence on `bridge`. A write error is counted and the next period tries
/// again; the last command is tried up to [`LAST_TRIES`] times.
pub fn run_final_stop(bridge: &mut Bridge, plan: StopPlan<'_>) -> FinalStop {
    let StopPlan {
        driven,
        model,
        gravity,
        mut q,
        damping,
        fresh_for,
        period,
        fault,
        task_time,
        injected,
    } = plan;
    let model = model.filter(|m| m.num_dofs() == q.len());
    let mut data = model.map(Data::new);
    let effort = model.map(Model::effort_limits);
    let gravity = model.filter(|_| gravity);
    let n = driven.names.len();
    let (mut tau, mut g, mut gains) = (vec![0.0; n], vec![0.0; n], vec![damping; n]);
    // The longest recent delay between a state and the command made from it, s: the loop's
    // own period when it keeps up, more on a loaded machine.
    let mut delay = period.as_secs_f64();
    let mut last_iter = Instant::now();
    let mut last_fresh = last_iter
        .checked_sub(bridge.since_fresh())
        .unwrap_or(last_iter);
    let mut write_errors = 0u64;
    let mut send = |bridge: &mut Bridge, tau: &[f64]| -> bool {
        if write_fails(fault, task_time(), *injected) {
            *injected += 1;
            write_errors += 1;
            return false;
        }
        match bridge.send_final(tau) {
            Ok(r) => r.published,
            Err(_) => {
                write_errors += 1;
                false
            }
        }
    };
    let start = Instant::now();
    let (mut rest_since, mut damped, mut at_rest) = (None::<Instant>, Duration::ZERO, false);
    loop {
        // The watchdog stops counting fresh states once latched: count them here.
        if bridge.read_state().is_ok_and(|r| r.fresh) {
            last_fresh = Instant::now();
        }
        let now = Instant::now();
        let elapsed = now - start;
        let age = now - last_fresh;
        let fresh = bridge.state().is_some() && age <= fresh_for;
        if let Some(s) = bridge.state() {
            for (k, &dof) in driven.dofs.iter().enumerate() {
                if let Some(slot) = q.get_mut(dof) {
                    *slot = s.q[k];
                }
            }
        }
        let iter = now - last_iter;
        last_iter = now;
        delay = (0.95 * delay)
            .max(iter.as_secs_f64() + age.as_secs_f64())
            .max(period.as_secs_f64());
        calc_hold(
            gravity,
            data.as_mut(),
            &q,
            driven,
            effort.as_deref(),
            &mut g,
        );
        calc_gains(model, data.as_mut(), &q, driven, damping, delay, &mut gains);
        match bridge.state().filter(|_| fresh) {
            Some(s) => {
                damped = elapsed;
                let speed = s.qd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                rest_since = if speed < REST_SPEED {
                    Some(rest_since.unwrap_or(now))
                } else {
                    None
                };
                at_rest = rest_since.is_some_and(|r| now - r >= REST_FOR);
                for (((t, g), qd), b) in tau.iter_mut().zip(&g).zip(&s.qd).zip(&gains) {
                    *t = g - b * qd;
                }
                clamp(&mut tau, driven, effort.as_deref());
            }
            // No damping on a velocity nobody updates: hold against gravity and wait for the
            // states to come back.
            None => {
                rest_since = None;
                tau.copy_from_slice(&g);
            }
        }
        if (elapsed >= DAMP_MIN && at_rest) || elapsed >= DAMP_MAX {
            break;
        }
        send(bridge, &tau);
        std::thread::sleep(period.min(Duration::from_millis(2)));
    }
    // The last command, which the robot's controller keeps: g(q) at the rest pose (or zero).
    let mut last_delivered = false;
    for _ in 0..LAST_TRIES {
        if send(bridge, &g) {
            last_delivered = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(DELIVERY);
    let hold = if gravity.is_some() {
        "g(q) at the rest pose"
    } else {
        "zero torque (the robot cancels gravity itself)"
    };
    let how = if damped.is_zero() {
        "no fresh state to damp with".to_string()
    } else if at_rest {
        format!("damped to rest in {:.2} s", damped.as_secs_f64())
    } else {
        format!(
            "damped for {:.2} s without reaching rest",
            damped.as_secs_f64()
        )
    };
    let delivered = if last_delivered {
        String::new()
    } else {
        format!(
            "; the last command could not be published in {LAST_TRIES} tries, the robot keeps an earlier one"
        )
    };
    let errors = if write_errors > 0 {
        format!(" ({write_errors} commands failed to publish and were retried)")
    } else {
        String::new()
    };
    FinalStop {
        description: format!("{how}, then left {hold}{errors}{delivered}"),
        damped_s: damped.as_secs_f64(),
        at_rest,
        write_errors,
        last_delivered,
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
