//! Resolving `probe` items: the measurement, its arguments and its component.

use super::{Resolver, closest};
use crate::check::lints::invalid_value::InvalidValue;
use crate::check::lints::unknown_frame::{JointProblem, UnknownFrame};
use crate::check::lints::unknown_name::UnknownName;
use crate::check::lints::wrong_length::WrongLength;
use crate::check::program::*;
use crate::check::value::Value;
use crate::span::{Span, Spanned};
use crate::syntax::ast::{self, Expr};

/// The probe functions, their argument counts and the components each has.
const PROBES: &[(&str, usize, &[&str])] = &[
    ("contact_force", 2, FORCE),
    ("tension", 1, &[]),
    ("stroke", 1, &[]),
    ("tip_force", 1, FORCE),
    ("tip_torque", 1, VECTOR),
    ("grip_force", 1, FORCE),
    ("tip_position", 1, VECTOR),
    ("joint_torque", 1, &[]),
    ("joint_position", 2, &[]),
    ("gripper_width", 1, &[]),
    ("grasped", 1, &[]),
    ("grip_failed", 1, &[]),
];
const FORCE: &[&str] = &["x", "y", "z", "normal", "tangential", "norm"];
const VECTOR: &[&str] = &["x", "y", "z", "norm"];

/// The probe functions' names (`tip_force`, `tension`, ...).
pub fn probe_functions() -> impl Iterator<Item = &'static str> {
    PROBES.iter().map(|p| p.0)
}

/// Whether `name` is a probe function such as `tip_force`.
pub(super) fn is_probe_function(name: &str) -> bool {
    PROBES.iter().any(|p| p.0 == name)
}

fn component_of(name: &str) -> Option<ForceComponent> {
    Some(match name {
        "x" => ForceComponent::X,
        "y" => ForceComponent::Y,
        "z" => ForceComponent::Z,
        "normal" => ForceComponent::Normal,
        "tangential" => ForceComponent::Tangential,
        "norm" => ForceComponent::Norm,
        _ => return None,
    })
}

