//! Starting the task and its phases, switching elements on, and advancing to the next phase.

pub(super) use super::conditions::Exit;
use super::{Event, ScheduleData, Signals, TaskOutcome};
use crate::check::program::{Action, ElementId, JointRef, ObjectKind, RefBase};
use crate::compile::schedule::{RefPlan, Schedule};
use crate::compile::trajectory::{
    Oscillation as OscSpec, Profile as TrajProfile, RefState, Segment,
};
use crate::control::ControlData;
use crate::control::Gains;

impl Schedule {
    /// What every phase start does before its statements: its clock and timed events restart,
    /// and the oscillations and patterns of the phase before end. In a branch, this touches
    /// only the elements the branch acts on.
    pub(super) fn start_phase_bare(&self, sd: &mut ScheduleData, t: f64) {
        sd.phase_start = t;
        sd.pending.clear();
        let lane = sd.lane;
        let owned = |e: usize| lane.is_none_or(|l| self.element_branch.get(e) == Some(&Some(l)));
        for (e, s) in sd.settle_since.iter_mut().enumerate() {
            if owned(e) {
                *s = None;
            }
        }
        // Oscillations and patterns belong to the phase that started them: a pattern ends at
        // once, an oscillation fades out over its ramp (at once without one). A move of the
        // new phase starts from the centre, without their offsets (those of the reference as
        // last evaluated, at `sd.now`).
        let now = sd.now;
        for (e, track) in sd.poses.iter_mut().enumerate() {
            let Some(track) = track.as_mut().filter(|_| owned(e)) else {
                continue;
            };
            if let Some((pat, t0)) = track.pattern.take() {
                let (dp, dv) = crate::compile::trajectory::pattern_eval(&pat, now - t0);
                track.state.position -= dp;
                track.state.linear_velocity -= dv;
            }
            for (osc, t0) in &mut track.oscillations {
                let (dp, dv) = osc.eval(now - *t0);
                track.state.position -= dp;
                track.state.linear_velocity -= dv;
                if osc.end.is_infinite() {
                    osc.end = t - *t0;
                }
            }
            track
                .oscillations
                .retain(|(osc, t0)| osc.ramp > 0.0 && !osc.done(t - t0));
        }
    }

    /// Switches element `e` on at time `t`, taking its reference from the current state.
    pub(super) fn activate(
        &self,
        sd: &mut ScheduleData,
        cdata: &mut ControlData,
        e: usize,
        t: f64,
    ) {
        if sd.active[e] {
            self.release_force(sd, cdata, e);
        }
        sd.active[e] = true;
        self.start_force(cdata, e);
        match &self.elements[e].reference {
            RefPlan::Pose(pr) => {
                let (p, o) = self.resolve_pose(sd, cdata, e, pr);
                let follow = match pr.base {
                    RefBase::Element(ElementId(f)) => Some(f),
                    _ => None,
                };
                // A following reference keeps its offset in the segment.
                let seg_p = if follow.is_some() { pr.offset } else { p };
                if let Some(track) = sd.poses[e].as_mut() {
                    track.follow = follow;
                    track.segment = Segment {
                        from_position: seg_p,
                        from_orientation: o,
                        to_position: seg_p,
                        to_orientation: o,
                        duration: 0.0,
                        profile: TrajProfile::Linear,
                    };
                    track.segment_start = t;
                    track.waypoints.clear();
                    track.oscillations.clear();
                    track.pattern = None;
                    track.state = RefState::at_rest(p, o);
                }
            }
            RefPlan::Joint(jr) => {
                let arm = self.elements[e].arm.unwrap_or(0);
                if let Some(track) = sd.joints[e].as_mut() {
                    match jr {
                        JointRef::Fixed(q0) if q0.len() == track.to.len() => track.to.copy_from(q0),
                        _ => self.arms[arm]
                            .chain
                            .gather(cdata.q.as_slice(), track.to.as_mut_slice()),
                    }
                    track.from.copy_from(&track.to);
                    track.duration = 0.0;
                }
            }
            RefPlan::None => {}
        }
    }

