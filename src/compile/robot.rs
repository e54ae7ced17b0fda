//! The robot block's settings lowered onto the model's degrees of freedom: the start configuration, the armature, gravity compensation, self-collision and the `bridge` block.

use super::schedule::ArmPlan;
use crate::check::program::Robot;
use crate::model::Model;

/// What a backend needs to know about the robot beyond its model.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotPlan {
    /// `start ARM = ..`, one value per model degree of freedom (joints of arms without a
    /// `start` are 0); `None` when no arm gives a start.
    pub start_q: Option<Vec<f64>>,
    /// The degrees of freedom some arm's `start` sets (the others in `start_q` are 0 by
    /// default, not by declaration).
    pub start_dofs: Vec<usize>,
    /// `armature ARM = ..`: reflected motor inertia (kg·m²) per joint name.
    pub armature: Vec<(String, f64)>,
    /// `compensate gravity`: the controller adds g(q), and the simulated links fall.
    pub compensate_gravity: bool,
    /// `self_collision on`.
    pub self_collision: bool,
    /// `bridge ros2 { ... }`, for the ROS 2 backend.
    pub bridge: Option<super::bridge::BridgePlan>,
}

/// The model degree of freedom of each of `arm`'s joints, in the order its vectors are written
/// (the checker's joint list, which follows an explicit `joints(..)`), else the chain's order.
fn arm_dofs(joints: &[String], plan: &ArmPlan, model: &Model) -> Vec<usize> {
    let named: Vec<usize> = joints.iter().filter_map(|j| model.dof_index(j)).collect();
    if !joints.is_empty() && named.len() == joints.len() {
        named
    } else {
        plan.chain.dofs().to_vec()
    }
}

/// Lowers the settings of `robot` whose arms compiled to `arms` (matched by name).
pub fn plan_robot(robot: &Robot, arms: &[ArmPlan], model: &Model) -> RobotPlan {
    let n = model.num_dofs();
    let mut plan = RobotPlan {
        compensate_gravity: robot.compensate_gravity.is_some(),
        self_collision: robot.self_collision,
        bridge: robot.bridge.as_ref().map(super::bridge::plan_bridge),
        ..RobotPlan::default()
    };
    for arm in &robot.arms {
        let Some(ap) = arms.iter().find(|a| a.name == arm.name.node) else {
            continue;
        };
        let dofs = arm_dofs(&arm.joints, ap, model);
        if let Some(start) = &arm.start {
            let q = plan.start_q.get_or_insert_with(|| vec![0.0; n]);
            for (d, v) in dofs.iter().zip(&start.node) {
                if let Some(slot) = q.get_mut(*d) {
                    *slot = *v;
                    if !plan.start_dofs.contains(d) {
                        plan.start_dofs.push(*d);
                    }
                }
            }
        }
        if let Some(arm_armature) = &arm.armature {
            for (d, v) in dofs.iter().zip(&arm_armature.node) {
                let name = model.dof_names()[*d].clone();
                plan.armature.retain(|(j, _)| *j != name);
                plan.armature.push((name, *v));
            }
        }
    }
    plan
}
