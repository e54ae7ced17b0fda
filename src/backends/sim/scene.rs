//! Scene objects as plain f64 specs (table, shoe, box, cylinder, peg, plate with a hole, bolted bar, cloth), their insertion and removal, and the chain-closure probe.

use super::cloth::{Cloth, ClothSpec};
use super::collide::scene_groups;
use super::convert::{pose_from_na, pose_to_na, vec_from_na, vec_to_na};
use super::{SimError, SimWorld};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rapier3d::prelude::{
    ActiveHooks, ColliderBuilder, ColliderHandle, FixedJointBuilder, ImpulseJointHandle,
    MassProperties, RigidBodyBuilder, RigidBodyHandle,
};

/// Index of a scene object in a [`SimWorld`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObjectId(pub usize);

/// A collision shape, in the object's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShapeSpec {
    Box {
        half_extents: [f64; 3],
    },
    /// A capsule along the local x axis.
    Capsule {
        half_length: f64,
        radius: f64,
    },
    Sphere {
        radius: f64,
    },
    /// A cylinder along the local z axis whose bottom edge is bevelled by `chamfer` (0: a sharp
    /// edge), as a machined peg's is: its end face then has radius `radius − chamfer`.
    ChamferedCylinder {
        half_height: f64,
        radius: f64,
        chamfer: f64,
    },
    /// A cylinder along the local z axis.
    Cylinder {
        half_height: f64,
        radius: f64,
    },
}

/// A rigid scene object: a table (fixed box), a shoe-sized shape, a box, a cylinder or a peg.
/// Its restitution is 0 unless [`SimWorld::set_material`] sets it.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidSpec {
    pub name: String,
    pub shape: ShapeSpec,
    pub pose: Isometry3<f64>,
    /// `None`: fixed in the world.
    pub mass: Option<f64>,
    pub friction: f64,
}

impl RigidSpec {
    /// A fixed table whose top surface is centred at `top_centre`.
    pub fn table(top_centre: [f64; 3], half_extents: [f64; 3]) -> RigidSpec {
        RigidSpec {
            name: "table".into(),
            shape: ShapeSpec::Box { half_extents },
            pose: Isometry3::translation(
                top_centre[0],
                top_centre[1],
                top_centre[2] - half_extents[2],
            ),
            mass: None,
            friction: 0.8,
        }
    }

    /// A box of full size `size` centred at `centre`: dynamic with a mass, fixed without.
    pub fn cuboid(name: &str, centre: [f64; 3], size: [f64; 3], mass: Option<f64>) -> RigidSpec {
        RigidSpec {
            name: name.into(),
            shape: ShapeSpec::Box {
                half_extents: [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0],
            },
            pose: Isometry3::translation(centre[0], centre[1], centre[2]),
            mass,
            friction: 0.8,
        }
    }

    /// A loose upright peg (axis along z) centred at `centre`, its bottom edge chamfered by
    /// `chamfer` (0: a plain cylinder).
    pub fn peg(
        name: &str,
        centre: [f64; 3],
        radius: f64,
        length: f64,
        chamfer: f64,
        mass: f64,
    ) -> RigidSpec {
        let shape = if chamfer > 0.0 {
            ShapeSpec::ChamferedCylinder {
                half_height: length / 2.0,
                radius,
                chamfer,
            }
        } else {
            ShapeSpec::Cylinder {
                half_height: length / 2.0,
                radius,
            }
        };
        RigidSpec {
            shape,
            ..Self::cylinder(name, centre, radius, length, Some(mass))
        }
    }

    /// An upright cylinder (axis along z) centred at `centre`: dynamic with a mass (a loose
    /// peg that a gripper can hold), fixed without.
    pub fn cylinder(
        name: &str,
        centre: [f64; 3],
        radius: f64,
        height: f64,
        mass: Option<f64>,
    ) -> RigidSpec {
        RigidSpec {
            name: name.into(),
            shape: ShapeSpec::Cylinder {
                half_height: height / 2.0,
                radius,
            },
            pose: Isometry3::translation(centre[0], centre[1], centre[2]),
            mass,
            friction: 0.8,
        }
    }