    /// Starts phase `k` at time `t`: runs its actions and queues its timed events.
    pub(super) fn start_phase(
        &self,
        sd: &mut ScheduleData,
        cdata: &mut ControlData,
        probes: &[f64],
        k: usize,
        t: f64,
    ) {
        sd.phase = k;
        self.start_phase_bare(sd, t);
        let Some(phase) = self.phases.get(k) else {
            sd.finished = true;
            return;
        };
        self.take_captures(sd, cdata, probes, k, true, t);
        for (i, o) in self.objects.iter().enumerate() {
            if let ObjectKind::Bar {
                attach_phase: Some(p),
                ..
            } = o.kind
                && p == k
                && k > 0
            {
                sd.pending.push((0.0, Event::Attach { object: i }, false));
            }
        }
        for a in &phase.actions {
            match &a.node {
                Action::Add(ElementId(e)) => self.activate(sd, cdata, *e, t),
                Action::Remove(ElementId(e)) => {
                    if sd.active[*e] {
                        self.release_force(sd, cdata, *e);
                    }
                    sd.active[*e] = false;
                }
                Action::Retune {
                    element: ElementId(e),
                    gains,
                    over,
                } => {
                    // A gain scaled by an input that has not arrived (or is not a finite,
                    // non-negative number) stays as it is.
                    let ks = self.gain_scale(sd, gains.stiffness_scale);
                    let bs = self.gain_scale(sd, gains.damping_scale);
                    let g = &mut sd.gains[*e];
                    cdata.params[*e].read_gains_into(&mut g.from_k, &mut g.from_b);
                    if let Some(k) = &gains.stiffness
                        && k.shape() == g.to_k.shape()
                        && ks.is_finite()
                        && ks >= 0.0
                    {
                        g.to_k.copy_from(k);
                        g.to_k.scale_mut(ks);
                    } else {
                        g.to_k.copy_from(&g.from_k);
                    }
                    if let Some(b) = &gains.damping
                        && b.shape() == g.to_b.shape()
                        && bs.is_finite()
                        && bs >= 0.0
                    {
                        g.to_b.copy_from(b);
                        g.to_b.scale_mut(bs);
                    } else {
                        g.to_b.copy_from(&g.from_b);
                    }
                    g.start = t;
                    g.duration = over.unwrap_or(0.0);
                    g.running = true;
                }
                Action::Move {
                    element: ElementId(e),
                    motion,
                } => self.start_move(sd, cdata, *e, motion, t),
                Action::Pattern { element, pattern } => {
                    if let Some(track) = sd.poses[element.0].as_mut() {
                        track.pattern = Some((pattern.clone(), t));
                    }
                }
                Action::Oscillate {
                    element: ElementId(e),
                    oscillation,
                } => {
                    if let Some(track) = sd.poses[*e].as_mut() {
                        // Room is reserved for the running and the fading ones; the oldest
                        // fading one gives way rather than allocating here.
                        if track.oscillations.len() == track.oscillations.capacity()
                            && !track.oscillations.is_empty()
                        {
                            track.oscillations.remove(0);
                        }
                        track.oscillations.push((
                            OscSpec {
                                amplitude: oscillation.amplitude,
                                frequency_hz: oscillation.frequency,
                                phase_rad: oscillation.phase_offset,
                                direction: oscillation.direction,
                                ramp: oscillation.ramp,
                                end: f64::INFINITY,
                            },
                            t,
                        ));
                    }
                }
                Action::Grip { arm, close, after } => sd.pending.push((
                    *after,
                    Event::Grip {
                        arm: arm.0,
                        close: *close,
                    },
                    false,
                )),
                Action::GripWidth {
                    arm,
                    command,
                    after,
                } => sd.pending.push((
                    *after,
                    Event::GripWidth {
                        arm: arm.0,
                        command: *command,
                    },
                    false,
                )),
                Action::Push {
                    arm,
                    force,
                    duration,
                    after,
                } => sd.pending.push((
                    *after,
                    Event::Push {
                        arm: arm.0,
                        force: *force,
                        duration: *duration,
                    },
                    false,
                )),
                Action::Release { object, arm, after } => sd.pending.push((
                    *after,
                    Event::Release {
                        object: object.0,
                        arm: arm.0,
                    },
                    false,
                )),
                Action::RemoveObject { object, after } => {
                    sd.pending
                        .push((*after, Event::RemoveObject { object: object.0 }, false))
                }
                Action::Limit(_) | Action::Capture { .. } => {}
            }
        }
    }

