//! Resolving `element` items: each kind's properties, gains, frames, saturation and damping.

use super::{Resolver, closest, quote_list};
use crate::check::elements;
use crate::check::lints;
use crate::check::lints::duplicate_name::DuplicateName;
use crate::check::lints::invalid_value::{InvalidRef, InvalidValue};
use crate::check::lints::missing_property::MissingProperty;
use crate::check::lints::unknown_frame::UnknownFrame;
use crate::check::lints::unknown_name::UnknownName;
use crate::check::lints::unknown_property::UnknownProperty;
use crate::check::program::*;
use crate::check::units::Dim;
use crate::check::value::{Entity, Value};
use crate::span::{Span, Spanned};
use crate::syntax::ast::{self, Expr, Property};
use nalgebra::DMatrix;
use std::collections::HashMap;

impl Resolver<'_> {
    pub(crate) fn props<'p>(
        &mut self,
        props: &'p [Property],
        allowed: &[&str],
        owner: &str,
    ) -> HashMap<&'p str, &'p Property> {
        let mut out: HashMap<&str, &Property> = HashMap::new();
        for p in props {
            let name = p.name.node.as_str();
            if !allowed.contains(&name) {
                let d = UnknownProperty::Property {
                    owner,
                    name,
                    allowed: &quote_list(allowed),
                    suggestion: closest(name, allowed.iter().copied()),
                }
                .diag(p.name.span);
                self.push(d);
                continue;
            }
            if let Some(first) = out.get(name) {
                let d = DuplicateName::Property {
                    name,
                    first: first.name.span,
                }
                .diag(p.name.span);
                self.push(d);
                continue;
            }
            out.insert(name, p);
        }
        out
    }

    pub(crate) fn require<'p>(
        &mut self,
        props: &HashMap<&str, &'p Property>,
        name: &str,
        owner: &str,
        at: Span,
        example: &str,
    ) -> Option<&'p Property> {
        match props.get(name) {
            Some(p) => Some(p),
            None => {
                let d = MissingProperty::Property {
                    owner,
                    name,
                    example,
                }
                .diag(at);
                self.push(d);
                None
            }
        }
    }

    pub(crate) fn saturation(
        &mut self,
        props: &HashMap<&str, &Property>,
        idx: usize,
    ) -> Saturation {
        let mut s = Saturation::default();
        if let Some(p) = props.get("max_force") {
            self.spans.max_force.insert(idx, p.value.span);
            s.force = self.limit_value(&p.value, Dim::FORCE, "max_force");
        }
        if let Some(p) = props.get("max_torque") {
            s.torque = self.limit_value(&p.value, Dim::TORQUE, "max_torque");
        }
        s
    }

    pub(crate) fn damping_mode(&mut self, props: &HashMap<&str, &Property>) -> DampingMode {
        match props.get("relative") {
            Some(p) => {
                match self.word(&p.value, &["ground", "reference"], "damping is relative to") {
                    Some(w) if w == "reference" => DampingMode::Reference,
                    _ => DampingMode::Ground,
                }
            }
            None => DampingMode::Ground,
        }
    }

    pub(crate) fn lint_gains(
        &mut self,
        k: Option<&DMatrix<f64>>,
        ks: Option<Span>,
        b: Option<&DMatrix<f64>>,
        bs: Option<Span>,
    ) {
        if let (Some(k), Some(s)) = (k, ks) {
            let mut out = Vec::new();
            lints::asymmetric_stiffness::check(k, s, &mut out);
            if out.is_empty() {
                lints::indefinite_stiffness::check(k, s, &mut out);
            }
            self.diags.extend(out);
        }
        if let (Some(b), Some(s)) = (b, bs) {
            lints::negative_damping::check(b, s, &mut self.diags);
        }
    }

    /// An element item: its kind's module (see `check/elements`) reads its properties and
    /// resolves it; an unknown keyword is reported with the list of registered kinds.
    pub(super) fn element(
        &mut self,
        e: &ast::ElementItem,
        span: Span,
        idx: usize,
        robot: &Robot,
    ) -> Element {
        let _ = robot;
        let (kind, saturation) = match elements::resolve(self, e, idx) {
            Some(k) => k,
            None => {
                let d = UnknownName::ElementKind { kind: &e.kind.node }.diag(e.kind.span);
                self.push(d);
                (
                    ElementKind::Joint(JointSpring {
                        arm: ArmId(0),
                        stiffness: DMatrix::zeros(0, 0),
                        damping: DMatrix::zeros(0, 0),
                        damping_mode: DampingMode::Ground,
                        reference: JointRef::Start,
                    }),
                    Saturation::default(),
                )
            }
        };
        Element {
            name: e.name.clone(),
            kind,
            saturation,
            span,
        }
    }

    /// The joint count of an arm as known so far (from the model or the first joint vector), else 0.
    pub(crate) fn known_dof(&self, arm: ArmId) -> usize {
        self.dof.get(arm.0).copied().flatten().unwrap_or(0)
    }

    pub(crate) fn scalar_gains(&mut self, k: Option<(f64, Span)>, b: Option<(f64, Span)>) {
        let k = k.map(|(v, s)| (DMatrix::from_element(1, 1, v), s));
        let b = b.map(|(v, s)| (DMatrix::from_element(1, 1, v), s));
        self.lint_gains(
            k.as_ref().map(|x| &x.0),
            k.as_ref().map(|x| x.1),
            b.as_ref().map(|x| &x.0),
            b.as_ref().map(|x| x.1),
        );
    }

    /// A Cartesian gain: 6 entries (translation then rotation), or 3 (translation only; the
    /// rotational part is zero). A single number in N/m sets all three translations.
    pub(crate) fn cart_gain(
        &mut self,
        e: &Spanned<Expr>,
        lin: Dim,
        rot: Dim,
        what: &str,
    ) -> Option<DMatrix<f64>> {
        let n = match self.peek(e) {
            Value::Vector(v) => v.len(),
            Value::Matrix(n, _) => n,
            Value::Num(q) if q.dim == rot => {
                let m = self.gain(e, 3, &|_| rot, what)?;
                let mut full = DMatrix::zeros(6, 6);
                full.view_mut((3, 3), (3, 3)).copy_from(&m);
                return Some(full);
            }
            _ => 3,
        };
        if n == 3 {
            let m = self.gain(e, 3, &|_| lin, what)?;
            let mut full = DMatrix::zeros(6, 6);
            full.view_mut((0, 0), (3, 3)).copy_from(&m);
            Some(full)
        } else {
            self.gain(e, 6, &|i| if i < 3 { lin } else { rot }, what)
        }
    }

    pub(crate) fn frame_ref(&mut self, e: &Spanned<Expr>) -> FrameRef {
        match &e.node {
            Expr::Member {
                base,
                name,
                args: Some(args),
            } if name.node == "frame" => {
                let arm = self.arm_of(base).unwrap_or(ArmId(0));
                let frame = match args.first().map(|a| (self.eval(a), a.span)) {
                    Some((Value::Str(s), span)) => {
                        if let Some(m) = self.model
                            && !m.has_frame(&s)
                        {
                            let d = UnknownFrame::Link {
                                link: &s,
                                source: &m.source,
                            }
                            .diag(span);
                            self.push(d);
                        }
                        Some(s)
                    }
                    _ => {
                        let d = InvalidRef::FrameName.diag(e.span);
                        self.push(d);
                        None
                    }
                };
                FrameRef { arm, frame }
            }
            Expr::Member {
                base,
                name,
                args: None,
            } if name.node == "tip" => FrameRef {
                arm: self.arm_of(base).unwrap_or(ArmId(0)),
                frame: None,
            },
            _ => FrameRef {
                arm: self.arm_of(e).unwrap_or(ArmId(0)),
                frame: None,
            },
        }
    }

    /// An element that must be Cartesian (its tip distance is measured in metres).
    pub(super) fn cartesian_element(&mut self, e: &Spanned<Expr>) -> Option<ElementId> {
        let el = self.element_expr(e)?;
        let kind = self.element_kinds.get(el.0).map_or("", String::as_str);
        if kind == "cartesian" {
            return Some(el);
        }
        let d = InvalidRef::NotCartesianTip { kind }.diag(e.span);
        self.push(d);
        None
    }

    /// The element a `force(ELEMENT)` drives, which must be Cartesian, and its arm (from the
    /// arm that element names; its own resolution reports a bad one).
    pub(crate) fn force_target(&mut self, e: &Spanned<Expr>) -> (Option<ElementId>, ArmId) {
        let Some(el) = self.element_expr(e) else {
            return (None, ArmId(0));
        };
        let kind = self.element_kinds.get(el.0).map_or("", String::as_str);
        if kind != "cartesian" {
            let d = InvalidValue::ForceOn { kind }.diag(e.span);
            self.push(d);
            return (None, ArmId(0));
        }
        let arm = self
            .element_first_arg
            .get(el.0)
            .and_then(|n| n.as_ref())
            .and_then(|n| match self.names.get(n) {
                Some((Entity::Arm(i), _)) => Some(ArmId(*i)),
                _ => None,
            })
            .unwrap_or(ArmId(0));
        (Some(el), arm)
    }

    pub(super) fn element_expr(&mut self, e: &Spanned<Expr>) -> Option<ElementId> {
        let target = match &e.node {
            Expr::Member {
                base,
                name,
                args: None,
            } if name.node == "reference" => &**base,
            _ => e,
        };
        self.entity(target, "an element", |x| match x {
            Entity::Element(i) => Some(i),
            _ => None,
        })
        .map(ElementId)
    }
}
