//! Resolving `capture` statements: their sources (`tip_pose(ARM)`, `tip_position(ARM)`, a
//! scalar probe), the names they declare for the whole task, and what a capture's name
//! evaluates to in moves and conditions.

use super::Resolver;
use crate::check::lints::duplicate_name::DuplicateName;
use crate::check::lints::invalid_value::InvalidValue;
use crate::check::program::*;
use crate::check::units::Dim;
use crate::check::value::{Entity, Value};
use crate::span::Spanned;
use crate::syntax::ast::{self, Expr, Stmt};
use nalgebra::Vector3;

impl Resolver<'_> {
    /// Declares every `capture` of the task (before its phases are resolved, so that a phase
    /// may use a capture that a later-written phase takes). One name written in several phases
    /// is one capture, as long as it measures the same thing.
    pub(super) fn declare_captures(
        &mut self,
        t: &ast::TaskItem,
        probes: &[Probe],
        objects: &[SceneObject],
    ) -> Vec<CaptureDef> {
        let mut defs: Vec<CaptureDef> = Vec::new();
        for ph in &t.phases {
            for st in &ph.node.stmts {
                let Stmt::Capture { name, value, .. } = &st.node else {
                    continue;
                };
                if name.node.is_empty() {
                    continue;
                }
                let source =
                    self.bound(&ph.node.bind, |r| r.capture_source(value, probes, objects));
                let Some(source) = source else { continue };
                if let Some(first) = defs.iter().find(|d| d.name.node == name.node) {
                    if first.source != source {
                        let d = DuplicateName::Capture {
                            name: &name.node,
                            first: first.name.span,
                        }
                        .diag(name.span);
                        self.push(d);
                    }
                    continue;
                }
                if let Some(first) = self
                    .names
                    .get(&name.node)
                    .map(|x| x.1)
                    .or_else(|| self.lets.get(&name.node).map(|x| x.1))
                {
                    let d = DuplicateName::ConstantShadows {
                        name: &name.node,
                        first,
                    }
                    .diag(name.span);
                    self.push(d);
                    continue;
                }
                self.captures
                    .insert(name.node.clone(), (CaptureId(defs.len()), source.clone()));
                defs.push(CaptureDef {
                    name: name.clone(),
                    source,
                    span: st.span,
                });
            }
        }
        defs
    }

    /// What a capture measures: `tip_pose(ARM)`, `tip_position(ARM)` (its position vector), or
    /// any scalar probe, named or written inline (`tip_force(hand).z`).
    fn capture_source(
        &mut self,
        e: &Spanned<Expr>,
        probes: &[Probe],
        objects: &[SceneObject],
    ) -> Option<CaptureSource> {
        if let Expr::Call { callee, args, .. } = &e.node
            && (callee.node == "tip_pose" || callee.node == "tip_position")
            && !self.lets.contains_key(&callee.node)
        {
            let Some(a) = args.first().filter(|_| args.len() == 1) else {
                let d = InvalidValue::CaptureSource.diag(e.span);
                self.push(d);
                return None;
            };
            let arm = self.arm_of(a)?;
            return Some(if callee.node == "tip_pose" {
                CaptureSource::Pose { arm }
            } else {
                CaptureSource::Position { arm }
            });
        }
        let probe = match self.inline_probe(e, probes.len(), objects) {
            Some(i) => i?,
            None => match self.eval(e) {
                Value::Entity(Entity::Probe(i)) => i,
                Value::Bad => return None,
                _ => {
                    let d = InvalidValue::CaptureSource.diag(e.span);
                    self.push(d);
                    return None;
                }
            },
        };
        let kind = probes.get(probe).map(|p| p.kind.clone()).or_else(|| {
            let k = probe.checked_sub(probes.len())?;
            self.inline_probes.get(k).map(|p| p.kind.clone())
        })?;
        Some(CaptureSource::Probe {
            probe: ProbeId(probe),
            dim: self.probe_dim(&kind),
        })
    }

    /// The value a capture's name stands for: a reference for a pose or position, a captured
    /// number for a probe.
    pub(super) fn capture_value(&self, name: &str) -> Option<Value> {
        let (id, source) = self.captures.get(name)?;
        Some(match source {
            CaptureSource::Pose { .. } | CaptureSource::Position { .. } => Value::Ref(PoseRef {
                base: RefBase::Capture {
                    capture: *id,
                    position_only: matches!(source, CaptureSource::Position { .. }),
                },
                offset: Vector3::zeros(),
            }),
            CaptureSource::Probe { dim, .. } => Value::Captured {
                read: CaptureRead {
                    capture: *id,
                    axis: None,
                },
                offset: 0.0,
                dim: *dim,
            },
        })
    }

    /// `.position`, `.x`, `.y` and `.z` of a captured pose or position (`r`).
    pub(super) fn capture_member(&self, r: &PoseRef, member: &str) -> Option<Value> {
        let RefBase::Capture { capture, .. } = r.base else {
            return None;
        };
        let axis = match member {
            "position" => {
                return Some(Value::Ref(PoseRef {
                    base: RefBase::Capture {
                        capture,
                        position_only: true,
                    },
                    offset: r.offset,
                }));
            }
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return None,
        };
        Some(Value::Captured {
            read: CaptureRead {
                capture,
                axis: Some(axis),
            },
            offset: r.offset[axis],
            dim: Dim::LENGTH,
        })
    }

    /// The unit a probe reads in.
    pub(super) fn probe_dim(&self, kind: &ProbeKind) -> Dim {
        let prismatic = |j: &str| {
            self.model.and_then(|m| m.dof_index(j)).is_some_and(|d| {
                let m = self.model.map(|m| m.dof_joint(d).kind);
                matches!(m, Some(crate::model::JointKind::Prismatic { .. }))
            })
        };
        match kind {
            ProbeKind::JointPosition { joint, .. } if prismatic(joint) => Dim::LENGTH,
            ProbeKind::JointPosition { .. } => Dim::ANGLE,
            ProbeKind::Stroke { .. }
            | ProbeKind::TipPosition { .. }
            | ProbeKind::GripperWidth { .. } => Dim::LENGTH,
            ProbeKind::Grasped { .. } | ProbeKind::GripFailed { .. } => Dim::NONE,
            ProbeKind::JointTorque { .. } | ProbeKind::TipTorque { .. } => Dim::TORQUE,
            _ => Dim::FORCE,
        }
    }
}
