//! The interface every robot backend implements for the tick loop: the simulator and the ROS 2 bridge alike.

use crate::check::program::ProbeKind;
use crate::compile::schedule::Schedule;
use crate::diagnostics::Diagnostic;
use crate::runtime::sequencer::Event;
use crate::runtime::summary::BridgeStats;

/// A fault the backend reports during a run; the loop answers it with a safe stop.
#[derive(Clone, Debug, PartialEq)]
pub struct BackendFault {
    pub code: &'static str,
    pub message: String,
}

impl BackendFault {
    pub fn new(code: &'static str, message: impl Into<String>) -> Self {
        BackendFault {
            code,
            message: message.into(),
        }
    }
}

impl std::fmt::Display for BackendFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} [{}]", self.message, self.code)
    }
}

/// A robot the tick loop can drive. The loop owns timing decisions; the backend owns the robot.
pub trait Backend {
    /// `sim` or `ros2`.
    fn name(&self) -> &'static str;

    /// Prepares for `schedule`: `joints` is the order of every q, q̇ and τ vector the loop
    /// passes (the model's degrees of freedom). Unknown joints or scene objects are errors.
    fn bind(&mut self, joints: &[String], schedule: &Schedule) -> Result<(), Diagnostic>;

    /// Time of the newest state, s since the start of the run.
    fn time(&self) -> f64;

    /// Writes the newest joint state.
    fn read_state(&mut self, q: &mut [f64], qd: &mut [f64]) -> Result<(), BackendFault>;

    /// Fills the probes the backend measures (contact forces, cloth tension); leaves the others.
    fn calc_probes(&mut self, schedule: &Schedule, out: &mut [f64]);

    /// What a 6-axis force/torque sensor at arm `arm`'s tip reads: `[force; torque]` in the base
    /// frame, the wrench the world exerts on the robot there. `Ok(false)` when the backend has
    /// no such sensor (the schedule then cannot use force feedback on it).
    fn read_tip_wrench(&mut self, arm: usize, out: &mut [f64; 6]) -> Result<bool, BackendFault> {
        let _ = arm;
        out.fill(0.0);
        Ok(false)
    }

    /// Writes the newest value of each of the schedule's inputs into `slots` (one per
    /// `Schedule::inputs`) at time `t`: messages that arrived, or `--input` values whose time
    /// has come. A backend that reads no inputs leaves them as they are (never received).
    fn read_inputs(
        &mut self,
        schedule: &Schedule,
        t: f64,
        slots: &mut [crate::runtime::sequencer::InputSlot],
    ) -> Result<(), BackendFault> {
        let _ = (schedule, t, slots);
        Ok(())
    }

    /// Carries out a scheduled event (grippers, disturbances).
    fn apply(&mut self, schedule: &Schedule, event: &Event) -> Result<(), BackendFault>;

    /// Sends joint torques.
    fn write_torques(&mut self, tau: &[f64]) -> Result<(), BackendFault>;

    /// Moves on by one tick: the simulator steps, a real robot waits for its next period.
    fn advance(&mut self) -> Result<(), BackendFault>;

    /// What the backend noticed that the user must know but that did not stop the run (a
    /// collision mesh it could not read, a bar bolted at the wrong length, ...). The summary
    /// lists them and `imp run` prints them.
    fn warnings(&self) -> Vec<Diagnostic> {
        Vec::new()
    }

    /// Figures only a bridge to a real robot has.
    fn bridge_stats(&self) -> Option<BridgeStats> {
        None
    }

    /// The bridge's figures that a recording samples during the run (cheap to take; `None`
    /// for a backend without a bridge).
    fn bridge_figures(&self) -> Option<BridgeFigures> {
        None
    }

    /// The final sequence after the last tick, whatever ended the run: a real robot is brought
    /// to rest and left with a command that holds it there. Returns what was sent (`None`: the
    /// backend has nothing to send, as the simulator).
    fn final_stop(&mut self) -> Option<FinalStop> {
        None
    }
}

