//! A deformable cloth: a grid of particles joined by spring-damper links (structural, shear, bending) that can tear, integrated by the cloth itself and colliding with the scene through parry point queries.
//!
//! The particles are not Rapier bodies: as 192 bodies with ball colliders they cost the solver,
//! the broad and narrow phases and Rapier's change tracking most of the shoeshine step
//! (issue 16). The cloth keeps Rapier's model of them, step for step:
//!
//! - Each physics substep, [`SimWorld::cloth_before_step`] computes the link forces from the
//!   particles' state, puts them on the bodies of the particles the grippers hold (a held
//!   particle is a Rapier body on a grasp joint while it is held, see [`super::gripper`]), and
//!   pushes dynamic scene objects with the free particles' contact forces of the previous
//!   substep. Rapier then steps the robot, the scene and the held particles.
//! - [`SimWorld::cloth_after_step`] reads the held particles back and integrates the free
//!   ones as Rapier integrates a body (forces into velocity, then position), with Rapier's
//!   contact constraint for a ball of the particle radius against each collider the
//!   cloth's collision groups admit: speculative contacts within the prediction distance, the
//!   soft position correction of Rapier's biased pass (its contact softness, 60 Hz against
//!   fixed bodies and 30 Hz against moving ones, so a particle pressed hard into a face sinks
//!   into it as a Rapier body does), warm-started impulses, and Coulomb friction, combined as
//!   Rapier combines it, in the unbiased pass.
//! - A dynamic object is treated as infinitely heavy within the particle's solve (a particle
//!   weighs a fraction of a gram) and feels the contact force one substep later.

use super::convert::{vec_from_na, vec_to_na};
use super::{ObjectId, SimWorld};
use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d::prelude::{CoefficientCombineRule, ColliderHandle, PhysicsWorld, RigidBodyHandle};

/// How a cloth is built. Lengths in metres, masses in kilograms, stiffness in N/m per link and
/// damping in N·s/m per link. The cloth lies in the x–y plane of `pose`, its corner particle
/// (0, 0) at the pose origin, `num_u` particles along x and `num_v` along y.
#[derive(Clone, Debug, PartialEq)]
pub struct ClothSpec {
    pub name: String,
    pub pose: Isometry3<f64>,
    pub num_u: usize,
    pub num_v: usize,
    /// Rest distance between neighbouring particles along x and y.
    pub spacing: [f64; 2],
    pub mass: f64,
    pub particle_radius: f64,
    pub stretch_stiffness: f64,
    pub shear_stiffness: f64,
    pub bend_stiffness: f64,
    pub damping: f64,
    pub friction: f64,
    /// A link breaks once stretched beyond this multiple of its rest length (`None`: never).
    pub tear_stretch: Option<f64>,
}

impl Default for ClothSpec {
    /// A 24 × 8 buffing cloth, 0.46 m × 0.14 m, 0.15 kg.
    fn default() -> Self {
        ClothSpec {
            name: "cloth".into(),
            pose: Isometry3::identity(),
            num_u: 24,
            num_v: 8,
            spacing: [0.02, 0.02],
            mass: 0.15,
            particle_radius: 0.008,
            stretch_stiffness: 120.0,
            shear_stiffness: 20.0,
            bend_stiffness: 2.0,
            damping: 0.03,
            friction: 0.6,
            tear_stretch: Some(3.0),
        }
    }
}

/// The kind of a cloth link.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkKind {
    Structural,
    Shear,
    Bending,
}

#[derive(Clone, Debug)]
pub(crate) struct ClothLink {
    pub a: usize,
    pub b: usize,
    pub rest: f64,
    pub stiffness: f64,
    pub kind: LinkKind,
    pub broken: bool,
}

/// A contact of one particle with a scene collider during the last substep.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ParticleContact {
    pub collider: ColliderHandle,
    /// The collider's body when it is dynamic (it is pushed back on the next substep).
    pub body: Option<RigidBodyHandle>,
    /// World point on the collider's surface.
    pub point: Vector3<f64>,
    /// Force (N, world) of the collider on the particle: normal and friction.
    pub force: Vector3<f64>,
    /// Magnitude of its normal part (N).
    pub normal: f64,
}

/// A scene collider the cloth can touch, gathered once per substep.
pub(crate) struct Obstacle {
    collider: ColliderHandle,
    body: Option<RigidBodyHandle>,
    mins: Vector3<f64>,
    maxs: Vector3<f64>,
    friction: f64,
    rule: CoefficientCombineRule,
    /// Not moved by the solver (fixed or kinematic): Rapier's stiffer static softness.
    fixed: bool,
}

