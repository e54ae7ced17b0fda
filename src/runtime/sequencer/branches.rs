//! Parallel blocks and task-wide guards at tick time: each branch's timeline (a [`Lane`]),
//! entering and leaving a block, and the guards that end every running phase.

use super::conditions::exit_of;
use super::phase::Exit;
use super::{EndedBy, Event, PhaseEnd, ScheduleData, Signals, TaskOutcome};
use crate::check::program::Trigger;
use crate::compile::schedule::Schedule;
use crate::control::ControlData;
use crate::span::Span;

/// One branch's timeline: its phase, when that phase started and its timed events.
#[derive(Clone, Debug)]
pub struct Lane {
    pub phase: usize,
    pub phase_start: f64,
    pending: Vec<(f64, Event, bool)>,
    /// Whether the branch is running (its block runs and it has not ended).
    pub running: bool,
}

impl Lane {
    pub(super) fn new(first: usize, max_pending: usize) -> Lane {
        Lane {
            phase: first,
            phase_start: 0.0,
            pending: Vec::with_capacity(max_pending),
            running: false,
        }
    }
}

impl Schedule {
    /// Swaps branch `gi`'s timeline with the main line's `phase`, `phase_start` and `pending`
    /// (so that the phase code runs on it); swapping again puts both back.
    fn swap_lane(&self, sd: &mut ScheduleData, gi: usize) {
        let lane = &mut sd.lanes[gi];
        std::mem::swap(&mut sd.phase, &mut lane.phase);
        std::mem::swap(&mut sd.phase_start, &mut lane.phase_start);
        std::mem::swap(&mut sd.pending, &mut lane.pending);
        sd.lane = match sd.lane {
            Some(_) => None,
            None => Some(gi),
        };
    }

    /// Starts phase `k` from the main line: a parallel block whose first phase it is starts
    /// every branch; the phase count ends the task.
    pub(super) fn enter(
        &self,
        sd: &mut ScheduleData,
        cdata: &mut ControlData,
        probes: &[f64],
        k: usize,
        t: f64,
    ) {
        sd.block = None;
        let Some(bi) = self.blocks.iter().position(|b| b.first_phase == k) else {
            self.start_phase(sd, cdata, probes, k, t);
            if !sd.finished {
                sd.started.push(k);
            }
            return;
        };
        // The main line's own phase start (what the phase before it started fades out), with
        // no statements of its own.
        self.start_phase_bare(sd, t);
        sd.phase = k;
        sd.block = Some(bi);
        for gi in self.blocks[bi].branches.clone() {
            let first = self.branches[gi].first;
            sd.lanes[gi].running = true;
            sd.lanes[gi].phase = first;
            self.swap_lane(sd, gi);
            self.start_phase(sd, cdata, probes, first, t);
            self.swap_lane(sd, gi);
            sd.started.push(first);
        }
    }

