//! The robot's collision geometry: colliders from the URDF's `<collision>` boxes, cylinders, spheres and meshes (convex hulls), placed on the merged bodies, and the collision groups shared by the robot, the scene and the cloth.
//!
//! - A link merged into its parent through fixed joints brings its collision shapes along, at
//!   its offset on the merged body.
//! - Mesh URIs (`package://`, `file://`, or paths relative to the URDF's folder) resolve through
//!   [`crate::model::resolve`], the same ROS lookup as for URDFs. A mesh becomes the convex
//!   hull of its vertices (cheap, robust contacts; concave features such as a gripper's gap are
//!   filled in).
//! - A mesh that cannot be read or hulled leaves that shape out and records a warning
//!   (`imp::collision-mesh-unreadable`, naming the URDF and the link); the robot still loads.
//! - Groups: scene objects collide with everything; robot links collide with scene objects
//!   (and with each other when [`super::SimConfig::self_collision`] is on); cloth particles
//!   collide with scene objects only (the cloth queries the colliders its groups admit, see
//!   [`super::cloth`]). Cloth particles do not touch robot links: a gripped particle sits
//!   inside the hand's collision shape at the grasp, and the contact would fight the grasp joint
//!   and push the cloth out of the hand (the thesis's cloth is held, not pinched between geometry).
//! - While nothing can touch the robot (no self-collision and no scene object that admits the
//!   robot's groups, e.g. every object `robot_contact off`), its link colliders are disabled,
//!   so the broad phase does not update their bounding boxes every step
//!   ([`super::SimWorld::sync_robot_colliders`]).

use super::convert::{pose_from_na, vec_to_na};
use crate::diagnostics::Diagnostic;
use crate::model::resolve::PackagePath;
use crate::model::urdf_pose;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d::geometry::MeshConverter;
use rapier3d::math::Vector;
use rapier3d::prelude::{
    ColliderBuilder, ColliderHandle, ColliderSet, Group, InteractionGroups, InteractionTestMode,
    RigidBodyHandle, RigidBodySet, SharedShape,
};
use std::collections::HashMap;
use std::path::Path;

/// Collision group of cloth particles.
pub(crate) const CLOTH_GROUP: Group = Group::GROUP_1;
/// Collision group of rigid scene objects.
pub(crate) const SCENE_GROUP: Group = Group::GROUP_2;
/// Collision group of the robot's moving links.
pub(crate) const ROBOT_GROUP: Group = Group::GROUP_3;
/// Collision group of the robot's fixed root (it never collides with the robot's own links:
/// the chains are mounted on it).
pub(crate) const ROBOT_ROOT_GROUP: Group = Group::GROUP_4;

/// The groups of a rigid scene object.
pub(crate) fn scene_groups() -> InteractionGroups {
    InteractionGroups::new(SCENE_GROUP, Group::ALL, InteractionTestMode::And)
}

/// The groups of a rigid scene object that the robot's links pass through.
pub(crate) fn scene_groups_without_robot() -> InteractionGroups {
    InteractionGroups::new(
        SCENE_GROUP,
        SCENE_GROUP | CLOTH_GROUP,
        InteractionTestMode::And,
    )
}

/// The groups of a cloth particle.
pub(crate) fn cloth_groups() -> InteractionGroups {
    InteractionGroups::new(CLOTH_GROUP, SCENE_GROUP, InteractionTestMode::And)
}

/// The groups of a robot link (`root`: the fixed root link).
pub(crate) fn robot_groups(root: bool, self_collision: bool) -> InteractionGroups {
    if root {
        InteractionGroups::new(ROBOT_ROOT_GROUP, SCENE_GROUP, InteractionTestMode::And)
    } else if self_collision {
        InteractionGroups::new(
            ROBOT_GROUP,
            SCENE_GROUP | ROBOT_GROUP,
            InteractionTestMode::And,
        )
    } else {
        InteractionGroups::new(ROBOT_GROUP, SCENE_GROUP, InteractionTestMode::And)
    }
}

/// How the robot's colliders are made.
pub(crate) struct LinkColliderOptions<'a> {
    pub urdf_path: &'a Path,
    pub friction: f64,
    pub restitution: f64,
    pub self_collision: bool,
}