/// The impulses of a particle's contact with one collider, kept for the next substep's warm
/// start (Rapier carries a contact's impulses over from step to step).
#[derive(Clone, Copy, Debug, Default)]
struct WarmImpulse {
    collider: Option<ColliderHandle>,
    normal: f64,
    tangent: Vector3<f64>,
}

/// A particle can touch this many colliders at once (a corner of the shoe on the bench).
const MAX_PARTICLE_CONTACTS: usize = 3;

/// One contact being solved.
#[derive(Clone, Copy, Default)]
struct ActiveContact {
    obstacle: usize,
    /// Outward normal of the collider at the contact.
    n: Vector3<f64>,
    /// Separation of the particle's surface from the collider's (negative: penetration).
    gap: f64,
    surface: Vector3<f64>,
    /// Velocity of the collider's surface point.
    vo: Vector3<f64>,
    normal: f64,
    tangent: Vector3<f64>,
    mu: f64,
    cfm_factor: f64,
    erp_inv_dt: f64,
}

/// The contact constants of one substep, from Rapier's integration parameters.
struct ContactParams {
    dt: f64,
    prediction: f64,
    max_corrective_velocity: f64,
    /// (cfm factor, erp / dt) against fixed and against moving bodies.
    fixed_softness: (f64, f64),
    moving_softness: (f64, f64),
    num_biased_iterations: usize,
    num_relax_iterations: usize,
}

/// A cloth in the world: particles (row-major, index `i * num_v + j`) and links.
#[derive(Clone, Debug)]
pub(crate) struct Cloth {
    pub spec: ClothSpec,
    pub links: Vec<ClothLink>,
    pub pos: Vec<Vector3<f64>>,
    pub vel: Vec<Vector3<f64>>,
    /// Link forces on each particle at the start of the substep.
    pub force: Vec<Vector3<f64>>,
    /// Whether a gripper holds each particle (refreshed every substep).
    pinned: Vec<bool>,
    pub particle_mass: f64,
    /// The contacts of the last substep.
    pub contacts: Vec<ParticleContact>,
    /// Each particle's contact impulses of the last substep.
    warm: Vec<[WarmImpulse; MAX_PARTICLE_CONTACTS]>,
}

impl Cloth {
    /// The link list of a `nu × nv` grid with the given spacing and stiffnesses.
    pub fn grid_links(spec: &ClothSpec) -> Vec<ClothLink> {
        let (nu, nv) = (spec.num_u, spec.num_v);
        let idx = |i: usize, j: usize| i * nv + j;
        let [du, dv] = spec.spacing;
        let diag = (du * du + dv * dv).sqrt();
        let mut links = Vec::new();
        let mut push = |a: usize, b: usize, rest: f64, stiffness: f64, kind: LinkKind| {
            links.push(ClothLink {
                a,
                b,
                rest,
                stiffness,
                kind,
                broken: false,
            })
        };
        for i in 0..nu {
            for j in 0..nv {
                if i + 1 < nu {
                    push(
                        idx(i, j),
                        idx(i + 1, j),
                        du,
                        spec.stretch_stiffness,
                        LinkKind::Structural,
                    );
                }
                if j + 1 < nv {
                    push(
                        idx(i, j),
                        idx(i, j + 1),
                        dv,
                        spec.stretch_stiffness,
                        LinkKind::Structural,
                    );
                }
                if i + 1 < nu && j + 1 < nv {
                    push(
                        idx(i, j),
                        idx(i + 1, j + 1),
                        diag,
                        spec.shear_stiffness,
                        LinkKind::Shear,
                    );
                    push(
                        idx(i + 1, j),
                        idx(i, j + 1),
                        diag,
                        spec.shear_stiffness,
                        LinkKind::Shear,
                    );
                }
                if i + 2 < nu {
                    push(
                        idx(i, j),
                        idx(i + 2, j),
                        2.0 * du,
                        spec.bend_stiffness,
                        LinkKind::Bending,
                    );
                }
                if j + 2 < nv {
                    push(
                        idx(i, j),
                        idx(i, j + 2),
                        2.0 * dv,
                        spec.bend_stiffness,
                        LinkKind::Bending,
                    );
                }
            }
        }
        links
    }

