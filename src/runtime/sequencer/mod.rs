//! The tick-time sequencer of a compiled [`Schedule`]: per-tick state, phase starts and
//! transitions, moves, oscillations, references, timed events and conditions.

mod branches;
mod captures;
mod conditions;
mod force;
mod inputs;
mod moves;
mod phase;
mod references;

pub use branches::Lane;
pub use captures::CaptureSlot;
pub use inputs::{InputChannel, InputSlot, input_channels};
pub use references::object_point;

use crate::check::program::Action;
use crate::compile::schedule::{RefPlan, Schedule};
use crate::compile::trajectory::{
    Oscillation as OscSpec, Profile as TrajProfile, RefState, Segment,
};
use crate::control::{ControlData, Controller, ElementParams, Gains};
use crate::diagnostics::Diagnostic;
use nalgebra::{DMatrix, DVector, Isometry3, UnitQuaternion, Vector3};

/// A Cartesian reference as it evolves: a move (segment queue) plus oscillations, or following another element.
#[derive(Clone, Debug)]
struct PoseTrack {
    /// The element whose reference this one follows; its segment then moves the offset.
    follow: Option<usize>,
    segment: Segment,
    segment_start: f64,
    /// Remaining waypoints of a `through` move, with the duration of each leg.
    waypoints: Vec<(Vector3<f64>, f64)>,
    profile: TrajProfile,
    oscillations: Vec<(OscSpec, f64)>,
    /// The phase's `spiral` or `lissajous` (the last one written), and when it began.
    pattern: Option<(crate::check::program::Pattern, f64)>,
    state: RefState,
    /// What the force elements driving this reference add to it now (m, base frame); the
    /// reference the controller follows is `state` plus this.
    force_offset: Vector3<f64>,
}

/// A joint reference as it evolves.
#[derive(Clone, Debug)]
struct JointTrack {
    from: DVector<f64>,
    to: DVector<f64>,
    start: f64,
    duration: f64,
    profile: TrajProfile,
    /// A `through` move: its knots (the start, then each waypoint) as columns; `n_knots` 0
    /// when the track is a plain `from` → `to` move.
    knots: DMatrix<f64>,
    n_knots: usize,
}

/// A gain change in progress.
#[derive(Clone, Debug)]
struct GainRamp {
    from_k: DMatrix<f64>,
    from_b: DMatrix<f64>,
    to_k: DMatrix<f64>,
    to_b: DMatrix<f64>,
    start: f64,
    duration: f64,
    running: bool,
}

/// What the schedule wants the runtime to do this tick, besides the torques.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    Grip {
        arm: usize,
        close: bool,
    },
    /// Drive the arm's parallel gripper to a width, with a speed and a force limit.
    GripWidth {
        arm: usize,
        command: crate::check::program::GripCommand,
    },
    Push {
        arm: usize,
        force: Vector3<f64>,
        duration: f64,
    },
    Release {
        object: usize,
        arm: usize,
    },
    RemoveObject {
        object: usize,
    },
    /// A scene object that joins the scene at the start of a phase (a bar bolted from then on).
    Attach {
        object: usize,
    },
}

/// Per-tick schedule state, allocated once by [`Schedule::make_data`].
#[derive(Clone, Debug)]
pub struct ScheduleData {
    /// Time of the last advance, s.
    pub now: f64,
    pub phase: usize,
    pub phase_start: f64,
    /// Time the task started (for `elapsed > T`), s.
    pub task_start: f64,
    /// The end of the phase that ended at the last advance (the runtime takes it).
    pub last_end: Option<PhaseEnd>,
    /// How the task ended, once it has.
    pub outcome: Option<TaskOutcome>,
    pub finished: bool,
    /// The current phase ended by its timeout rather than its condition.
    pub timed_out: Vec<bool>,
    pub active: Vec<bool>,
    poses: Vec<Option<PoseTrack>>,
    joints: Vec<Option<JointTrack>>,
    gains: Vec<GainRamp>,
    /// Timed events of the current phase: (time after phase start, event, fired).
    pending: Vec<(f64, Event, bool)>,
    /// Events that became due this tick.
    pub due: Vec<Event>,
    settle_since: Vec<Option<f64>>,
    /// Each capture's value, once taken.
    pub captures: Vec<CaptureSlot>,
    /// The captures taken at the last advance (the runtime logs them).
    pub captured_now: Vec<usize>,
    /// Each input's newest value, written by the backend before each tick.
    pub inputs: Vec<InputSlot>,
    /// Each branch's timeline (one per [`Schedule::branches`]).
    pub lanes: Vec<Lane>,
    /// The parallel block running (then `phase` is the block's first phase).
    pub block: Option<usize>,
    /// The branch whose state is in `phase`, `phase_start` and `pending` just now.
    lane: Option<usize>,
    /// The phases that ended at the last advance, in order (the runtime takes them).
    pub ended: Vec<PhaseEnd>,
    /// The phases that started at the last advance, in order.
    pub started: Vec<usize>,
}

