//! Resolving `probe` items.

use super::Resolver;
use crate::check::lints::invalid_value::InvalidValue;
use crate::check::lints::unknown_name::UnknownName;
use crate::check::lints::wrong_length::WrongLength;
use crate::check::program::*;
use crate::span::Span;
use crate::syntax::ast::{self, Expr};

impl Resolver<'_> {
    pub(super) fn probe(
        &mut self,
        p: &ast::ProbeItem,
        span: Span,
        objects: &[SceneObject],
    ) -> Probe {
        let fallback = ProbeKind::TipPosition { arm: ArmId(0) };
        let (call, component) = match &p.value.node {
            Expr::Member {
                base,
                name,
                args: None,
            } => {
                let c = match name.node.as_str() {
                    "normal" => Some(ForceComponent::Normal),
                    "tangential" => Some(ForceComponent::Tangential),
                    "norm" => Some(ForceComponent::Norm),
                    _ => None,
                };
                if c.is_none() {
                    let d = InvalidValue::ForceComponent {
                        component: &name.node,
                    }
                    .diag(name.span);
                    self.push(d);
                }
                (&**base, c)
            }
            _ => (&p.value, None),
        };
        let kind = match &call.node {
            Expr::Call { callee, args, .. } => match callee.node.as_str() {
                "contact_force" if args.len() == 2 => {
                    let a = self.object_of(&args[0]);
                    let b = self.object_of(&args[1]);
                    match (a, b) {
                        (Some(a), Some(b)) => ProbeKind::ContactForce {
                            a,
                            b,
                            component: component.unwrap_or(ForceComponent::Norm),
                        },
                        _ => fallback,
                    }
                }
                "tension" if args.len() == 1 => match self.object_of(&args[0]) {
                    Some(c) => {
                        if !matches!(
                            objects.get(c.0).map(|o| &o.kind),
                            Some(ObjectKind::Cloth { .. })
                        ) {
                            let d = InvalidValue::TensionOfNonCloth.diag(args[0].span);
                            self.push(d);
                        }
                        ProbeKind::ClothTension { cloth: c }
                    }
                    None => fallback,
                },
                "stroke" | "tip_force" | "tip_position" | "joint_torque" if args.len() == 1 => {
                    let Some(e0) = args.first().cloned() else {
                        return Probe {
                            name: p.name.clone(),
                            kind: fallback,
                            span,
                        };
                    };
                    match self.arm_of(&e0) {
                        Some(arm) => match callee.node.as_str() {
                            "stroke" => ProbeKind::Stroke { arm },
                            "tip_force" => ProbeKind::TipForce {
                                arm,
                                component: component.unwrap_or(ForceComponent::Norm),
                            },
                            "tip_position" => ProbeKind::TipPosition { arm },
                            _ => ProbeKind::JointTorque { arm },
                        },
                        None => fallback,
                    }
                }
                "contact_force" | "tension" | "stroke" | "tip_force" | "tip_position"
                | "joint_torque" => {
                    let want = if callee.node == "contact_force" { 2 } else { 1 };
                    let d = WrongLength::ProbeArgs {
                        probe: &callee.node,
                        want,
                        found: args.len(),
                    }
                    .diag(call.span);
                    self.push(d);
                    fallback
                }
                other => {
                    let d = UnknownName::Probe { name: other }.diag(callee.span);
                    self.push(d);
                    fallback
                }
            },
            _ => {
                let d = InvalidValue::NotAMeasurement.diag(p.value.span);
                self.push(d);
                fallback
            }
        };
        if component.is_some()
            && !matches!(
                kind,
                ProbeKind::ContactForce { .. } | ProbeKind::TipForce { .. }
            )
        {
            let d = InvalidValue::NoComponents.diag(p.value.span);
            self.push(d);
        }
        Probe {
            name: p.name.clone(),
            kind,
            span,
        }
    }
}