    /// A cloth at rest with its particles at `pos` (row-major).
    pub fn new(spec: ClothSpec, pos: Vec<Vector3<f64>>) -> Cloth {
        let links = Self::grid_links(&spec);
        let n = pos.len();
        Cloth {
            particle_mass: spec.mass / n.max(1) as f64,
            spec,
            links,
            pos,
            vel: vec![Vector3::zeros(); n],
            force: vec![Vector3::zeros(); n],
            pinned: vec![false; n],
            contacts: Vec::with_capacity(n * MAX_PARTICLE_CONTACTS),
            warm: vec![[WarmImpulse::default(); MAX_PARTICLE_CONTACTS]; n],
        }
    }

    /// The rest position of particle (i, j) in the cloth frame.
    pub fn rest_point(spec: &ClothSpec, i: usize, j: usize) -> Point3<f64> {
        Point3::new(i as f64 * spec.spacing[0], j as f64 * spec.spacing[1], 0.0)
    }

    /// Computes the link forces on every particle from their positions and velocities. Links
    /// stretched past the tear limit break. Returns the number of links that broke.
    pub fn calc_link_forces(&mut self) -> usize {
        for f in self.force.iter_mut() {
            *f = Vector3::zeros();
        }
        let damping = self.spec.damping;
        let tear = self.spec.tear_stretch;
        let mut num_broken = 0;
        for link in self.links.iter_mut() {
            if link.broken {
                continue;
            }
            let d = self.pos[link.b] - self.pos[link.a];
            let len2 = d.norm_squared();
            if len2 <= 1e-24 {
                continue;
            }
            let len = len2.sqrt();
            if let Some(limit) = tear
                && len > limit * link.rest
            {
                link.broken = true;
                num_broken += 1;
                continue;
            }
            let u = d / len;
            let rel = (self.vel[link.b] - self.vel[link.a]).dot(&u);
            let f = u * (link.stiffness * (len - link.rest) + damping * rel);
            self.force[link.a] += f;
            self.force[link.b] -= f;
        }
        num_broken
    }

    /// The contacts particle `k` at `x` makes with `obstacles` (at most
    /// [`MAX_PARTICLE_CONTACTS`]), with last substep's impulses on the same colliders.
    fn find_contacts(
        &self,
        k: usize,
        x: &Vector3<f64>,
        obstacles: &[Obstacle],
        world: &PhysicsWorld,
        c: &ContactParams,
        out: &mut [ActiveContact; MAX_PARTICLE_CONTACTS],
    ) -> usize {
        let r = self.spec.particle_radius;
        let reach = r + c.prediction;
        let mut num = 0;
        for (oi, ob) in obstacles.iter().enumerate() {
            if num == MAX_PARTICLE_CONTACTS {
                break;
            }
            if (0..3).any(|i| x[i] + reach < ob.mins[i] || x[i] - reach > ob.maxs[i]) {
                continue;
            }
            let Some(co) = world.colliders.get(ob.collider) else {
                continue;
            };
            let proj = co
                .shape()
                .project_point(co.position(), vec_from_na(x), false);
            let surface = vec_to_na(proj.point);
            let d = x - surface;
            let dist = d.norm();
            if dist < 1e-12 {
                continue;
            }
            let (n, signed) = if proj.is_inside {
                (-d / dist, -dist)
            } else {
                (d / dist, dist)
            };
            let gap = signed - r;
            if gap > c.prediction {
                continue;
            }
            let vo = match ob.body.and_then(|b| world.bodies.get(b)) {
                Some(rb) if !ob.fixed || rb.is_kinematic() => {
                    vec_to_na(rb.velocity_at_point(proj.point))
                }
                _ => Vector3::zeros(),
            };
            let warm = self.warm[k]
                .iter()
                .find(|w| w.collider == Some(ob.collider))
                .copied()
                .unwrap_or_default();
            let (cfm_factor, erp_inv_dt) = if ob.fixed {
                c.fixed_softness
            } else {
                c.moving_softness
            };
            out[num] = ActiveContact {
                obstacle: oi,
                n,
                gap,
                surface,
                vo,
                normal: warm.normal,
                tangent: warm.tangent - n * warm.tangent.dot(&n),
                mu: combine(self.spec.friction, ob.friction, ob.rule),
                cfm_factor,
                erp_inv_dt,
            };
            num += 1;
        }
        num
    }