/// How a phase ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EndedBy {
    /// Its `for` duration ran out.
    Duration,
    /// Its `until` condition held.
    Condition,
    /// Its `timeout` ran out.
    Timeout,
    /// A `when` statement held (its span is in [`PhaseEnd::reaction`]).
    Reaction,
    /// Another branch of its parallel block ended the block (a `race` won, a `goto` out of
    /// the block, `succeed` or `fail`).
    Cut,
}

impl EndedBy {
    /// The word `summary.json` uses.
    pub fn as_str(self) -> &'static str {
        match self {
            EndedBy::Duration => "duration",
            EndedBy::Condition => "condition",
            EndedBy::Timeout => "timeout",
            EndedBy::Reaction => "reaction",
            EndedBy::Cut => "cut",
        }
    }
}

/// The end of one run of a phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseEnd {
    pub phase: usize,
    pub by: EndedBy,
    /// The `when` statement that ended it.
    pub reaction: Option<crate::span::Span>,
}

/// How the task ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TaskOutcome {
    /// `succeed`, or the last phase ended with nothing after it.
    Succeeded,
    /// `fail "MESSAGE"`, written at `at` in phase `phase` (see [`Schedule::fail_message`]).
    Failed { phase: usize, at: crate::span::Span },
}

/// What the conditions of a phase can read each tick.
pub struct Signals<'a> {
    pub probes: &'a [f64],
    /// Each arm's tip wrench as its F/T sensor reads it (`[force; torque]`, base frame, the
    /// wrench the world exerts on the tip), for the force elements; NaN where not read.
    pub tip_wrenches: &'a [[f64; 6]],
}

impl Schedule {
    pub fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// The controller that runs in `phase` (past the last phase, the last phase's).
    pub fn controller(&self, phase: usize) -> &Controller {
        let i = self
            .phase_controller
            .get(phase)
            .or(self.phase_controller.last())
            .copied()
            .unwrap_or(0);
        &self.controllers[i]
    }

