//! Grippers at robot frames: a closed gripper holds the cloth particles within its grasp radius (each held particle becomes a Rapier body on a point-to-point joint to the gripper's link, which tears when overloaded) and any loose rigid object (a peg, a box) within the radius (a fixed joint at the current relative pose); the grip-force and cloth-tension probes.
//!
//! The cloth integrates its free particles itself ([`super::cloth`]); a held one is a body
//! while it is held, so that Rapier solves its grasp joint and its contacts together with the
//! arm, as it did when every particle was a body.

use super::convert::{pose_from_na, pose_to_na, vec_from_na, vec_to_na};
use super::scene::ObjectKind;
use super::{ObjectId, SimError, SimWorld};
use nalgebra::{Point3, Vector3};
use rapier3d::prelude::{
    ColliderBuilder, FixedJointBuilder, ImpulseJointHandle, RigidBodyBuilder, RigidBodyHandle,
    SphericalJointBuilder,
};

/// A cloth particle a gripper holds.
pub(crate) struct HeldParticle {
    pub cloth: ObjectId,
    pub particle: usize,
    /// The particle's body while it is held (a ball of the particle's radius, mass and
    /// friction, rotations locked) and its joint to the gripper's link.
    pub body: RigidBodyHandle,
    pub joint: ImpulseJointHandle,
}

/// A gripper at a robot frame.
pub(crate) struct Gripper {
    pub frame: String,
    pub closed: bool,
    /// Held cloth particles.
    pub held: Vec<HeldParticle>,
    /// Held rigid objects: (object, fixed joint).
    pub held_rigid: Vec<(ObjectId, ImpulseJointHandle)>,
}

/// The wrench an impulse joint put on its first body during the last substep, world frame:
/// (force, torque about the world origin).
pub(crate) struct JointWrench {
    pub force: Vector3<f64>,
    pub torque: Vector3<f64>,
}

impl SimWorld {
    fn gripper_index(&mut self, frame: &str) -> usize {
        match self.grippers.iter().position(|g| g.frame == frame) {
            Some(i) => i,
            None => {
                self.grippers.push(Gripper {
                    frame: frame.to_string(),
                    closed: false,
                    held: Vec::new(),
                    held_rigid: Vec::new(),
                });
                self.grippers.len() - 1
            }
        }
    }

    /// Closes (`true`) or opens a gripper at a robot frame. Closing grasps the cloth particles
    /// within [`super::SimConfig::grasp_radius`] of the frame origin (the nearest
    /// [`super::SimConfig::max_grasp_particles`]) and every loose (dynamic) rigid object whose
    /// surface is within that radius, the latter by a fixed joint at the current relative
    /// pose. Opening lets go of everything. Returns how many particles and objects are held.
    pub fn set_gripper(&mut self, frame: &str, closed: bool) -> Result<usize, SimError> {
        let f = self.frame_info(frame)?;
        let gi = self.gripper_index(frame);
        if !closed {
            // The particles let go keep their velocity.
            let held = std::mem::take(&mut self.grippers[gi].held);
            self.let_go(held);
            let held = std::mem::take(&mut self.grippers[gi].held_rigid);
            for (_, j) in held {
                self.world.impulse_joints.remove(j, true);
            }
            self.grippers[gi].closed = false;
            return Ok(0);
        }
        if self.grippers[gi].closed {
            let g = &self.grippers[gi];
            return Ok(g.held.len() + g.held_rigid.len());
        }
        self.grippers[gi].closed = true;
        let Some(body) = self.world.bodies.get(f.body) else {
            return Err(SimError::UnknownFrame(frame.to_string()));
        };
        let body_pose = pose_to_na(body.position());
        let grip_point = body_pose * f.offset * Point3::origin();
        let radius = self.config.grasp_radius;
        let mut to_hold = Vec::new();
        for (id, cloth) in &self.cloths {
            for (k, p) in cloth.pos.iter().enumerate() {
                let taken = self
                    .grippers
                    .iter()
                    .flat_map(|g| &g.held)
                    .any(|h| h.cloth == *id && h.particle == k);
                let distance = (Point3::from(*p) - grip_point).norm();
                if distance <= radius && !taken {
                    to_hold.push((distance, *id, k, body_pose.inverse() * Point3::from(*p)));
                }
            }
        }
        to_hold.sort_by(|a, b| a.0.total_cmp(&b.0));
        to_hold.truncate(self.config.max_grasp_particles);
        for (_, id, k, local) in to_hold {
            let held = self.hold_particle(f.body, id, k, &local.coords);
            self.grippers[gi].held.extend(held);
        }
        for (id, object_body) in self.rigid_within(grip_point, radius) {
            let Some(rb) = self.world.bodies.get(object_body) else {
                continue;
            };
            let relative = body_pose.inverse() * pose_to_na(rb.position());
            let joint = FixedJointBuilder::new()
                .local_frame1(pose_from_na(&relative))
                .local_frame2(rapier3d::math::Pose::IDENTITY)
                .contacts_enabled(false);
            let j = self
                .world
                .impulse_joints
                .insert(f.body, object_body, joint, true);
            self.grippers[gi].held_rigid.push((id, j));
        }
        let g = &self.grippers[gi];
        Ok(g.held.len() + g.held_rigid.len())
    }