    /// Integrates the free particles over one substep and solves their contacts with
    /// `obstacles`. A held particle is a Rapier body while it is held (see
    /// [`super::gripper`]): it keeps the state Rapier gave it.
    fn integrate(
        &mut self,
        gravity: &Vector3<f64>,
        obstacles: &[Obstacle],
        world: &PhysicsWorld,
        c: &ContactParams,
    ) {
        self.contacts.clear();
        for k in 0..self.pos.len() {
            if self.pinned[k] {
                self.warm[k] = Default::default();
                continue;
            }
            let v = self.vel[k] + (self.force[k] / self.particle_mass + gravity) * c.dt;
            let (x, v) = self.solve_contacts(k, self.pos[k], v, obstacles, world, c);
            self.pos[k] = x;
            self.vel[k] = v;
        }
    }

    /// Solves particle `k`'s contacts as Rapier solves a body's: the warm start, the biased
    /// pass (normal impulses only, soft position correction), the position update, then the
    /// unbiased pass (rigid normal, Coulomb friction). Records the contacts and keeps their
    /// impulses for the next substep. Returns the new position and velocity.
    fn solve_contacts(
        &mut self,
        k: usize,
        x: Vector3<f64>,
        mut v: Vector3<f64>,
        obstacles: &[Obstacle],
        world: &PhysicsWorld,
        c: &ContactParams,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (m, dt) = (self.particle_mass, c.dt);
        let mut active = [ActiveContact::default(); MAX_PARTICLE_CONTACTS];
        let num = self.find_contacts(k, &x, obstacles, world, c, &mut active);
        let contacts = &mut active[..num];
        for a in contacts.iter() {
            v += (a.n * a.normal + a.tangent) / m;
        }
        for _ in 0..c.num_biased_iterations {
            for a in contacts.iter_mut() {
                let bias = (a.gap * a.erp_inv_dt).clamp(-c.max_corrective_velocity, 0.0);
                let rhs = a.gap.max(0.0) / dt + bias;
                let cfm = if a.gap <= 0.0 { a.cfm_factor } else { 1.0 };
                // Rapier's normal row: the separating velocity plus its right-hand side.
                let dvel = (v - a.vo).dot(&a.n) + rhs;
                let normal = cfm * (a.normal - m * dvel).max(0.0);
                v += a.n * ((normal - a.normal) / m);
                a.normal = normal;
            }
        }
        let x_new = x + v * dt;
        for _ in 0..c.num_relax_iterations {
            for a in contacts.iter_mut() {
                let gap = a.gap + (x_new - x - a.vo * dt).dot(&a.n);
                let dvel = (v - a.vo).dot(&a.n) + gap.max(0.0) / dt;
                let normal = (a.normal - m * dvel).max(0.0);
                v += a.n * ((normal - a.normal) / m);
                a.normal = normal;
                let rel = v - a.vo;
                let slip = rel - a.n * rel.dot(&a.n);
                let mut tangent = a.tangent - slip * m;
                let limit = a.mu * a.normal;
                let norm = tangent.norm();
                if norm > limit {
                    tangent *= limit / norm;
                }
                v += (tangent - a.tangent) / m;
                a.tangent = tangent;
            }
        }
        let warm = &mut self.warm[k];
        *warm = Default::default();
        for (w, a) in warm.iter_mut().zip(contacts.iter()) {
            let ob = &obstacles[a.obstacle];
            *w = WarmImpulse {
                collider: Some(ob.collider),
                normal: a.normal,
                tangent: a.tangent,
            };
            if a.normal > 0.0 || a.tangent != Vector3::zeros() {
                self.contacts.push(ParticleContact {
                    collider: ob.collider,
                    body: (!ob.fixed).then_some(ob.body).flatten(),
                    point: a.surface,
                    force: (a.n * a.normal + a.tangent) / dt,
                    normal: a.normal / dt,
                });
            }
        }
        (x_new, v)
    }

    /// (number of links, number broken) of one kind.
    pub fn count_links(&self, kind: LinkKind) -> (usize, usize) {
        let of_kind = self.links.iter().filter(|l| l.kind == kind);
        let broken = of_kind.clone().filter(|l| l.broken).count();
        (of_kind.count(), broken)
    }

    pub fn num_broken(&self) -> usize {
        self.links.iter().filter(|l| l.broken).count()
    }
}

/// Rapier's rule for combining two friction coefficients (the cloth's rule is the default,
/// `Average`; the higher rule wins).
fn combine(cloth: f64, other: f64, rule: CoefficientCombineRule) -> f64 {
    CoefficientCombineRule::combine(
        cloth as f32,
        other as f32,
        CoefficientCombineRule::Average,
        rule,
    ) as f64
}