    /// Fresh schedule state and controller data, sized once.
    pub fn make_data(&self) -> Result<(ScheduleData, ControlData), Diagnostic> {
        let params: Vec<ElementParams> = self.elements.iter().map(|e| e.initial.clone()).collect();
        let cdata = self.controllers[0]
            .make_data(params)
            .map_err(|e| e.to_diagnostic().with_source(self.source.clone()))?;
        let n = self.elements.len();
        let max_pending = self
            .phases
            .iter()
            .map(|p| p.actions.len())
            .max()
            .unwrap_or(0);
        let max_osc = self
            .phases
            .iter()
            .map(|p| {
                p.actions
                    .iter()
                    .filter(|a| matches!(a.node, Action::Oscillate { .. }))
                    .count()
            })
            .max()
            .unwrap_or(0);
        let rest = RefState::at_rest(Vector3::zeros(), UnitQuaternion::identity());
        let poses = self
            .elements
            .iter()
            .map(|e| {
                matches!(e.reference, RefPlan::Pose(_)).then(|| PoseTrack {
                    follow: None,
                    segment: Segment {
                        from_position: Vector3::zeros(),
                        from_orientation: UnitQuaternion::identity(),
                        to_position: Vector3::zeros(),
                        to_orientation: UnitQuaternion::identity(),
                        duration: 0.0,
                        profile: TrajProfile::Linear,
                    },
                    segment_start: 0.0,
                    waypoints: Vec::with_capacity(self.max_waypoints),
                    profile: TrajProfile::Linear,
                    // The phase's own and those of the last phase fading out.
                    oscillations: Vec::with_capacity(2 * max_osc.max(1)),
                    pattern: None,
                    state: rest,
                    force_offset: Vector3::zeros(),
                })
            })
            .collect();
        let joints = self
            .elements
            .iter()
            .map(|e| {
                matches!(e.reference, RefPlan::Joint(_)).then(|| {
                    let n = e.arm.map_or(0, |a| self.arms[a].chain.num_dofs());
                    JointTrack {
                        from: DVector::zeros(n),
                        to: DVector::zeros(n),
                        start: 0.0,
                        duration: 0.0,
                        profile: TrajProfile::Linear,
                        knots: DMatrix::zeros(n, self.max_waypoints + 1),
                        n_knots: 0,
                    }
                })
            })
            .collect();
        let gains = self
            .elements
            .iter()
            .map(|e| {
                let (k, b) = e.initial.gains();
                GainRamp {
                    from_k: k.clone(),
                    from_b: b.clone(),
                    to_k: k,
                    to_b: b,
                    start: 0.0,
                    duration: 0.0,
                    running: false,
                }
            })
            .collect();
        Ok((
            ScheduleData {
                now: 0.0,
                phase: 0,
                phase_start: 0.0,
                task_start: 0.0,
                last_end: None,
                outcome: None,
                finished: self.phases.is_empty(),
                timed_out: vec![false; self.phases.len()],
                active: vec![false; n],
                poses,
                joints,
                gains,
                pending: Vec::with_capacity(max_pending),
                due: Vec::with_capacity(max_pending * (1 + self.branches.len())),
                settle_since: vec![None; n],
                captures: vec![CaptureSlot::EMPTY; self.captures.len()],
                captured_now: Vec::with_capacity(2 * self.captures.len()),
                inputs: vec![InputSlot::EMPTY; self.inputs.len()],
                lanes: self
                    .branches
                    .iter()
                    .map(|b| Lane::new(b.first, max_pending))
                    .collect(),
                block: None,
                lane: None,
                ended: Vec::with_capacity(self.branches.len() + 2),
                started: Vec::with_capacity(self.branches.len() + 2),
            },
            cdata,
        ))
    }

    /// Direction and centre of element `e`'s first running oscillation, if it has one.
    pub fn oscillation_of(
        &self,
        sd: &ScheduleData,
        e: usize,
    ) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let track = sd.poses.get(e)?.as_ref()?;
        // A running one before one that fades out.
        let (osc, t0) = track
            .oscillations
            .iter()
            .find(|(o, _)| o.end.is_infinite())
            .or_else(|| track.oscillations.first())?;
        let (offset, _) = osc.eval(sd.now - t0);
        Some((osc.direction, track.state.position - offset))
    }

    /// The current reference of Cartesian element `e` (its tip pose before it was switched on),
    /// with what force elements add to it.
    pub fn reference_of(&self, sd: &ScheduleData, e: usize) -> Option<RefState> {
        sd.poses.get(e)?.as_ref().map(|p| RefState {
            position: p.state.position + p.force_offset,
            ..p.state
        })
    }

    pub(super) fn tip_pose(&self, cdata: &ControlData, e: usize) -> Option<Isometry3<f64>> {
        let arm = self.elements[e].arm?;
        Some(cdata.frames[self.arms[arm].tip_slot].pose)
    }

    /// Distance from element `e`'s tip to its reference, m.
    pub fn distance(&self, sd: &ScheduleData, cdata: &ControlData, e: usize) -> Option<f64> {
        let r = self.reference_of(sd, e)?;
        let tip = self.tip_pose(cdata, e)?;
        Some((tip.translation.vector - r.position).norm())
    }
}
