//! The bridge's final stop, the same on every exit path (task end, `fail`, a fault, a signal,
//! a caught panic): damp the arm to rest from fresh states, then leave one command that holds
//! it there, g(q) at the rest pose for a robot that does not cancel gravity itself, zero torque
//! for one that does. A forward effort controller keeps that last command.

use super::bridge::Bridge;
use super::driven::Driven;
use super::fault::{TestFault, write_fails};
use crate::model::{Data, Model, calc_gravity, calc_joint_kinematics};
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
    /// The model of a robot that does not cancel gravity itself (`compensate gravity`).
    pub gravity: Option<&'a Model>,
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
        gravity,
        mut q,
        damping,
        fresh_for,
        period,
        fault,
        task_time,
        injected,
    } = plan;
    let mut data = gravity.map(Data::new);
    let effort = gravity.map(Model::effort_limits);
    let n = driven.names.len();
    let (mut tau, mut g) = (vec![0.0; n], vec![0.0; n]);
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
        let _ = bridge.read_state();
        let now = Instant::now();
        let elapsed = now - start;
        let fresh = bridge.state().is_some() && bridge.since_fresh() <= fresh_for;
        if let Some(s) = bridge.state() {
            for (k, &dof) in driven.dofs.iter().enumerate() {
                if let Some(slot) = q.get_mut(dof) {
                    *slot = s.q[k];
                }
            }
        }
        calc_hold(
            gravity,
            data.as_mut(),
            &q,
            driven,
            effort.as_deref(),
            &mut g,
        );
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
                for ((t, g), qd) in tau.iter_mut().zip(&g).zip(&s.qd) {
                    *t = g - damping * qd;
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

fn clamp(tau: &mut [f64], driven: &Driven, effort: Option<&[f64]>) {
    let Some(effort) = effort else { return };
    for (t, &dof) in tau.iter_mut().zip(&driven.dofs) {
        let limit = effort.get(dof).copied().unwrap_or(f64::INFINITY);
        *t = t.clamp(-limit, limit);
    }
}
