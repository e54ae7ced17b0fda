//! The joints a script drives over ROS 2 (its arms' joints, nothing else) and the effort
//! command mapping built from them: one topic in script order, an explicit order, or one topic
//! per arm.

use super::config::{BAD_CONFIG, CommandMapping, DEFAULT_EFFORT_TOPIC, EffortController};
use crate::compile::schedule::Schedule;
use crate::diagnostics::Diagnostic;

/// The driven joints: the script's arms' joints, arm by arm in script order, each arm's in
/// chain order (base to tip), a joint shared by two arms once.
#[derive(Clone, Debug, PartialEq)]
pub struct Driven {
    pub names: Vec<String>,
    /// Model degree of freedom of each of `names`.
    pub dofs: Vec<usize>,
    /// Each arm's name and joints (empty when the joints do not come from arms).
    pub arms: Vec<(String, Vec<String>)>,
}

impl Driven {
    /// The arms' names, comma-separated (for diagnostics that list them).
    pub fn arm_list(&self) -> String {
        self.arms
            .iter()
            .map(|(a, _)| a.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The joints of `schedule`'s arms; `dof_names` is the model's DOF order. A script without
    /// arms drives every DOF.
    pub fn of_schedule(schedule: &Schedule, dof_names: &[String]) -> Driven {
        if schedule.arms.is_empty() {
            return Driven::all(dof_names);
        }
        let mut d = Driven {
            names: Vec::new(),
            dofs: Vec::new(),
            arms: Vec::with_capacity(schedule.arms.len()),
        };
        for arm in &schedule.arms {
            let mut joints = Vec::with_capacity(arm.chain.dofs().len());
            for &dof in arm.chain.dofs() {
                let Some(name) = dof_names.get(dof) else {
                    continue;
                };
                joints.push(name.clone());
                if !d.dofs.contains(&dof) {
                    d.dofs.push(dof);
                    d.names.push(name.clone());
                }
            }
            d.arms.push((arm.name.clone(), joints));
        }
        d
    }

    /// Every DOF of the model, in model order, with no arms.
    pub fn all(dof_names: &[String]) -> Driven {
        Driven {
            names: dof_names.to_vec(),
            dofs: (0..dof_names.len()).collect(),
            arms: Vec::new(),
        }
    }
}

fn bad(message: String, help: &str) -> Diagnostic {
    Diagnostic::error(BAD_CONFIG, message).with_help(help.to_string())
}

/// The effort mapping for `driven` from the `--effort-topic` values (`TOPIC` for the whole
/// robot, or `ARM=TOPIC` once per arm; none: the default topic) and an explicit joint order
/// (`--effort-joints`, single topic only). Every name must be a driven joint.
pub fn effort_mapping(
    driven: &Driven,
    topics: &[String],
    order: Option<&[String]>,
) -> Result<CommandMapping, Diagnostic> {
    let per_arm: Vec<(&str, &str)> = topics
        .iter()
        .filter_map(|t| t.split_once('='))
        .map(|(a, t)| (a.trim(), t.trim()))
        .collect();
    if per_arm.is_empty() {
        if topics.len() > 1 {
            return Err(bad(
                format!("{} effort topics are given without arms", topics.len()),
                "give one --effort-topic TOPIC for the whole robot, or --effort-topic ARM=TOPIC once per arm",
            ));
        }
        let topic = topics.first().map_or(DEFAULT_EFFORT_TOPIC, |t| t.trim());
        let joint_order = match order {
            Some(order) => {
                check_order(driven, order)?;
                order.to_vec()
            }
            None => driven.names.clone(),
        };
        return Ok(CommandMapping::Effort {
            controllers: vec![EffortController {
                topic: topic.to_string(),
                joint_order,
            }],
        });
    }
    if per_arm.len() != topics.len() {
        return Err(bad(
            "--effort-topic mixes TOPIC and ARM=TOPIC".into(),
            "with one topic per arm, give every one as ARM=TOPIC",
        ));
    }
    if order.is_some() {
        return Err(bad(
            "--effort-joints gives one order for one topic, but the effort topics are per arm"
                .into(),
            "with --effort-topic ARM=TOPIC each arm's command holds its joints in chain order; drop --effort-joints",
        ));
    }
    let mut controllers = Vec::with_capacity(per_arm.len());
    for (arm, topic) in &per_arm {
        let Some((_, joints)) = driven.arms.iter().find(|(a, _)| a == arm) else {
            return Err(bad(
                format!("--effort-topic names arm `{arm}`, which the script does not have"),
                &format!("the script's arms are: {}", driven.arm_list()),
            ));
        };
        if per_arm.iter().filter(|(a, _)| a == arm).count() > 1 {
            return Err(bad(
                format!("--effort-topic gives arm `{arm}` more than one topic"),
                "give each arm one topic",
            ));
        }
        controllers.push(EffortController {
            topic: topic.to_string(),
            joint_order: joints.clone(),
        });
    }
    if let Some((arm, _)) = driven
        .arms
        .iter()
        .find(|(a, _)| !per_arm.iter().any(|(p, _)| p == a))
    {
        return Err(bad(
            format!("arm `{arm}` has no effort topic"),
            "with one topic per arm, give --effort-topic ARM=TOPIC for every arm",
        ));
    }
    Ok(CommandMapping::Effort { controllers })
}

/// Every name of `order` is a driven joint, and every driven joint is named once.
fn check_order(driven: &Driven, order: &[String]) -> Result<(), Diagnostic> {
    let list = driven.names.join(", ");
    for (k, name) in order.iter().enumerate() {
        if !driven.names.contains(name) {
            return Err(bad(
                format!("--effort-joints names `{name}`, which no arm of the script has"),
                &format!("the arms drive: {list}"),
            ));
        }
        if order[..k].contains(name) {
            return Err(bad(
                format!("--effort-joints names `{name}` twice"),
                "name each joint once, in the controller's `joints` order",
            ));
        }
    }
    if let Some(missing) = driven.names.iter().find(|n| !order.contains(n)) {
        return Err(bad(
            format!("--effort-joints leaves out `{missing}`, which an arm drives"),
            &format!("list every driven joint once: {list}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    fn two_arms() -> Driven {
        Driven {
            names: names(&["l1", "l2", "r1"]),
            dofs: vec![3, 4, 0],
            arms: vec![
                ("left".into(), names(&["l1", "l2"])),
                ("right".into(), names(&["r1"])),
            ],
        }
    }

    #[test]
    fn issue_13_default_explicit_and_per_arm_effort_mappings() {
        let d = two_arms();
        let m = effort_mapping(&d, &[], None).expect("default");
        assert_eq!(
            m.topics(),
            [(DEFAULT_EFFORT_TOPIC.to_string(), names(&["l1", "l2", "r1"]))]
        );
        let order = names(&["r1", "l2", "l1"]);
        let m = effort_mapping(&d, &names(&["/arm/commands"]), Some(&order)).expect("order");
        assert_eq!(m.topics(), [("/arm/commands".to_string(), order)]);
        let m = effort_mapping(&d, &names(&["right=/r/commands", "left=/l/commands"]), None)
            .expect("per arm");
        assert_eq!(
            m.topics(),
            [
                ("/r/commands".to_string(), names(&["r1"])),
                ("/l/commands".to_string(), names(&["l1", "l2"]))
            ]
        );
    }

    #[test]
    fn issue_13_bad_effort_mappings_are_diagnostics() {
        let d = two_arms();
        let err = |topics: &[&str], order: Option<&[&str]>| {
            let order = order.map(names);
            let e =
                effort_mapping(&d, &names(topics), order.as_deref()).expect_err("must be refused");
            assert_eq!(e.code, BAD_CONFIG);
            assert!(e.help.is_some());
            e.message
        };
        assert!(err(&[], Some(&["l1", "l2", "finger"])).contains("`finger`, which no arm"));
        assert!(err(&[], Some(&["l1", "l2"])).contains("leaves out `r1`"));
        assert!(err(&[], Some(&["l1", "l1", "l2", "r1"])).contains("twice"));
        assert!(err(&["left=/l"], None).contains("arm `right` has no effort topic"));
        assert!(err(&["left=/l", "head=/h"], None).contains("arm `head`"));
        assert!(err(&["left=/l", "/r"], None).contains("mixes"));
        assert!(err(&["left=/l", "right=/r"], Some(&["l1"])).contains("per arm"));
        // Two arms claiming one topic: the configuration's check refuses it.
        let m = effort_mapping(&d, &names(&["left=/c", "right=/c"]), None).expect("parsed");
        let mut cfg = super::super::BridgeConfig::new(d.names.clone());
        cfg.commands = m;
        assert!(cfg.validate().is_err());
    }
}
