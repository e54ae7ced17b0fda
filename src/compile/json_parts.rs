//! Plain-JSON forms of the schedule's parts (references, conditions, actions, limits, probes and
//! scene objects) for `imp compile --emit json`: named fields, numbers and arrays, never Rust
//! `Debug` text, with arms, elements, objects and probes named as in the script.

use super::schedule::{RefPlan, Schedule};
use crate::check::program::{
    Action, Condition, Contactor, ForceComponent, JointRef, Limit, LimitKind, LimitTarget,
    LimitValue, MoveTarget, ObjectKind, Outcome, Pose, PoseRef, ProbeKind, Reaction, RefBase,
    Timing, Trigger,
};
use crate::control::{Clamp3, FrameSpec, TorqueClamp, WrenchLimit};
use nalgebra::{DMatrix, Vector3};
use serde_json::{Value, json};

fn v3(v: &Vector3<f64>) -> Value {
    json!([v.x, v.y, v.z])
}

fn mat(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

/// The JSON name of a vector component (`x`, `norm`, ...).
pub fn component_name(c: ForceComponent) -> &'static str {
    match c {
        ForceComponent::X => "x",
        ForceComponent::Y => "y",
        ForceComponent::Z => "z",
        ForceComponent::Normal => "normal",
        ForceComponent::Tangential => "tangential",
        ForceComponent::Norm => "norm",
    }
}

fn pose(p: &Pose) -> Value {
    let q = p.orientation.quaternion();
    json!({"position": v3(&p.position), "orientation_xyzw": [q.i, q.j, q.k, q.w]})
}

/// A clamp on a 3-vector.
pub fn clamp3(c: &Clamp3) -> Value {
    match c {
        Clamp3::Norm(n) => json!({"norm": n}),
        Clamp3::PerAxis(a) => json!({"per_axis": a}),
    }
}

/// A frame slot with its limits; `force_step_per_tick` appears only when a force-rate limit
/// is in force.
pub fn frame(f: &FrameSpec) -> Value {
    let mut v = json!({"frame": f.name, "limit": f.limit.as_ref().map(wrench_limit)});
    if let (Some(step), Some(map)) = (&f.force_step, v.as_object_mut()) {
        map.insert("force_step_per_tick".into(), clamp3(step));
    }
    v
}

/// A force/torque limit on a frame.
pub fn wrench_limit(w: &WrenchLimit) -> Value {
    json!({
        "force": w.force.as_ref().map(clamp3),
        "torque": w.torque.as_ref().map(clamp3),
    })
}

/// A clamp on the joint-torque vector.
pub fn torque_clamp(c: &TorqueClamp) -> Value {
    match c {
        TorqueClamp::Norm(n) => json!({"norm": n}),
        TorqueClamp::PerAxis(a) => json!({"per_axis": a}),
    }
}

fn limit_value(v: &LimitValue) -> Value {
    match v {
        LimitValue::Norm(n) => json!({"norm": n}),
        LimitValue::PerAxis(a) => json!({"per_axis": a.iter().collect::<Vec<_>>()}),
    }
}

fn limit_kind(k: LimitKind) -> &'static str {
    match k {
        LimitKind::Force => "force",
        LimitKind::Torque => "torque",
        LimitKind::JointTorque => "joint_torque",
        LimitKind::JointTorqueRate => "joint_torque_rate",
        LimitKind::ForceRate => "force_rate",
    }
}

impl Schedule {
    fn arm_name(&self, a: usize) -> Value {
        self.arms.get(a).map_or(Value::Null, |x| json!(x.name))
    }

    fn input_name(&self, i: usize) -> Value {
        self.inputs
            .get(i)
            .map_or(Value::Null, |x| json!(x.name.node))
    }

    fn capture_name(&self, c: usize) -> Value {
        self.captures
            .get(c)
            .map_or(Value::Null, |x| json!(x.name.node))
    }

    fn element_name(&self, e: usize) -> Value {
        self.elements.get(e).map_or(Value::Null, |x| json!(x.name))
    }

    fn object_name(&self, o: usize) -> Value {
        self.objects
            .get(o)
            .map_or(Value::Null, |x| json!(x.name.node))
    }

    fn probe_name(&self, p: usize) -> Value {
        self.probes
            .get(p)
            .map_or(Value::Null, |x| json!(x.name.node))
    }

