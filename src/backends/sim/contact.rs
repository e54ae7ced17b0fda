//! Contact and force probes: the contact force between any two contactors (scene objects or robot links), the force/torque sensors at robot frames ([`SimWorld::tip_wrench`]), contact materials and unbolting bars.
//!
//! Contact forces come from the solver's impulses of the last physics substep divided by the
//! substep length: the normal impulse of every contact point plus its friction impulse (per
//! point for contacts with a robot link, which Rapier solves with Coulomb friction; per
//! manifold for two scene objects, which it solves with its simplified friction model, whose
//! last-substep friction impulse is the one reported).
//!
//! **Sensor sign convention.** A sensor at a frame reads the wrench the environment exerts ON
//! the robot beyond that frame: a table pushing up on the hand reads +z force. Force in the
//! world (base) frame, torque about the frame's origin, also in the world frame.

use super::convert::{pose_to_na, vec_to_na};
use super::scene::ObjectKind;
use super::{ObjectId, SimError, SimWorld};
use nalgebra::{Point3, Vector3};
use rapier3d::geometry::ContactPair;
use rapier3d::prelude::{ColliderHandle, RigidBodyHandle};
use rapier3d::utils::OrthonormalBasis;

/// One side of a contact: a scene object or a robot link (by URDF link name; links merged
/// through fixed joints share one body, so naming any of them names the body's colliders).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Contactor {
    Object(ObjectId),
    Link(String),
}

/// The contact force between two contactors during the last substep.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForce {
    /// Force (N, world frame) that the second contactor exerts on the first: normal and
    /// friction parts.
    pub force: Vector3<f64>,
    /// Sum of the normal-force magnitudes over the contact points (N, ≥ 0).
    pub normal: f64,
}

/// A force (N) and a torque (N·m), world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    pub force: Vector3<f64>,
    pub torque: Vector3<f64>,
}

impl Wrench {
    fn add_force_at(&mut self, force: Vector3<f64>, point: Vector3<f64>, origin: Vector3<f64>) {
        self.force += force;
        self.torque += (point - origin).cross(&force);
    }
}

/// A 6-axis force/torque sensor at a robot frame: the bodies beyond it and their colliders,
/// and its filter state.
pub(crate) struct FtSensor {
    frame: String,
    body: RigidBodyHandle,
    offset: nalgebra::Isometry3<f64>,
    bodies: Vec<RigidBodyHandle>,
    colliders: Vec<ColliderHandle>,
    raw: Wrench,
    filtered: Wrench,
}

/// The force of one contact pair on its collider 1's body, as a list of (force, world point)
/// per contact point (friction of a simplified-model manifold at the manifold's first point),
/// and the sum of the normal magnitudes. `scale` is 1 / substep length.
fn pair_forces(
    sim: &SimWorld,
    pair: &ContactPair,
    scale: f64,
    mut out: impl FnMut(Vector3<f64>, Vector3<f64>),
) -> f64 {
    let Some(co1) = sim.world.colliders.get(pair.collider1) else {
        return 0.0;
    };
    let pose1 = pose_to_na(co1.position());
    let is_link = |c: ColliderHandle| {
        sim.world
            .colliders
            .get(c)
            .and_then(|co| co.parent())
            .is_some_and(|b| sim.world.multibody_joints.rigid_body_link(b).is_some())
    };
    let coulomb = is_link(pair.collider1) || is_link(pair.collider2);
    let mut normal_sum = 0.0;
    for m in pair.solver_manifolds() {
        // Rapier's solver pushes body 1 along -normal, with friction in the basis it derives
        // from that direction.
        let dir1 = -m.data.normal;
        let t1 = dir1.orthonormal_vector();
        let t2 = dir1.cross(t1);
        let mut first_point = None;
        for p in &m.points {
            let n = p.data.impulse as f64;
            let mut f = vec_to_na(dir1) * n;
            if coulomb {
                let ti = p.data.tangent_impulse;
                f += vec_to_na(t1) * ti.x as f64 + vec_to_na(t2) * ti.y as f64;
            }
            if n == 0.0 && f == Vector3::zeros() {
                continue;
            }
            normal_sum += n.abs();
            let point = (pose1 * Point3::from(vec_to_na(p.local_p1))).coords;
            first_point.get_or_insert(point);
            out(f * scale, point);
        }
        if !coulomb && let (Some(point), Some(p)) = (first_point, m.points.first()) {
            out(vec_to_na(p.data.warmstart_tangent_world) * scale, point);
        }
    }
    normal_sum * scale
}

