//! What the checker knows about the robot model: frames, movable joints of each chain, and a
//! rough endpoint inertia for the discrete-time stability lint.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A joint of the URDF tree.
#[derive(Clone, Debug, PartialEq)]
pub struct JointInfo {
    pub name: String,
    pub parent: String,
    pub child: String,
    pub movable: bool,
}

/// A link's mass properties.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LinkMass {
    /// kg.
    pub mass: f64,
    /// Mean of the principal moments about the link's centre of mass, kg·m².
    pub mean_inertia: f64,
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
                (
                    l.name.clone(),
                    LinkMass {
                        mass: l.inertial.mass.value,
                        mean_inertia: (i.ixx + i.iyy + i.izz) / 3.0,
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

/// The endpoint inertia used by the stability lint for an arm: from the model when one was
/// loaded, else `None` (the lint is skipped).
pub fn endpoint_inertia(
    model: Option<&ModelInfo>,
    base: &str,
    tip: &str,
) -> Option<EndpointInertia> {
    model?.endpoint_inertia(base, tip)
}