    /// Loose rigid objects (dynamic, not held elsewhere) whose collider is within `radius` of
    /// `point`, in object order.
    pub(crate) fn rigid_within(
        &self,
        point: Point3<f64>,
        radius: f64,
    ) -> Vec<(ObjectId, rapier3d::prelude::RigidBodyHandle)> {
        let held: Vec<ObjectId> = self
            .grippers
            .iter()
            .flat_map(|g| g.held_rigid.iter().map(|(id, _)| *id))
            .collect();
        let mut out = Vec::new();
        for (i, o) in self.objects.iter().enumerate() {
            let Some(o) = o else { continue };
            let id = ObjectId(i);
            if o.kind != ObjectKind::Rigid || held.contains(&id) {
                continue;
            }
            let Some(&body) = o.bodies.first() else {
                continue;
            };
            if !self
                .world
                .bodies
                .get(body)
                .is_some_and(|rb| rb.is_dynamic())
            {
                continue;
            }
            let near = o.colliders.iter().any(|c| {
                self.world.colliders.get(*c).is_some_and(|co| {
                    let d = co.shape().distance_to_point(
                        co.position(),
                        vec_from_na(&point.coords),
                        true,
                    );
                    (d as f64) <= radius
                })
            });
            if near {
                out.push((id, body));
            }
        }
        out
    }

    pub(crate) fn check_frame(&self, frame: &str) -> Result<(), SimError> {
        if self.robot.frames.contains_key(frame) {
            Ok(())
        } else {
            Err(SimError::UnknownFrame(frame.to_string()))
        }
    }

    /// Cloth particles currently held by the gripper at `frame`.
    pub fn num_held(&self, frame: &str) -> Result<usize, SimError> {
        self.check_frame(frame)?;
        Ok(self
            .grippers
            .iter()
            .find(|g| g.frame == frame)
            .map(|g| g.held.len())
            .unwrap_or(0))
    }

    /// The rigid objects the gripper at `frame` holds.
    pub fn held_objects(&self, frame: &str) -> Result<Vec<ObjectId>, SimError> {
        self.check_frame(frame)?;
        Ok(self
            .grippers
            .iter()
            .find(|g| g.frame == frame)
            .map(|g| g.held_rigid.iter().map(|(id, _)| *id).collect())
            .unwrap_or_default())
    }

    /// The force (N, world frame) the gripper at `frame` exerts on what it holds (cloth
    /// particles and rigid objects), from the last step's joint impulses. Zero when it holds
    /// nothing.
    pub fn grip_force_vector(&self, frame: &str) -> Result<Vector3<f64>, SimError> {
        self.check_frame(frame)?;
        let mut total = Vector3::zeros();
        if let Some(g) = self.grippers.iter().find(|g| g.frame == frame) {
            for h in &g.held {
                total -= self.joint_wrench(h.joint).force;
            }
            for (_, j) in &g.held_rigid {
                total -= self.joint_wrench(*j).force;
            }
        }
        Ok(total)
    }

    /// Magnitude of [`Self::grip_force_vector`].
    pub fn grip_force(&self, frame: &str) -> Result<f64, SimError> {
        Ok(self.grip_force_vector(frame)?.norm())
    }

