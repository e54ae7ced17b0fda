//! Loading a URDF robot into Rapier as multibodies (one per chain off the fixed root): fixed-joint links merged into their parents (named frames kept, collision shapes carried along, see `collide.rs`), and imp's own joint-name ↔ DOF map.

use super::SimError;
use super::collide::{LinkColliderOptions, insert_link_colliders};
use crate::diagnostics::Diagnostic;
use crate::model::urdf_pose;
use nalgebra::{Isometry3, Matrix3, Vector3};
use rapier3d::prelude::{
    ColliderHandle, ColliderSet, MultibodyIndex, MultibodyJointSet, RigidBodyBuilder,
    RigidBodyHandle, RigidBodySet,
};
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};
use std::collections::HashMap;
use std::path::Path;

/// One actuated (non-fixed) URDF joint as simulated.
#[derive(Clone, Debug)]
pub(crate) struct SimJoint {
    pub name: String,
    /// Rigid body of the child link (after merging) and of its parent.
    pub child: RigidBodyHandle,
    pub parent: RigidBodyHandle,
    /// Joint axis in the child body's frame (which is the URDF child link frame).
    pub axis: Vector3<f64>,
    /// The multibody (chain) of the joint.
    pub multibody: MultibodyIndex,
    /// Multibody link id of the child and the index of its DOF in the generalized vectors.
    pub link_id: usize,
    pub dof: usize,
    /// Viscous joint damping from `<dynamics damping>`.
    pub damping: f64,
}

/// Where a URDF link frame sits: on which merged body, at which fixed offset.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FrameInfo {
    pub body: RigidBodyHandle,
    pub offset: Isometry3<f64>,
}

pub(crate) struct LoadedRobot {
    pub joints: Vec<SimJoint>,
    pub frames: HashMap<String, FrameInfo>,
    pub frame_names: Vec<String>,
    /// Non-fixed joints the simulator freezes (prismatic, planar, floating).
    pub frozen: Vec<String>,
    pub bodies: Vec<RigidBodyHandle>,
    pub multibodies: Vec<MultibodyIndex>,
    /// The colliders on each body (from the links' `<collision>` shapes).
    pub colliders: HashMap<RigidBodyHandle, Vec<ColliderHandle>>,
    /// The links with at least one collider, in URDF order.
    pub collision_links: Vec<String>,
    /// Collision shapes that could not be built (`imp::collision-mesh-unreadable`).
    pub warnings: Vec<Diagnostic>,
}

fn inertia_matrix(i: &urdf_rs::Inertia) -> Matrix3<f64> {
    Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    )
}

/// Mass, centre of mass and inertia about the centre of mass, all in one frame.
#[derive(Clone, Copy)]
struct Lump {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

impl Lump {
    fn from_inertial(inertial: &urdf_rs::Inertial, frame: &Isometry3<f64>) -> Lump {
        let origin = frame * urdf_pose(&inertial.origin);
        let rot = origin.rotation.to_rotation_matrix();
        Lump {
            mass: inertial.mass.value,
            com: origin.translation.vector,
            inertia: rot.matrix() * inertia_matrix(&inertial.inertia) * rot.matrix().transpose(),
        }
    }