    /// A shoe-sized block (0.28 × 0.10 × 0.10 m, 0.6 kg) standing on a surface at `floor_z`,
    /// its long side along x, centred at (x, y).
    pub fn shoe(x: f64, y: f64, floor_z: f64) -> RigidSpec {
        RigidSpec {
            name: "shoe".into(),
            shape: ShapeSpec::Box {
                half_extents: [0.14, 0.05, 0.05],
            },
            pose: Isometry3::translation(x, y, floor_z + 0.05),
            mass: Some(0.6),
            friction: 0.8,
        }
    }
}

/// A rigid bar bolted between two robot frames (it closes a kinematic chain).
#[derive(Clone, Debug, PartialEq)]
pub struct BarSpec {
    pub name: String,
    pub frame_a: String,
    pub frame_b: String,
    pub mass: f64,
    pub radius: f64,
}

/// A fixed plate with a round through-hole (for peg-in-hole), axis-aligned, top face up.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateSpec {
    pub name: String,
    /// Centre of the plate (m, world).
    pub centre: [f64; 3],
    /// Full size (x, y, thickness) in m.
    pub size: [f64; 3],
    /// Centre of the hole (x, y) relative to the plate centre (m).
    pub hole: [f64; 2],
    /// Radius of the hole (m). The hole is a 32-sided polygon circumscribing this circle, so a
    /// peg of this radius fits.
    pub hole_radius: f64,
    pub friction: f64,
}

/// Sides of the polygon that makes a plate's hole.
const HOLE_SIDES: usize = 32;

