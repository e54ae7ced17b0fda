//! What a recording holds, fixed before the first tick: the joints, the link tree's edges for
//! `/tf` and `/tf_static`, the Cartesian references, the probes, the arms' force sensors and the
//! phase labels. The tick side sizes its samples from it; the writer names its topics from it.

use crate::compile::schedule::Schedule;
use crate::model::{FrameId, Model};

/// One URDF joint as a TF edge: the child link's frame in the parent link's frame.
#[derive(Clone, Debug)]
pub struct TfEdge {
    pub parent: FrameId,
    pub child: FrameId,
    pub parent_name: String,
    pub child_name: String,
}

/// A Cartesian element whose reference is published as TF frame `imp/<name>`.
#[derive(Clone, Debug)]
pub struct RefFrame {
    pub element: usize,
    pub name: String,
    /// The arm's base frame, which the reference is expressed in.
    pub parent: String,
}

/// Everything about a recording that does not change during the run.
#[derive(Clone, Debug)]
pub struct Layout {
    pub joints: Vec<String>,
    /// Edges whose transform moves with q (a movable joint between two bodies).
    pub moving: Vec<TfEdge>,
    /// Edges inside one body (fixed joints), published once on `/tf_static`.
    pub fixed: Vec<TfEdge>,
    pub refs: Vec<RefFrame>,
    pub probes: Vec<String>,
    /// Arm names, in arm order; the tip wrench of arm i goes to `/imp/tip_wrench/<name>`.
    pub arms: Vec<String>,
    /// The frame tip wrenches are expressed in (the model's root link).
    pub root: String,
    /// Phase labels (`name` or `name#pass`), in schedule order.
    pub phases: Vec<String>,
    /// The task's captures, by name (`/imp/captures` when there are any).
    pub captures: Vec<String>,
    /// The inputs' readings, each on `/imp/input/<name>` (`target.x` on `/imp/input/target/x`).
    pub inputs: Vec<crate::runtime::sequencer::InputChannel>,
    /// The parallel blocks' branch names, in schedule order.
    pub branches: Vec<String>,
}

impl Layout {
    pub fn new(schedule: &Schedule, model: &Model) -> Layout {
        let mut moving = Vec::new();
        let mut fixed = Vec::new();
        for j in &model.tree().joints {
            let (Some(parent), Some(child)) = (model.frame_id(&j.parent), model.frame_id(&j.child))
            else {
                continue;
            };
            let edge = TfEdge {
                parent,
                child,
                parent_name: j.parent.clone(),
                child_name: j.child.clone(),
            };
            if model.frame(parent).body == model.frame(child).body {
                fixed.push(edge);
            } else {
                moving.push(edge);
            }
        }
        let refs = schedule
            .elements
            .iter()
            .enumerate()
            .filter(|(_, e)| e.initial.pose_impedance().is_some())
            .filter_map(|(i, e)| {
                let arm = schedule.arms.get(e.arm?)?;
                Some(RefFrame {
                    element: i,
                    name: format!("imp/{}", e.name),
                    parent: model.frame(arm.chain.base()).name.clone(),
                })
            })
            .collect();
        Layout {
            joints: model.dof_names().to_vec(),
            moving,
            fixed,
            refs,
            probes: schedule
                .probes
                .iter()
                .map(|p| p.name.node.clone())
                .collect(),
            arms: schedule.arms.iter().map(|a| a.name.clone()).collect(),
            root: root_link(model),
            phases: schedule.phases.iter().map(|p| p.label.clone()).collect(),
            branches: schedule.branches.iter().map(|b| b.name.clone()).collect(),
            captures: schedule
                .captures
                .iter()
                .map(|c| c.name.node.clone())
                .collect(),
            inputs: crate::runtime::sequencer::input_channels(schedule),
        }
    }
}

/// The URDF's root link: the parent of the first joint, followed up to a link no joint has
/// as its child (the model's first frame for a robot without joints).
fn root_link(model: &Model) -> String {
    let joints = &model.tree().joints;
    let Some(first) = joints.first() else {
        return model
            .frames()
            .first()
            .map_or_else(String::new, |f| f.name.clone());
    };
    let mut link = first.parent.as_str();
    for _ in 0..joints.len() {
        match joints.iter().find(|j| j.child == link) {
            Some(j) => link = &j.parent,
            None => break,
        }
    }
    link.to_string()
}
