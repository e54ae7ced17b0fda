//! A deformable cloth: a grid of particle bodies with ball colliders joined by spring-damper links (structural, shear, bending) that can tear.

use super::convert::{vec_from_na, vec_to_na};
use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d::prelude::{RigidBodyHandle, RigidBodySet};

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

/// A cloth in the world: particle bodies (row-major, index `i * num_v + j`) and links.
#[derive(Clone, Debug)]
pub(crate) struct Cloth {
    pub spec: ClothSpec,
    pub particles: Vec<RigidBodyHandle>,
    pub links: Vec<ClothLink>,
    /// Scratch buffers reused every step (no allocation in the step).
    pos: Vec<Vector3<f64>>,
    vel: Vec<Vector3<f64>>,
    force: Vec<Vector3<f64>>,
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

    pub fn new(spec: ClothSpec, particles: Vec<RigidBodyHandle>) -> Cloth {
        let links = Self::grid_links(&spec);
        let n = particles.len();
        Cloth {
            spec,
            particles,
            links,
            pos: vec![Vector3::zeros(); n],
            vel: vec![Vector3::zeros(); n],
            force: vec![Vector3::zeros(); n],
        }
    }

    /// The rest position of particle (i, j) in the cloth frame.
    pub fn rest_point(spec: &ClothSpec, i: usize, j: usize) -> Point3<f64> {
        Point3::new(i as f64 * spec.spacing[0], j as f64 * spec.spacing[1], 0.0)
    }

    /// Computes the link forces (f64) and sets them as the particle bodies' user forces. Links stretched past the tear limit break. Returns the
    /// number of links that broke this step.
    pub fn apply_link_forces(&mut self, bodies: &mut RigidBodySet) -> usize {
        for (k, h) in self.particles.iter().enumerate() {
            if let Some(rb) = bodies.get(*h) {
                self.pos[k] = vec_to_na(rb.translation());
                self.vel[k] = vec_to_na(rb.linvel());
            }
            self.force[k] = Vector3::zeros();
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
        for (k, h) in self.particles.iter().enumerate() {
            if let Some(rb) = bodies.get_mut(*h) {
                rb.reset_forces(false);
                rb.add_force(vec_from_na(&self.force[k]), false);
            }
        }
        num_broken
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