impl Default for BarSpec {
    /// The 0.265 kg bar between Baxter's hands.
    fn default() -> Self {
        BarSpec {
            name: "bar".into(),
            frame_a: "left_hand".into(),
            frame_b: "right_hand".into(),
            mass: 0.265,
            radius: 0.015,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ObjectKind {
    Rigid,
    Bar,
    Cloth,
}

pub(crate) struct SceneObject {
    pub name: String,
    pub kind: ObjectKind,
    pub bodies: Vec<RigidBodyHandle>,
    pub colliders: Vec<ColliderHandle>,
    pub joints: Vec<ImpulseJointHandle>,
    /// A bar's length: the distance between its two frames when it was bolted.
    pub length: Option<f64>,
}

fn shape_collider(shape: &ShapeSpec) -> Result<ColliderBuilder, SimError> {
    let ok = |v: f64| v.is_finite() && v > 0.0;
    match *shape {
        ShapeSpec::Box { half_extents: h } if h.iter().all(|v| ok(*v)) => Ok(
            ColliderBuilder::cuboid(h[0] as f32, h[1] as f32, h[2] as f32),
        ),
        ShapeSpec::Capsule {
            half_length,
            radius,
        } if ok(half_length) && ok(radius) => Ok(ColliderBuilder::capsule_x(
            half_length as f32,
            radius as f32,
        )),
        ShapeSpec::Sphere { radius } if ok(radius) => Ok(ColliderBuilder::ball(radius as f32)),
        // Rapier's cylinders run along y: turn it onto z.
        ShapeSpec::Cylinder {
            half_height,
            radius,
        } if ok(half_height) && ok(radius) => Ok(ColliderBuilder::cylinder(
            half_height as f32,
            radius as f32,
        )
        .position(rapier3d::math::Pose::rotation(
            rapier3d::math::Vector::X * std::f32::consts::FRAC_PI_2,
        ))),
        ShapeSpec::ChamferedCylinder {
            half_height,
            radius,
            chamfer,
        } if ok(half_height) && ok(radius) && ok(chamfer) && chamfer < radius.min(half_height) => {
            chamfered_cylinder(half_height, radius, chamfer)
        }
        _ => Err(SimError::BadConfig(format!(
            "shape sizes must be finite and positive: {shape:?}"
        ))),
    }
}

/// Sides of the polygon that makes a chamfered cylinder.
const CHAMFER_SIDES: usize = 32;

/// The convex hull of a cylinder along z (a 32-sided prism circumscribing it) with its bottom
/// edge bevelled by `chamfer` at 45°.
fn chamfered_cylinder(h: f64, r: f64, c: f64) -> Result<ColliderBuilder, SimError> {
    use rapier3d::math::Vector;
    // The polygon circumscribes the circle, as the plate's hole polygon does.
    let circumscribe = 1.0 / (std::f64::consts::PI / CHAMFER_SIDES as f64).cos();
    let mut points = Vec::with_capacity(3 * CHAMFER_SIDES);
    for k in 0..CHAMFER_SIDES {
        let th = k as f64 * std::f64::consts::TAU / CHAMFER_SIDES as f64;
        let (cs, sn) = (th.cos() * circumscribe, th.sin() * circumscribe);
        for (radius, z) in [(r, h), (r, -h + c), (r - c, -h)] {
            points.push(Vector::new(
                (radius * cs) as f32,
                (radius * sn) as f32,
                z as f32,
            ));
        }
    }
    ColliderBuilder::convex_hull(&points).ok_or_else(|| {
        SimError::BadConfig(format!(
            "a chamfered cylinder (radius {r} m, half height {h} m, chamfer {c} m) has no hull"
        ))
    })
}

fn pose_is_finite(p: &Isometry3<f64>) -> bool {
    p.translation.vector.iter().all(|v| v.is_finite())
        && p.rotation.coords.iter().all(|v| v.is_finite())
}

impl SimWorld {
    fn check_new_name(&self, name: &str) -> Result<(), SimError> {
        if self.objects.iter().flatten().any(|o| o.name == name) {
            return Err(SimError::BadConfig(format!(
                "a scene object named `{name}` already exists"
            )));
        }
        Ok(())
    }

    fn push_object(&mut self, object: SceneObject) -> ObjectId {
        self.objects.push(Some(object));
        ObjectId(self.objects.len() - 1)
    }

    fn next_id(&self) -> ObjectId {
        ObjectId(self.objects.len())
    }

    /// Adds a rigid object (table, shoe...).
    pub fn add_rigid(&mut self, spec: &RigidSpec) -> Result<ObjectId, SimError> {
        self.check_new_name(&spec.name)?;
        if !(pose_is_finite(&spec.pose) && spec.friction.is_finite() && spec.friction >= 0.0) {
            return Err(SimError::BadConfig(format!(
                "object `{}` has a non-finite pose or a bad friction",
                spec.name
            )));
        }
        let builder = match spec.mass {
            None => RigidBodyBuilder::fixed(),
            Some(m) if m.is_finite() && m > 0.0 => RigidBodyBuilder::dynamic().can_sleep(false),
            Some(m) => {
                return Err(SimError::BadConfig(format!(
                    "object `{}` has mass {m}; it must be positive",
                    spec.name
                )));
            }
        };
        let id = self.next_id();
        let body = self
            .world
            .bodies
            .insert(builder.pose(pose_from_na(&spec.pose)));
        let mut collider = shape_collider(&spec.shape)?
            .friction(spec.friction as f32)
            .collision_groups(scene_groups())
            .user_data(id.0 as u128 + 1);
        if let Some(m) = spec.mass {
            collider = collider.mass(m as f32);
        }
        let c = self
            .world
            .colliders
            .insert_with_parent(collider, body, &mut self.world.bodies);
        Ok(self.push_object(SceneObject {
            name: spec.name.clone(),
            kind: ObjectKind::Rigid,
            bodies: vec![body],
            colliders: vec![c],
            joints: vec![],
            length: None,
        }))
    }

    /// Adds a fixed plate with a round hole: the plate minus a square around the hole is four
    /// boxes, the square minus the hole is a fan of convex wedges (one compound collider).
    pub fn add_plate(&mut self, spec: &PlateSpec) -> Result<ObjectId, SimError> {
        self.check_new_name(&spec.name)?;
        let [sx, sy, t] = spec.size;
        let [hx, hy] = spec.hole;
        let r = spec.hole_radius;
        // Half side of the square around the hole (the polygon's circumradius).
        let s = r / (std::f64::consts::PI / HOLE_SIDES as f64).cos();
        let finite = spec.centre.iter().chain(&spec.size).chain(&spec.hole);
        if !(finite.clone().all(|v| v.is_finite())
            && sx > 0.0
            && sy > 0.0
            && t > 0.0
            && r > 0.0
            && hx.abs() + s < sx / 2.0
            && hy.abs() + s < sy / 2.0
            && spec.friction.is_finite()
            && spec.friction >= 0.0)
        {
            return Err(SimError::BadConfig(format!(
                "plate `{}`: sizes and hole radius must be positive and the hole must lie \
                 inside the plate",
                spec.name
            )));
        }
        let shapes = plate_pieces(spec, s);
        let id = self.next_id();
        let [cx, cy, cz] = spec.centre;
        let body = self.world.bodies.insert(
            RigidBodyBuilder::fixed().pose(pose_from_na(&Isometry3::translation(cx, cy, cz))),
        );
        // Rapier recycles a touching pair's contacts (normals and anchors frozen) until the
        // pair has moved 5 cm relative to each other, unless the pair has active hooks. A peg
        // entering the hole kept the tilted normals the rim's edge gave it and jammed 11 mm in,
        // 3 mm from every wall. The hook flag keeps the plate's contacts fresh every step; the
        // hooks themselves are Rapier's no-op `()`.
        let collider = ColliderBuilder::compound(shapes)
            .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS)
            .friction(spec.friction as f32)
            .collision_groups(scene_groups())
            .user_data(id.0 as u128 + 1);
        let c = self
            .world
            .colliders
            .insert_with_parent(collider, body, &mut self.world.bodies);
        Ok(self.push_object(SceneObject {
            name: spec.name.clone(),
            kind: ObjectKind::Rigid,
            bodies: vec![body],
            colliders: vec![c],
            joints: vec![],
            length: None,
        }))
    }

    /// Bolts a bar between two robot frames at their current poses (fixed joints at both ends).
    pub fn add_bar(&mut self, spec: &BarSpec) -> Result<ObjectId, SimError> {
        self.check_new_name(&spec.name)?;
        if !(spec.mass.is_finite()
            && spec.mass > 0.0
            && spec.radius.is_finite()
            && spec.radius > 0.0)
        {
            return Err(SimError::BadConfig(
                "bar mass and radius must be positive".into(),
            ));
        }
        let fa = self.frame_info(&spec.frame_a)?;
        let fb = self.frame_info(&spec.frame_b)?;
        let pa = self.frame_pose(&spec.frame_a)?;
        let pb = self.frame_pose(&spec.frame_b)?;
        let d = pb.translation.vector - pa.translation.vector;
        let length = d.norm();
        if length < 1e-6 {
            return Err(SimError::BadConfig("the bar's two frames coincide".into()));
        }
        // Bar frame: x along the bar, centred between the frames.
        let rot = UnitQuaternion::rotation_between(&Vector3::x(), &d).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
        });
        let centre = (pa.translation.vector + pb.translation.vector) * 0.5;
        let bar_pose = Isometry3::from_parts(Translation3::from(centre), rot);
        let (m, r, l) = (spec.mass, spec.radius, length);
        let ix = 0.5 * m * r * r;
        let iyz = m * (3.0 * r * r + l * l) / 12.0;
        let body = self.world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .can_sleep(false)
                .pose(pose_from_na(&bar_pose))
                .additional_mass_properties(MassProperties::new(
                    rapier3d::math::Vector::ZERO,
                    m as f32,
                    rapier3d::math::Vector::new(ix as f32, iyz as f32, iyz as f32),
                )),
        );
        let mut joints = Vec::new();
        for (f, p) in [(fa, pa), (fb, pb)] {
            let link_pose = self
                .world
                .bodies
                .get(f.body)
                .map(|rb| pose_to_na(rb.position()))
                .ok_or_else(|| SimError::UnknownFrame(spec.frame_a.clone()))?;
            let frame1 = link_pose.inverse() * p;
            let frame2 = bar_pose.inverse() * p;
            let joint = FixedJointBuilder::new()
                .local_frame1(pose_from_na(&frame1))
                .local_frame2(pose_from_na(&frame2))
                .contacts_enabled(false);
            joints.push(self.world.impulse_joints.insert(f.body, body, joint, true));
        }
        Ok(self.push_object(SceneObject {
            name: spec.name.clone(),
            kind: ObjectKind::Bar,
            bodies: vec![body],
            colliders: vec![],
            joints,
            length: Some(length),
        }))
    }

    /// A bar's length: the distance between its two frames when it was bolted (compare with
    /// the bar's real length to see whether the hands were where the bar fits).
    pub fn bar_length(&self, id: ObjectId) -> Result<f64, SimError> {
        let o = self.object(id)?;
        o.length
            .ok_or_else(|| SimError::UnknownObject(format!("`{}` (not a bar)", o.name)))
    }

    /// The worst chain-closure error of a bolted object's joints: (position error in m,
    /// orientation error in rad).
    pub fn closure_error(&self, id: ObjectId) -> Result<(f64, f64), SimError> {
        let o = self.object(id)?;
        let mut worst = (0.0f64, 0.0f64);
        for j in &o.joints {
            let Some(joint) = self.world.impulse_joints.get(*j) else {
                continue;
            };
            let (Some(b1), Some(b2)) = (
                self.world.bodies.get(joint.body1()),
                self.world.bodies.get(joint.body2()),
            ) else {
                continue;
            };
            let w1 = pose_to_na(b1.position()) * pose_to_na(&joint.data.local_frame1);
            let w2 = pose_to_na(b2.position()) * pose_to_na(&joint.data.local_frame2);
            let lin = (w1.translation.vector - w2.translation.vector).norm();
            let ang = w1.rotation.angle_to(&w2.rotation);
            worst = (worst.0.max(lin), worst.1.max(ang));
        }
        Ok(worst)
    }

    /// Adds a cloth (particles jittered by the config seed, up to 0.1 mm out of plane).
    pub fn add_cloth(&mut self, spec: &ClothSpec) -> Result<ObjectId, SimError> {
        self.check_new_name(&spec.name)?;
        let finite_pos = |v: f64| v.is_finite() && v > 0.0;
        let finite_nonneg = |v: f64| v.is_finite() && v >= 0.0;
        if spec.num_u < 2
            || spec.num_v < 2
            || spec.num_u * spec.num_v > 20_000
            || !spec.spacing.iter().all(|s| finite_pos(*s))
            || !finite_pos(spec.mass)
            || !finite_pos(spec.particle_radius)
            || ![
                spec.stretch_stiffness,
                spec.shear_stiffness,
                spec.bend_stiffness,
                spec.damping,
                spec.friction,
            ]
            .iter()
            .all(|v| finite_nonneg(*v))
            || spec
                .tear_stretch
                .is_some_and(|t| !(t.is_finite() && t > 1.0))
            || !pose_is_finite(&spec.pose)
        {
            return Err(SimError::BadConfig(format!(
                "cloth `{}`: sizes, mass and radius must be positive, gains finite and ≥ 0, \
                 tear stretch > 1, at least 2 × 2 particles",
                spec.name
            )));
        }
        let id = self.next_id();
        let n = spec.num_u * spec.num_v;
        let mut rng = rand::rngs::StdRng::seed_from_u64(self.config.seed ^ (id.0 as u64) << 32);
        let mut points = Vec::with_capacity(n);
        for i in 0..spec.num_u {
            for j in 0..spec.num_v {
                let mut local = Cloth::rest_point(spec, i, j);
                local.z += rng.random_range(-1e-4..1e-4);
                // Rapier's f32 precision, as when the particles were bodies.
                let p = vec_to_na(vec_from_na(&(spec.pose * local).coords));
                points.push(p);
            }
        }
        self.cloths.push((id, Cloth::new(spec.clone(), points)));
        Ok(self.push_object(SceneObject {
            name: spec.name.clone(),
            kind: ObjectKind::Cloth,
            bodies: vec![],
            colliders: vec![],
            joints: vec![],
            length: None,
        }))
    }

    pub(crate) fn object(&self, id: ObjectId) -> Result<&SceneObject, SimError> {
        self.objects
            .get(id.0)
            .and_then(|o| o.as_ref())
            .ok_or_else(|| SimError::UnknownObject(format!("#{}", id.0)))
    }

    /// The id of a scene object by name.
    pub fn object_id(&self, name: &str) -> Result<ObjectId, SimError> {
        self.objects
            .iter()
            .position(|o| o.as_ref().is_some_and(|o| o.name == name))
            .map(ObjectId)
            .ok_or_else(|| SimError::UnknownObject(name.to_string()))
    }

    /// Names of the scene objects present now.
    pub fn object_names(&self) -> Vec<String> {
        self.objects
            .iter()
            .flatten()
            .map(|o| o.name.clone())
            .collect()
    }

    /// World pose of a rigid object or bar (the first body of the object; for a cloth, its
    /// first particle).
    pub fn object_pose(&self, id: ObjectId) -> Result<Isometry3<f64>, SimError> {
        let o = self.object(id)?;
        if let Some(p) = self.cloth(id).and_then(|c| c.pos.first()) {
            return Ok(Isometry3::translation(p.x, p.y, p.z));
        }
        o.bodies
            .first()
            .and_then(|b| self.world.bodies.get(*b))
            .map(|rb| pose_to_na(rb.position()))
            .ok_or_else(|| SimError::UnknownObject(o.name.clone()))
    }

    /// Positions of a cloth's particles, row-major (`i * num_v + j`).
    pub fn cloth_points(&self, id: ObjectId, out: &mut Vec<Point3<f64>>) -> Result<(), SimError> {
        let (_, cloth) = self
            .cloths
            .iter()
            .find(|(cid, _)| *cid == id)
            .ok_or_else(|| SimError::UnknownObject(format!("#{} (not a cloth)", id.0)))?;
        out.clear();
        out.extend(cloth.pos.iter().map(|p| Point3::from(*p)));
        Ok(())
    }

    /// (number of links, number broken) of one kind in a cloth.
    pub fn cloth_links(
        &self,
        id: ObjectId,
        kind: super::LinkKind,
    ) -> Result<(usize, usize), SimError> {
        self.cloths
            .iter()
            .find(|(cid, _)| *cid == id)
            .map(|(_, c)| c.count_links(kind))
            .ok_or_else(|| SimError::UnknownObject(format!("#{} (not a cloth)", id.0)))
    }

    /// Number of broken cloth links.
    pub fn cloth_num_broken_links(&self, id: ObjectId) -> Result<usize, SimError> {
        self.cloths
            .iter()
            .find(|(cid, _)| *cid == id)
            .map(|(_, c)| c.num_broken())
            .ok_or_else(|| SimError::UnknownObject(format!("#{} (not a cloth)", id.0)))
    }

    /// Removes a scene object (its bodies, colliders and joints; grippers let go of it).
    pub fn remove_object(&mut self, id: ObjectId) -> Result<(), SimError> {
        self.object(id)?;
        let Some(object) = self.objects.get_mut(id.0).and_then(|o| o.take()) else {
            return Err(SimError::UnknownObject(format!("#{}", id.0)));
        };
        let mut dropped = Vec::new();
        for g in &mut self.grippers {
            let (gone, kept): (Vec<_>, Vec<_>) = g.held.drain(..).partition(|h| h.cloth == id);
            g.held = kept;
            dropped.extend(gone);
            let mut kept = Vec::with_capacity(g.held_rigid.len());
            for (oid, j) in g.held_rigid.drain(..) {
                if oid == id {
                    self.world.impulse_joints.remove(j, true);
                } else {
                    kept.push((oid, j));
                }
            }
            g.held_rigid = kept;
        }
        self.let_go(dropped);
        self.cloths.retain(|(cid, _)| *cid != id);
        for j in object.joints {
            self.world.impulse_joints.remove(j, true);
        }
        for b in object.bodies {
            self.world.remove_body_with_colliders(b, true);
        }
        let _ = object.kind;
        Ok(())
    }
}

