//! The JSON form of a compiled schedule (`imp compile --emit json`).

use super::schedule::Schedule;
use crate::control::ControllerSpec;
use crate::control::Gains;
use crate::model::Model;
use crate::span::Span;
use nalgebra::DMatrix;

impl Schedule {
    /// A stable, diff-able JSON form of the schedule: every item with the script line it came from.
    pub fn to_json(&self, model: &Model) -> serde_json::Value {
        use serde_json::json;
        // The line in the span's own file (with includes, the joined text holds several).
        let part = |s: Span| {
            self.files
                .iter()
                .rposition(|(start, _)| *start <= s.start as usize)
                .filter(|&k| k > 0)
        };
        let line = |s: Span| match part(s).and_then(|k| self.files.get(k)) {
            Some((start, f)) => crate::span::line_col(&f.text, s.start as usize - start).0,
            None => crate::span::line_col(&self.source.text, s.start as usize).0,
        };
        // The file of an item of an included file (`None`: the script's own).
        let file_of = |s: Span| {
            part(s)
                .and_then(|k| self.files.get(k))
                .map(|(_, f)| f.name.clone())
        };
        let with_file = |mut v: serde_json::Value, s: Span| {
            if let Some(f) = file_of(s) {
                v["file"] = json!(f);
            }
            v
        };
        let mat = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
            (0..m.nrows())
                .map(|r| m.row(r).iter().copied().collect())
                .collect()
        };
        let elements: Vec<serde_json::Value> = self
            .elements
            .iter()
            .zip(self.controllers[0].spec().elements.iter())
            .map(|(p, spec)| {
                let (k, b) = p.initial.gains();
                let mut v = json!({
                    "name": p.name,
                    "line": line(p.span),
                    "kind": spec.kind.kind_name(),
                    "arm": p.arm.map(|a| self.arms[a].name.clone()),
                    "initially_active": p.initially_active,
                    "stiffness": mat(&k),
                    "damping": mat(&b),
                    "reference": self.ref_json(&p.reference),
                });
                // A force element's two gains are its target and admittance: named as such.
                if let Some(f) = p.initial.clone().force_tracking_mut() {
                    v["stiffness"] = serde_json::Value::Null;
                    v["damping"] = serde_json::Value::Null;
                    v["force"] = json!({
                        "drives": self.elements.get(f.element).map(|e| e.name.clone()),
                        "target_n": f.target,
                        "direction": [f.direction.x, f.direction.y, f.direction.z],
                        "admittance_m_per_s_n": f.admittance,
                        "max_speed_m_s": f.max_speed,
                        "max_travel_m": f.max_travel,
                    });
                }
                with_file(v, p.span)
            })
            .collect();
        let spec = self.controllers[0].spec();
        let saturation = |spec: &ControllerSpec| {
            json!({
                "frames": spec.frames.iter().map(super::json_parts::frame).collect::<Vec<_>>(),
                "torque_limit": spec.torque_limit.as_ref().map(super::json_parts::torque_clamp),
                "joint_limits": spec.joint_limits,
                "rate_limit_per_tick": spec.rate_limit.as_ref().map(|r| r.max_step.clone()),
            })
        };
        let phases: Vec<serde_json::Value> = self
            .phases
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let own = self.phase_controller.get(k).copied().unwrap_or(0);
                let before = if k == 0 { 0 } else { self.phase_controller[k - 1] };
                let limits = (own != before).then(|| saturation(self.controllers[own].spec()));
                let mut ph = json!({
                    "name": p.name,
                    "line": line(p.span),
                    "duration_s": p.duration,
                    "until": p.until.as_ref().map(|c| json!({"line": line(c.span), "condition": self.condition_json(&c.node)})),
                    "timeout_s": p.timeout,
                    "actions": p.actions.iter().map(|a| json!({"line": line(a.span), "action": self.action_json(&a.node)})).collect::<Vec<_>>(),
                    "saturation": limits,
                    "reactions": p.reactions.iter().map(|r| self.reaction_json(r, line(r.span))).collect::<Vec<_>>(),
                    "then": p.then.as_ref().map(|t| self.outcome_json(&t.node)),
                });
                // Only phases of `repeat` blocks carry these (other scripts' output is unchanged).
                if let Some(k) = p.pass {
                    ph["pass"] = json!(k);
                }
                // Only phases of parallel blocks carry their branch.
                if let Some(b) = p.branch.and_then(|b| self.branches.get(b)) {
                    ph["branch"] = json!(b.name);
                }
                if let Some(le) = &p.loop_exit {
                    ph["repeat_until"] = json!({
                        "line": line(le.until.span),
                        "condition": self.condition_json(&le.until.node),
                        "exit_to": self.phases.get(le.to).map(|q| q.label.clone()),
                    });
                }
                with_file(ph, p.span)
            })
            .collect();
        let mut out = json!({
            "script": self.source.name,
            "task": self.task_name,
            "rate_hz": self.rate_hz,
            "num_dofs": model.num_dofs(),
            "arms": self.arms.iter().map(|a| with_file(json!({
                "name": a.name,
                "line": line(a.span),
                "base": model.frame(a.chain.base()).name,
                "tip": a.tip,
                "joints": a.chain.dof_names(model),
                "start": self.robot.start_q.as_ref().map(|q| a.chain.dofs().iter().map(|d| q[*d]).collect::<Vec<_>>()),
                "armature": a.chain.dof_names(model).iter().map(|j| {
                    self.robot.armature.iter().find(|(n, _)| n.as_str() == *j).map_or(0.0, |x| x.1)
                }).collect::<Vec<_>>(),
            }), a.span)).collect::<Vec<_>>(),
            "compensate_gravity": self.robot.compensate_gravity,
            "self_collision": self.robot.self_collision,
            "elements": elements,
            "saturation": saturation(spec),
            "phases": phases,
            "captures": self.captures.iter().map(|c| with_file(json!({
                "name": c.name.node,
                "line": line(c.span),
                "measures": match &c.source {
                    crate::check::program::CaptureSource::Pose { arm } => json!({"tip_pose": self.arms.get(arm.0).map(|a| a.name.clone())}),
                    crate::check::program::CaptureSource::Position { arm } => json!({"tip_position": self.arms.get(arm.0).map(|a| a.name.clone())}),
                    crate::check::program::CaptureSource::Probe { probe, .. } => json!({"probe": self.probes.get(probe.0).map(|p| p.name.node.clone())}),
                },
            }), c.span)).collect::<Vec<_>>(),
            "inputs": self.inputs.iter().map(|i| with_file(json!({
                "name": i.name.node,
                "line": line(i.span),
                "type": i.kind.word(),
                "message": i.kind.ros2_type(),
                "topic": i.topic.node,
                "max_age_s": i.max_age,
            }), i.span)).collect::<Vec<_>>(),
            "probes": self.probes.iter().map(|p| with_file(json!({"name": p.name.node, "line": line(p.span), "signal": self.probe_json(&p.kind)}), p.span)).collect::<Vec<_>>(),
            "objects": self.objects.iter().map(|o| with_file(json!({"name": o.name.node, "line": line(o.span), "object": self.object_json(&o.kind)}), o.span)).collect::<Vec<_>>(),
        });
        if let Some(b) = &self.robot.bridge {
            out["bridge"] = b.to_json();
        }
        // Only scripts with guards or parallel blocks carry them.
        if !self.guards.is_empty() {
            out["guards"] = self
                .guards
                .iter()
                .map(|r| self.reaction_json(r, line(r.span)))
                .collect();
        }
        if !self.blocks.is_empty() {
            out["parallel"] = self
                .blocks
                .iter()
                .map(|b| {
                    json!({
                        "race": b.race,
                        "branches": self.branches[b.branches.clone()].iter().map(|br| json!({
                            "name": br.name,
                            "phases": self.phases[br.first..br.end].iter().map(|p| p.label.clone()).collect::<Vec<_>>(),
                        })).collect::<Vec<_>>(),
                    })
                })
                .collect();
        }
        // Only scripts with params carry them (other scripts' output is unchanged).
        if !self.params.is_empty() {
            out["params"] = self
                .params
                .iter()
                .map(|p| {
                    let mut v = p.to_json();
                    v["line"] = json!(line(p.span));
                    with_file(v, p.span)
                })
                .collect();
        }
        out
    }
}
