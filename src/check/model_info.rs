//! What the checker knows about the robot model: frames, movable joints of each chain, and a
//! rough endpoint inertia for the discrete-time stability lint.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A joint of the URDF tree.
#[derive(Clone, Debug, PartialEq)]
pub struct JointInfo {
    pub name: String,
    pub parent: String,
    pub child: String,
    pub movable: bool,
    /// Child frame in the parent frame at zero joint position.
    pub origin: Isometry3<f64>,
    /// Joint axis in the child frame.
    pub axis: Vector3<f64>,
}

/// A link's mass properties.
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

/// The parts of a URDF the checker uses.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelInfo {
    pub path: PathBuf,
    /// How the script named it: the URI that resolved, or the `--urdf` path as given.
    pub source: String,
    pub links: HashMap<String, LinkMass>,
    pub joints: Vec<JointInfo>,
}

/// A rough endpoint inertia of an arm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EndpointInertia {
    /// Apparent translational mass at the tip, kg.
    pub mass: f64,
    /// Apparent rotational inertia at the tip, kg·m².
    pub rot_inertia: f64,
}

impl ModelInfo {
    /// Reads a URDF file.
    pub fn load(path: &Path, source: &str) -> Result<ModelInfo, String> {
        let robot = urdf_rs::read_file(path).map_err(|e| e.to_string())?;
        let links = robot
            .links
            .iter()
            .map(|l| {
                let i = &l.inertial.inertia;
                let frame = iso(&l.inertial.origin);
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
            .map(|j| JointInfo {
                name: j.name.clone(),
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                movable: !matches!(j.joint_type, urdf_rs::JointType::Fixed),
                origin: iso(&j.origin),
                axis: Vector3::from(j.axis.xyz.0),
            })
            .collect();
        Ok(ModelInfo {
            path: path.to_path_buf(),
            source: source.to_string(),
            links,
            joints,
        })
    }

    pub fn has_frame(&self, name: &str) -> bool {
        self.links.contains_key(name)
    }

    pub fn has_joint(&self, name: &str) -> bool {
        self.joints.iter().any(|j| j.name == name)
    }

    /// The joints from `base` down to `tip` in order, or `None` when `tip` does not hang below `base`.
    pub fn chain(&self, base: &str, tip: &str) -> Option<Vec<&JointInfo>> {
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

    /// Names of the movable joints from `base` to `tip`.
    pub fn chain_joints(&self, base: &str, tip: &str) -> Option<Vec<String>> {
        Some(
            self.chain(base, tip)?
                .into_iter()
                .filter(|j| j.movable)
                .map(|j| j.name.clone())
                .collect(),
        )
    }

    /// A rough endpoint inertia of the chain `base → tip`.
    ///
    /// This is an estimate from URDF link masses only, not the configuration-dependent
    /// `M_x = (J M_q⁻¹ Jᵀ)⁻¹`: the links moved by the last half of the chain's movable joints
    /// (forearm, wrist, hand and what hangs below) are taken as the mass the tip drags along,
    /// and the mean principal inertia of the links below the last three joints as the rotational
    /// inertia. For Baxter this gives a few kilograms, the same order as the thesis's
    /// `m_x,URDF` = 4.40 kg. The compiler can replace it with the real `M_x` from the robot model.
    pub fn endpoint_inertia(&self, base: &str, tip: &str) -> Option<EndpointInertia> {
        let chain = self.chain(base, tip)?;
        let movable: Vec<usize> = chain
            .iter()
            .enumerate()
            .filter(|(_, j)| j.movable)
            .map(|(i, _)| i)
            .collect();
        if movable.is_empty() {
            return None;
        }
        let distal = |from_joint: usize| -> Vec<&str> {
            let mut out = Vec::new();
            let mut stack = vec![chain[from_joint].child.as_str()];
            while let Some(l) = stack.pop() {
                out.push(l);
                for j in &self.joints {
                    if j.parent == l {
                        stack.push(&j.child);
                    }
                }
            }
            out
        };
        let half = movable[movable.len() / 2];
        let mass: f64 = distal(half)
            .iter()
            .filter_map(|l| self.links.get(*l))
            .map(|m| m.mass)
            .sum();
        let wrist = movable[movable.len().saturating_sub(3)];
        let rot: f64 = distal(wrist)
            .iter()
            .filter_map(|l| self.links.get(*l))
            .map(|m| m.mean_inertia)
            .sum();
        Some(EndpointInertia {
            mass: mass.max(0.1),
            rot_inertia: rot.max(1e-3),
        })
    }
}

fn iso(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

impl ModelInfo {
    /// A rough inertia about each movable joint of the chain `base → tip`, kg·m².
    ///
    /// Also an estimate, from URDF link masses only: the robot is taken at zero joint angles,
    /// and every link below a joint (including branches such as gripper fingers) contributes
    /// its inertia about the joint axis (parallel-axis theorem). Reflected motor inertia, which
    /// is large on Baxter (Eqn 4.6), is not included, so real inertias are higher.
    pub fn joint_inertias(&self, base: &str, tip: &str) -> Option<Vec<(String, f64)>> {
        let chain = self.chain(base, tip)?;
        // World (base) pose of every link below `base`.
        let mut pose: HashMap<&str, Isometry3<f64>> = HashMap::new();
        pose.insert(base, Isometry3::identity());
        let mut stack = vec![base];
        while let Some(l) = stack.pop() {
            let parent = pose.get(l).copied().unwrap_or_else(Isometry3::identity);
            for j in self.joints.iter().filter(|j| j.parent == l) {
                if pose.contains_key(j.child.as_str()) {
                    continue;
                }
                pose.insert(&j.child, parent * j.origin);
                stack.push(&j.child);
            }
        }
        let mut out = Vec::new();
        for j in chain.iter().filter(|j| j.movable) {
            let frame = pose.get(j.child.as_str())?;
            let axis = frame.rotation * j.axis.try_normalize(1e-12)?;
            let at = frame.translation.vector;
            let mut inertia = 0.0;
            let mut below = vec![j.child.as_str()];
            while let Some(l) = below.pop() {
                if let (Some(m), Some(p)) = (self.links.get(l), pose.get(l)) {
                    let com = p * nalgebra::Point3::from(m.com);
                    let r = com.coords - at;
                    let off_axis = r - axis * axis.dot(&r);
                    let rot = p.rotation.to_rotation_matrix();
                    let world_i = rot.matrix() * m.inertia * rot.matrix().transpose();
                    inertia += m.mass * off_axis.norm_squared() + axis.dot(&(world_i * axis));
                }
                below.extend(
                    self.joints
                        .iter()
                        .filter(|x| x.parent == l)
                        .map(|x| x.child.as_str()),
                );
            }
            out.push((j.name.clone(), inertia.max(1e-4)));
        }
        Some(out)
    }
}

/// Rough inertia about each joint of an arm (see [`ModelInfo::joint_inertias`]), or `None`
/// without a model.
pub fn joint_inertias(
    model: Option<&ModelInfo>,
    base: &str,
    tip: &str,
) -> Option<Vec<(String, f64)>> {
    model?.joint_inertias(base, tip)
}

/// The endpoint inertia used by the stability lint for an arm: from the model when one was
/// loaded, else `None` (the lint is skipped).
pub fn endpoint_inertia(
    model: Option<&ModelInfo>,
    base: &str,
    tip: &str,
) -> Option<EndpointInertia> {
    model?.endpoint_inertia(base, tip)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Baxter found the way users find it (`scripts/env.sh` sets the search path up).
    fn baxter() -> ModelInfo {
        let pp = crate::model::resolve::PackagePath::from_env();
        let path = [
            "package://baxter_description/urdf/baxter.urdf",
            "package://hpp-baxter/urdf/baxter.urdf",
        ]
        .iter()
        .find_map(|u| pp.resolve(u, None).ok())
        .expect("no Baxter URDF on ROS_PACKAGE_PATH / AMENT_PREFIX_PATH: run `bash scripts/setup.sh` and `source scripts/env.sh`");
        ModelInfo::load(&path, "baxter.urdf").expect("Baxter URDF")
    }

    #[test]
    fn baxter_chain_has_seven_joints_and_plausible_inertias() {
        let m = baxter();
        let joints = m.chain_joints("base", "left_gripper").expect("chain");
        assert_eq!(
            joints,
            [
                "left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"
            ]
        );
        let e = m.endpoint_inertia("base", "left_gripper").expect("inertia");
        // Same order as the thesis's m_x,URDF = 4.40 kg (Table 4.5).
        assert!(e.mass > 2.0 && e.mass < 12.0, "{e:?}");
        let ji = m
            .joint_inertias("base", "left_gripper")
            .expect("joint inertias");
        assert_eq!(ji.len(), 7);
        // The shoulder carries the whole arm, the last wrist joint only the hand.
        assert!(ji[1].1 > 1.0, "{ji:?}");
        assert!(ji[6].1 < 0.1, "{ji:?}");
        assert!(ji[1].1 > ji[3].1 && ji[3].1 > ji[6].1, "{ji:?}");
    }

    #[test]
    fn tip_above_base_is_not_a_chain() {
        assert!(baxter().chain("left_gripper", "base").is_none());
    }
}
