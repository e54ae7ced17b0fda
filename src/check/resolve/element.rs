//! Resolving `element` items: each kind's properties, gains, frames, saturation and damping.

use super::{Resolver, closest, quote_list, report};
use crate::check::lints;
use crate::check::program::*;
use crate::check::units::Dim;
use crate::check::value::{Entity, Value};
use crate::span::{Span, Spanned};
use crate::syntax::ast::{self, Expr, Property};
use nalgebra::{DMatrix, Matrix6, Vector3};
use std::collections::HashMap;

impl Resolver<'_> {
    pub(super) fn props<'p>(
        &mut self,
        props: &'p [Property],
        allowed: &[&str],
        owner: &str,
    ) -> HashMap<&'p str, &'p Property> {
        let mut out: HashMap<&str, &Property> = HashMap::new();
        for p in props {
            let name = p.name.node.as_str();
            if !allowed.contains(&name) {
                let mut d = report(
                    &lints::unknown_property::LINT,
                    p.name.span,
                    format!("{owner} has no property `{name}`"),
                    "unknown property",
                );
                d = d.with_help(match closest(name, allowed.iter().copied()) {
                    Some(s) => format!(
                        "did you mean `{s}`? properties here: {}",
                        quote_list(allowed)
                    ),
                    None => format!("properties here: {}", quote_list(allowed)),
                });
                self.push(d);
                continue;
            }
            if let Some(first) = out.get(name) {
                let d = report(
                    &lints::duplicate_name::LINT,
                    p.name.span,
                    format!("property `{name}` is given twice"),
                    "given again here",
                )
                .with_label(first.name.span, "first given here");
                self.push(d);
                continue;
            }
            out.insert(name, p);
        }
        out
    }

    pub(super) fn require<'p>(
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
                let d = report(
                    &lints::missing_property::LINT,
                    at,
                    format!("{owner} needs a `{name}`"),
                    format!("no `{name}` given"),
                )
                .with_help(format!("add `{name} {example}`"));
                self.push(d);
                None
            }
        }
    }

    pub(super) fn saturation(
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

    pub(super) fn damping_mode(&mut self, props: &HashMap<&str, &Property>) -> DampingMode {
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

    pub(super) fn lint_gains(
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

    pub(super) fn element(
        &mut self,
        e: &ast::ElementItem,
        span: Span,
        idx: usize,
        robot: &Robot,
    ) -> Element {
        let kind = e.kind.node.as_str();
        let owner = format!("{kind} element `{}`", e.name.node);
        let arm = |s: &mut Self| -> ArmId {
            match e.args.first() {
                Some(a) => s.arm_of(a).unwrap_or(ArmId(0)),
                None => {
                    let d = report(
                        &lints::missing_property::LINT,
                        e.kind.span,
                        format!("{owner} needs an arm, as in `{kind}(left)`"),
                        "no arm given",
                    );
                    s.push(d);
                    ArmId(0)
                }
            }
        };
        let _ = robot;
        let (k, saturation) = match kind {
            "cartesian" => {
                let arm = arm(self);
                let p = self.props(
                    &e.props,
                    &[
                        "stiffness",
                        "damping",
                        "relative",
                        "reference",
                        "max_force",
                        "max_torque",
                    ],
                    &owner,
                );
                let stiffness = self
                    .require(
                        &p,
                        "stiffness",
                        &owner,
                        e.name.span,
                        "diag(500 N/m, 500 N/m, 500 N/m, 5 Nm/rad, 5 Nm/rad, 5 Nm/rad)",
                    )
                    .and_then(|x| {
                        self.spans.stiffness.insert(idx, x.value.span);
                        self.cart_gain(
                            &x.value,
                            Dim::LIN_STIFFNESS,
                            Dim::ROT_STIFFNESS,
                            "stiffness",
                        )
                        .map(|m| (m, x.value.span))
                    });
                let damping = p.get("damping").and_then(|x| {
                    self.cart_gain(&x.value, Dim::LIN_DAMPING, Dim::ROT_DAMPING, "damping")
                        .map(|m| (m, x.value.span))
                });
                self.lint_gains(
                    stiffness.as_ref().map(|s| &s.0),
                    stiffness.as_ref().map(|s| s.1),
                    damping.as_ref().map(|s| &s.0),
                    damping.as_ref().map(|s| s.1),
                );
                let reference = match p.get("reference") {
                    Some(x) => {
                        self.spans.reference.insert(idx, x.value.span);
                        self.pose_ref(&x.value, "reference")
                    }
                    None => None,
                }
                .unwrap_or(PoseRef {
                    base: RefBase::Start,
                    offset: Vector3::zeros(),
                });
                let to6 = |m: Option<(DMatrix<f64>, Span)>| -> Matrix6<f64> {
                    m.map(|(m, _)| Matrix6::from_iterator(m.iter().copied()))
                        .unwrap_or_else(Matrix6::zeros)
                };
                let mode = self.damping_mode(&p);
                (
                    ElementKind::Cartesian(CartesianSpring {
                        arm,
                        stiffness: to6(stiffness),
                        damping: to6(damping),
                        damping_mode: mode,
                        reference,
                    }),
                    self.saturation(&p, idx),
                )
            }
            "joint" | "nullspace" => {
                let arm = arm(self);
                let allowed: &[&str] = if kind == "joint" {
                    &[
                        "stiffness",
                        "damping",
                        "relative",
                        "reference",
                        "max_torque",
                    ]
                } else {
                    &[
                        "stiffness",
                        "damping",
                        "reference",
                        "method",
                        "weight",
                        "pinv_threshold",
                        "eigen_threshold",
                        "ramp",
                        "max_torque",
                    ]
                };
                let p = self.props(&e.props, allowed, &owner);
                let stiffness = self
                    .require(
                        &p,
                        "stiffness",
                        &owner,
                        e.name.span,
                        "[0.5, 10, 5, 0.7, 0.7, 0.08, 0.05] Nm/rad",
                    )
                    .and_then(|x| {
                        self.spans.stiffness.insert(idx, x.value.span);
                        let n = self.arm_dof(arm, &x.value);
                        self.gain(&x.value, n, &|_| Dim::ROT_STIFFNESS, "joint stiffness")
                            .map(|m| (m, x.value.span))
                    });
                let damping = p.get("damping").and_then(|x| {
                    let n = self.arm_dof(arm, &x.value);
                    self.gain(&x.value, n, &|_| Dim::ROT_DAMPING, "joint damping")
                        .map(|m| (m, x.value.span))
                });
                self.lint_gains(
                    stiffness.as_ref().map(|s| &s.0),
                    stiffness.as_ref().map(|s| s.1),
                    damping.as_ref().map(|s| &s.0),
                    damping.as_ref().map(|s| s.1),
                );
                let n = self.dof.get(arm.0).copied().flatten().unwrap_or(0);
                let reference = p
                    .get("reference")
                    .and_then(|x| self.joint_ref(&x.value, n, "joint reference"))
                    .unwrap_or(JointRef::Start);
                let stiffness = stiffness
                    .map(|s| s.0)
                    .unwrap_or_else(|| DMatrix::zeros(n, n));
                let damping = damping.map(|s| s.0).unwrap_or_else(|| DMatrix::zeros(n, n));
                let mut sat = Saturation::default();
                if let Some(x) = p.get("max_torque") {
                    sat.torque = self.limit_value(&x.value, Dim::TORQUE, "max_torque");
                }
                if kind == "joint" {
                    let mode = self.damping_mode(&p);
                    (
                        ElementKind::Joint(JointSpring {
                            arm,
                            stiffness,
                            damping,
                            damping_mode: mode,
                            reference,
                        }),
                        sat,
                    )
                } else {
                    let method = p
                        .get("method")
                        .and_then(|x| {
                            self.word(&x.value, &["projected", "impedance"], "nullspace method")
                        })
                        .unwrap_or_else(|| "projected".into());
                    let method = if method == "impedance" {
                        for bad in ["weight", "pinv_threshold"] {
                            if let Some(x) = p.get(bad) {
                                let d = report(
                                    &lints::unknown_property::LINT,
                                    x.name.span,
                                    format!("`{bad}` belongs to `method projected`"),
                                    "not used by `method impedance`",
                                );
                                self.push(d);
                            }
                        }
                        NullspaceMethod::ImpedanceBased {
                            eigen_threshold: p
                                .get("eigen_threshold")
                                .and_then(|x| {
                                    self.at_least(&x.value, Dim::NONE, "eigen_threshold", true)
                                })
                                .unwrap_or(1e-6),
                            ramp: p
                                .get("ramp")
                                .and_then(|x| self.scalar(&x.value, Dim::TIME, "ramp"))
                                .unwrap_or(0.0),
                        }
                    } else {
                        for bad in ["eigen_threshold", "ramp"] {
                            if let Some(x) = p.get(bad) {
                                let d = report(
                                    &lints::unknown_property::LINT,
                                    x.name.span,
                                    format!("`{bad}` belongs to `method impedance`"),
                                    "not used by `method projected`",
                                );
                                self.push(d);
                            }
                        }
                        let weight = p
                            .get("weight")
                            .and_then(|x| {
                                self.gain(&x.value, n, &|_| Dim::NONE, "nullspace weight")
                                    .inspect(|w| {
                                        let mut out = Vec::new();
                                        lints::indefinite_stiffness::check_named(
                                            w,
                                            x.value.span,
                                            "weight",
                                            &mut out,
                                        );
                                        self.diags.extend(out);
                                    })
                            })
                            .unwrap_or_else(|| DMatrix::identity(n, n));
                        NullspaceMethod::Projected {
                            weight,
                            pinv_threshold: p
                                .get("pinv_threshold")
                                .and_then(|x| {
                                    self.at_least(&x.value, Dim::NONE, "pinv_threshold", true)
                                })
                                .unwrap_or(1e-3),
                        }
                    };
                    (
                        ElementKind::Nullspace(NullspaceSpring {
                            arm,
                            stiffness,
                            damping,
                            reference,
                            method,
                        }),
                        sat,
                    )
                }
            }
            "spring" => {
                let p = self.props(
                    &e.props,
                    &["stiffness", "damping", "rest_length", "max_force"],
                    &owner,
                );
                let mut frames = Vec::new();
                for a in e.args.iter().take(2) {
                    frames.push(self.frame_ref(a));
                }
                if e.args.len() != 2 {
                    let d = report(
                        &lints::wrong_length::LINT,
                        e.kind.span,
                        format!("{owner} joins two frames, found {}", e.args.len()),
                        "expected `spring(left, right)`",
                    );
                    self.push(d);
                }
                let fr = |i: usize, f: &Vec<FrameRef>| {
                    f.get(i).cloned().unwrap_or(FrameRef {
                        arm: ArmId(0),
                        frame: None,
                    })
                };
                let k = self
                    .require(&p, "stiffness", &owner, e.name.span, "40 N/m")
                    .and_then(|x| {
                        self.spans.stiffness.insert(idx, x.value.span);
                        self.scalar(&x.value, Dim::LIN_STIFFNESS, "spring stiffness")
                            .map(|v| (v, x.value.span))
                    });
                let b = p.get("damping").and_then(|x| {
                    self.scalar(&x.value, Dim::LIN_DAMPING, "spring damping")
                        .map(|v| (v, x.value.span))
                });
                self.scalar_gains(k, b);
                let rest = p
                    .get("rest_length")
                    .and_then(|x| self.at_least(&x.value, Dim::LENGTH, "rest_length", false))
                    .unwrap_or(0.0);
                (
                    ElementKind::Spring(FrameSpring {
                        a: fr(0, &frames),
                        b: fr(1, &frames),
                        stiffness: k.map(|x| x.0).unwrap_or(0.0),
                        damping: b.map(|x| x.0).unwrap_or(0.0),
                        rest_length: rest,
                    }),
                    self.saturation(&p, idx),
                )
            }
            "wall" | "field" => {
                let arm = arm(self);
                let allowed: &[&str] = if kind == "wall" {
                    &["point", "normal", "stiffness", "damping", "max_force"]
                } else {
                    &["center", "radius", "stiffness", "damping", "max_force"]
                };
                let p = self.props(&e.props, allowed, &owner);
                let k = self
                    .require(&p, "stiffness", &owner, e.name.span, "2000 N/m")
                    .and_then(|x| {
                        self.spans.stiffness.insert(idx, x.value.span);
                        self.scalar(&x.value, Dim::LIN_STIFFNESS, "stiffness")
                            .map(|v| (v, x.value.span))
                    });
                let b = p.get("damping").and_then(|x| {
                    self.scalar(&x.value, Dim::LIN_DAMPING, "damping")
                        .map(|v| (v, x.value.span))
                });
                self.scalar_gains(k, b);
                let (k, b) = (k.map(|x| x.0).unwrap_or(0.0), b.map(|x| x.0).unwrap_or(0.0));
                let sat = self.saturation(&p, idx);
                if kind == "wall" {
                    let point = self
                        .require(&p, "point", &owner, e.name.span, "[0, 0, 0.1] m")
                        .and_then(|x| self.vec3(&x.value, Dim::LENGTH, "wall point"))
                        .unwrap_or_default();
                    let normal = self
                        .require(&p, "normal", &owner, e.name.span, "[0, 0, 1]")
                        .and_then(|x| {
                            let v = self.vec3(&x.value, Dim::NONE, "wall normal")?;
                            if v.norm() < 1e-9 {
                                let d = report(
                                    &lints::invalid_value::LINT,
                                    x.value.span,
                                    "a wall normal cannot be zero",
                                    "zero vector",
                                );
                                self.push(d);
                                None
                            } else {
                                Some(v.normalize())
                            }
                        })
                        .unwrap_or(Vector3::z());
                    (
                        ElementKind::Wall(Wall {
                            arm,
                            point,
                            normal,
                            stiffness: k,
                            damping: b,
                        }),
                        sat,
                    )
                } else {
                    let center = self
                        .require(&p, "center", &owner, e.name.span, "[0.7, 0, 0.2] m")
                        .and_then(|x| self.vec3(&x.value, Dim::LENGTH, "field centre"))
                        .unwrap_or_default();
                    let radius = self
                        .require(&p, "radius", &owner, e.name.span, "10 cm")
                        .and_then(|x| self.at_least(&x.value, Dim::LENGTH, "field radius", true))
                        .unwrap_or(0.0);
                    (
                        ElementKind::Field(Field {
                            arm,
                            center,
                            radius,
                            stiffness: k,
                            damping: b,
                        }),
                        sat,
                    )
                }
            }
            "inertia" => {
                let arm = arm(self);
                let p = self.props(&e.props, &["inertia", "force_gain"], &owner);
                let inertia = self
                    .require(
                        &p,
                        "inertia",
                        &owner,
                        e.name.span,
                        "diag(2 kg, 2 kg, 2 kg, 0.05 kg*m^2, 0.05 kg*m^2, 0.05 kg*m^2)",
                    )
                    .and_then(|x| {
                        let m = self.cart_gain(&x.value, Dim::MASS, Dim::INERTIA, "inertia")?;
                        let mut out = Vec::new();
                        lints::indefinite_stiffness::check_named(
                            &m,
                            x.value.span,
                            "inertia",
                            &mut out,
                        );
                        self.diags.extend(out);
                        Some(m)
                    })
                    .map(|m| Matrix6::from_iterator(m.iter().copied()))
                    .unwrap_or_else(Matrix6::zeros);
                let force_gain = p
                    .get("force_gain")
                    .and_then(|x| self.scalar(&x.value, Dim::NONE, "force_gain"))
                    .unwrap_or(0.0);
                (
                    ElementKind::InertiaShaping(InertiaShaping {
                        arm,
                        inertia,
                        force_gain,
                    }),
                    Saturation::default(),
                )
            }
            other => {
                let d = report(
                    &lints::unknown_name::LINT,
                    e.kind.span,
                    format!("unknown kind of element `{other}`"),
                    "not an element kind",
                )
                .with_help("element kinds are `cartesian`, `joint`, `spring`, `nullspace`, `wall`, `field` and `inertia`");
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
            kind: k,
            saturation,
            span,
        }
    }

    pub(super) fn scalar_gains(&mut self, k: Option<(f64, Span)>, b: Option<(f64, Span)>) {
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
    pub(super) fn cart_gain(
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

    pub(super) fn frame_ref(&mut self, e: &Spanned<Expr>) -> FrameRef {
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
                            let d = report(
                                &lints::unknown_frame::LINT,
                                span,
                                format!("frame `{s}` is not in the URDF `{}`", m.source),
                                "no such link",
                            );
                            self.push(d);
                        }
                        Some(s)
                    }
                    _ => {
                        let d = report(
                            &lints::invalid_value::LINT,
                            e.span,
                            "expected `ARM.frame(\"LINK\")`",
                            "frame name must be a string",
                        );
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
        let d = report(
            &lints::invalid_value::LINT,
            e.span,
            format!(
                "`distance` and `settled` measure a Cartesian element's tip; this is a `{kind}` element"
            ),
            "not Cartesian",
        );
        self.push(d);
        None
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
