//! A parallel gripper read from the URDF: the prismatic finger joints hanging off the body of
//! an arm's tip (the links joined to the tip by fixed joints), one independent joint and the
//! fingers that mimic it, and the width range between the fingers that their limits allow.

use nalgebra::Vector3;

/// One finger: its joint, and how its opening follows the driving joint's position `q`
/// (`multiplier · q + offset`, m).
#[derive(Clone, Debug, PartialEq)]
pub struct Finger {
    pub joint: String,
    pub multiplier: f64,
    pub offset: f64,
    /// The joint's axis in its parent link's frame.
    pub axis: Vector3<f64>,
}

/// The fingers of an arm's parallel gripper. The width between them is the sum of the
/// fingers' openings: `scale · q + offset` for the driving joint's position `q`.
#[derive(Clone, Debug, PartialEq)]
pub struct Fingers {
    /// The independent joint the others follow (the first finger joint found).
    pub driver: String,
    pub fingers: Vec<Finger>,
    /// The link the fingers hang off.
    pub parent: String,
    /// The width at the URDF's zero position, m.
    pub rest_width: f64,
    /// The narrowest and widest the fingers open, m.
    pub min_width: f64,
    pub max_width: f64,
    /// The largest force the driving joint's `<limit effort>` gives (infinite without one), N.
    pub max_force: f64,
}

impl Fingers {
    /// The fingers below `tip`: prismatic joints whose parent link is joined to `tip` by fixed
    /// joints. A second finger without a `<mimic>` is taken to move with the first (a parallel
    /// gripper drives its fingers together). `None` when there is no such joint.
    pub fn find(model: &super::Model, tip: &str) -> Option<Fingers> {
        let urdf = model.urdf();
        let hand = rigid_links(urdf, tip);
        let prismatic: Vec<&urdf_rs::Joint> = urdf
            .joints
            .iter()
            .filter(|j| {
                matches!(j.joint_type, urdf_rs::JointType::Prismatic)
                    && hand.contains(&j.parent.link)
            })
            .collect();
        let driver = prismatic
            .iter()
            .find(|j| j.mimic.is_none())
            .or(prismatic.first())?;
        let fingers: Vec<Finger> = prismatic
            .iter()
            .map(|j| {
                let (multiplier, offset) = match &j.mimic {
                    Some(m) if m.joint == driver.name => {
                        (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0))
                    }
                    _ => (1.0, 0.0),
                };
                Finger {
                    joint: j.name.clone(),
                    multiplier,
                    offset,
                    axis: Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]),
                }
            })
            .collect();
        let scale: f64 = fingers.iter().map(|f| f.multiplier).sum();
        let offset: f64 = fingers.iter().map(|f| f.offset).sum();
        let (lo, hi) = (driver.limit.lower, driver.limit.upper);
        let (a, b) = (scale * lo + offset, scale * hi + offset);
        let effort = driver.limit.effort;
        Some(Fingers {
            driver: driver.name.clone(),
            fingers,
            parent: driver.parent.link.clone(),
            rest_width: offset,
            min_width: a.min(b),
            max_width: a.max(b),
            max_force: if effort > 0.0 { effort } else { f64::INFINITY },
        })
    }

    /// The finger joints' names, driver first.
    pub fn joint_names(&self) -> Vec<&str> {
        self.fingers.iter().map(|f| f.joint.as_str()).collect()
    }
}

/// `link` and every link joined to it by fixed joints, up and down the tree.
fn rigid_links(urdf: &urdf_rs::Robot, link: &str) -> Vec<String> {
    let mut out = vec![link.to_string()];
    let mut k = 0;
    while k < out.len() {
        let here = out[k].clone();
        for j in &urdf.joints {
            if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                continue;
            }
            let other = if j.parent.link == here {
                &j.child.link
            } else if j.child.link == here {
                &j.parent.link
            } else {
                continue;
            };
            if !out.contains(other) {
                out.push(other.clone());
            }
        }
        k += 1;
    }
    out
}
