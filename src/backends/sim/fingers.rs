//! A parallel gripper's fingers: the width between them driven toward a commanded width at a
//! speed, stopping on the object between them, and the squeezing force that then builds up to
//! the commanded force. The fingers' state is integrated here, not by Rapier (their links'
//! collision shapes stay where the URDF's zero position puts them); the object between the
//! fingers is found among the loose rigid objects near the grip point, and its width is its
//! bounding box measured along the finger axis. A grasp holds the object by the grippers' fixed
//! joint ([`SimWorld::set_gripper`]).

use super::convert::vec_to_na;
use super::{SimError, SimWorld};
use nalgebra::Vector3;

/// How fast the squeezing force grows once the fingers touch, per metre of commanded travel
/// past the contact (the fingers' and pads' contact stiffness), N/m.
pub const FINGER_STIFFNESS: f64 = 4000.0;

/// Where a parallel gripper is and what it was told.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerState {
    /// The width between the fingers, m.
    pub width: f64,
    /// The commanded width, speed (m/s) and force (N).
    pub target: f64,
    pub speed: f64,
    pub max_force: f64,
    /// The force the fingers squeeze with, N.
    pub force: f64,
    /// The fingers stopped on an object short of the target.
    pub stalled: bool,
    /// The fingers reached the commanded width.
    pub reached: bool,
    /// Whether the gripper holds the object (stalled with the force reached).
    pub grasped: bool,
}

impl FingerState {
    /// Fingers at rest at `width`, with nothing commanded.
    pub fn at(width: f64) -> FingerState {
        FingerState {
            width,
            target: width,
            speed: 0.0,
            max_force: 0.0,
            force: 0.0,
            stalled: false,
            reached: true,
            grasped: false,
        }
    }

    /// A new command: the fingers set off toward `target`.
    pub fn command(&mut self, target: f64, speed: f64, max_force: f64) {
        self.target = target;
        self.speed = speed;
        self.max_force = max_force;
        self.reached = false;
        if target > self.width {
            self.stalled = false;
            self.grasped = false;
            self.force = 0.0;
        }
    }

    /// One step of `dt` s with `object` the width of what is between the fingers (m), if
    /// anything. Returns whether the grasp began during this step.
    pub fn step(&mut self, dt: f64, object: Option<f64>) -> bool {
        if self.reached || self.grasped {
            return false;
        }
        let closing = self.target < self.width;
        let travel = self.speed * dt;
        if !closing {
            self.width = (self.width + travel).min(self.target);
            self.reached = self.width >= self.target - 1e-12;
            return false;
        }
        // Fingers on the object stay on it (its measured width moves a little as it settles).
        let (width, stalled) = (self.width, self.stalled);
        let touching = |w: &f64| {
            *w > self.target && (stalled || (*w <= width + 1e-12 && width - travel <= *w))
        };
        match object.filter(touching) {
            Some(w) => {
                // On the object: the fingers stop and squeeze harder as the drive pushes on.
                self.width = w;
                self.stalled = true;
                self.force = (self.force + FINGER_STIFFNESS * travel).min(self.max_force);
                if self.force >= self.max_force - 1e-9 {
                    self.grasped = true;
                    return true;
                }
                false
            }
            None => {
                self.stalled = false;
                self.force = 0.0;
                self.width = (self.width - travel).max(self.target);
                self.reached = self.width <= self.target + 1e-12;
                false
            }
        }
    }
}

impl SimWorld {
    /// The width along `axis` (a unit vector, world frame) of the loose rigid object nearest
    /// the robot frame `frame`'s origin within the grasp radius: its bounding box's extent
    /// along the axis. `None` when no object is there.
    pub fn object_width_at(
        &self,
        frame: &str,
        axis: &Vector3<f64>,
    ) -> Result<Option<f64>, SimError> {
        let point = nalgebra::Point3::from(self.frame_pose(frame)?.translation.vector);
        let mut best: Option<(f64, f64)> = None;
        for (id, _) in self.rigid_within(point, self.config.grasp_radius) {
            let Some(Some(o)) = self.objects.get(id.0) else {
                continue;
            };
            for c in &o.colliders {
                let Some(co) = self.world.colliders.get(*c) else {
                    continue;
                };
                let aabb = co.compute_aabb();
                let (lo, hi) = (vec_to_na(aabb.mins), vec_to_na(aabb.maxs));
                let size = hi - lo;
                let centre = (hi + lo) / 2.0;
                let width = size.x * axis.x.abs() + size.y * axis.y.abs() + size.z * axis.z.abs();
                let d = (centre - point.coords).norm();
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, width));
                }
            }
        }
        Ok(best.map(|(_, w)| w))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closing_on_an_object_stalls_and_builds_the_force() {
        let mut f = FingerState::at(0.08);
        f.command(0.01, 0.05, 20.0);
        let mut began = 0;
        for _ in 0..2000 {
            if f.step(0.001, Some(0.04)) {
                began += 1;
            }
        }
        assert!(f.stalled && f.grasped && !f.reached);
        assert_eq!(began, 1);
        // 4 cm at 5 cm/s, then 20 N at 4000 N/m × 5 cm/s = 200 N/s.
        let mut g = FingerState::at(0.08);
        g.command(0.01, 0.05, 20.0);
        let mut t: f64 = 0.0;
        while !g.step(0.001, Some(0.04)) {
            t += 0.001;
        }
        assert!((t - 0.9).abs() < 0.003, "{t}");
        assert!((f.width - 0.04).abs() < 1e-12);
        assert!((f.force - 20.0).abs() < 1e-9);
    }

    #[test]
    fn closing_on_nothing_reaches_the_width_at_the_speed() {
        let mut f = FingerState::at(0.08);
        f.command(0.02, 0.05, 20.0);
        for _ in 0..600 {
            f.step(0.001, None);
        }
        // 6 cm at 5 cm/s: 1.2 s, so after 0.6 s the fingers are half way.
        assert!((f.width - 0.05).abs() < 1e-9, "{}", f.width);
        for _ in 0..700 {
            f.step(0.001, None);
        }
        assert!(f.reached && !f.stalled && !f.grasped);
        assert!((f.width - 0.02).abs() < 1e-12);
    }

    #[test]
    fn an_object_wider_than_the_fingers_is_not_touched() {
        let mut f = FingerState::at(0.03);
        f.command(0.0, 0.05, 20.0);
        for _ in 0..1000 {
            f.step(0.001, Some(0.05));
        }
        assert!(f.reached && !f.grasped);
    }
}