    /// Phase transitions in each running branch of block `bi`; the block ends when every
    /// branch has ended (`race`: when one has), or a branch leaves it.
    pub(super) fn advance_block(
        &self,
        sd: &mut ScheduleData,
        cdata: &mut ControlData,
        signals: &Signals,
        bi: usize,
        t: f64,
    ) {
        let block = &self.blocks[bi];
        let mut leave: Option<(Exit, usize)> = None;
        let mut one_ended = false;
        for gi in block.branches.clone() {
            if !sd.lanes[gi].running {
                continue;
            }
            self.swap_lane(sd, gi);
            if let Some((end, exit)) = self.phase_exit(sd, cdata, signals, t) {
                self.end_phase(sd, cdata, signals.probes, end, t);
                let br = &self.branches[gi];
                let next = match exit {
                    Exit::Next => end.phase + 1,
                    Exit::Goto(j) => j,
                    Exit::Succeed | Exit::Fail(_) => usize::MAX,
                };
                if (br.first..br.end).contains(&next) {
                    self.start_phase(sd, cdata, signals.probes, next, t);
                    sd.started.push(next);
                } else {
                    sd.lanes[gi].running = false;
                    sd.pending.clear();
                    if next == br.end && exit == Exit::Next {
                        one_ended = true;
                    } else {
                        leave = Some((exit, end.phase));
                    }
                }
            }
            self.swap_lane(sd, gi);
            if leave.is_some() {
                break;
            }
        }
        let all_ended = block.branches.clone().all(|g| !sd.lanes[g].running);
        if leave.is_none() && (all_ended || (block.race && one_ended)) {
            leave = Some((Exit::Goto(block.end_phase), sd.phase));
        }
        let Some((exit, from)) = leave else {
            return;
        };
        self.cut_lanes(sd, cdata, signals.probes, bi, EndedBy::Cut, None, t);
        if let Exit::Fail(at) = exit {
            sd.outcome = Some(TaskOutcome::Failed { phase: from, at });
            sd.finished = true;
        } else {
            self.follow_exit(sd, cdata, signals.probes, exit, t);
        }
    }

    /// The end of phase `end.phase`: noted, with its captures.
    pub(super) fn end_phase(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        probes: &[f64],
        end: PhaseEnd,
        t: f64,
    ) {
        if end.by == EndedBy::Timeout {
            sd.timed_out[end.phase] = true;
        }
        sd.ended.push(end);
        self.take_captures(sd, cdata, probes, end.phase, false, t);
    }

    /// Ends the phase of every running branch of block `bi`.
    #[allow(clippy::too_many_arguments)]
    fn cut_lanes(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        probes: &[f64],
        bi: usize,
        by: EndedBy,
        reaction: Option<Span>,
        t: f64,
    ) {
        for gi in self.blocks[bi].branches.clone() {
            let lane = &mut sd.lanes[gi];
            if !lane.running {
                continue;
            }
            lane.running = false;
            lane.pending.clear();
            let end = PhaseEnd {
                phase: lane.phase,
                by,
                reaction,
            };
            self.end_phase(sd, cdata, probes, end, t);
        }
    }

    /// A task-wide guard ends every running phase: the main line's, or each branch's.
    pub(super) fn cut_all(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        probes: &[f64],
        reaction: Option<Span>,
        t: f64,
    ) {
        let by = EndedBy::Reaction;
        match sd.block {
            Some(bi) => self.cut_lanes(sd, cdata, probes, bi, by, reaction, t),
            None => {
                let end = PhaseEnd {
                    phase: sd.phase,
                    by,
                    reaction,
                };
                self.end_phase(sd, cdata, probes, end, t);
            }
        }
    }

    /// The first task-wide guard that holds at `t`: its span and where the task goes.
    pub(super) fn guard_exit(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        signals: &Signals,
        t: f64,
    ) -> Option<(Span, Exit)> {
        let tp = t - sd.phase_start;
        for g in &self.guards {
            if let Trigger::When(c) = &g.trigger
                && self.condition_holds(sd, cdata, signals, &c.node, tp, t)
            {
                return Some((g.span, exit_of(&g.outcome, g.span)));
            }
        }
        None
    }

    /// Timed events that became due, of the main line and of every running branch.
    pub(super) fn fire_pending(&self, sd: &mut ScheduleData, t: f64) {
        let ScheduleData {
            pending,
            lanes,
            due,
            phase_start,
            ..
        } = sd;
        let lanes = lanes
            .iter_mut()
            .filter(|l| l.running)
            .map(|l| (l.phase_start, &mut l.pending));
        for (start, pending) in std::iter::once((*phase_start, pending)).chain(lanes) {
            let tp = t - start;
            for (after, ev, fired) in pending.iter_mut() {
                if !*fired && tp + 1e-12 >= *after {
                    *fired = true;
                    due.push(*ev);
                }
            }
        }
    }
}
