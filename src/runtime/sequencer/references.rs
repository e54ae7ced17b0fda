//! Evaluating every element's reference (moves, waypoints, oscillations, followed references)
//! and gain ramp at a tick, and the named points of scene objects.

use super::ScheduleData;
use crate::check::program::{ElementId, ObjectKind, PoseRef, RefBase};
use crate::compile::schedule::Schedule;
use crate::compile::trajectory::{RefState, Segment};
use crate::control::Gains;
use crate::control::{ControlData, JointReference};
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

/// The named point of a scene object, in the robot base frame. A cloth's `corner(i)` counts
/// counter-clockwise seen from above from (+x, +y): 0 = (+x, +y), 1 = (−x, +y), 2 = (−x, −y),
/// 3 = (+x, −y); a table's or shoe's point 0 is the centre of its top.
pub fn object_point(kind: &ObjectKind, index: usize) -> Option<Vector3<f64>> {
    match kind {
        ObjectKind::Cloth { position, size, .. } => {
            let (w, d) = (size[0] / 2.0, size[1] / 2.0);
            let c = [(d, w), (-d, w), (-d, -w), (d, -w)];
            c.get(index)
                .map(|(dx, dy)| position + Vector3::new(*dx, *dy, 0.0))
        }
        ObjectKind::Table { position, size } if index == 0 => {
            Some(position + Vector3::new(0.0, 0.0, size.z / 2.0))
        }
        ObjectKind::Shoe {
            position, height, ..
        } if index == 0 => Some(position + Vector3::new(0.0, 0.0, *height)),
        ObjectKind::Box { position, size, .. } | ObjectKind::Plate { position, size, .. }
            if index == 0 =>
        {
            Some(position + Vector3::new(0.0, 0.0, size.z / 2.0))
        }
        ObjectKind::Cylinder {
            position, height, ..
        } if index == 0 => Some(position + Vector3::new(0.0, 0.0, height / 2.0)),
        ObjectKind::Peg {
            position, length, ..
        } if index == 0 => Some(position + Vector3::new(0.0, 0.0, length / 2.0)),
        _ => None,
    }
}

pub(super) fn iso(position: &Vector3<f64>, orientation: &UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(*position), *orientation)
}