    /// Starts the task at time `t`: switches on the elements that are never added and runs phase 0.
    /// Call after the runtime has filled `cdata.q` and the frames once.
    pub fn calc_start(&self, sd: &mut ScheduleData, cdata: &mut ControlData, t: f64) {
        let none = Signals {
            probes: &[],
            tip_wrenches: &[],
        };
        self.calc_start_with(sd, cdata, &none, t);
    }

    /// [`Schedule::calc_start`] with this tick's probes, which the first phase's `at start`
    /// captures read.
    pub fn calc_start_with(
        &self,
        sd: &mut ScheduleData,
        cdata: &mut ControlData,
        signals: &Signals,
        t: f64,
    ) {
        sd.captured_now.clear();
        sd.now = t;
        sd.task_start = t;
        for e in self.ref_order.iter().copied() {
            if self.elements[e].initially_active {
                self.activate(sd, cdata, e, t);
            }
        }
        self.enter(sd, cdata, signals.probes, 0, t);
        sd.started.clear();
        self.calc_references(sd, cdata, t);
    }

    /// Advances the schedule to time `t`: the task-wide guards, phase transitions (of every
    /// branch of a parallel block), gain ramps, references and timed events (left in
    /// `sd.due`). The phases that ended and started are in `sd.ended` and `sd.started`; returns
    /// the last one that started, if any. Allocates nothing.
    pub fn calc_advance(
        &self,
        sd: &mut ScheduleData,
        cdata: &mut ControlData,
        signals: &Signals,
        t: f64,
    ) -> Option<usize> {
        sd.due.clear();
        sd.captured_now.clear();
        sd.ended.clear();
        sd.started.clear();
        sd.now = t;
        if sd.finished {
            return None;
        }
        if let Some((span, exit)) = self.guard_exit(sd, cdata, signals, t) {
            self.cut_all(sd, cdata, signals.probes, Some(span), t);
            self.follow_exit(sd, cdata, signals.probes, exit, t);
        } else if let Some(b) = sd.block {
            self.advance_block(sd, cdata, signals, b, t);
        } else if let Some((end, exit)) = self.phase_exit(sd, cdata, signals, t) {
            self.end_phase(sd, cdata, signals.probes, end, t);
            let exit = match exit {
                Exit::Next => Exit::Goto(sd.phase + 1),
                e => e,
            };
            self.follow_exit(sd, cdata, signals.probes, exit, t);
        }
        sd.last_end = sd.ended.last().copied();
        if sd.finished {
            return None;
        }
        self.fire_pending(sd, t);
        self.calc_references(sd, cdata, t);
        self.calc_force_tracking(sd, cdata, signals.tip_wrenches);
        sd.started.last().copied()
    }

    /// Where the task goes from the main line: a phase (or a parallel block), or its end.
    pub(super) fn follow_exit(
        &self,
        sd: &mut ScheduleData,
        cdata: &mut ControlData,
        probes: &[f64],
        exit: Exit,
        t: f64,
    ) {
        match exit {
            Exit::Fail(at) => {
                sd.outcome = Some(TaskOutcome::Failed {
                    phase: sd.phase,
                    at,
                });
                sd.finished = true;
            }
            Exit::Next | Exit::Goto(_) | Exit::Succeed => {
                let k = match exit {
                    Exit::Goto(k) => k,
                    _ => self.phases.len(),
                };
                self.enter(sd, cdata, probes, k, t);
                if sd.finished {
                    sd.outcome = Some(TaskOutcome::Succeeded);
                }
            }
        }
    }
}
