//! Starting a move of an element's reference: joint moves, relative moves of a following
//! reference, and multi-leg `through` moves.

use super::ScheduleData;
use crate::check::program::{self as prog, MoveTarget, Timing};
use crate::compile::schedule::Schedule;
use crate::compile::trajectory::{Profile as TrajProfile, Segment};
use crate::control::ControlData;
use nalgebra::{UnitQuaternion, Vector3};

impl Schedule {
    pub(super) fn start_move(
        &self,
        sd: &mut ScheduleData,
        cdata: &ControlData,
        e: usize,
        motion: &prog::Motion,
        t: f64,
    ) {
        let profile = match motion.profile {
            prog::Profile::Linear => TrajProfile::Linear,
            prog::Profile::MinJerk => TrajProfile::MinJerk,
        };
        let dt = self.dt();
        if let MoveTarget::Joints(q) = &motion.target {
            if let Some(track) = sd.joints[e].as_mut()
                && q.len() == track.to.len()
            {
                // The move starts where the reference is now.
                let s_now = if track.duration > 0.0 {
                    track.profile.eval((t - track.start) / track.duration).0
                } else {
                    1.0
                };
                for i in 0..track.from.len() {
                    track.from[i] += (track.to[i] - track.from[i]) * s_now;
                }
                track.to.copy_from(q);
                track.start = t;
                track.profile = profile;
                let dist = (&track.to - &track.from).amax();
                track.duration = match motion.timing {
                    Timing::Over(d) => d,
                    Timing::Speed(v) if v > 0.0 => (dist / v).max(dt),
                    _ => 0.0,
                };
            }
            return;
        }
        let target = match &motion.target {
            MoveTarget::To(pr) => Some(self.resolve_pose(sd, cdata, e, pr)),
            _ => None,
        };
        let Some(track) = sd.poses[e].as_mut() else {
            return;
        };
        // A relative move of a following reference moves its offset; any other move takes over
        // from following.
        if let (Some(_), MoveTarget::By(d)) = (track.follow, &motion.target) {
            let off = track.segment.eval(t - track.segment_start);
            let duration = match motion.timing {
                Timing::Over(d) => d,
                Timing::Speed(v) => {
                    Segment::duration_at_speed(&off.position, &(off.position + d), v, dt)
                }
                Timing::Instant => 0.0,
            };
            track.segment = Segment {
                from_position: off.position,
                from_orientation: off.orientation,
                to_position: off.position + d,
                to_orientation: off.orientation,
                duration,
                profile,
            };
            track.segment_start = t;
            return;
        }
        track.follow = None;
        let now = track.state;
        let (to_p, to_o, rest): (Vector3<f64>, UnitQuaternion<f64>, &[Vector3<f64>]) =
            match (&motion.target, target) {
                (MoveTarget::To(_), Some((p, o))) => (p, o, &[]),
                (MoveTarget::By(d), _) => (now.position + d, now.orientation, &[]),
                (MoveTarget::ByTool(d), _) => {
                    (now.position + now.orientation * d, now.orientation, &[])
                }
                (MoveTarget::Rotate(r), _) => (now.position, now.orientation * r, &[]),
                (MoveTarget::Position(p), _) => (*p, now.orientation, &[]),
                (MoveTarget::Through(pts), _) if !pts.is_empty() => {
                    (pts[0], now.orientation, &pts[1..])
                }
                _ => (now.position, now.orientation, &[]),
            };
        let leg = |from: &Vector3<f64>, to: &Vector3<f64>| match motion.timing {
            Timing::Over(d) => d,
            Timing::Speed(v) => Segment::duration_at_speed(from, to, v, dt),
            Timing::Instant => 0.0,
        };
        let n_legs = 1 + rest.len();
        let first = match (motion.timing, &motion.target) {
            (Timing::Over(d), MoveTarget::Through(_)) => d / n_legs as f64,
            // A rotation `at SPEED` (rad/s) takes its angle over the speed.
            (Timing::Speed(v), MoveTarget::Rotate(r)) if v > 0.0 => (r.angle() / v).max(dt),
            _ => leg(&now.position, &to_p),
        };
        track.segment = Segment {
            from_position: now.position,
            from_orientation: now.orientation,
            to_position: to_p,
            to_orientation: to_o,
            duration: first,
            profile,
        };
        track.segment_start = t;
        track.profile = profile;
        track.waypoints.clear();
        let mut prev = to_p;
        for p in rest {
            let d = match motion.timing {
                Timing::Over(d) => d / n_legs as f64,
                _ => leg(&prev, p),
            };
            if track.waypoints.len() < track.waypoints.capacity() {
                track.waypoints.push((*p, d));
            }
            prev = *p;
        }
        // Waypoints are consumed from the back.
        track.waypoints.reverse();
    }
}