/// The convex pieces of a plate (in the plate's frame): four boxes around the square of half
/// side `s` about the hole, and per quadrant a fan of triangular prisms from the square's corner
/// to the hole polygon's vertices (circumradius `s`).
fn plate_pieces(
    spec: &PlateSpec,
    s: f64,
) -> Vec<(rapier3d::math::Pose, rapier3d::prelude::SharedShape)> {
    use rapier3d::math::{Pose, Vector};
    use rapier3d::prelude::SharedShape;
    let [sx, sy, t] = spec.size;
    let [hx, hy] = spec.hole;
    let (x0, x1, y0, y1) = (-sx / 2.0, sx / 2.0, -sy / 2.0, sy / 2.0);
    let mut out = Vec::new();
    let mut slab = |xa: f64, xb: f64, ya: f64, yb: f64| {
        if xb - xa > 1e-9 && yb - ya > 1e-9 {
            out.push((
                Pose::translation(((xa + xb) / 2.0) as f32, ((ya + yb) / 2.0) as f32, 0.0),
                SharedShape::cuboid(
                    ((xb - xa) / 2.0) as f32,
                    ((yb - ya) / 2.0) as f32,
                    (t / 2.0) as f32,
                ),
            ));
        }
    };
    slab(x0, hx - s, y0, y1);
    slab(hx + s, x1, y0, y1);
    slab(hx - s, hx + s, y0, hy - s);
    slab(hx - s, hx + s, hy + s, y1);
    let per_quadrant = HOLE_SIDES / 4;
    for q in 0..4 {
        let corner_angle = std::f64::consts::FRAC_PI_4 + q as f64 * std::f64::consts::FRAC_PI_2;
        let corner = [
            hx + s * std::f64::consts::SQRT_2 * corner_angle.cos(),
            hy + s * std::f64::consts::SQRT_2 * corner_angle.sin(),
        ];
        for k in 0..per_quadrant {
            let a = |i: usize| {
                let th = (q * per_quadrant + i) as f64 * std::f64::consts::TAU / HOLE_SIDES as f64;
                [hx + s * th.cos(), hy + s * th.sin()]
            };
            let tri = [corner, a(k), a(k + 1)];
            let points: Vec<Vector> = tri
                .iter()
                .flat_map(|p| {
                    [-t / 2.0, t / 2.0].map(|z| Vector::new(p[0] as f32, p[1] as f32, z as f32))
                })
                .collect();
            if let Some(shape) = SharedShape::convex_hull(&points) {
                out.push((Pose::IDENTITY, shape));
            }
        }
    }
    out
}

