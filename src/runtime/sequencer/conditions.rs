//! When a phase is over and where the task goes: its `when` reactions, its duration, its
//! `until` condition and its timeout, then its `on timeout`, `on done` or `then`, and at the end
//! of a pass of `repeat until`, the loop's exit.

use super::{EndedBy, PhaseEnd, ScheduleData, Signals};
use crate::check::program::{Condition, Outcome, Trigger, end_outcome};
use crate::compile::schedule::Schedule;
use crate::control::ControlData;
use crate::span::Span;
use nalgebra::Vector3;

/// Where the task goes when a phase ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Exit {
    Next,
    Goto(usize),
    Succeed,
    /// `fail` written at this span.
    Fail(Span),
}

pub(super) fn exit_of(o: &Outcome, at: Span) -> Exit {
    match o {
        Outcome::Goto(k) => Exit::Goto(*k),
        Outcome::Succeed => Exit::Succeed,
        Outcome::Fail(_) => Exit::Fail(at),
    }
}

impl Schedule {
    /// The message of the `fail` written at `at` in phase `phase`.
    pub fn fail_message(&self, phase: usize, at: Span) -> &str {
        if let Some(Outcome::Fail(m)) = self
            .guards
            .iter()
            .find(|g| g.span == at)
            .map(|g| &g.outcome)
        {
            return m;
        }
        let Some(ph) = self.phases.get(phase) else {
            return "";
        };
        let from_reaction = ph
            .reactions
            .iter()
            .find(|r| r.span == at)
            .map(|r| &r.outcome);
        let from_then = ph.then.as_ref().filter(|t| t.span == at).map(|t| &t.node);
        match from_reaction.or(from_then) {
            Some(Outcome::Fail(m)) => m,
            _ => "",
        }
    }

    /// When the current phase is over at time `t`: how it ended and where the task goes. The
    /// `when` statements come first (the first that holds wins), then the phase's own end.
    pub(super) fn phase_exit(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        signals: &Signals,
        t: f64,
    ) -> Option<(PhaseEnd, Exit)> {
        let k = sd.phase;
        let phase = &self.phases[k];
        let tp = t - sd.phase_start;
        for r in &phase.reactions {
            if let Trigger::When(c) = &r.trigger
                && self.condition_holds(sd, cdata, signals, &c.node, tp, t)
            {
                let end = PhaseEnd {
                    phase: k,
                    by: EndedBy::Reaction,
                    reaction: Some(r.span),
                };
                return Some((end, exit_of(&r.outcome, r.span)));
            }
        }
        let by = self.phase_done(sd, cdata, signals, t)?;
        let exit = end_outcome(
            &phase.reactions,
            phase.then.as_ref(),
            by == EndedBy::Timeout,
        )
        .map_or(Exit::Next, |(o, at)| exit_of(o, at));
        // The end of a pass of `repeat until COND`: COND holding leaves the loop.
        let exit = match &phase.loop_exit {
            Some(le)
                if exit == Exit::Next
                    && self.condition_holds(sd, cdata, signals, &le.until.node, tp, t) =>
            {
                Exit::Goto(le.to)
            }
            _ => exit,
        };
        let end = PhaseEnd {
            phase: k,
            by,
            reaction: None,
        };
        Some((end, exit))
    }

    /// How the current phase ends by itself at time `t`, if it does.
    fn phase_done(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        signals: &Signals,
        t: f64,
    ) -> Option<EndedBy> {
        let phase = &self.phases[sd.phase];
        let tp = t - sd.phase_start;
        let eps = 1e-9;
        if let Some(d) = phase.duration
            && tp + eps >= d
        {
            return Some(EndedBy::Duration);
        }
        if let Some(c) = &phase.until
            && self.condition_holds(sd, cdata, signals, &c.node, tp, t)
        {
            return Some(EndedBy::Condition);
        }
        if let Some(to) = phase.timeout
            && tp + eps >= to
        {
            return Some(EndedBy::Timeout);
        }
        None
    }

    pub(super) fn condition_holds(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        signals: &Signals,
        c: &Condition,
        tp: f64,
        t: f64,
    ) -> bool {
        match c {
            Condition::Any(cs) => cs
                .iter()
                .any(|c| self.condition_holds(sd, cdata, signals, &c.node, tp, t)),
            Condition::All(cs) => cs
                .iter()
                .all(|c| self.condition_holds(sd, cdata, signals, &c.node, tp, t)),
            Condition::Not(c) => !self.condition_holds(sd, cdata, signals, &c.node, tp, t),
            Condition::Time(d) => tp + 1e-9 >= *d,
            Condition::Elapsed(d) => t - sd.task_start + 1e-9 >= *d,
            Condition::Probe {
                probe,
                above,
                threshold,
                relative,
            } => {
                let v = signals.probes.get(probe.0).copied().unwrap_or(f64::NAN);
                let threshold =
                    &(threshold + relative.map_or(0.0, |r| self.capture_number(sd, &r)));
                v.is_finite()
                    && if *above {
                        v > *threshold
                    } else {
                        v < *threshold
                    }
            }
            Condition::InputTrue(i) => self.input_true(sd, *i),
            Condition::InputCompare {
                read,
                above,
                threshold,
            } => {
                let v = self.input_number(sd, read);
                v.is_finite()
                    && if *above {
                        v > *threshold
                    } else {
                        v < *threshold
                    }
            }
            Condition::Stale(i) => self.input_stale(sd, *i, t),
            Condition::Distance { element, within } => self
                .distance(sd, cdata, element.0)
                .is_some_and(|d| d <= *within),
            Condition::Settled {
                element,
                within,
                speed,
            } => {
                let e = element.0;
                let close = self.distance(sd, cdata, e).is_some_and(|d| d <= *within);
                let slow = self.elements[e].arm.is_some_and(|a| {
                    let slot = self.arms[a].tip_slot;
                    let j = &cdata.frames[slot].jacobian;
                    let ch = &self.arms[a].chain;
                    let mut v = Vector3::<f64>::zeros();
                    for (c, &dof) in ch.dofs().iter().enumerate().take(j.ncols()) {
                        for r in 0..3 {
                            v[r] += j[(r, c)] * cdata.qdot[dof];
                        }
                    }
                    v.norm() <= *speed
                });
                if close && slow {
                    // Settled means it has stayed so for a tenth of a second.
                    let since = *sd.settle_since[e].get_or_insert(t);
                    t - since >= 0.1
                } else {
                    sd.settle_since[e] = None;
                    false
                }
            }
        }
    }
}