/// The shapes of one `<collision>` element, each with its pose in the link frame. `Err` is a
/// message for the warning.
fn collision_shapes(
    geometry: &urdf_rs::Geometry,
    origin: &Isometry3<f64>,
    urdf_dir: &Path,
    packages: &PackagePath,
) -> Result<Vec<(Isometry3<f64>, SharedShape)>, String> {
    let ok = |v: f64| v.is_finite() && v > 0.0;
    match geometry {
        urdf_rs::Geometry::Box { size } => {
            let s = size.0;
            if !s.iter().all(|v| ok(*v)) {
                return Ok(vec![]);
            }
            Ok(vec![(
                *origin,
                SharedShape::cuboid(
                    (s[0] / 2.0) as f32,
                    (s[1] / 2.0) as f32,
                    (s[2] / 2.0) as f32,
                ),
            )])
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            if !(ok(*radius) && ok(*length)) {
                return Ok(vec![]);
            }
            // Rapier's cylinders run along y, the URDF's along z.
            let turn =
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
            Ok(vec![(
                origin * Isometry3::from_parts(Translation3::identity(), turn),
                SharedShape::cylinder((length / 2.0) as f32, *radius as f32),
            )])
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            if !(ok(*radius) && ok(*length)) {
                return Ok(vec![]);
            }
            Ok(vec![(
                *origin,
                SharedShape::capsule_z((length / 2.0) as f32, *radius as f32),
            )])
        }
        urdf_rs::Geometry::Sphere { radius } => {
            if !ok(*radius) {
                return Ok(vec![]);
            }
            Ok(vec![(*origin, SharedShape::ball(*radius as f32))])
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let path = packages
                .resolve(filename, Some(urdf_dir))
                .map_err(|e| format!("mesh `{filename}`: {e}"))?;
            let scale = scale
                .map(|s| Vector::new(s.0[0] as f32, s.0[1] as f32, s.0[2] as f32))
                .unwrap_or(Vector::splat(1.0));
            let loaded =
                rapier3d_meshloader::load_from_path(&path, &MeshConverter::ConvexHull, scale)
                    .map_err(|e| format!("mesh `{}`: {e}", path.display()))?;
            let mut out = Vec::new();
            for shape in loaded {
                let shape = shape.map_err(|e| format!("mesh `{}`: {e}", path.display()))?;
                out.push((
                    origin * super::convert::pose_to_na(&shape.pose),
                    shape.shape,
                ));
            }
            if out.is_empty() {
                return Err(format!("mesh `{}` has no triangles", path.display()));
            }
            Ok(out)
        }
    }
}

/// Where a link's collision shapes reach, as the simulator builds them (meshes as convex hulls).
#[derive(Clone, Debug, PartialEq)]
pub struct LinkBounds {
    pub link: String,
    /// The axis-aligned box around the link's shapes, in the frame the link poses are given in.
    pub mins: Vector3<f64>,
    pub maxs: Vector3<f64>,
}

/// The bounding box of every link's collision shapes with each link at `pose_of(link)`, and the
/// warnings for links whose shapes could not be built (a mesh that does not resolve or load).
pub fn link_bounds(
    robot: &urdf_rs::Robot,
    pose_of: impl Fn(&str) -> Option<Isometry3<f64>>,
    urdf_path: &Path,
    packages: &PackagePath,
) -> (Vec<LinkBounds>, Vec<Diagnostic>) {
    let urdf_dir = urdf_path.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    let mut warnings = Vec::new();
    for link in &robot.links {
        let Some(pose) = pose_of(&link.name) else {
            continue;
        };
        let mut bounds: Option<(Vector3<f64>, Vector3<f64>)> = None;
        for c in &link.collision {
            let origin = pose * urdf_pose(&c.origin);
            match collision_shapes(&c.geometry, &origin, urdf_dir, packages) {
                Ok(shapes) => {
                    for (p, shape) in shapes {
                        let aabb = shape.compute_aabb(&pose_from_na(&p));
                        let (lo, hi) = (vec_to_na(aabb.mins), vec_to_na(aabb.maxs));
                        bounds = Some(match bounds {
                            Some((a, b)) => (a.inf(&lo), b.sup(&hi)),
                            None => (lo, hi),
                        });
                    }
                }
                Err(why) => warnings.push(unreadable_mesh(urdf_path, &link.name, &why)),
            }
        }
        if let Some((mins, maxs)) = bounds {
            out.push(LinkBounds {
                link: link.name.clone(),
                mins,
                maxs,
            });
        }
    }
    (out, warnings)
}

