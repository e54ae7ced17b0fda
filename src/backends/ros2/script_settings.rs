//! The script's `bridge ros2 { ... }` block applied to the backend's settings (command-line
//! flags are applied after it, so they override it).

use crate::backends::ros2::gripper_action::{GripperActionConfig, GripperKind};
use crate::backends::ros2_backend::{CommandKind, Ros2Settings};
use crate::compile::bridge::BridgePlan;
use ros2_client::ServiceMapping;

impl Ros2Settings {
    /// The settings a script's `bridge ros2` block gives; the others stay as they are.
    pub fn apply_plan(&mut self, plan: &BridgePlan) {
        if let Some(d) = plan.domain {
            self.domain_id = Some(d);
        }
        if let Some(baxter) = plan.baxter {
            self.commands = if baxter {
                CommandKind::Baxter
            } else {
                CommandKind::Effort
            };
            if baxter {
                self.state_topic = "/robot/joint_states".into();
            }
        }
        if let Some(t) = &plan.state_topic {
            self.state_topic = t.clone();
        }
        if !plan.effort_topics.is_empty() {
            self.effort_topics = plan
                .effort_topics
                .iter()
                .map(|(arm, topic)| match arm {
                    Some(a) => format!("{a}={topic}"),
                    None => topic.clone(),
                })
                .collect();
        }
        if let Some(order) = &plan.effort_joints {
            self.effort_joints = Some(order.clone());
        }
        for (arm, topic) in &plan.wrench_topics {
            self.set_wrench_topic(arm, topic);
        }
        if let Some(w) = plan.watchdog {
            self.watchdog = w;
        }
        if let Some(age) = plan.max_state_age {
            self.max_state_age = (!age.is_zero()).then_some(age);
        }
        if let Some(tol) = plan.start_tolerance {
            self.start_tolerance = tol;
        }
        if let Some(k) = &plan.keystore {
            self.keystore = Some(k.into());
        }
        if let Some(sim) = plan.sim_clock {
            self.sim_time = sim;
        }
        if let Some(c) = &plan.hold_controller {
            self.hold_controller = Some(c.clone());
        }
        if let Some(t) = plan.switch_timeout {
            self.switch_timeout = t;
        }
        if let Some(e) = &plan.enclave {
            self.enclave = Some(e.clone());
        }
        for (arm, action, grasp) in &plan.gripper_actions {
            self.gripper_actions.retain(|g| g.arm != *arm);
            self.gripper_actions.push(GripperActionConfig {
                arm: arm.clone(),
                action: action.clone(),
                kind: if *grasp {
                    GripperKind::FrankaGrasp
                } else {
                    GripperKind::Command
                },
            });
        }
        let g = &mut self.gripper_options;
        if let Some(t) = plan.gripper_timeout {
            g.goal_timeout = t;
        }
        if let Some(e) = plan.grasp_epsilon {
            g.grasp_epsilon = e;
        }
        if let Some(h) = plan.gripper_half_width {
            g.half_width = h;
        }
        if let Some(f) = plan.rmw_fastrtps {
            g.mapping = if f {
                ServiceMapping::Enhanced
            } else {
                ServiceMapping::Cyclone
            };
        }
        for j in &plan.require_joints {
            if !self.require_joints.contains(j) {
                self.require_joints.push(j.clone());
            }
        }
    }

    /// Sets arm `arm`'s force/torque topic (`ARM=TOPIC` in `wrench_topics`), replacing one
    /// given before for the same arm.
    pub fn set_wrench_topic(&mut self, arm: &str, topic: &str) {
        self.wrench_topics
            .retain(|w| w.split_once('=').is_none_or(|(a, _)| a.trim() != arm));
        self.wrench_topics.push(format!("{arm}={topic}"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn issue_13_the_block_sets_only_what_it_writes() {
        let mut s = Ros2Settings::default();
        let plan = BridgePlan {
            domain: Some(9),
            state_topic: Some("/panda/joint_states".into()),
            effort_topics: vec![(Some("hand".into()), "/hand/commands".into())],
            wrench_topics: vec![("hand".into(), "/ft".into())],
            max_state_age: Some(Duration::ZERO),
            require_joints: vec!["panda_finger_joint1".into()],
            sim_clock: Some(true),
            gripper_actions: vec![("hand".into(), "/panda_gripper/grasp".into(), true)],
            gripper_timeout: Some(Duration::from_millis(500)),
            rmw_fastrtps: Some(true),
            hold_controller: Some("joint_hold_controller".into()),
            switch_timeout: Some(Duration::from_millis(300)),
            ..BridgePlan::default()
        };
        assert!(!s.sim_time);
        assert_eq!(s.hold_controller, None);
        s.apply_plan(&plan);
        assert!(s.sim_time);
        assert_eq!(s.domain_id, Some(9));
        assert_eq!(s.state_topic, "/panda/joint_states");
        assert_eq!(s.effort_topics, ["hand=/hand/commands"]);
        assert_eq!(s.wrench_topics, ["hand=/ft"]);
        assert_eq!(s.max_state_age, None);
        assert_eq!(s.watchdog, Ros2Settings::default().watchdog);
        assert_eq!(s.require_joints, ["panda_finger_joint1"]);
        assert_eq!(s.gripper_actions[0].kind, GripperKind::FrankaGrasp);
        assert_eq!(s.gripper_actions[0].action, "/panda_gripper/grasp");
        assert_eq!(s.gripper_options.goal_timeout, Duration::from_millis(500));
        assert_eq!(s.gripper_options.mapping, ServiceMapping::Enhanced);
        assert!(!s.gripper_options.half_width);
        assert_eq!(s.hold_controller.as_deref(), Some("joint_hold_controller"));
        assert_eq!(s.switch_timeout, Duration::from_millis(300));
        s.set_wrench_topic("hand", "/other");
        assert_eq!(s.wrench_topics, ["hand=/other"]);
        let baxter = BridgePlan {
            baxter: Some(true),
            ..BridgePlan::default()
        };
        s.apply_plan(&baxter);
        assert_eq!(s.commands, CommandKind::Baxter);
        assert_eq!(s.state_topic, "/robot/joint_states");
    }
}