    fn pose_ref(&self, r: &PoseRef) -> Value {
        let base = match &r.base {
            RefBase::Fixed(p) => json!({"kind": "fixed", "pose": pose(p)}),
            RefBase::Start => json!({"kind": "start"}),
            RefBase::Element(e) => json!({"kind": "element", "element": self.element_name(e.0)}),
            RefBase::ObjectPoint { object, index } => {
                json!({"kind": "object_point", "object": self.object_name(object.0), "index": index})
            }
            RefBase::Capture {
                capture,
                position_only,
            } => json!({
                "kind": "capture",
                "capture": self.capture_name(capture.0),
                "position_only": position_only,
            }),
            RefBase::Input {
                input,
                position_only,
            } => json!({
                "kind": "input",
                "input": self.input_name(input.0),
                "position_only": position_only,
            }),
        };
        json!({"base": base, "offset_m": v3(&r.offset)})
    }

    /// An element's reference plan.
    pub(super) fn ref_json(&self, r: &RefPlan) -> Value {
        match r {
            RefPlan::Pose(p) => json!({"space": "cartesian", "pose": self.pose_ref(p)}),
            RefPlan::Joint(JointRef::Start) => json!({"space": "joint", "start": true}),
            RefPlan::Joint(JointRef::Fixed(q)) => {
                json!({"space": "joint", "angles_rad": q.iter().collect::<Vec<_>>()})
            }
            RefPlan::None => Value::Null,
        }
    }

    /// A condition, with named probes and elements.
    pub(super) fn condition_json(&self, c: &Condition) -> Value {
        match c {
            Condition::Any(cs) => json!({
                "any": cs.iter().map(|c| self.condition_json(&c.node)).collect::<Vec<_>>()
            }),
            Condition::All(cs) => json!({
                "all": cs.iter().map(|c| self.condition_json(&c.node)).collect::<Vec<_>>()
            }),
            Condition::Not(c) => json!({"not": self.condition_json(&c.node)}),
            Condition::Time(t) => json!({"time_s": t}),
            Condition::Elapsed(t) => json!({"elapsed_s": t}),
            Condition::Probe {
                probe,
                above,
                threshold,
                relative,
            } => json!({
                "probe": self.probe_name(probe.0),
                "op": if *above { ">" } else { "<" },
                "threshold": threshold,
                "plus_capture": relative.map(|r| json!({
                    "capture": self.capture_name(r.capture.0),
                    "axis": r.axis.map(|i| ["x", "y", "z"][i]),
                })),
            }),
            Condition::Distance { element, within } => {
                json!({"distance": self.element_name(element.0), "within_m": within})
            }
            Condition::Settled {
                element,
                within,
                speed,
            } => json!({
                "settled": self.element_name(element.0),
                "within_m": within,
                "speed_m_s": speed,
            }),
            Condition::InputTrue(i) => json!({"input": self.input_name(i.0)}),
            Condition::InputCompare {
                read,
                above,
                threshold,
            } => json!({
                "input": self.input_name(read.input.0),
                "axis": read.axis.map(|i| ["x", "y", "z"][i]),
                "op": if *above { ">" } else { "<" },
                "threshold": threshold,
            }),
            Condition::Stale(i) => json!({"stale": self.input_name(i.0)}),
        }
    }

    /// What follows a phase or a reaction.
    pub(super) fn outcome_json(&self, o: &Outcome) -> Value {
        match o {
            Outcome::Goto(k) => {
                json!({"goto": self.phases.get(*k).map(|p| p.name.clone())})
            }
            Outcome::Succeed => json!({"succeed": true}),
            Outcome::Fail(m) => json!({"fail": m}),
        }
    }

    /// A `when`, `on timeout` or `on done` statement.
    pub(super) fn reaction_json(&self, r: &Reaction, line: usize) -> Value {
        let mut v = match &r.trigger {
            Trigger::When(c) => json!({"when": self.condition_json(&c.node)}),
            Trigger::Timeout => json!({"on": "timeout"}),
            Trigger::Done => json!({"on": "done"}),
        };
        v["line"] = json!(line);
        v["outcome"] = self.outcome_json(&r.outcome);
        v
    }

    fn limit_json(&self, l: &Limit) -> Value {
        let target = match l.target {
            LimitTarget::Sum(a) => json!({"sum": self.arm_name(a.0)}),
            LimitTarget::Element(e) => json!({"element": self.element_name(e.0)}),
            LimitTarget::Arm(a) => json!({"arm": self.arm_name(a.0)}),
        };
        json!({"kind": limit_kind(l.kind), "value": limit_value(&l.value), "on": target})
    }