/// Ids of the objects of [`shoeshine_scene`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShoeshineIds {
    pub table: ObjectId,
    pub shoe: ObjectId,
    pub cloth: ObjectId,
}

/// Where the shoeshine scene's objects go (Baxter base frame: x forward, z up).
#[derive(Clone, Debug, PartialEq)]
pub struct ShoeshineLayout {
    pub table_top_z: f64,
    /// Table top centre (x, y) and half extents.
    pub table_centre: [f64; 2],
    pub table_half_extents: [f64; 3],
    /// Shoe centre (x, y) on the table.
    pub shoe_xy: [f64; 2],
    /// Fixed shoe (`true`) or a loose one resting on the table.
    pub shoe_fixed: bool,
    /// The cloth, with its pose.
    pub cloth: ClothSpec,
}

impl Default for ShoeshineLayout {
    /// The shoe 5 cm below Baxter's nominal endpoints (x = 0.80 m, z = 0.211 m, thesis
    /// Table 4.1), the 24 × 8 cloth lying flat on the table between the robot and the shoe,
    /// its long side along y.
    fn default() -> Self {
        let table_top_z = 0.211 - 0.05 - 0.10;
        let mut cloth = ClothSpec::default();
        let length = (cloth.num_u - 1) as f64 * cloth.spacing[0];
        cloth.pose = Self::cloth_across_y(
            0.62,
            -length / 2.0,
            table_top_z + cloth.particle_radius + 1e-3,
        );
        ShoeshineLayout {
            table_top_z,
            table_centre: [0.75, 0.0],
            table_half_extents: [0.35, 0.6, 0.02],
            shoe_xy: [0.80, 0.0],
            shoe_fixed: true,
            cloth,
        }
    }
}