impl Schedule {
    pub(super) fn resolve_pose(
        &self,
        sd: &ScheduleData,
        cdata: &ControlData,
        e: usize,
        pr: &PoseRef,
    ) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let tip = self.tip_pose(cdata, e).unwrap_or_else(Isometry3::identity);
        let (p, o) = match &pr.base {
            RefBase::Fixed(pose) => (pose.position, pose.orientation),
            RefBase::Start => (tip.translation.vector, tip.rotation),
            RefBase::Element(ElementId(f)) => match self.reference_of(sd, *f) {
                Some(r) => (r.position, r.orientation),
                None => (tip.translation.vector, tip.rotation),
            },
            RefBase::ObjectPoint { object, index } => {
                let p = self
                    .objects
                    .get(object.0)
                    .and_then(|o| object_point(&o.kind, *index))
                    .unwrap_or(tip.translation.vector);
                (p, tip.rotation)
            }
            RefBase::Capture {
                capture,
                position_only,
            } => match sd.captures.get(capture.0) {
                Some(c) if c.set && *position_only => {
                    let o = self
                        .reference_of(sd, e)
                        .map_or(tip.rotation, |r| r.orientation);
                    (c.position, o)
                }
                Some(c) if c.set => (c.position, c.orientation),
                _ => (tip.translation.vector, tip.rotation),
            },
            // Before its first message a pose input leaves the reference where it is.
            RefBase::Input {
                input,
                position_only,
            } => {
                let here = self
                    .reference_of(sd, e)
                    .map_or((tip.translation.vector, tip.rotation), |r| {
                        (r.position, r.orientation)
                    });
                match sd.inputs.get(input.0) {
                    Some(s) if s.received && *position_only => (s.position, here.1),
                    Some(s) if s.received => (s.position, s.orientation),
                    _ => return here,
                }
            }
        };
        (p + pr.offset, o)
    }

    /// Evaluates every reference and gain ramp at time `t` into the controller parameters.
    pub(super) fn calc_references(&self, sd: &mut ScheduleData, cdata: &mut ControlData, t: f64) {
        for e in self.ref_order.iter().copied() {
            // Gains.
            let g = &mut sd.gains[e];
            if g.running {
                let s = if g.duration > 0.0 {
                    ((t - g.start) / g.duration).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                cdata.params[e].write_interpolated((&g.from_k, &g.from_b), (&g.to_k, &g.to_b), s);
                if s >= 1.0 {
                    g.running = false;
                }
            }
            // Cartesian references.
            let leader = sd.poses[e]
                .as_ref()
                .and_then(|tr| tr.follow)
                .and_then(|f| self.reference_of(sd, f));
            if let Some(track) = sd.poses[e].as_mut() {
                let mut st = if let Some(r) = leader {
                    let off = track.segment.eval(t - track.segment_start);
                    RefState {
                        position: r.position + off.position,
                        linear_velocity: r.linear_velocity + off.linear_velocity,
                        ..r
                    }
                } else {
                    let mut local = t - track.segment_start;
                    while local >= track.segment.duration
                        && let Some((p, d)) = track.waypoints.pop()
                    {
                        let end = track.segment.eval(f64::INFINITY);
                        track.segment_start += track.segment.duration;
                        track.segment = Segment {
                            from_position: end.position,
                            from_orientation: end.orientation,
                            to_position: p,
                            to_orientation: end.orientation,
                            duration: d,
                            profile: track.profile,
                        };
                        local = t - track.segment_start;
                    }
                    track.segment.eval(local)
                };
                for (osc, t0) in &track.oscillations {
                    let (dp, dv) = osc.eval(t - t0);
                    st.position += dp;
                    st.linear_velocity += dv;
                }
                if let Some((pat, t0)) = &track.pattern {
                    let (dp, dv) = crate::compile::trajectory::pattern_eval(pat, t - t0);
                    st.position += dp;
                    st.linear_velocity += dv;
                }
                track.state = st;
                if let Some(c) = cdata.params[e].pose_impedance_mut() {
                    c.reference = iso(&st.position, &st.orientation);
                    c.reference_twist = Vector6::new(
                        st.linear_velocity.x,
                        st.linear_velocity.y,
                        st.linear_velocity.z,
                        st.angular_velocity.x,
                        st.angular_velocity.y,
                        st.angular_velocity.z,
                    );
                }
            }
            // Joint references.
            if let Some(track) = sd.joints[e].as_ref()
                && let Some(r) = cdata.params[e].joint_reference_mut()
            {
                write_joint_reference(track, t, r);
            }
        }
        // Elements that reflect a task (impedance-based nullspaces) take its current stiffness.
        for (e, plan) in self.elements.iter().enumerate() {
            if let Some(from) = plan.task_stiffness_from
                && let Some(k) = cdata.params[from].task_stiffness().copied()
                && let Some(n) = cdata.params[e].reflected_task_stiffness_mut()
            {
                *n = k;
            }
        }
    }
}

/// Writes joint track `track` at time `t` into a kind's joint reference: along its knots, or
/// from its start to its target with the track's profile.
fn write_joint_reference(track: &super::JointTrack, t: f64, r: JointReference<'_>) {
    if track.n_knots > 0 {
        match r.velocity {
            Some(v) => super::moves::joint_path_eval(track, t, r.position, v),
            None => {
                let mut none = DVector::zeros(0);
                super::moves::joint_path_eval(track, t, r.position, &mut none);
            }
        }
        return;
    }
    let (s, ds) = if track.duration > 0.0 {
        track.profile.eval((t - track.start) / track.duration)
    } else {
        (1.0, 0.0)
    };
    let rate = if track.duration > 0.0 && t - track.start < track.duration {
        ds / track.duration
    } else {
        0.0
    };
    let reference = r.position;
    for i in 0..reference.len().min(track.to.len()) {
        reference[i] = track.from[i] + (track.to[i] - track.from[i]) * s;
    }
    if let Some(v) = r.velocity {
        for i in 0..v.len().min(track.to.len()) {
            v[i] = (track.to[i] - track.from[i]) * rate;
        }
    }
}