impl Resolver<'_> {
    pub(super) fn probe(
        &mut self,
        p: &ast::ProbeItem,
        span: Span,
        objects: &[SceneObject],
    ) -> Probe {
        let (call, member) = match &p.value.node {
            Expr::Member {
                base,
                name,
                args: None,
            } => (&**base, Some(name)),
            _ => (&p.value, None),
        };
        let kind = self.probe_kind(call, member, objects, &p.value);
        Probe {
            name: p.name.clone(),
            kind: kind.unwrap_or(ProbeKind::TipPosition {
                arm: ArmId(0),
                component: ForceComponent::Norm,
            }),
            span,
        }
    }

    pub(super) fn probe_kind(
        &mut self,
        call: &Spanned<Expr>,
        member: Option<&ast::Name>,
        objects: &[SceneObject],
        whole: &Spanned<Expr>,
    ) -> Option<ProbeKind> {
        let Expr::Call { callee, args, .. } = &call.node else {
            let d = InvalidValue::NotAMeasurement.diag(whole.span);
            self.push(d);
            return None;
        };
        let Some(&(name, want, components)) = PROBES.iter().find(|p| p.0 == callee.node) else {
            let d = UnknownName::Probe { name: &callee.node }.diag(callee.span);
            self.push(d);
            return None;
        };
        if args.len() != want {
            let d = WrongLength::ProbeArgs {
                probe: name,
                want,
                found: args.len(),
            }
            .diag(call.span);
            self.push(d);
            return None;
        }
        // The component: one this probe has, else none at all.
        let component = match member {
            None => ForceComponent::Norm,
            Some(m) if components.is_empty() => {
                let d = InvalidValue::NoComponents { probe: name }.diag(m.span);
                self.push(d);
                return None;
            }
            Some(m) => match component_of(&m.node).filter(|_| components.contains(&&*m.node)) {
                Some(c) => c,
                None => {
                    let options: Vec<String> =
                        components.iter().map(|c| format!("`.{c}`")).collect();
                    let d = InvalidValue::ForceComponent {
                        component: &m.node,
                        probe: name,
                        options: &options.join(", "),
                    }
                    .diag(m.span);
                    self.push(d);
                    return None;
                }
            },
        };
        match name {
            "contact_force" => {
                let a = self.contactor(&args[0]);
                let b = self.contactor(&args[1]);
                Some(ProbeKind::ContactForce {
                    a: a?,
                    b: b?,
                    component,
                })
            }
            "tension" => {
                let c = self.object_of(&args[0])?;
                if !matches!(
                    objects.get(c.0).map(|o| &o.kind),
                    Some(ObjectKind::Cloth { .. })
                ) {
                    let d = InvalidValue::TensionOfNonCloth.diag(args[0].span);
                    self.push(d);
                }
                Some(ProbeKind::ClothTension { cloth: c })
            }
            "joint_position" => {
                let arm = self.arm_of(&args[0]);
                let joint = self.probe_joint(arm, &args[0], &args[1]);
                Some(ProbeKind::JointPosition {
                    arm: arm?,
                    joint: joint?,
                    dof: None,
                })
            }
            _ => {
                let arm = self.arm_of(&args[0])?;
                Some(match name {
                    "stroke" => ProbeKind::Stroke { arm },
                    "tip_force" => ProbeKind::TipForce { arm, component },
                    "tip_torque" => ProbeKind::TipTorque { arm, component },
                    "grip_force" => ProbeKind::GripForce { arm, component },
                    "tip_position" => ProbeKind::TipPosition { arm, component },
                    "gripper_width" => ProbeKind::GripperWidth { arm },
                    "grasped" => ProbeKind::Grasped { arm },
                    "grip_failed" => ProbeKind::GripFailed { arm },
                    _ => ProbeKind::JointTorque { arm },
                })
            }
        }
    }

    /// The quoted joint of `joint_position(ARM, "JOINT")`: a movable joint of the arm's chain
    /// (checked when the model is loaded).
    fn probe_joint(
        &mut self,
        arm: Option<ArmId>,
        arm_e: &Spanned<Expr>,
        e: &Spanned<Expr>,
    ) -> Option<String> {
        let joint = match self.eval(e) {
            Value::Str(j) => j,
            Value::Bad => return None,
            other => {
                self.expected(
                    e.span,
                    "the joint of `joint_position`",
                    "a quoted joint name",
                    &other,
                );
                return None;
            }
        };
        let (Some(m), Some(arm)) = (self.model, arm) else {
            return Some(joint);
        };
        let chain = self.arm_joints.get(arm.0).cloned().unwrap_or_default();
        let problem = if !m.has_joint(&joint) {
            Some(JointProblem::NotInUrdf)
        } else if !chain.is_empty() && !chain.contains(&joint) {
            Some(JointProblem::NotOnChain)
        } else {
            None
        };
        if let Some(problem) = problem {
            let arm_name = match &arm_e.node {
                Expr::Name(n) => n.clone(),
                _ => String::new(),
            };
            let d = UnknownFrame::Joint {
                arm: &arm_name,
                joint: &joint,
                problem,
                suggestion: closest(&joint, chain.iter().map(String::as_str)),
                chain: &chain,
            }
            .diag(e.span);
            self.push(d);
            return None;
        }
        Some(joint)
    }

    /// One side of `contact_force`: a scene object, or a robot link named by its URDF link
    /// name (a name nothing in the script defines, or a string). An arm is refused with a hint.
    fn contactor(&mut self, e: &Spanned<Expr>) -> Option<Contactor> {
        let link = match &e.node {
            Expr::Str(s) => Some(s.clone()),
            Expr::Name(n) if !self.names.contains_key(n) && !self.lets.contains_key(n) => {
                Some(n.clone())
            }
            _ => None,
        };
        if let Some(link) = link {
            return match self.model {
                Some(m) if !m.has_frame(&link) => {
                    let suggestion = closest(&link, m.link_names());
                    let d = UnknownName::Contactor {
                        name: &link,
                        suggestion,
                    }
                    .diag(e.span);
                    self.push(d);
                    None
                }
                _ => Some(Contactor::Link(link)),
            };
        }
        if let Expr::Name(n) = &e.node
            && let Some((crate::check::value::Entity::Arm(_), _)) = self.names.get(n)
        {
            let d = InvalidValue::ArmInContact { arm: n }.diag(e.span);
            self.push(d);
            return None;
        }
        self.object_of(e).map(Contactor::Object)
    }
}