impl SimWorld {
    /// The Rapier colliders of a contactor. A cloth's are those of the particles its grippers
    /// hold (the free particles are not Rapier bodies, see [`super::cloth`]).
    fn contactor_colliders(&self, c: &Contactor) -> Result<Vec<ColliderHandle>, SimError> {
        match c {
            Contactor::Object(id) if self.cloth(*id).is_some() => Ok(self
                .grippers
                .iter()
                .flat_map(|g| &g.held)
                .filter(|h| h.cloth == *id)
                .filter_map(|h| self.world.bodies.get(h.body))
                .flat_map(|rb| rb.colliders().iter().copied())
                .collect()),
            Contactor::Object(id) => Ok(self.object(*id)?.colliders.clone()),
            Contactor::Link(name) => {
                let f = self.frame_info(name)?;
                Ok(self
                    .robot
                    .colliders
                    .get(&f.body)
                    .cloned()
                    .unwrap_or_default())
            }
        }
    }

    /// The contact force between two contactors (scene objects or robot links) during the
    /// last substep: the force `b` exerts on `a` and the total normal force. Zero when they do
    /// not touch.
    pub fn contact_force(&self, a: &Contactor, b: &Contactor) -> Result<ContactForce, SimError> {
        if let Some(f) = self.cloth_contact_force(a, b)? {
            return Ok(f);
        }
        let ca = self.contactor_colliders(a)?;
        let cb = self.contactor_colliders(b)?;
        Ok(self.colliders_contact_force(&ca, &cb))
    }

    /// The contact force colliders `cb` exerted on colliders `ca` during the last substep,
    /// from Rapier's contact pairs, and the total normal force.
    fn colliders_contact_force(
        &self,
        ca: &[ColliderHandle],
        cb: &[ColliderHandle],
    ) -> ContactForce {
        let scale = 1.0 / self.substep_dt;
        let mut total = ContactForce::default();
        for c in ca {
            for pair in self.world.narrow_phase.contact_pairs_with(*c) {
                let (other, sign) = if pair.collider1 == *c {
                    (pair.collider2, 1.0)
                } else {
                    (pair.collider1, -1.0)
                };
                if !cb.contains(&other) {
                    continue;
                }
                total.normal += pair_forces(self, pair, scale, |f, _| total.force += f * sign);
            }
        }
        total
    }

    /// The contact force when one side is a cloth (`None`: neither is). The particles touch
    /// scene objects only: a cloth against itself, another cloth or a link reads zero.
    fn cloth_contact_force(
        &self,
        a: &Contactor,
        b: &Contactor,
    ) -> Result<Option<ContactForce>, SimError> {
        let cloth_of = |c: &Contactor| match c {
            Contactor::Object(id) => self.cloth(*id).map(|cl| (*id, cl)),
            Contactor::Link(_) => None,
        };
        let ((cloth_id, cloth), other, sign) = match (cloth_of(a), cloth_of(b)) {
            (None, None) => return Ok(None),
            (Some(c), None) => (c, b, 1.0),
            (None, Some(c)) => (c, a, -1.0),
            (Some(_), Some(_)) => return Ok(Some(ContactForce::default())),
        };
        let mut total = ContactForce::default();
        if let Contactor::Object(id) = other {
            let colliders = &self.object(*id)?.colliders;
            for c in cloth
                .contacts
                .iter()
                .filter(|c| colliders.contains(&c.collider))
            {
                total.force += c.force * sign;
                total.normal += c.normal;
            }
            // A held particle is a body: Rapier has its contacts.
            let held = self.contactor_colliders(&Contactor::Object(cloth_id))?;
            let on_held = self.colliders_contact_force(&held, colliders);
            total.force += on_held.force * sign;
            total.normal += on_held.normal;
        } else {
            self.contactor_colliders(other)?;
        }
        Ok(Some(total))
    }