impl ShoeshineLayout {
    /// A cloth pose with the cloth's x (long side) along world y and its y along world -x,
    /// first particle at (x, y, z).
    pub fn cloth_across_y(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        )
    }

    /// The default layout with the cloth spanning both nominal endpoints (y = ±0.135 m) at
    /// their height, ready to be gripped over the shoe.
    pub fn cloth_at_hands() -> Self {
        let mut layout = Self::default();
        let c = &layout.cloth;
        let length = (c.num_u - 1) as f64 * c.spacing[0];
        let width = (c.num_v - 1) as f64 * c.spacing[1];
        layout.cloth.pose = Self::cloth_across_y(0.80 + width / 2.0, -length / 2.0, 0.211);
        layout
    }
}

/// Builds the shoeshine scene: a fixed table, a shoe on it and a cloth.
pub fn shoeshine_scene(
    sim: &mut SimWorld,
    layout: &ShoeshineLayout,
) -> Result<ShoeshineIds, SimError> {
    let [tx, ty] = layout.table_centre;
    let table = sim.add_rigid(&RigidSpec::table(
        [tx, ty, layout.table_top_z],
        layout.table_half_extents,
    ))?;
    let mut shoe = RigidSpec::shoe(layout.shoe_xy[0], layout.shoe_xy[1], layout.table_top_z);
    if layout.shoe_fixed {
        shoe.mass = None;
    }
    let shoe = sim.add_rigid(&shoe)?;
    let cloth = sim.add_cloth(&layout.cloth)?;
    Ok(ShoeshineIds { table, shoe, cloth })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_12_a_chamfered_peg_is_bevelled_at_its_bottom_edge_only() {
        let (h, r, c) = (0.04, 0.01, 0.004);
        let collider = chamfered_cylinder(h, r, c).unwrap().build();
        let hull = collider
            .shape()
            .as_convex_polyhedron()
            .expect("a convex hull");
        let points = hull.points();
        // 32 corners on each of the three rings survive as hull vertices.
        assert_eq!(points.len(), 3 * CHAMFER_SIDES);
        let circumscribed = |radius: f64| radius / (std::f64::consts::PI / 32.0).cos();
        for p in points {
            let (rho, z) = (f64::from(p.x).hypot(f64::from(p.y)), f64::from(p.z));
            let want = if (z + h).abs() < 1e-6 {
                circumscribed(r - c) // the end face: radius r − c
            } else {
                circumscribed(r) // the top ring and the top of the bevel
            };
            assert!((rho - want).abs() < 1e-5, "vertex at ρ {rho}, z {z}");
            assert!(
                (z - h).abs() < 1e-6 || (z + h - c).abs() < 1e-6 || (z + h).abs() < 1e-6,
                "vertex at z {z}"
            );
        }
        // A chamfer as wide as the radius leaves no end face: refused.
        assert!(
            shape_collider(&ShapeSpec::ChamferedCylinder {
                half_height: h,
                radius: r,
                chamfer: r,
            })
            .is_err()
        );
    }
}
