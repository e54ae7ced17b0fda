//! Resolving the robot block's `bridge ros2 { ... }`: each setting's value, ROS topic names,
//! joints against the model and the arms, and topics claimed twice.

use super::{Resolver, closest};
use crate::check::lints::bad_bridge::{BadBridge, SETTINGS};
use crate::check::lints::duplicate_name::DuplicateName;
use crate::check::lints::invalid_value::InvalidValue;
use crate::check::program::{Arm, BridgeSettings};
use crate::check::units::Dim;
use crate::check::value::Value;
use crate::rules::{enclave_problem, topic_problem};
use crate::span::{Span, Spanned};
use crate::syntax::ast::{self, Expr};

/// The settings that are written once per arm (`SETTING ARM = VALUE`).
const PER_ARM: &[&str] = &["wrench_topic", "gripper_action", "grasp_action"];
/// The settings that may be given either way.
const EITHER: &[&str] = &["effort_topic"];
/// The settings that may be given more than once.
const REPEATABLE: &[&str] = &["require_joint"];

/// Where each checked topic was claimed, to report a second claim.
#[derive(Default)]
struct Claims(Vec<(String, Span)>);

impl Claims {
    fn first(&self, topic: &str) -> Option<Span> {
        self.0.iter().find(|(t, _)| t == topic).map(|(_, s)| *s)
    }
}