    /// Total normal contact force (N) between two scene objects during the last step.
    pub fn contact_normal_force(&self, a: ObjectId, b: ObjectId) -> Result<f64, SimError> {
        Ok(self
            .contact_force(&Contactor::Object(a), &Contactor::Object(b))?
            .normal)
    }

    /// Sets the friction coefficient and restitution of a contactor's colliders (a scene
    /// object's, or a robot link's body's). Rapier averages each with the other collider's.
    /// A cloth's free particles take the friction only: their contacts have no restitution.
    pub fn set_material(
        &mut self,
        c: &Contactor,
        friction: f64,
        restitution: f64,
    ) -> Result<(), SimError> {
        if !(friction.is_finite() && friction >= 0.0 && restitution.is_finite())
            || restitution < 0.0
        {
            return Err(SimError::BadConfig(format!(
                "friction and restitution must be finite and ≥ 0, got {friction} and {restitution}"
            )));
        }
        if let Contactor::Object(id) = c
            && let Some((_, cloth)) = self.cloths.iter_mut().find(|(cid, _)| cid == id)
        {
            cloth.spec.friction = friction;
        }
        for h in self.contactor_colliders(c)? {
            if let Some(co) = self.world.colliders.get_mut(h) {
                co.set_friction(friction as f32);
                co.set_restitution(restitution as f32);
            }
        }
        Ok(())
    }

    /// Whether the robot's links collide with a scene object (on by default). Off, the links
    /// pass through it while it still touches the other objects and the cloth: for a scene laid
    /// out for a robot without collisions (the thesis's shoeshine hands reach down to a cloth on
    /// the bench, and the URDF's wrist cylinders, coarser than the real wrist, would press on
    /// the bench).
    pub fn set_robot_contact(&mut self, id: ObjectId, on: bool) -> Result<(), SimError> {
        let groups = if on {
            super::collide::scene_groups()
        } else {
            super::collide::scene_groups_without_robot()
        };
        for h in self.object(id)?.colliders.clone() {
            if let Some(co) = self.world.colliders.get_mut(h) {
                co.set_collision_groups(groups);
            }
        }
        Ok(())
    }

    /// Registers a 6-axis force/torque sensor at a robot frame (once is enough; again is a
    /// no-op). From the next step on, [`Self::tip_wrench`] reads it. The sensor sees the
    /// frame's body and every body beyond it in the kinematic tree.
    pub fn add_ft_sensor(&mut self, frame: &str) -> Result<(), SimError> {
        if self.sensors.iter().any(|s| s.frame == frame) {
            return Ok(());
        }
        let f = self.frame_info(frame)?;
        let mut bodies = vec![f.body];
        let mut grew = true;
        while grew {
            grew = false;
            for j in &self.robot.joints {
                if bodies.contains(&j.parent) && !bodies.contains(&j.child) {
                    bodies.push(j.child);
                    grew = true;
                }
            }
        }
        let colliders = bodies
            .iter()
            .flat_map(|b| self.robot.colliders.get(b).cloned().unwrap_or_default())
            .collect();
        self.sensors.push(FtSensor {
            frame: frame.to_string(),
            body: f.body,
            offset: f.offset,
            bodies,
            colliders,
            raw: Wrench::default(),
            filtered: Wrench::default(),
        });
        Ok(())
    }

    /// What a 6-axis force/torque sensor at `frame` reads (registered with
    /// [`Self::add_ft_sensor`]): the wrench that contacts, held objects (gripper joints), bolted
    /// bars and scripted pushes exert on the frame's body and every body beyond it, low-pass
    /// filtered (first order, [`super::SimConfig::ft_cutoff_hz`]). The force the environment
    /// exerts ON the robot, world frame, torque about the frame's origin.
    pub fn tip_wrench(&self, frame: &str) -> Result<Wrench, SimError> {
        self.check_frame(frame)?;
        self.sensors
            .iter()
            .find(|s| s.frame == frame)
            .map(|s| s.filtered)
            .ok_or_else(|| SimError::NoSensor(frame.to_string()))
    }

    /// The unfiltered reading of the sensor at `frame` during the last substep.
    pub fn tip_wrench_raw(&self, frame: &str) -> Result<Wrench, SimError> {
        self.check_frame(frame)?;
        self.sensors
            .iter()
            .find(|s| s.frame == frame)
            .map(|s| s.raw)
            .ok_or_else(|| SimError::NoSensor(frame.to_string()))
    }