    /// The wrench an impulse joint applied on its body 1 during the last substep (world frame,
    /// torque about the world origin). Body 2 gets the opposite.
    pub(crate) fn joint_wrench(&self, j: ImpulseJointHandle) -> JointWrench {
        let zero = JointWrench {
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
        };
        let Some(joint) = self.world.impulse_joints.get(j) else {
            return zero;
        };
        let Some(rb1) = self.world.bodies.get(joint.body1()) else {
            return zero;
        };
        let frame1 = pose_to_na(rb1.position()) * pose_to_na(&joint.data.local_frame1);
        let i = &joint.impulses;
        let lin = Vector3::new(i[0] as f64, i[1] as f64, i[2] as f64);
        let ang = Vector3::new(i[3] as f64, i[4] as f64, i[5] as f64);
        let force = frame1.rotation * lin / self.substep_dt;
        let anchor = frame1.translation.vector;
        JointWrench {
            force,
            torque: frame1.rotation * ang / self.substep_dt + anchor.cross(&force),
        }
    }

    /// Makes particle `k` of a cloth a body on a point-to-point joint to `link`, at `local` in
    /// the link's frame (`None`: no such cloth).
    fn hold_particle(
        &mut self,
        link: RigidBodyHandle,
        cloth: ObjectId,
        k: usize,
        local: &Vector3<f64>,
    ) -> Option<HeldParticle> {
        let (_, c) = self.cloths.iter().find(|(id, _)| *id == cloth)?;
        let body = self.world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(vec_from_na(&c.pos[k]))
                .linvel(vec_from_na(&c.vel[k]))
                .lock_rotations()
                .can_sleep(false),
        );
        self.world.colliders.insert_with_parent(
            ColliderBuilder::ball(c.spec.particle_radius as f32)
                .mass(c.particle_mass as f32)
                .friction(c.spec.friction as f32)
                .collision_groups(super::collide::cloth_groups()),
            body,
            &mut self.world.bodies,
        );
        let joint = SphericalJointBuilder::new()
            .local_anchor1(vec_from_na(local))
            .local_anchor2(rapier3d::math::Vector::ZERO)
            .contacts_enabled(false);
        let joint = self.world.impulse_joints.insert(link, body, joint, true);
        Some(HeldParticle {
            cloth,
            particle: k,
            body,
            joint,
        })
    }

    /// Lets particles go: each leaves with its body's position and velocity, and the body and
    /// joint go.
    pub(crate) fn let_go(&mut self, held: Vec<HeldParticle>) {
        for h in held {
            if let Some(rb) = self.world.bodies.get(h.body)
                && let Some((_, c)) = self.cloths.iter_mut().find(|(id, _)| *id == h.cloth)
            {
                c.pos[h.particle] = vec_to_na(rb.translation());
                c.vel[h.particle] = vec_to_na(rb.linvel());
            }
            self.world.impulse_joints.remove(h.joint, true);
            self.world.remove_body_with_colliders(h.body, true);
        }
    }

    pub(crate) fn tear_overloaded_grips(&mut self) {
        let limit = self.config.grip_tear_force;
        let mut torn = Vec::new();
        for gi in 0..self.grippers.len() {
            let held = std::mem::take(&mut self.grippers[gi].held);
            let (gone, kept): (Vec<_>, Vec<_>) = held
                .into_iter()
                .partition(|h| self.joint_wrench(h.joint).force.norm() > limit);
            self.grippers[gi].held = kept;
            torn.extend(gone);
        }
        self.num_torn += torn.len();
        self.let_go(torn);
    }

    /// How many gripped particles have torn free of a gripper so far.
    pub fn num_torn_grips(&self) -> usize {
        self.num_torn
    }

    /// The pull (N) of the cloth along the line between two grippers: the mean of the forces
    /// on both grippers projected on the hand-to-hand line, positive when taut.
    pub fn cloth_tension(&self, gripper_a: &str, gripper_b: &str) -> Result<f64, SimError> {
        let pa = self.frame_pose(gripper_a)?.translation.vector;
        let pb = self.frame_pose(gripper_b)?.translation.vector;
        let d = pb - pa;
        if d.norm() < 1e-9 {
            return Ok(0.0);
        }
        let u = d / d.norm();
        // The grippers pull the cloth outward when it is taut: gripper a pulls along -u.
        let fa = self.grip_force_vector(gripper_a)?;
        let fb = self.grip_force_vector(gripper_b)?;
        Ok(0.5 * (-fa.dot(&u) + fb.dot(&u)))
    }
}
