//! Starting a move of an element's reference: joint moves, relative moves of a following
//! reference, and multi-leg `through` moves.

use super::ScheduleData;
use crate::check::program::{self as prog, MoveTarget, Timing};
use crate::compile::schedule::Schedule;
use crate::compile::trajectory::{Profile as TrajProfile, Segment};
use crate::control::ControlData;
use nalgebra::{DVector, UnitQuaternion, Vector3};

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
        if let MoveTarget::JointsThrough(qs) = &motion.target {
            if let Some(track) = sd.joints[e].as_mut() {
                start_joint_path(track, qs, motion.timing, dt, t);
            }
            return;
        }
        if let MoveTarget::Joints(q) = &motion.target {
            if let Some(track) = sd.joints[e].as_mut()
                && q.len() == track.to.len()
            {
                // The move starts where the reference is now.
                if track.n_knots > 0 {
                    // Where the path is now, into `from` (no allocation: `v` is empty).
                    let mut from = std::mem::replace(&mut track.from, DVector::zeros(0));
                    joint_path_eval(track, t, &mut from, &mut DVector::zeros(0));
                    track.from = from;
                    track.to.copy_from(&track.from);
                    track.duration = 0.0;
                    track.n_knots = 0;
                }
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

/// Starts a joint `through` move at `t` from where the reference is now.
fn start_joint_path(
    track: &mut super::JointTrack,
    qs: &[DVector<f64>],
    timing: Timing,
    dt: f64,
    t: f64,
) {
    let n = track.from.len();
    let cap = track.knots.ncols();
    if qs.is_empty() || qs.iter().any(|q| q.len() != n) || cap < 2 {
        return;
    }
    // Knot 0: the reference now (a `to` move in progress, or a path in progress), worked out in
    // `from` (no allocation here: this runs in the control loop).
    let mut now = std::mem::replace(&mut track.from, DVector::zeros(0));
    if track.n_knots > 0 {
        joint_path_eval(track, t, &mut now, &mut DVector::zeros(0));
    } else {
        let s = if track.duration > 0.0 {
            track.profile.eval((t - track.start) / track.duration).0
        } else {
            1.0
        };
        for i in 0..n {
            now[i] += (track.to[i] - now[i]) * s;
        }
    }
    track.knots.column_mut(0).copy_from(&now);
    track.from = now;
    let m = qs.len().min(cap - 1);
    for (k, q) in qs.iter().take(m).enumerate() {
        track.knots.column_mut(k + 1).copy_from(q);
    }
    track.n_knots = m + 1;
    track.start = t;
    track.duration = match timing {
        Timing::Over(d) => d,
        Timing::Speed(v) if v > 0.0 => {
            let dist: f64 = (0..m)
                .map(|k| {
                    (0..n)
                        .map(|i| (track.knots[(i, k + 1)] - track.knots[(i, k)]).abs())
                        .fold(0.0, f64::max)
                })
                .sum();
            (dist / v).max(dt)
        }
        _ => 0.0,
    };
    // The last waypoint is where the reference rests afterwards.
    track.from.copy_from(&track.knots.column(m));
    track.to.copy_from(&track.knots.column(m));
}

/// Position and velocity of a joint `through` path at `t`: equal time per leg, one cubic
/// Hermite per leg, with the tangent at each inner waypoint from its neighbours (Catmull-Rom)
/// and at rest at both ends, so the velocity is continuous through the waypoints.
pub(super) fn joint_path_eval(
    track: &super::JointTrack,
    t: f64,
    q: &mut DVector<f64>,
    v: &mut DVector<f64>,
) {
    let m = track.n_knots.saturating_sub(1);
    let n = track.knots.nrows().min(q.len());
    if m == 0 || track.duration <= 0.0 || t - track.start >= track.duration {
        for i in 0..n {
            q[i] = track.knots[(i, m)];
        }
        for x in v.iter_mut() {
            *x = 0.0;
        }
        return;
    }
    let h = track.duration / m as f64;
    let tau = ((t - track.start) / h).max(0.0);
    let k = (tau.floor() as usize).min(m - 1);
    let s = tau - k as f64;
    let (h00, h10, h01, h11) = (
        2.0 * s * s * s - 3.0 * s * s + 1.0,
        s * s * s - 2.0 * s * s + s,
        -2.0 * s * s * s + 3.0 * s * s,
        s * s * s - s * s,
    );
    let (d00, d10, d01, d11) = (
        6.0 * s * s - 6.0 * s,
        3.0 * s * s - 4.0 * s + 1.0,
        -6.0 * s * s + 6.0 * s,
        3.0 * s * s - 2.0 * s,
    );
    let knot = |j: usize, i: usize| track.knots[(i, j)];
    // Tangent (per unit of leg time) at knot j.
    let tangent = |j: usize, i: usize| {
        if j == 0 || j == m {
            0.0
        } else {
            (knot(j + 1, i) - knot(j - 1, i)) / 2.0
        }
    };
    for i in 0..n {
        let (p0, p1, m0, m1) = (knot(k, i), knot(k + 1, i), tangent(k, i), tangent(k + 1, i));
        q[i] = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1;
        if i < v.len() {
            v[i] = (d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1) / h;
        }
    }
}