/// What [`Backend::final_stop`] sent.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FinalStop {
    /// One line: how the robot was brought to rest and what command was left with it.
    pub description: String,
    /// Seconds spent damping to rest (0 when there was no fresh state to damp with).
    pub damped_s: f64,
    /// Seconds spent damping the arm's predicted state (no fresh state: the model's forward
    /// dynamics from the last one and the commands sent since).
    pub predicted_s: f64,
    /// Whether the joint speeds fell below the rest threshold before the sequence ended
    /// (measured, or predicted when `damped_s` is 0 and `predicted_s` is not).
    pub at_rest: bool,
    /// Commands of the sequence that could not be published (each was retried next period).
    pub write_errors: u64,
    /// Whether the last command, the one the robot's controller keeps, was published (after
    /// a hand-over: whether the switch happened).
    pub last_delivered: bool,
    /// The robot's own hold controller the final stop switched to (`hold_controller`), when
    /// the controller manager switched.
    pub hold_controller: Option<String>,
    /// `code: message` when the sequence fell short of what was asked for (a refused or
    /// unanswered switch): it joins the run's warnings.
    pub warning: Option<String>,
}

/// A few of a bridge's counters and figures, for `--record`'s `/imp/bridge/*` channels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BridgeFigures {
    pub values: [f64; BRIDGE_FIGURES.len()],
}

/// The names of [`BridgeFigures::values`], each recorded on `/imp/bridge/NAME`.
pub const BRIDGE_FIGURES: [&str; 8] = [
    "states_received",
    "states_stale",
    "commands_published",
    "publish_would_block",
    "write_errors",
    "loop_overruns",
    "watchdog_trips",
    "since_fresh_state_ms",
];

/// Code of the warning for a probe that reads the simulator's scene on a backend that has none.
pub const SIM_ONLY_PROBE: &str = "imp::ros2-sim-only-probe";

/// One warning per probe that reads the simulator's scene (a contact force between objects, a
/// cloth's tension), which a robot cannot measure: [`calc_wrench_probes`] sets it to NaN, and
/// a condition on it never holds.
pub fn sim_only_probe_warnings(schedule: &Schedule) -> Vec<Diagnostic> {
    let probes = schedule.probes.iter().filter(|p| {
        matches!(
            p.kind,
            ProbeKind::ContactForce { .. } | ProbeKind::ClothTension { .. }
        )
    });
    probes
        .map(|p| {
            Diagnostic::warning(
                SIM_ONLY_PROBE,
                format!(
                    "probe `{}` reads the simulator's scene: on a robot it reads NaN, and a condition on it never holds",
                    p.name.node
                ),
            )
            .with_label(p.span, "measured only in the simulator")
            .with_help(
                "on a robot, sense the force at the tool (`tip_force(ARM)` with the bridge's `wrench_topic`), or keep this probe for simulator runs",
            )
            .with_source(schedule.source.clone())
        })
        .collect()
}

/// Fills the `tip_force` and `tip_torque` probes from a force/torque sensor, `read` giving arm
/// `arm`'s wrench as [`Backend::read_tip_wrench`] does, and sets the contact and cloth probes,
/// which a real robot cannot measure, to NaN. Allocates nothing.
pub fn calc_wrench_probes(
    schedule: &Schedule,
    out: &mut [f64],
    mut read: impl FnMut(usize, &mut [f64; 6]) -> Result<bool, BackendFault>,
) {
    let mut w = [0.0; 6];
    for (p, o) in schedule.probes.iter().zip(out.iter_mut()) {
        match p.kind {
            ProbeKind::ContactForce { .. } | ProbeKind::ClothTension { .. } => *o = f64::NAN,
            ProbeKind::TipForce { arm, component } | ProbeKind::TipTorque { arm, component } => {
                let torque = matches!(p.kind, ProbeKind::TipTorque { .. });
                *o = match read(arm.0, &mut w) {
                    Ok(true) => {
                        let k = if torque { 3 } else { 0 };
                        component.of(&nalgebra::Vector3::new(w[k], w[k + 1], w[k + 2]))
                    }
                    _ => f64::NAN,
                };
            }
            _ => {}
        }
    }
}