/// The warning for a collision shape left out.
pub(crate) fn unreadable_mesh(urdf: &Path, link: &str, why: &str) -> Diagnostic {
    Diagnostic::warning(
        "imp::collision-mesh-unreadable",
        format!(
            "{}: link `{link}` collides with nothing: {why}",
            urdf.display()
        ),
    )
    .with_help(
        "make the mesh resolvable (`package://` through ROS_PACKAGE_PATH or AMENT_PREFIX_PATH) \
         or give the link a box, cylinder or sphere <collision>",
    )
}

/// Builds every link's collision shapes on its merged body. `frames` gives, for each URDF link,
/// its merged body and offset; `root_body` is the fixed root. Returns the colliders per body, the
/// links that got at least one collider (in URDF order), and the warnings (one per link whose
/// shapes could not all be built; such a link gets none).
pub(crate) fn insert_link_colliders(
    robot: &urdf_rs::Robot,
    frames: &HashMap<String, (RigidBodyHandle, Isometry3<f64>)>,
    root_body: Option<RigidBodyHandle>,
    options: &LinkColliderOptions,
    bodies: &mut RigidBodySet,
    colliders: &mut ColliderSet,
) -> (
    HashMap<RigidBodyHandle, Vec<ColliderHandle>>,
    Vec<String>,
    Vec<Diagnostic>,
) {
    let packages = PackagePath::from_env();
    let urdf_dir = options.urdf_path.parent().unwrap_or(Path::new("."));
    let mut out: HashMap<RigidBodyHandle, Vec<ColliderHandle>> = HashMap::new();
    let mut warnings = Vec::new();
    let mut with_shapes = Vec::new();
    for link in &robot.links {
        let Some(&(body, offset)) = frames.get(&link.name) else {
            continue;
        };
        let mut shapes = Vec::new();
        let mut failure = None;
        for c in &link.collision {
            let origin = offset * urdf_pose(&c.origin);
            match collision_shapes(&c.geometry, &origin, urdf_dir, &packages) {
                Ok(s) => shapes.extend(s),
                Err(why) => {
                    failure = Some(why);
                    break;
                }
            }
        }
        if let Some(why) = failure {
            warnings.push(unreadable_mesh(options.urdf_path, &link.name, &why));
            continue;
        }
        let groups = robot_groups(Some(body) == root_body, options.self_collision);
        if !shapes.is_empty() {
            with_shapes.push(link.name.clone());
        }
        for (pose, shape) in shapes {
            let collider = ColliderBuilder::new(shape)
                .position(pose_from_na(&pose))
                .density(0.0)
                .friction(options.friction as f32)
                .restitution(options.restitution as f32)
                .collision_groups(groups);
            let h = colliders.insert_with_parent(collider, body, bodies);
            out.entry(body).or_default().push(h);
        }
    }
    (out, with_shapes, warnings)
}

impl super::SimWorld {
    /// Takes the robot's link colliders out of the collision pipeline while nothing in the
    /// world can touch them (no self-collision, and no scene object whose collision filter
    /// admits the robot's groups), and puts them back as soon as something can: the broad
    /// phase then skips updating their bounding boxes every step, which changes no contact.
    pub(crate) fn sync_robot_colliders(&mut self) {
        let robot = ROBOT_GROUP | ROBOT_ROOT_GROUP;
        let needed = self.config.self_collision
            || self.objects.iter().flatten().any(|o| {
                o.kind != super::scene::ObjectKind::Cloth
                    && o.colliders.iter().any(|c| {
                        self.world
                            .colliders
                            .get(*c)
                            .is_some_and(|co| co.collision_groups().filter.intersects(robot))
                    })
            });
        if needed == self.robot_colliders_on {
            return;
        }
        self.robot_colliders_on = needed;
        for handles in self.robot.colliders.values() {
            for h in handles {
                if let Some(co) = self.world.colliders.get_mut(*h) {
                    co.set_enabled(needed);
                }
            }
        }
    }
}