    fn move_target(&self, t: &MoveTarget) -> Value {
        match t {
            MoveTarget::To(p) => json!({"to": self.pose_ref(p)}),
            MoveTarget::Position(p) => json!({"to_position_m": v3(p)}),
            MoveTarget::By(d) => json!({"by_m": v3(d)}),
            MoveTarget::ByTool(d) => json!({"by_in_tool_m": v3(d)}),
            MoveTarget::Rotate(r) => json!({"rotate_by_quat_xyzw": [r.i, r.j, r.k, r.w]}),
            MoveTarget::Through(ps) => json!({"through_m": ps.iter().map(v3).collect::<Vec<_>>()}),
            MoveTarget::Joints(q) => json!({"to_joints_rad": q.iter().collect::<Vec<_>>()}),
            MoveTarget::JointsThrough(qs) => json!({
                "through_joints_rad": qs.iter().map(|q| q.iter().collect::<Vec<_>>()).collect::<Vec<_>>()
            }),
        }
    }

    /// A phase action, with named elements, arms and objects.
    pub(super) fn action_json(&self, a: &Action) -> Value {
        match a {
            Action::Add(e) => json!({"add": self.element_name(e.0)}),
            Action::Remove(e) => json!({"remove": self.element_name(e.0)}),
            Action::Retune {
                element,
                gains,
                over,
            } => json!({
                "retune": self.element_name(element.0),
                "stiffness": gains.stiffness.as_ref().map(mat),
                "damping": gains.damping.as_ref().map(mat),
                "over_s": over,
            }),
            Action::Move { element, motion } => {
                let (timing, value) = match motion.timing {
                    Timing::Over(t) => ("over_s", json!(t)),
                    Timing::Speed(s) => ("speed", json!(s)),
                    Timing::Instant => ("instant", json!(true)),
                };
                let mut m = json!({
                    "move": self.element_name(element.0),
                    "target": self.move_target(&motion.target),
                    "profile": match motion.profile {
                        crate::check::program::Profile::Linear => "linear",
                        crate::check::program::Profile::MinJerk => "min_jerk",
                    },
                });
                m[timing] = value;
                m
            }
            Action::Oscillate {
                element,
                oscillation: o,
            } => json!({
                "oscillate": self.element_name(element.0),
                "amplitude_m": o.amplitude,
                "frequency_hz": o.frequency,
                "direction": v3(&o.direction),
                "phase_offset_rad": o.phase_offset,
                "ramp_s": o.ramp,
            }),
            Action::Pattern { element, pattern } => match pattern {
                crate::check::program::Pattern::Spiral {
                    radius,
                    turns,
                    duration,
                    u,
                    v,
                } => json!({
                    "spiral": self.element_name(element.0),
                    "radius_m": radius,
                    "turns": turns,
                    "over_s": duration,
                    "plane": [v3(u), v3(v)],
                }),
                crate::check::program::Pattern::Lissajous {
                    amplitude,
                    frequency,
                    u,
                    v,
                } => json!({
                    "lissajous": self.element_name(element.0),
                    "amplitude_m": amplitude,
                    "frequency_hz": frequency,
                    "plane": [v3(u), v3(v)],
                }),
            },
            Action::Grip { arm, close, after } => json!({
                "grip": self.arm_name(arm.0),
                "action": if *close { "close" } else { "open" },
                "after_s": after,
            }),
            Action::GripWidth {
                arm,
                command,
                after,
            } => json!({
                "grip": self.arm_name(arm.0),
                "width_m": command.width,
                "speed_m_s": command.speed,
                "force_n": command.force,
                "after_s": after,
            }),
            Action::Push {
                arm,
                force,
                duration,
                after,
            } => json!({
                "push": self.arm_name(arm.0),
                "force_n": v3(force),
                "for_s": duration,
                "after_s": after,
            }),
            Action::Release { object, arm, after } => json!({
                "release": self.object_name(object.0),
                "from": self.arm_name(arm.0),
                "after_s": after,
            }),
            Action::RemoveObject { object, after } => {
                json!({"remove_object": self.object_name(object.0), "after_s": after})
            }
            Action::Limit(l) => json!({"limit": self.limit_json(l)}),
            Action::Capture { capture, at_start } => json!({
                "capture": self.capture_name(capture.0),
                "when": if *at_start { "start" } else { "end" },
            }),
        }
    }