impl Resolver<'_> {
    /// The first `bridge` block's settings (a second block is reported).
    pub(super) fn bridge(
        &mut self,
        decls: &[Spanned<ast::BridgeDecl>],
        arms: &[Arm],
    ) -> Option<BridgeSettings> {
        let first = decls.first()?;
        for extra in &decls[1..] {
            let d = DuplicateName::Setting {
                what: "`bridge ros2 { ... }`",
                first: first.span,
            }
            .diag(extra.span);
            self.push(d);
        }
        if first.node.kind.node != "ros2" {
            let d = BadBridge::Kind {
                kind: &first.node.kind.node,
            }
            .diag(first.node.kind.span);
            self.push(d);
            return None;
        }
        let mut out = BridgeSettings {
            span: first.span,
            ..BridgeSettings::default()
        };
        let mut seen: Vec<(String, Option<String>, Span)> = Vec::new();
        let mut claims = Claims::default();
        let mut joints_span = None;
        let mut enclave_span = None;
        for s in &first.node.settings {
            let name = s.node.name.node.as_str();
            if !SETTINGS.contains(&name) {
                let d = BadBridge::Setting {
                    name,
                    suggestion: closest(name, SETTINGS.iter().copied()),
                }
                .diag(s.node.name.span);
                self.push(d);
                continue;
            }
            let per_arm = s.node.arm.is_some();
            if per_arm != PER_ARM.contains(&name) && !EITHER.contains(&name) {
                let d = BadBridge::ArmForm { name, per_arm }.diag(s.span);
                self.push(d);
                continue;
            }
            let arm = s.node.arm.as_ref().map(|a| a.node.clone());
            if !REPEATABLE.contains(&name)
                && let Some((_, _, first)) = seen.iter().find(|(n, a, _)| n == name && *a == arm)
            {
                let what = match &arm {
                    Some(a) => format!("`{name}` of arm `{a}`"),
                    None => format!("`{name}`"),
                };
                let d = DuplicateName::Setting {
                    what: &what,
                    first: *first,
                }
                .diag(s.span);
                self.push(d);
                continue;
            }
            seen.push((name.to_string(), arm.clone(), s.span));
            if let Some(a) = &s.node.arm
                && self.arm_name(a).is_none()
            {
                continue;
            }
            if name == "effort_joints" {
                joints_span = Some(s.node.value.span);
            }
            if name == "enclave" {
                enclave_span = Some(s.span);
            }
            self.bridge_setting(&mut out, &mut claims, &s.node, arms);
        }
        self.bridge_mapping(&out, first.span, joints_span, arms);
        if out.enclave.is_some() && out.keystore.is_none() {
            let span = enclave_span.unwrap_or(first.span);
            let d = BadBridge::EnclaveWithoutKeystore.diag(span);
            self.push(d);
        }
        Some(out)
    }

    /// One setting's value into `out`.
    fn bridge_setting(
        &mut self,
        out: &mut BridgeSettings,
        claims: &mut Claims,
        s: &ast::BridgeSetting,
        arms: &[Arm],
    ) {
        let v = &s.value;
        let arm = s.arm.as_ref().map(|a| a.node.clone());
        match s.name.node.as_str() {
            "domain" => {
                if let Some(x) = self.scalar(v, Dim::NONE, "the DDS domain") {
                    if x.fract() == 0.0 && (0.0..=232.0).contains(&x) {
                        out.domain = Some(x as u16);
                    } else {
                        let d = InvalidValue::Bound {
                            what: "the DDS domain",
                            want: "a whole number from 0 to 232",
                        }
                        .diag(v.span);
                        self.push(d);
                    }
                }
            }
            "commands" => {
                out.commands = self.word(v, &["effort", "baxter"], "`commands`");
            }
            "clock" => out.clock = self.word(v, &["wall", "sim"], "`clock`"),
            "state_topic" => out.state_topic = self.topic(v, claims),
            "effort_topic" => {
                if let Some(t) = self.topic(v, claims) {
                    match arm {
                        Some(a) => out.arm_effort_topics.push((a, t)),
                        None => out.effort_topic = Some(t),
                    }
                }
            }
            "wrench_topic" => {
                if let (Some(t), Some(a)) = (self.topic(v, claims), arm) {
                    out.wrench_topics.push((a, t));
                }
            }
            "effort_joints" => {
                if let Some(list) = self.joint_names(v, "`effort_joints`") {
                    self.check_effort_joints(&list, arms);
                    out.effort_joints = Some(list.into_iter().map(|j| j.node).collect());
                }
            }
            "require_joint" => {
                if let Some(list) = self.joint_names(v, "`require_joint`") {
                    out.require_joints.extend(list.into_iter().map(|j| j.node));
                }
            }
            "keystore" => out.keystore = self.bridge_string(v, "the keystore", "a quoted folder"),
            "enclave" => {
                out.enclave = self
                    .bridge_string(v, "the enclave", "a quoted enclave path such as \"/imp\"")
                    .filter(|e| match enclave_problem(e) {
                        None => true,
                        Some(why) => {
                            let d = BadBridge::Enclave { enclave: e, why }.diag(v.span);
                            self.push(d);
                            false
                        }
                    });
            }
            "gripper_action" | "grasp_action" => {
                if let Some(a) = &arm
                    && out.gripper_actions.iter().any(|g| g.0 == *a)
                {
                    let d = BadBridge::GripperTwice { arm: a }.diag(s.name.span);
                    self.push(d);
                } else if let (Some(t), Some(a)) = (self.topic(v, claims), arm) {
                    let grasp = s.name.node == "grasp_action";
                    out.gripper_actions.push((a, t, grasp));
                }
            }
            "gripper_timeout" => {
                out.gripper_timeout_s = self.bridge_time(v, "the gripper timeout", false)
            }
            "grasp_epsilon" => {
                if let Some(x) = self.scalar(v, Dim::LENGTH, "the grasp epsilon") {
                    if x >= 0.0 && x.is_finite() {
                        out.grasp_epsilon = Some(x);
                    } else {
                        let d = InvalidValue::Bound {
                            what: "the grasp epsilon",
                            want: "zero or more",
                        }
                        .diag(v.span);
                        self.push(d);
                    }
                }
            }
            "gripper_position" => {
                out.gripper_position = self.word(v, &["width", "half_width"], "`gripper_position`")
            }
            "rmw" => out.rmw = self.word(v, &["cyclonedds", "fastrtps"], "`rmw`"),
            "watchdog" => out.watchdog_s = self.bridge_time(v, "the watchdog", false),
            "hold_controller" => {
                out.hold_controller = self.bridge_string(
                    v,
                    "the hold controller",
                    "a quoted controller name such as \"joint_hold_controller\"",
                )
            }
            "switch_timeout" => {
                out.switch_timeout_s = self.bridge_time(v, "the switch timeout", false)
            }
            "max_state_age" => {
                out.max_state_age_s = self.bridge_time(v, "the largest state age", true)
            }
            _ => {
                // "start_tolerance", the last one SETTINGS knows.
                if let Some(x) = self.scalar(v, Dim::ANGLE, "the start tolerance") {
                    if x >= 0.0 && x.is_finite() {
                        out.start_tolerance = Some(x);
                    } else {
                        let d = InvalidValue::Bound {
                            what: "the start tolerance",
                            want: "zero or more",
                        }
                        .diag(v.span);
                        self.push(d);
                    }
                }
            }
        }
    }

    /// A quoted string setting (`want` describes it in the type error).
    fn bridge_string(&mut self, v: &Spanned<Expr>, what: &str, want: &str) -> Option<String> {
        match self.eval(v) {
            Value::Str(t) if !t.trim().is_empty() => Some(t),
            Value::Bad => None,
            other => {
                self.expected(v.span, what, want, &other);
                None
            }
        }
    }

    /// A duration setting: positive (or zero when `zero_ok`).
    fn bridge_time(&mut self, v: &Spanned<Expr>, what: &str, zero_ok: bool) -> Option<f64> {
        let x = self.scalar(v, Dim::TIME, what)?;
        if x.is_finite() && (x > 0.0 || (zero_ok && x == 0.0)) {
            return Some(x);
        }
        let want = if zero_ok { "zero or more" } else { "positive" };
        let d = InvalidValue::Bound { what, want }.diag(v.span);
        self.push(d);
        None
    }

    /// A quoted topic name, checked to be a ROS 2 name and not claimed before.
    fn topic(&mut self, v: &Spanned<Expr>, claims: &mut Claims) -> Option<String> {
        let t = match self.eval(v) {
            Value::Str(t) => t,
            Value::Bad => return None,
            other => {
                self.expected(v.span, "a topic", "a quoted topic name", &other);
                return None;
            }
        };
        if let Some(why) = topic_problem(&t) {
            let d = BadBridge::Topic { topic: &t, why }.diag(v.span);
            self.push(d);
            return None;
        }
        let full = if t.starts_with('/') {
            t.clone()
        } else {
            format!("/{t}")
        };
        if let Some(first) = claims.first(&full) {
            let d = BadBridge::TopicTwice { topic: &t, first }.diag(v.span);
            self.push(d);
            return None;
        }
        claims.0.push((full, v.span));
        Some(t)
    }

    /// A quoted joint name or a list of them, each a joint of the model (when loaded).
    fn joint_names(&mut self, v: &Spanned<Expr>, what: &str) -> Option<Vec<Spanned<String>>> {
        let items: Vec<Spanned<Expr>> = match &v.node {
            Expr::Vector { items, unit: None } => items.clone(),
            _ => vec![v.clone()],
        };
        let mut out = Vec::with_capacity(items.len());
        for item in &items {
            match self.eval(item) {
                Value::Str(j) => out.push(Spanned::new(j, item.span)),
                Value::Bad => return None,
                other => {
                    self.expected(item.span, what, "quoted joint names", &other);
                    return None;
                }
            }
        }
        if let Some(m) = self.model {
            for j in &out {
                if !m.has_joint(&j.node) {
                    let d = BadBridge::Joint {
                        joint: &j.node,
                        suggestion: closest(&j.node, m.dof_names().iter().map(String::as_str)),
                    }
                    .diag(j.span);
                    self.push(d);
                }
            }
        }
        Some(out)
    }

    /// `effort_joints`: each a driven joint, once (missing ones are reported by
    /// [`Resolver::bridge_mapping`]).
    fn check_effort_joints(&mut self, list: &[Spanned<String>], arms: &[Arm]) {
        let driven = |j: &str| arms.iter().any(|a| a.joints.iter().any(|x| x == j));
        let known = arms.iter().any(|a| !a.joints.is_empty());
        for (k, j) in list.iter().enumerate() {
            if list[..k].iter().any(|o| o.node == j.node) {
                let d = BadBridge::JointTwice { joint: &j.node }.diag(j.span);
                self.push(d);
            } else if known && !driven(&j.node) && self.model.is_some_and(|m| m.has_joint(&j.node))
            {
                let d = BadBridge::NotDriven { joint: &j.node }.diag(j.span);
                self.push(d);
            }
        }
    }

    /// The effort command mapping as a whole: one topic or one per arm, every driven joint in
    /// `effort_joints`, nothing for a Baxter.
    fn bridge_mapping(
        &mut self,
        out: &BridgeSettings,
        span: Span,
        joints_span: Option<Span>,
        arms: &[Arm],
    ) {
        let why = if out.commands.as_deref() == Some("baxter")
            && (out.effort_topic.is_some()
                || !out.arm_effort_topics.is_empty()
                || out.effort_joints.is_some())
        {
            Some("`commands baxter` takes no `effort_topic` or `effort_joints` (Baxter's limbs are commanded by joint name)".to_string())
        } else if out.effort_topic.is_some() && !out.arm_effort_topics.is_empty() {
            Some("`effort_topic` is given both for the whole robot and per arm".to_string())
        } else if !out.arm_effort_topics.is_empty() && out.effort_joints.is_some() {
            Some("`effort_joints` orders one command, but the effort topics are per arm (each arm's command holds its joints in chain order)".to_string())
        } else if !out.arm_effort_topics.is_empty() {
            arms.iter()
                .find(|a| !out.arm_effort_topics.iter().any(|(n, _)| *n == a.name.node))
                .map(|a| format!("arm `{}` has no `effort_topic`", a.name.node))
        } else {
            None
        };
        if let Some(why) = why {
            let d = BadBridge::Mapping { why: &why }.diag(span);
            self.push(d);
            return;
        }
        let Some(order) = &out.effort_joints else {
            return;
        };
        let mut missing: Vec<String> = Vec::new();
        for a in arms {
            for j in &a.joints {
                if !order.contains(j) && !missing.contains(j) {
                    missing.push(j.clone());
                }
            }
        }
        if !missing.is_empty() {
            let list: Vec<String> = missing.iter().map(|j| format!("`{j}`")).collect();
            let d = BadBridge::MissingJoints {
                missing: &list.join(", "),
            }
            .diag(joints_span.unwrap_or(span));
            self.push(d);
        }
    }
}