    /// Reads every sensor after a substep and advances its filter.
    pub(crate) fn update_sensors(&mut self) {
        if self.sensors.is_empty() {
            return;
        }
        let alpha =
            1.0 - (-std::f64::consts::TAU * self.config.ft_cutoff_hz * self.substep_dt).exp();
        for i in 0..self.sensors.len() {
            let raw = self.sensor_wrench(&self.sensors[i]);
            let s = &mut self.sensors[i];
            s.raw = raw;
            s.filtered.force += (raw.force - s.filtered.force) * alpha;
            s.filtered.torque += (raw.torque - s.filtered.torque) * alpha;
            // A decay towards zero would stop at the smallest subnormal (5e-324), which then
            // reads as a force in the reports and costs subnormal arithmetic: flush it.
            for v in s
                .filtered
                .force
                .iter_mut()
                .chain(s.filtered.torque.iter_mut())
            {
                if v.is_subnormal() {
                    *v = 0.0;
                }
            }
        }
    }

    fn sensor_wrench(&self, s: &FtSensor) -> Wrench {
        let origin = self
            .world
            .bodies
            .get(s.body)
            .map(|rb| (pose_to_na(rb.position()) * s.offset).translation.vector)
            .unwrap_or_default();
        let scale = 1.0 / self.substep_dt;
        let mut w = Wrench::default();
        for c in &s.colliders {
            for pair in self.world.narrow_phase.contact_pairs_with(*c) {
                let (other, sign) = if pair.collider1 == *c {
                    (pair.collider2, 1.0)
                } else {
                    (pair.collider1, -1.0)
                };
                if s.colliders.contains(&other) {
                    continue;
                }
                pair_forces(self, pair, scale, |f, p| {
                    w.add_force_at(f * sign, p, origin)
                });
            }
        }
        for b in &s.bodies {
            for (b1, b2, h, _) in self.world.impulse_joints.attached_joints(*b) {
                let (other, sign) = if b1 == *b { (b2, 1.0) } else { (b1, -1.0) };
                if s.bodies.contains(&other) {
                    continue;
                }
                let jw = self.joint_wrench(h);
                w.force += jw.force * sign;
                w.torque += (jw.torque - origin.cross(&jw.force)) * sign;
            }
        }
        for p in &self.pushes {
            if let Some(at) = p.applied_at
                && s.bodies.contains(&p.body)
            {
                w.add_force_at(p.force, at, origin);
            }
        }
        w
    }

    /// Unbolts a bar: its joints go, and it falls.
    pub fn unbolt(&mut self, id: ObjectId) -> Result<(), SimError> {
        let o = self.object(id)?;
        if o.kind != ObjectKind::Bar {
            return Err(SimError::BadConfig(format!(
                "`{}` is not a bar; only bars are bolted",
                o.name
            )));
        }
        let joints = self
            .objects
            .get_mut(id.0)
            .and_then(|o| o.as_mut())
            .map(|o| std::mem::take(&mut o.joints))
            .unwrap_or_default();
        for j in joints {
            self.world.impulse_joints.remove(j, true);
        }
        Ok(())
    }

    /// Unbolts every bar bolted to the link carrying `frame`.
    pub(crate) fn unbolt_at(&mut self, frame: &str) -> Result<(), SimError> {
        let body = self.frame_info(frame)?.body;
        let bars: Vec<ObjectId> = self
            .objects
            .iter()
            .enumerate()
            .filter_map(|(i, o)| {
                let o = o.as_ref()?;
                let bolted_here = o.kind == ObjectKind::Bar
                    && o.joints.iter().any(|j| {
                        self.world
                            .impulse_joints
                            .get(*j)
                            .is_some_and(|j| j.body1() == body)
                    });
                bolted_here.then_some(ObjectId(i))
            })
            .collect();
        for id in bars {
            self.unbolt(id)?;
        }
        Ok(())
    }

    /// Distance (m) between the origins of two robot frames now.
    pub fn frame_distance(&self, a: &str, b: &str) -> Result<f64, SimError> {
        let pa = self.frame_pose(a)?.translation.vector;
        let pb = self.frame_pose(b)?.translation.vector;
        Ok((pb - pa).norm())
    }
}
