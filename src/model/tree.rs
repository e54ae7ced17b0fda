//! The URDF's link tree as written, before fixed links are merged into bodies: every link with
//! its own mass properties and every joint, fixed ones included. The checker asks it for
//! frames, joints and chains, and `analysis` takes its rough inertia estimates from it.

use nalgebra::{
    Isometry3, IsometryMatrix3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3,
};
use std::collections::HashMap;

/// A joint of the URDF tree (fixed joints included).
#[derive(Clone, Debug, PartialEq)]
pub struct TreeJoint {
    pub name: String,
    pub parent: String,
    pub child: String,
    /// Whether the URDF declares it movable (not `fixed`); locks given at load time do not change it.
    pub movable: bool,
    /// Child frame in the parent frame at zero joint position.
    pub origin: Isometry3<f64>,
    /// Joint axis in the child frame, as written (not normalized).
    pub axis: Vector3<f64>,
}

/// A link's own mass properties.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkMass {
    /// kg.
    pub mass: f64,
    /// Mean of the principal moments about the link's centre of mass, kg·m².
    pub mean_inertia: f64,
    /// Centre of mass in the link frame, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in the link frame, kg·m².
    pub inertia: Matrix3<f64>,
}

/// The links and joints of a URDF as written.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinkTree {
    pub links: HashMap<String, LinkMass>,
    /// In file order.
    pub joints: Vec<TreeJoint>,
}

impl LinkTree {
    /// The tree of a parsed URDF.
    pub(crate) fn from_robot(robot: &urdf_rs::Robot) -> LinkTree {
        let links = robot
            .links
            .iter()
            .map(|l| {
                let i = &l.inertial.inertia;
                let frame = urdf_pose(&l.inertial.origin);
                let local = Matrix3::new(
                    i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
                );
                let r = frame.rotation.to_rotation_matrix();
                (
                    l.name.clone(),
                    LinkMass {
                        mass: l.inertial.mass.value,
                        mean_inertia: (i.ixx + i.iyy + i.izz) / 3.0,
                        com: frame.translation.vector,
                        inertia: r.matrix() * local * r.matrix().transpose(),
                    },
                )
            })
            .collect();
        let joints = robot
            .joints
            .iter()
            .map(|j| TreeJoint {
                name: j.name.clone(),
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                movable: !matches!(j.joint_type, urdf_rs::JointType::Fixed),
                origin: urdf_pose(&j.origin),
                axis: Vector3::from(j.axis.xyz.0),
            })
            .collect();
        LinkTree { links, joints }
    }

    pub fn has_link(&self, name: &str) -> bool {
        self.links.contains_key(name)
    }

    /// Whether the URDF has a joint of this name (fixed joints included).
    pub fn has_joint(&self, name: &str) -> bool {
        self.joints.iter().any(|j| j.name == name)
    }

    /// The joints from `base` down to `tip` in order (fixed ones included), or `None` when `tip`
    /// does not hang below `base`.
    pub fn chain(&self, base: &str, tip: &str) -> Option<Vec<&TreeJoint>> {
        let mut path = Vec::new();
        let mut link = tip;
        let mut guard = 0;
        while link != base {
            let j = self.joints.iter().find(|j| j.child == link)?;
            path.push(j);
            link = &j.parent;
            guard += 1;
            if guard > self.joints.len() {
                return None;
            }
        }
        path.reverse();
        Some(path)
    }

    /// Names of the movable joints from `base` to `tip` (mimic joints included).
    pub fn chain_joints(&self, base: &str, tip: &str) -> Option<Vec<String>> {
        Some(
            self.chain(base, tip)?
                .into_iter()
                .filter(|j| j.movable)
                .map(|j| j.name.clone())
                .collect(),
        )
    }

    /// The joints whose parent is `link`, in file order.
    pub fn child_joints<'t>(&'t self, link: &'t str) -> impl Iterator<Item = &'t TreeJoint> + 't {
        self.joints.iter().filter(move |j| j.parent == link)
    }
}

/// A URDF `<origin>` (xyz, then roll–pitch–yaw about fixed x, y, z) as a quaternion isometry,
/// for the link tree and the simulator's bodies. [`urdf_pose_matrix`] is the same pose with a
/// rotation matrix, for the model's bodies; both forms are kept because each side's numbers
/// (the stability lint's estimates, the dynamics the Pinocchio tests compare) were fixed with it.
pub fn urdf_pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

/// The pose of [`urdf_pose`] with a rotation matrix: the model's body placements and inertias.
pub fn urdf_pose_matrix(p: &urdf_rs::Pose) -> IsometryMatrix3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    IsometryMatrix3::from_parts(
        Translation3::new(x, y, z),
        Rotation3::from_euler_angles(r, pi, ya),
    )
}