    fn contactor(&self, c: &Contactor) -> Value {
        match c {
            Contactor::Object(o) => json!({"object": self.object_name(o.0)}),
            Contactor::Link(l) => json!({"link": l}),
        }
    }

    /// What a probe measures.
    pub(super) fn probe_json(&self, k: &ProbeKind) -> Value {
        let arm_probe = |kind: &str, arm: usize, c: Option<ForceComponent>| json!({"kind": kind, "arm": self.arm_name(arm), "component": c.map(component_name)});
        match k {
            ProbeKind::ContactForce { a, b, component } => json!({
                "kind": "contact_force",
                "between": [self.contactor(a), self.contactor(b)],
                "component": component_name(*component),
            }),
            ProbeKind::ClothTension { cloth } => {
                json!({"kind": "cloth_tension", "cloth": self.object_name(cloth.0)})
            }
            ProbeKind::Stroke { arm } => arm_probe("stroke", arm.0, None),
            ProbeKind::TipForce { arm, component } => {
                arm_probe("tip_force", arm.0, Some(*component))
            }
            ProbeKind::TipTorque { arm, component } => {
                arm_probe("tip_torque", arm.0, Some(*component))
            }
            ProbeKind::GripForce { arm, component } => {
                arm_probe("grip_force", arm.0, Some(*component))
            }
            ProbeKind::TipPosition { arm, component } => {
                arm_probe("tip_position", arm.0, Some(*component))
            }
            ProbeKind::JointTorque { arm } => arm_probe("joint_torque", arm.0, None),
            ProbeKind::GripperWidth { arm } => arm_probe("gripper_width", arm.0, None),
            ProbeKind::Grasped { arm } => arm_probe("grasped", arm.0, None),
            ProbeKind::GripFailed { arm } => arm_probe("grip_failed", arm.0, None),
            ProbeKind::JointPosition { arm, joint, .. } => {
                json!({"kind": "joint_position", "arm": self.arm_name(arm.0), "joint": joint})
            }
        }
    }

    /// A scene object's kind and geometry.
    pub(super) fn object_json(&self, k: &ObjectKind) -> Value {
        match k {
            ObjectKind::Table { position, size } => {
                json!({"kind": "table", "position_m": v3(position), "size_m": v3(size)})
            }
            ObjectKind::Shoe {
                on,
                position,
                length,
                width,
                height,
            } => json!({
                "kind": "shoe",
                "on": on.map(|o| self.object_name(o.0)),
                "position_m": v3(position),
                "length_m": length, "width_m": width, "height_m": height,
            }),
            ObjectKind::Cloth {
                position,
                size,
                grid,
                mass,
            } => json!({
                "kind": "cloth", "position_m": v3(position), "size_m": size, "grid": grid,
                "mass_kg": mass,
            }),
            ObjectKind::Box {
                position,
                size,
                mass,
                friction,
            } => json!({
                "kind": "box", "position_m": v3(position), "size_m": v3(size), "mass_kg": mass,
                "friction": friction,
            }),
            ObjectKind::Cylinder {
                position,
                radius,
                height,
                mass,
                friction,
            } => json!({
                "kind": "cylinder", "position_m": v3(position), "radius_m": radius,
                "height_m": height, "mass_kg": mass, "friction": friction,
            }),
            ObjectKind::Plate {
                position,
                size,
                hole,
                radius,
                friction,
            } => json!({
                "kind": "plate", "position_m": v3(position), "size_m": v3(size), "hole_m": hole,
                "radius_m": radius, "friction": friction,
            }),
            ObjectKind::Peg {
                position,
                radius,
                length,
                chamfer,
                mass,
                friction,
            } => json!({
                "kind": "peg", "position_m": v3(position), "radius_m": radius,
                "length_m": length, "chamfer_m": chamfer, "mass_kg": mass, "friction": friction,
            }),
            ObjectKind::Bar {
                between,
                mass,
                length,
                attach_phase,
            } => json!({
                "kind": "bar",
                "between": [self.arm_name(between[0].0), self.arm_name(between[1].0)],
                "mass_kg": mass, "length_m": length,
                "attach_phase": attach_phase.and_then(|k| self.phases.get(k)).map(|p| p.name.clone()),
            }),
        }
    }
}
