//! Resolving statements inside phases, and move waypoints.

use super::Resolver;
use crate::check::elements::{GainKind, Reference};
use crate::check::lints::invalid_value::InvalidValue;
use crate::check::lints::wrong_length::WrongLength;
use crate::check::program::*;
use crate::check::units::Dim;
use crate::check::value::{Q, Value};
use crate::span::{Span, Spanned};
use crate::syntax::ast::{self, Expr, Stmt};
use nalgebra::{DMatrix, DVector, Vector3};

impl Resolver<'_> {
    pub(super) fn stmt(
        &mut self,
        s: &Stmt,
        span: Span,
        robot: &Robot,
        elements: &[Element],
        objects: &[SceneObject],
    ) -> Vec<Action> {
        let _ = span;
        match s {
            // Reactions are resolved with their phase (`task.rs`).
            Stmt::React { .. } => Vec::new(),
            Stmt::Capture { name, at_start, .. } => match self.captures.get(&name.node) {
                Some((id, _)) => vec![Action::Capture {
                    capture: *id,
                    at_start: *at_start,
                }],
                None => Vec::new(),
            },
            Stmt::Add(names) => names
                .iter()
                .filter_map(|n| self.element_name(n))
                .map(Action::Add)
                .collect(),
            Stmt::Remove(names) => names
                .iter()
                .filter_map(|n| self.element_name(n))
                .map(Action::Remove)
                .collect(),
            Stmt::Retune {
                targets,
                props,
                over,
            } => self.retune(targets, props, over.as_ref(), elements),
            Stmt::Move {
                targets,
                kind,
                value,
                timing,
                profile,
            } => {
                let timing = self.move_timing(timing.as_ref());
                let profile = match profile.as_ref().map(|p| p.node.as_str()) {
                    Some("min_jerk") => Profile::MinJerk,
                    _ => Profile::Linear,
                };
                let mut out = Vec::new();
                for t in targets {
                    let Some(el) = self.element_expr(t) else {
                        continue;
                    };
                    let reference = elements.get(el.0).map(|e| e.kind.reference());
                    let is_joint = matches!(reference, Some(Reference::Joint(_)));
                    let is_cart = matches!(reference, Some(Reference::Pose(_)));
                    if !is_joint && !is_cart {
                        let d = InvalidValue::NoReference.diag(t.span);
                        self.push(d);
                        continue;
                    }
                    let target = self.move_target(kind, value, el, is_joint, robot, elements);
                    if let Some(target) = target {
                        out.push(Action::Move {
                            element: el,
                            motion: Motion {
                                target,
                                timing,
                                profile,
                            },
                        });
                    }
                }
                out
            }
            Stmt::Oscillate {
                targets,
                amplitude,
                frequency,
                direction,
                phase_offset,
                ramp,
            } => {
                let oscillation = self.oscillation(
                    amplitude,
                    frequency,
                    direction,
                    phase_offset.as_ref(),
                    ramp.as_ref(),
                );
                self.oscillate_targets(targets, oscillation, elements)
            }
            Stmt::Spiral { .. } | Stmt::Lissajous { .. } => self.pattern_stmt(s, elements),
            Stmt::Grip { arm, close, after } => {
                let after = self.after(after);
                self.arm_name(arm)
                    .map(|a| Action::Grip {
                        arm: a,
                        close: close.node,
                        after,
                    })
                    .into_iter()
                    .collect()
            }
            Stmt::GripWidth {
                arm,
                width,
                speed,
                force,
                after,
            } => {
                let after = self.after(after);
                let Some(a) = self.arm_name(arm) else {
                    return Vec::new();
                };
                let values = (width, speed.as_ref(), force.as_ref());
                self.grip_command(a, robot, values, span)
                    .map(|command| Action::GripWidth {
                        arm: a,
                        command,
                        after,
                    })
                    .into_iter()
                    .collect()
            }
            Stmt::Push {
                arm,
                force,
                duration,
                after,
            } => {
                let a = self.arm_name(arm);
                let f = self.vec3(force, Dim::FORCE, "push force");
                let d = self.duration(duration, "push time");
                let after = self.after(after);
                match (a, f, d) {
                    (Some(arm), Some(force), Some(duration)) => vec![Action::Push {
                        arm,
                        force,
                        duration,
                        after,
                    }],
                    _ => Vec::new(),
                }
            }
            Stmt::Release { object, arm, after } => {
                let o = self.object_name(object);
                let a = self.arm_name(arm);
                let after = self.after(after);
                match (o, a) {
                    (Some(object), Some(arm)) => vec![Action::Release { object, arm, after }],
                    _ => Vec::new(),
                }
            }
            Stmt::RemoveObject { object, after } => {
                let o = self.object_name(object);
                let after = self.after(after);
                let _ = objects;
                o.map(|object| Action::RemoveObject { object, after })
                    .into_iter()
                    .collect()
            }
            Stmt::Limit(l) => self
                .limit(l, robot)
                .map(Action::Limit)
                .into_iter()
                .collect(),
        }
    }

    /// `retune TARGETS { stiffness .. damping .. } over T`: one action per target element.
    fn retune(
        &mut self,
        targets: &[ast::Name],
        props: &[ast::Property],
        over: Option<&Spanned<Expr>>,
        elements: &[Element],
    ) -> Vec<Action> {
        let over = over.and_then(|e| self.duration(e, "retune time"));
        let mut out = Vec::new();
        for t in targets {
            let Some(el) = self.element_name(t) else {
                continue;
            };
            let Some(element) = elements.get(el.0) else {
                continue;
            };
            let owner = format!("retune of `{}`", t.node);
            let names: &[&str] = match element.kind.gains() {
                GainKind::Force => &["target", "admittance"],
                _ => &["stiffness", "damping"],
            };
            let p = self.props(props, names, &owner);
            let mut gains = Gains::default();
            let (ks, bs) = (
                p.get("stiffness").map(|x| x.value.span),
                p.get("damping").map(|x| x.value.span),
            );
            match element.kind.gains() {
                GainKind::Cartesian => {
                    gains.stiffness = p.get("stiffness").and_then(|x| {
                        let (scale, value) = self.gain_scale(&x.value).unwrap_or((None, &x.value));
                        gains.stiffness_scale = scale;
                        self.cart_gain(value, Dim::LIN_STIFFNESS, Dim::ROT_STIFFNESS, "stiffness")
                    });
                    gains.damping = p.get("damping").and_then(|x| {
                        let (scale, value) = self.gain_scale(&x.value).unwrap_or((None, &x.value));
                        gains.damping_scale = scale;
                        self.cart_gain(value, Dim::LIN_DAMPING, Dim::ROT_DAMPING, "damping")
                    });
                }
                GainKind::Joint(n) => {
                    gains.stiffness = p.get("stiffness").and_then(|x| {
                        let (scale, value) = self.gain_scale(&x.value).unwrap_or((None, &x.value));
                        gains.stiffness_scale = scale;
                        self.gain(value, n, &|_| Dim::ROT_STIFFNESS, "joint stiffness")
                    });
                    gains.damping = p.get("damping").and_then(|x| {
                        let (scale, value) = self.gain_scale(&x.value).unwrap_or((None, &x.value));
                        gains.damping_scale = scale;
                        self.gain(value, n, &|_| Dim::ROT_DAMPING, "joint damping")
                    });
                }
                GainKind::Scalar => {
                    gains.stiffness = p
                        .get("stiffness")
                        .and_then(|x| self.scalar(&x.value, Dim::LIN_STIFFNESS, "stiffness"))
                        .map(|v| DMatrix::from_element(1, 1, v));
                    gains.damping = p
                        .get("damping")
                        .and_then(|x| self.scalar(&x.value, Dim::LIN_DAMPING, "damping"))
                        .map(|v| DMatrix::from_element(1, 1, v));
                }
                GainKind::Force => {
                    gains.stiffness = p.get("target").and_then(|x| {
                        let v = self.scalar(&x.value, Dim::FORCE, "target")?;
                        if v <= 0.0 {
                            let d = InvalidValue::ForceTarget { value: v }.diag(x.value.span);
                            self.push(d);
                            return None;
                        }
                        Some(DMatrix::from_element(1, 1, v))
                    });
                    gains.damping = p
                        .get("admittance")
                        .and_then(|x| self.scalar(&x.value, Dim::ADMITTANCE, "admittance"))
                        .map(|v| DMatrix::from_element(1, 1, v));
                }
                GainKind::None(message, label) => {
                    let d = InvalidValue::NoGains { message, label }.diag(t.span);
                    self.push(d);
                }
            }
            self.lint_gains(gains.stiffness.as_ref(), ks, gains.damping.as_ref(), bs);
            out.push(Action::Retune {
                element: el,
                gains,
                over,
            });
        }
        out
    }

    /// A move's `over D` or `at SPEED`; a move without either, or with a bad one, is instant.
    fn move_timing(&mut self, timing: Option<&Spanned<ast::MoveTiming>>) -> Timing {
        match timing.map(|t| &t.node) {
            Some(ast::MoveTiming::Over(e)) => self.duration(e, "move time").map(Timing::Over),
            Some(ast::MoveTiming::Speed(e)) => {
                let v = self.eval(e);
                match v {
                    Value::Num(q) if q.dim == Dim::SPEED || q.dim == Dim::ANGULAR_SPEED => {
                        if q.v > 0.0 {
                            Some(Timing::Speed(q.v))
                        } else {
                            let d = InvalidValue::Speed.diag(e.span);
                            self.push(d);
                            None
                        }
                    }
                    Value::Num(q) => {
                        self.dim_error(e.span, Dim::SPEED, q.dim, "move speed");
                        None
                    }
                    other => {
                        self.expected(e.span, "move speed", "a speed such as `2 cm/s`", &other);
                        None
                    }
                }
            }
            None => Some(Timing::Instant),
        }
        .unwrap_or(Timing::Instant)
    }

    /// Where a move takes element `el` (`is_joint`: a joint or nullspace element).
    fn move_target(
        &mut self,
        kind: &Spanned<ast::MoveKind>,
        value: &Spanned<Expr>,
        el: ElementId,
        is_joint: bool,
        robot: &Robot,
        elements: &[Element],
    ) -> Option<MoveTarget> {
        match (kind.node, is_joint) {
            (ast::MoveKind::By | ast::MoveKind::ByTool, false) => {
                if let Value::Rot(r) = self.peek(value) {
                    return Some(MoveTarget::Rotate(r));
                }
                let d = self.vec3(value, Dim::LENGTH, "move offset")?;
                Some(if kind.node == ast::MoveKind::ByTool {
                    MoveTarget::ByTool(d)
                } else {
                    MoveTarget::By(d)
                })
            }
            (ast::MoveKind::To, false) => {
                if matches!(self.peek(value), Value::Vector(_)) {
                    self.vec3(value, Dim::LENGTH, "move target")
                        .map(MoveTarget::Position)
                } else {
                    self.pose_ref(value, "move target").map(MoveTarget::To)
                }
            }
            (ast::MoveKind::MisplacedTool, _) => {
                let d = InvalidValue::ToolFrame.diag(kind.span);
                self.push(d);
                None
            }
            (ast::MoveKind::Through, false) => {
                let v = self.eval(value);
                self.waypoints(v, value.span)
            }
            (ast::MoveKind::To, true) => {
                let n = elements[el.0]
                    .arm()
                    .and_then(|a| robot.arms.get(a.0))
                    .map_or(0, |a| a.num_dof);
                match self.joint_ref(value, n, "joint target") {
                    Some(JointRef::Fixed(q)) => Some(MoveTarget::Joints(q)),
                    _ => None,
                }
            }
            (ast::MoveKind::Through, true) => {
                let n = elements[el.0]
                    .arm()
                    .and_then(|a| robot.arms.get(a.0))
                    .map_or(0, |a| a.num_dof);
                self.joint_waypoints(value, n)
            }
            (_, true) => {
                let d = InvalidValue::JointMoveNotTo.diag(kind.span);
                self.push(d);
                None
            }
        }
    }

    /// An oscillation's unit direction: `along DIR`, or `angle A from AXIS in plane PLANE`.
    fn osc_direction(&mut self, direction: &Spanned<ast::OscDirection>) -> Option<Vector3<f64>> {
        match &direction.node {
            ast::OscDirection::Along(e) => self.vec3(e, Dim::NONE, "direction").and_then(|v| {
                if v.norm() < 1e-9 {
                    let d = InvalidValue::ZeroDirection.diag(e.span);
                    self.push(d);
                    None
                } else {
                    Some(v.normalize())
                }
            }),
            ast::OscDirection::Angle { angle, from, plane } => {
                let ang = self.scalar(angle, Dim::ANGLE, "angle");
                let axis = |c: char| match c {
                    'x' => Some(Vector3::x()),
                    'y' => Some(Vector3::y()),
                    'z' => Some(Vector3::z()),
                    _ => None,
                };
                let pl: Vec<char> = plane.node.chars().collect();
                let from_c = from.node.chars().next().filter(|_| from.node.len() == 1);
                let ok = pl.len() == 2
                    && pl[0] != pl[1]
                    && pl.iter().all(|c| axis(*c).is_some())
                    && from_c.is_some_and(|c| pl.contains(&c));
                if !ok {
                    let d = InvalidValue::PlaneAxis {
                        from: &from.node,
                        plane: &plane.node,
                    }
                    .diag(from.span.join(plane.span));
                    self.push(d);
                    None
                } else {
                    let fc = from_c.unwrap_or('x');
                    let other = if pl[0] == fc { pl[1] } else { pl[0] };
                    match (ang, axis(fc), axis(other)) {
                        (Some(t), Some(u), Some(v)) => Some(u * t.cos() + v * t.sin()),
                        _ => None,
                    }
                }
            }
        }
    }

    /// An oscillation's amplitude, frequency, direction, phase offset and ramp; `None` when
    /// amplitude, frequency or direction is bad (each problem is reported).
    fn oscillation(
        &mut self,
        amplitude: &Spanned<Expr>,
        frequency: &Spanned<Expr>,
        direction: &Spanned<ast::OscDirection>,
        phase_offset: Option<&Spanned<Expr>>,
        ramp: Option<&Spanned<Expr>>,
    ) -> Option<Oscillation> {
        let a = self.at_least(amplitude, Dim::LENGTH, "amplitude", true);
        let f = self.at_least(frequency, Dim::FREQUENCY, "frequency", true);
        let dir = self.osc_direction(direction);
        let phase = phase_offset
            .and_then(|e| self.scalar(e, Dim::ANGLE, "phase_offset"))
            .unwrap_or(0.0);
        let ramp = ramp.and_then(|e| self.duration(e, "ramp")).unwrap_or(0.0);
        match (a, f, dir) {
            (Some(a), Some(f), Some(d)) => Some(Oscillation {
                amplitude: a,
                frequency: f,
                direction: d,
                phase_offset: phase,
                ramp,
            }),
            _ => None,
        }
    }

    /// The targets of an `oscillate` or a pattern that are Cartesian elements; the others are
    /// reported (only a Cartesian element's reference can move that way).
    pub(super) fn cartesian_targets(
        &mut self,
        targets: &[Spanned<Expr>],
        elements: &[Element],
    ) -> Vec<ElementId> {
        let mut out = Vec::new();
        for t in targets {
            let Some(el) = self.element_expr(t) else {
                continue;
            };
            if !matches!(
                elements.get(el.0).map(|e| e.kind.reference()),
                Some(Reference::Pose(_))
            ) {
                let d = InvalidValue::OscillateNotCartesian.diag(t.span);
                self.push(d);
                continue;
            }
            out.push(el);
        }
        out
    }

    /// One `Oscillate` action per Cartesian target; other targets are reported.
    fn oscillate_targets(
        &mut self,
        targets: &[Spanned<Expr>],
        oscillation: Option<Oscillation>,
        elements: &[Element],
    ) -> Vec<Action> {
        let els = self.cartesian_targets(targets, elements);
        let Some(oscillation) = oscillation else {
            return Vec::new();
        };
        els.into_iter()
            .map(|element| Action::Oscillate {
                element,
                oscillation: oscillation.clone(),
            })
            .collect()
    }

    /// `through [[..] rad, [..] rad, ...]` of a joint reference of `n` joints.
    fn joint_waypoints(&mut self, value: &Spanned<Expr>, n: usize) -> Option<MoveTarget> {
        let items = match self.eval(value) {
            Value::List(items) => items,
            Value::Matrix(k, data) => data
                .chunks(k.max(1))
                .map(|r| Value::Vector(r.to_vec()))
                .collect(),
            other => {
                let want = "a list of joint angles `[[..] rad, [..] rad]`";
                self.expected(value.span, "joint waypoints", want, &other);
                return None;
            }
        };
        let mut qs = Vec::with_capacity(items.len());
        for it in items {
            let Value::Vector(v) = it else {
                let want = "a list of joint angles `[[..] rad, [..] rad]`";
                self.expected(value.span, "joint waypoints", want, &it);
                return None;
            };
            if v.len() != n && n > 0 {
                let d = WrongLength::JointAngles {
                    what: "joint waypoint",
                    n,
                    found: v.len(),
                }
                .diag(value.span);
                self.push(d);
                return None;
            }
            if !self.check_entries(value.span, &v, &|_| Dim::ANGLE, "joint waypoint") {
                return None;
            }
            qs.push(DVector::from_iterator(v.len(), v.iter().map(|q| q.v)));
        }
        Some(MoveTarget::JointsThrough(qs))
    }

    pub(super) fn waypoints(&mut self, v: Value, span: Span) -> Option<MoveTarget> {
        let rows: Vec<Vec<Q>> = match v {
            Value::Matrix(n, data) => data.chunks(n.max(1)).map(<[Q]>::to_vec).collect(),
            Value::List(items) => {
                let mut rows = Vec::new();
                for it in items {
                    match it {
                        Value::Vector(r) => rows.push(r),
                        other => {
                            self.expected(
                                span,
                                "waypoints",
                                "a list of positions `[[x, y, z] m, ...]`",
                                &other,
                            );
                            return None;
                        }
                    }
                }
                rows
            }
            Value::Vector(r) => vec![r],
            other => {
                self.expected(
                    span,
                    "waypoints",
                    "a list of positions `[[x, y, z] m, ...]`",
                    &other,
                );
                return None;
            }
        };
        let mut pts = Vec::with_capacity(rows.len());
        for r in rows {
            if r.len() != 3 {
                let d = WrongLength::Waypoint { found: r.len() }.diag(span);
                self.push(d);
                return None;
            }
            if !self.check_entries(span, &r, &|_| Dim::LENGTH, "waypoint") {
                return None;
            }
            pts.push(Value::as_vec3(&r));
        }
        Some(MoveTarget::Through(pts))
    }
}