impl SimWorld {
    /// Before Rapier's substep: the link forces, put on the bodies of the held particles too,
    /// and the free particles' contact forces of the previous substep on dynamic objects.
    pub(crate) fn cloth_before_step(&mut self) {
        for h in self.cloth_loaded.drain(..) {
            if let Some(rb) = self.world.bodies.get_mut(h) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        if self.cloths.is_empty() {
            return;
        }
        for (_, cloth) in &mut self.cloths {
            cloth.calc_link_forces();
            for c in &cloth.contacts {
                if let Some(b) = c.body
                    && let Some(rb) = self.world.bodies.get_mut(b)
                {
                    rb.add_force_at_point(vec_from_na(&-c.force), vec_from_na(&c.point), true);
                    if !self.cloth_loaded.contains(&b) {
                        self.cloth_loaded.push(b);
                    }
                }
            }
        }
        // A held particle's body feels its links; Rapier adds its weight.
        for h in self.grippers.iter().flat_map(|g| &g.held) {
            let Some((_, cloth)) = self.cloths.iter().find(|(id, _)| *id == h.cloth) else {
                continue;
            };
            if let Some(rb) = self.world.bodies.get_mut(h.body) {
                rb.reset_forces(false);
                rb.add_force(vec_from_na(&cloth.force[h.particle]), true);
            }
        }
    }

    /// After Rapier's substep: the held particles take their bodies' state, the free ones are
    /// integrated and collide with the scene.
    pub(crate) fn cloth_after_step(&mut self) {
        if self.cloths.is_empty() {
            return;
        }
        let ip = &self.world.integration_parameters;
        let dt = self.substep_dt;
        let softness = |k: &rapier3d::prelude::SpringCoefficients<f32>| {
            (
                k.cfm_factor(dt as f32) as f64,
                k.erp_inv_dt(dt as f32) as f64,
            )
        };
        let params = ContactParams {
            dt,
            prediction: ip.prediction_distance() as f64,
            max_corrective_velocity: ip.max_corrective_velocity() as f64,
            fixed_softness: softness(&ip.static_contact_softness),
            moving_softness: softness(&ip.contact_softness),
            num_biased_iterations: ip.num_solver_iterations * ip.num_internal_pgs_iterations,
            num_relax_iterations: ip.num_solver_iterations
                * ip.num_internal_stabilization_iterations,
        };
        let mut obstacles = std::mem::take(&mut self.cloth_obstacles);
        obstacles.clear();
        let groups = super::collide::cloth_groups();
        for o in self.objects.iter().flatten() {
            if o.kind == super::scene::ObjectKind::Cloth {
                continue;
            }
            for h in &o.colliders {
                let Some(co) = self.world.colliders.get(*h) else {
                    continue;
                };
                if !co.is_enabled() || !groups.test(co.collision_groups()) {
                    continue;
                }
                let body = co.parent();
                let fixed = body
                    .and_then(|b| self.world.bodies.get(b))
                    .is_none_or(|rb| !rb.is_dynamic());
                let aabb = co.compute_aabb();
                obstacles.push(Obstacle {
                    collider: *h,
                    body,
                    mins: vec_to_na(aabb.mins),
                    maxs: vec_to_na(aabb.maxs),
                    friction: co.friction() as f64,
                    rule: co.friction_combine_rule(),
                    fixed,
                });
            }
        }
        let gravity = vec_to_na(self.world.gravity);
        for (id, cloth) in &mut self.cloths {
            cloth.pinned.iter_mut().for_each(|p| *p = false);
            let held = self.grippers.iter().flat_map(|g| &g.held);
            for h in held.filter(|h| h.cloth == *id) {
                if let Some(rb) = self.world.bodies.get(h.body) {
                    cloth.pinned[h.particle] = true;
                    cloth.pos[h.particle] = vec_to_na(rb.translation());
                    cloth.vel[h.particle] = vec_to_na(rb.linvel());
                }
            }
            cloth.integrate(&gravity, &obstacles, &self.world, &params);
        }
        self.cloth_obstacles = obstacles;
    }

    /// The cloth with this object id.
    pub(crate) fn cloth(&self, id: ObjectId) -> Option<&Cloth> {
        self.cloths
            .iter()
            .find(|(cid, _)| *cid == id)
            .map(|(_, c)| c)
    }
}