    /// Combines two lumps (parallel-axis theorem).
    fn merge(self, other: Lump) -> Lump {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Lump {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia: self.inertia + other.inertia,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |l: &Lump| {
            let d = l.com - com;
            l.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * l.mass
        };
        Lump {
            mass,
            com,
            inertia: shift(&self) + shift(&other),
        }
    }
}

/// Whether the simulator moves a joint: revolute and continuous joints move; fixed ones and
/// the unsupported kinds (prismatic, planar, floating) are frozen at their zero position.
pub(crate) fn is_moving(joint: &urdf_rs::Joint) -> bool {
    matches!(
        joint.joint_type,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous
    )
}

/// For every original link: the merged link it lives on and its offset there.
type LinkFrames = HashMap<String, (String, Isometry3<f64>)>;

/// Each link's index and the joint above it, after checking that the links and joints form a
/// tree: known links, unique names, one parent per link, no loops.
#[allow(clippy::type_complexity)]
fn check_tree(
    robot: &urdf_rs::Robot,
) -> Result<(HashMap<&str, usize>, Vec<Option<usize>>), SimError> {
    let link_index: HashMap<&str, usize> = robot
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    for (j, joint) in robot.joints.iter().enumerate() {
        let Some(&c) = link_index.get(joint.child.link.as_str()) else {
            return Err(SimError::BadUrdf(format!(
                "joint `{}` names unknown child link `{}`",
                joint.name, joint.child.link
            )));
        };
        if !link_index.contains_key(joint.parent.link.as_str()) {
            return Err(SimError::BadUrdf(format!(
                "joint `{}` names unknown parent link `{}`",
                joint.name, joint.parent.link
            )));
        }
        if parent_joint[c].is_some() {
            return Err(SimError::BadUrdf(format!(
                "link `{}` is the child of two joints",
                joint.child.link
            )));
        }
        parent_joint[c] = Some(j);
    }
    let mut names = std::collections::HashSet::new();
    for l in &robot.links {
        if !names.insert(l.name.as_str()) {
            return Err(SimError::BadUrdf(format!(
                "link `{}` is defined twice",
                l.name
            )));
        }
    }
    let mut names = std::collections::HashSet::new();
    for j in &robot.joints {
        if !names.insert(j.name.as_str()) {
            return Err(SimError::BadUrdf(format!(
                "joint `{}` is defined twice",
                j.name
            )));
        }
    }
    // Every chain of parents must end at a root: no cycles.
    for start in 0..robot.links.len() {
        let mut link = start;
        let mut depth = 0;
        while let Some(j) = parent_joint[link] {
            link = link_index[robot.joints[j].parent.link.as_str()];
            depth += 1;
            if depth > robot.links.len() {
                return Err(SimError::BadUrdf(format!(
                    "the joints above link `{}` form a loop",
                    robot.links[start].name
                )));
            }
        }
    }
    Ok((link_index, parent_joint))
}

/// Rewrites `robot` so that every link reached through fixed joints is merged into the nearest
/// ancestor attached by a moving joint (or the root). Returns the merged robot and, for every
/// original link, the merged link it lives on and its offset there.
fn merge_fixed_links(robot: &urdf_rs::Robot) -> Result<(urdf_rs::Robot, LinkFrames), SimError> {
    let (link_index, parent_joint) = check_tree(robot)?;
    // For each link: the group root and the pose of the link in the root's frame.
    let mut placement: Vec<Option<(usize, Isometry3<f64>)>> = vec![None; robot.links.len()];
    fn place(
        i: usize,
        robot: &urdf_rs::Robot,
        link_index: &HashMap<&str, usize>,
        parent_joint: &[Option<usize>],
        placement: &mut Vec<Option<(usize, Isometry3<f64>)>>,
        depth: usize,
    ) -> Result<(usize, Isometry3<f64>), SimError> {
        if let Some(p) = placement[i] {
            return Ok(p);
        }
        if depth > robot.links.len() {
            return Err(SimError::BadUrdf("the joints form a loop".into()));
        }
        let p = match parent_joint[i] {
            Some(j) if !is_moving(&robot.joints[j]) => {
                let parent = link_index[robot.joints[j].parent.link.as_str()];
                let (root, pose) = place(
                    parent,
                    robot,
                    link_index,
                    parent_joint,
                    placement,
                    depth + 1,
                )?;
                (root, pose * urdf_pose(&robot.joints[j].origin))
            }
            _ => (i, Isometry3::identity()),
        };
        placement[i] = Some(p);
        Ok(p)
    }
    for i in 0..robot.links.len() {
        place(i, robot, &link_index, &parent_joint, &mut placement, 0)?;
    }
    let mut lumps: HashMap<usize, Lump> = HashMap::new();
    let mut frames = HashMap::new();
    for (i, link) in robot.links.iter().enumerate() {
        let Some((root, pose)) = placement[i] else {
            continue;
        };
        let lump = Lump::from_inertial(&link.inertial, &pose);
        lumps
            .entry(root)
            .and_modify(|l| *l = l.merge(lump))
            .or_insert(lump);
        frames.insert(link.name.clone(), (robot.links[root].name.clone(), pose));
    }
    let mut merged = robot.clone();
    merged.links.clear();
    merged.joints.clear();
    for (i, link) in robot.links.iter().enumerate() {
        if placement[i].map(|p| p.0) != Some(i) {
            continue;
        }
        let lump = lumps[&i];
        let mut link = link.clone();
        link.visual.clear();
        link.collision.clear();
        // A massless body cannot be dynamic in Rapier: give it a negligible mass.
        let (mass, inertia) = if lump.mass > 0.0 {
            (lump.mass, lump.inertia)
        } else {
            (1e-6, Matrix3::identity() * 1e-9)
        };
        link.inertial.origin = urdf_rs::Pose {
            xyz: urdf_rs::Vec3([lump.com.x, lump.com.y, lump.com.z]),
            rpy: urdf_rs::Vec3([0.0, 0.0, 0.0]),
        };
        link.inertial.mass.value = mass;
        link.inertial.inertia = urdf_rs::Inertia {
            ixx: inertia[(0, 0)],
            ixy: inertia[(0, 1)],
            ixz: inertia[(0, 2)],
            iyy: inertia[(1, 1)],
            iyz: inertia[(1, 2)],
            izz: inertia[(2, 2)],
        };
        merged.links.push(link);
    }
    for joint in &robot.joints {
        if !is_moving(joint) {
            continue;
        }
        let parent = link_index[joint.parent.link.as_str()];
        let Some((root, pose)) = placement[parent] else {
            continue;
        };
        let origin = pose * urdf_pose(&joint.origin);
        let (roll, pitch, yaw) = origin.rotation.euler_angles();
        let mut joint = joint.clone();
        joint.parent.link = robot.links[root].name.clone();
        joint.origin = urdf_rs::Pose {
            xyz: urdf_rs::Vec3(origin.translation.vector.into()),
            rpy: urdf_rs::Vec3([roll, pitch, yaw]),
        };
        merged.joints.push(joint);
    }
    Ok((merged, frames))
}

/// Reads and parses a URDF file.
pub(crate) fn read_urdf(path: &Path) -> Result<urdf_rs::Robot, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    urdf_rs::read_from_string(&text).map_err(|e| SimError::BadUrdf(e.to_string()))
}

/// Builds the robot's multibody in the given sets. Robot bodies get gravity scale 0 (the robot
/// compensates gravity itself) and never sleep; their colliders come from the URDF's
/// `<collision>` shapes.
pub(crate) fn insert_robot(
    robot: &urdf_rs::Robot,
    default_damping: f64,
    collide: &LinkColliderOptions,
    bodies: &mut RigidBodySet,
    colliders: &mut ColliderSet,
    multibodies: &mut MultibodyJointSet,
) -> Result<LoadedRobot, SimError> {
    let (mut merged, link_frames) = merge_fixed_links(robot)?;
    if merged.joints.is_empty() {
        return Err(SimError::BadUrdf("the robot has no moving joint".into()));
    }
    split_fixed_roots(&mut merged);
    let options = UrdfLoaderOptions {
        create_colliders_from_collision_shapes: false,
        create_colliders_from_visual_shapes: false,
        apply_imported_mass_props: true,
        make_roots_fixed: true,
        squeeze_empty_fixed_links: false,
        rigid_body_blueprint: RigidBodyBuilder::dynamic()
            .gravity_scale(0.0)
            .can_sleep(false),
        ..UrdfLoaderOptions::default()
    };
    let urdf_robot = UrdfRobot::from_robot(&merged, options, Path::new("."));
    // With self-collision, links of one chain touch unless a joint joins them (the loader
    // disables contacts across each joint).
    let self_contacts = if collide.self_collision {
        UrdfMultibodyOptions::empty()
    } else {
        UrdfMultibodyOptions::DISABLE_SELF_CONTACTS
    };
    let handles =
        urdf_robot.insert_using_multibody_joints(bodies, colliders, multibodies, self_contacts);
    let link_bodies: HashMap<&str, RigidBodyHandle> = merged
        .links
        .iter()
        .zip(&handles.links)
        .map(|(l, h)| (l.name.as_str(), h.body))
        .collect();
    // The distinct multibodies (one per chain hanging off the fixed root), in joint order.
    let mut mbs: Vec<MultibodyIndex> = Vec::new();
    for h in &handles.joints {
        if let Some(link) = multibodies.rigid_body_link(h.link2)
            && !mbs.contains(&link.multibody)
        {
            mbs.push(link.multibody);
        }
    }
    // Resolve the fixed roots now: until then a root counts as a free 6-DOF joint and the DOF
    // indices are shifted.
    for m in &mbs {
        if let Some(mb) = multibodies.get_multibody_mut(*m) {
            mb.forward_kinematics(bodies, false);
            mb.update_rigid_bodies(bodies, true);
        }
    }
    let joints = sim_joints(&merged, &handles.joints, multibodies, &mbs, default_damping)?;
    let mut frames = HashMap::new();
    let mut frame_names = Vec::new();
    for link in &robot.links {
        if let Some((root, offset)) = link_frames.get(&link.name)
            && let Some(&body) = link_bodies.get(root.as_str())
        {
            frames.insert(
                link.name.clone(),
                FrameInfo {
                    body,
                    offset: *offset,
                },
            );
            frame_names.push(link.name.clone());
        }
    }
    let on_bodies: HashMap<String, (RigidBodyHandle, Isometry3<f64>)> = frames
        .iter()
        .map(|(name, f)| (name.clone(), (f.body, f.offset)))
        .collect();
    let children: std::collections::HashSet<&str> = merged
        .joints
        .iter()
        .map(|j| j.child.link.as_str())
        .collect();
    let root_body = robot
        .links
        .iter()
        .find(|l| !robot.joints.iter().any(|j| j.child.link == l.name))
        .and_then(|l| link_frames.get(&l.name))
        .filter(|(root, _)| !children.contains(root.as_str()))
        .and_then(|(root, _)| link_bodies.get(root.as_str()).copied());
    let (link_colliders, collision_links, warnings) =
        insert_link_colliders(robot, &on_bodies, root_body, collide, bodies, colliders);
    let frozen = robot
        .joints
        .iter()
        .filter(|j| j.joint_type != urdf_rs::JointType::Fixed && !is_moving(j))
        .map(|j| j.name.clone())
        .collect();
    Ok(LoadedRobot {
        joints,
        frozen,
        frames,
        frame_names,
        bodies: handles.links.iter().map(|h| h.body).collect(),
        multibodies: mbs,
        colliders: link_colliders,
        collision_links,
        warnings,
    })
}

/// Gives every moving joint attached to a root link its own fixed copy of that root, so that
/// each chain (each arm, the head) becomes a separate, smaller Rapier multibody. The fixed
/// root does not move, so the dynamics are unchanged, and the multibody cost (which grows
/// with links × DOFs²) drops several-fold.
/// The moving joints as imp drives them (name, bodies, axis, multibody DOF, damping), checked
/// against the multibodies they were inserted in.
fn sim_joints(
    merged: &urdf_rs::Robot,
    handles: &[rapier3d_urdf::UrdfJointHandle<Option<rapier3d::prelude::MultibodyJointHandle>>],
    multibodies: &MultibodyJointSet,
    mbs: &[MultibodyIndex],
    default_damping: f64,
) -> Result<Vec<SimJoint>, SimError> {
    let mut joints = Vec::new();
    for (joint, h) in merged.joints.iter().zip(handles) {
        let Some(link) = multibodies.rigid_body_link(h.link2).copied() else {
            return Err(SimError::BadUrdf(format!(
                "joint `{}` could not be inserted in a multibody",
                joint.name
            )));
        };
        let Some(mb) = multibodies.get_multibody(link.multibody) else {
            return Err(SimError::BadUrdf(
                "multibody missing after insertion".into(),
            ));
        };
        let Some(mb_link) = mb.link(link.id) else {
            return Err(SimError::BadUrdf("multibody link missing".into()));
        };
        let axis = Vector3::from(joint.axis.xyz.0);
        let axis = if axis.norm() > 0.0 {
            axis.normalize()
        } else {
            return Err(SimError::BadUrdf(format!(
                "joint `{}` has a zero axis",
                joint.name
            )));
        };
        joints.push(SimJoint {
            name: joint.name.clone(),
            child: h.link2,
            parent: h.link1,
            axis,
            multibody: link.multibody,
            link_id: link.id,
            dof: mb_link.assembly_id(),
            damping: joint
                .dynamics
                .as_ref()
                .map(|d| d.damping)
                .unwrap_or(default_damping),
        });
    }
    for m in mbs {
        let ndofs = multibodies
            .get_multibody(*m)
            .map(|mb| mb.ndofs())
            .unwrap_or(0);
        let mine: Vec<&SimJoint> = joints.iter().filter(|j| j.multibody == *m).collect();
        if ndofs != mine.len() || mine.iter().any(|j| j.dof >= ndofs) {
            return Err(SimError::BadUrdf(format!(
                "a multibody has {ndofs} DOFs for {} moving joints",
                mine.len()
            )));
        }
    }
    Ok(joints)
}

fn split_fixed_roots(merged: &mut urdf_rs::Robot) {
    let children: std::collections::HashSet<String> =
        merged.joints.iter().map(|j| j.child.link.clone()).collect();
    let mut mounts = Vec::new();
    for joint in &mut merged.joints {
        if children.contains(&joint.parent.link) {
            continue;
        }
        let Some(root) = merged.links.iter().find(|l| l.name == joint.parent.link) else {
            continue;
        };
        let mut mount = root.clone();
        mount.name = format!("{}#mount:{}", root.name, joint.name);
        joint.parent.link = mount.name.clone();
        mounts.push(mount);
    }
    merged.links.extend(mounts);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lump_merge_parallel_axis() {
        let a = Lump {
            mass: 1.0,
            com: Vector3::new(1.0, 0.0, 0.0),
            inertia: Matrix3::zeros(),
        };
        let b = Lump {
            mass: 1.0,
            com: Vector3::new(-1.0, 0.0, 0.0),
            inertia: Matrix3::zeros(),
        };
        let m = a.merge(b);
        assert_eq!(m.mass, 2.0);
        assert!(m.com.norm() < 1e-12);
        assert!((m.inertia[(1, 1)] - 2.0).abs() < 1e-12);
        assert!((m.inertia[(2, 2)] - 2.0).abs() < 1e-12);
        assert!(m.inertia[(0, 0)].abs() < 1e-12);
    }
}
