//! Resolving the `task`: phases, their conditions, durations and limits.

use super::Resolver;
use crate::check::lints::duplicate_name::DuplicateName;
use crate::check::lints::force_condition_without_source::ForceConditionWithoutSource;
use crate::check::lints::invalid_value::InvalidValue;
use crate::check::lints::missing_property::MissingProperty;
use crate::check::lints::unknown_name::UnknownName;
use crate::check::lints::unknown_property::UnknownProperty;
use crate::check::lints::wrong_length::WrongLength;
use crate::check::program::*;
use crate::check::units::Dim;
use crate::check::value::{Entity, Value};
use crate::span::{Span, Spanned};
use crate::syntax::ast::{self, Expr};
use nalgebra::DVector;
use std::collections::HashMap;

/// The kinds of `limit KIND VALUE`: the word, what it limits and the value's dimension.
pub(super) const LIMITS: &[(&str, LimitKind, Dim)] = &[
    ("force", LimitKind::Force, Dim::FORCE),
    ("torque", LimitKind::Torque, Dim::TORQUE),
    ("joint_torque", LimitKind::JointTorque, Dim::TORQUE),
    (
        "joint_torque_rate",
        LimitKind::JointTorqueRate,
        Dim::TORQUE_RATE,
    ),
    ("force_rate", LimitKind::ForceRate, Dim::FORCE_RATE),
];

impl Resolver<'_> {
    pub(crate) fn limit_value(
        &mut self,
        e: &Spanned<Expr>,
        dim: Dim,
        what: &str,
    ) -> Option<LimitValue> {
        let v = self.eval(e);
        let lv = match v {
            Value::Num(q) if q.dim == dim => LimitValue::Norm(q.v),
            Value::Num(q) => {
                self.dim_error(e.span, dim, q.dim, what);
                return None;
            }
            Value::Vector(v) => {
                if !self.check_entries(e.span, &v, &|_| dim, what) {
                    return None;
                }
                LimitValue::PerAxis(DVector::from_iterator(v.len(), v.iter().map(|q| q.v)))
            }
            other => {
                self.expected(e.span, what, &format!("a limit in {dim}"), &other);
                return None;
            }
        };
        let bad = match &lv {
            LimitValue::Norm(x) => *x <= 0.0,
            LimitValue::PerAxis(v) => v.iter().any(|x| *x <= 0.0),
        };
        if bad {
            let d = InvalidValue::Limit { what }.diag(e.span);
            self.push(d);
            return None;
        }
        Some(lv)
    }

    pub(super) fn task(
        &mut self,
        t: &ast::TaskItem,
        robot: &Robot,
        elements: &[Element],
        objects: &[SceneObject],
        probes: &[Probe],
    ) -> Task {
        let limits = t
            .limits
            .iter()
            .filter_map(|l| self.limit(&l.node, robot).map(|x| Spanned::new(x, l.span)))
            .collect();
        let captures = self.declare_captures(t, probes, objects);
        let mut phases = Vec::new();
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for ph in &t.phases {
            if let Some(first) = seen.get(ph.node.name.node.as_str()) {
                let d = DuplicateName::Phase {
                    name: &ph.node.name.node,
                    first: *first,
                }
                .diag(ph.node.name.span);
                self.push(d);
            } else {
                seen.insert(&ph.node.name.node, ph.node.name.span);
            }
            let phase = self.bound(&ph.node.bind, |r| {
                r.phase(&ph.node, ph.span, robot, elements, objects, probes)
            });
            phases.push(phase);
        }
        let names: Vec<&str> = t.phases.iter().map(|p| p.node.name.node.as_str()).collect();
        for (ph, out) in t.phases.iter().zip(phases.iter_mut()) {
            self.bound(&ph.node.bind, |r| {
                r.reactions(&ph.node, &names, probes, objects, out);
            });
        }
        let phases = self.unroll(t, phases, probes, objects);
        let mut task = Task {
            name: t.name.clone(),
            limits,
            phases,
            captures,
            blocks: Vec::new(),
            guards: Vec::new(),
        };
        self.parallel(t, &mut task, elements, (probes, objects));
        task
    }

    pub(super) fn duration(&mut self, e: &Spanned<Expr>, what: &str) -> Option<f64> {
        let v = self.scalar(e, Dim::TIME, what)?;
        if v < 0.0 || !v.is_finite() {
            let d = InvalidValue::NegativeTime { what }.diag(e.span);
            self.push(d);
            return None;
        }
        Some(v)
    }

    pub(super) fn once<'e>(
        &mut self,
        list: &'e [Spanned<Expr>],
        what: &str,
    ) -> Option<&'e Spanned<Expr>> {
        for extra in list.iter().skip(1) {
            let d = DuplicateName::Clause {
                what,
                first: list[0].span,
            }
            .diag(extra.span);
            self.push(d);
        }
        list.first()
    }

    pub(super) fn phase(
        &mut self,
        ph: &ast::PhaseDecl,
        span: Span,
        robot: &Robot,
        elements: &[Element],
        objects: &[SceneObject],
        probes: &[Probe],
    ) -> Phase {
        // An invalid value still counts as given (the error is reported; lints should not pile on).
        let duration = self
            .once(&ph.duration, "for")
            .map(|e| self.duration(e, "phase duration").unwrap_or(0.0));
        let timeout = self
            .once(&ph.timeout, "timeout")
            .map(|e| self.duration(e, "timeout").unwrap_or(0.0));
        for extra in ph.until.iter().skip(1) {
            let d = DuplicateName::Until.diag(extra.span);
            self.push(d);
        }
        let until = ph.until.first().map(|c| {
            let cond = self
                .condition(c, probes, objects)
                .unwrap_or(Condition::Time(0.0));
            if let Condition::Not(inner) = &cond
                && let Condition::Time(_) | Condition::Elapsed(_) = inner.node
            {
                // `until time < T` alone holds at once.
                let what = if matches!(inner.node, Condition::Time(_)) {
                    "time"
                } else {
                    "elapsed"
                };
                let d = InvalidValue::TimeBelow { what }.diag(c.span);
                self.push(d);
            }
            Spanned::new(cond, c.span)
        });
        let mut actions = Vec::new();
        for st in &ph.stmts {
            for a in self.stmt(&st.node, st.span, robot, elements, objects) {
                actions.push(Spanned::new(a, st.span));
            }
        }
        Phase {
            name: ph.name.clone(),
            duration,
            until,
            timeout,
            actions,
            reactions: Vec::new(),
            then: None,
            pass: None,
            loop_exit: None,
            branch: ph.branch.as_ref().map(|b| (b.block, b.index)),
            span,
        }
    }

    /// Unrolls `repeat N { ... }` blocks: `phases` (one per phase written, gotos by that index)
    /// become one phase per pass, and each goto points at its target in the same pass (a
    /// target in another block: its first pass).
    fn unroll(
        &mut self,
        t: &ast::TaskItem,
        phases: Vec<Phase>,
        probes: &[Probe],
        objects: &[SceneObject],
    ) -> Vec<Phase> {
        // (written index, pass) of each phase run, in order.
        let mut order: Vec<(usize, Option<usize>)> = Vec::new();
        // `repeat until`: (index in `order` of the last phase of a pass, its exit).
        let mut exits: Vec<(usize, LoopExit)> = Vec::new();
        let mut k = 0;
        while k < t.phases.len() {
            let Some(rep) = &t.phases[k].node.repeat else {
                order.push((k, None));
                k += 1;
                continue;
            };
            let end = (k..t.phases.len())
                .find(|&j| {
                    t.phases[j]
                        .node
                        .repeat
                        .as_ref()
                        .is_none_or(|r| r.group != rep.group)
                })
                .unwrap_or(t.phases.len());
            let until = rep.until.as_ref().and_then(|c| {
                let cond = self.condition(c, probes, objects)?;
                Some(Spanned::new(cond, c.span))
            });
            let n = self.repeat_count(&rep.count, rep.until.is_some());
            let mut lasts = Vec::new();
            for pass in 1..=n {
                order.extend((k..end).map(|j| (j, Some(pass))));
                if pass < n {
                    lasts.push(order.len() - 1);
                }
            }
            if let Some(until) = until {
                let to = order.len();
                exits.extend(lasts.into_iter().map(|i| {
                    let until = until.clone();
                    (i, LoopExit { until, to })
                }));
            }
            k = end;
        }
        let group = |j: usize| t.phases[j].node.repeat.as_ref().map(|r| r.group);
        let target = |from: usize, pass: Option<usize>, to: usize| -> usize {
            let same = group(from).is_some() && group(from) == group(to);
            order
                .iter()
                .position(|&(j, p)| j == to && (!same || p == pass))
                .unwrap_or(usize::MAX)
        };
        let remap = |o: &mut Outcome, from: usize, pass: Option<usize>| {
            if let Outcome::Goto(to) = o {
                *to = target(from, pass, *to);
            }
        };
        let mut out = Vec::with_capacity(order.len());
        for &(j, pass) in &order {
            let mut ph = phases[j].clone();
            ph.pass = pass;
            for r in &mut ph.reactions {
                remap(&mut r.outcome, j, pass);
            }
            if let Some(th) = &mut ph.then {
                remap(&mut th.node, j, pass);
            }
            out.push(ph);
        }
        for (i, exit) in exits {
            if let Some(ph) = out.get_mut(i) {
                ph.loop_exit = Some(exit);
            }
        }
        // A goto to a phase in a block repeated 0 times has no target: drop it (the count is
        // reported).
        for ph in &mut out {
            ph.reactions
                .retain(|r| !matches!(r.outcome, Outcome::Goto(usize::MAX)));
            if matches!(
                ph.then.as_ref().map(|t| &t.node),
                Some(Outcome::Goto(usize::MAX))
            ) {
                ph.then = None;
            }
        }
        out
    }

    /// The pass count of `repeat N` (`until`: of its `max N`): a whole number of at least 1
    /// (0 passes is reported).
    fn repeat_count(&mut self, e: &Spanned<Expr>, until: bool) -> usize {
        match self.eval(e) {
            Value::Num(q)
                if q.dim == Dim::NONE && q.v >= 1.0 && q.v.fract() == 0.0 && q.v <= 1000.0 =>
            {
                q.v as usize
            }
            other => {
                let found = match &other {
                    Value::Num(q) if q.dim == Dim::NONE => format!("`{}`", q.v),
                    _ => other.describe(),
                };
                let d = InvalidValue::RepeatCount {
                    found: &found,
                    until,
                }
                .diag(e.span);
                self.push(d);
                0
            }
        }
    }

    /// The phase's `when` and `on` statements and its `then`, with every `goto` target resolved
    /// against the task's phase `names`.
    pub(super) fn reactions(
        &mut self,
        ph: &ast::PhaseDecl,
        names: &[&str],
        probes: &[Probe],
        objects: &[SceneObject],
        out: &mut Phase,
    ) {
        let mut seen_on: Vec<(bool, Span)> = Vec::new();
        for st in &ph.stmts {
            let ast::Stmt::React { trigger, outcome } = &st.node else {
                continue;
            };
            let trigger = match trigger {
                ast::Trigger::When(c) => {
                    let Some(cond) = self.condition(c, probes, objects) else {
                        continue;
                    };
                    Trigger::When(Spanned::new(cond, c.span))
                }
                ast::Trigger::Timeout | ast::Trigger::Done => {
                    let timeout = matches!(trigger, ast::Trigger::Timeout);
                    let what = if timeout { "on timeout" } else { "on done" };
                    if let Some((_, first)) = seen_on.iter().find(|(t, _)| *t == timeout) {
                        let d = DuplicateName::Clause {
                            what,
                            first: *first,
                        }
                        .diag(st.span);
                        self.push(d);
                        continue;
                    }
                    seen_on.push((timeout, st.span));
                    if timeout && out.timeout.is_none() {
                        let d = MissingProperty::Timeout {
                            phase: &ph.name.node,
                        }
                        .diag(st.span);
                        self.push(d);
                    }
                    if timeout {
                        Trigger::Timeout
                    } else {
                        Trigger::Done
                    }
                }
            };
            let Some(outcome) = self.outcome(outcome, names) else {
                continue;
            };
            out.reactions.push(Reaction {
                trigger,
                outcome,
                span: st.span,
            });
        }
        out.then = ph
            .then
            .as_ref()
            .and_then(|t| self.outcome(t, names).map(|o| Spanned::new(o, t.span)));
    }

    fn outcome(&mut self, o: &Spanned<ast::Outcome>, names: &[&str]) -> Option<Outcome> {
        Some(match &o.node {
            ast::Outcome::Succeed => Outcome::Succeed,
            ast::Outcome::Fail(m) => Outcome::Fail(m.clone()),
            ast::Outcome::Goto(n) => match names.iter().position(|x| *x == n.node) {
                Some(i) => Outcome::Goto(i),
                None => {
                    let suggestion = crate::syntax::names::closest(&n.node, names.iter().copied());
                    let d = UnknownName::GotoPhase {
                        name: &n.node,
                        suggestion,
                    }
                    .diag(n.span);
                    self.push(d);
                    return None;
                }
            },
        })
    }

    pub(super) fn condition(
        &mut self,
        c: &Spanned<ast::Condition>,
        probes: &[Probe],
        objects: &[SceneObject],
    ) -> Option<Condition> {
        match &c.node {
            ast::Condition::Any(list) | ast::Condition::All(list) => {
                let v: Vec<_> = list
                    .iter()
                    .filter_map(|x| {
                        self.condition(x, probes, objects)
                            .map(|y| Spanned::new(y, x.span))
                    })
                    .collect();
                if v.len() != list.len() {
                    return None;
                }
                Some(if matches!(c.node, ast::Condition::Any(_)) {
                    Condition::Any(v)
                } else {
                    Condition::All(v)
                })
            }
            ast::Condition::Not(inner) => {
                let x = self.condition(inner, probes, objects)?;
                Some(Condition::Not(Box::new(Spanned::new(x, inner.span))))
            }
            ast::Condition::Test(e) if let Some(c) = self.input_test(e) => c,
            ast::Condition::Test(e) if matches!(&e.node, Expr::Call { callee, .. } if callee.node == "grasped" || callee.node == "grip_failed") =>
            {
                let probe = self.inline_probe(e, probes.len(), objects)??;
                Some(Condition::Probe {
                    probe: ProbeId(probe),
                    above: true,
                    threshold: 0.5,
                    relative: None,
                })
            }
            ast::Condition::Test(e) => match &e.node {
                Expr::Call { callee, args, .. } if callee.node == "settled" && !args.is_empty() => {
                    let el = self.cartesian_element(&args[0])?;
                    let within = match args.get(1) {
                        Some(a) => self.scalar(a, Dim::LENGTH, "settled tolerance")?,
                        None => 0.005,
                    };
                    let speed = match args.get(2) {
                        Some(a) => self.scalar(a, Dim::SPEED, "settled speed")?,
                        None => 0.01,
                    };
                    Some(Condition::Settled {
                        element: el,
                        within,
                        speed,
                    })
                }
                _ => {
                    let d = InvalidValue::NotACondition.diag(e.span);
                    self.push(d);
                    None
                }
            },
            ast::Condition::Compare { lhs, op, rhs } => {
                self.comparison(lhs, op, rhs, probes, objects)
            }
        }
    }

    /// `LHS OP RHS`: `time`, `elapsed`, `distance(E)`, or a probe (named, or written inline
    /// as in `tip_force(left).norm`) against a threshold in its unit.
    fn comparison(
        &mut self,
        lhs: &Spanned<Expr>,
        op: &Spanned<ast::CmpOp>,
        rhs: &Spanned<Expr>,
        probes: &[Probe],
        objects: &[SceneObject],
    ) -> Option<Condition> {
        let above = matches!(op.node, ast::CmpOp::Gt | ast::CmpOp::Ge);
        if let Some(c) = self.input_comparison(lhs, above, rhs) {
            return c;
        }
        match &lhs.node {
            Expr::Name(n) if (n == "time" || n == "elapsed") && !self.is_defined(n) => {
                let t = self.duration(rhs, n)?;
                let reached = if n == "time" {
                    Condition::Time(t)
                } else {
                    Condition::Elapsed(t)
                };
                Some(if above {
                    reached
                } else {
                    // Before T: not yet T (only useful joined with `and`; see `phase`).
                    Condition::Not(Box::new(Spanned::new(reached, lhs.span)))
                })
            }
            Expr::Call { callee, args, .. } if callee.node == "distance" && args.len() == 1 => {
                let el = self.cartesian_element(&args[0])?;
                let within = self.scalar(rhs, Dim::LENGTH, "distance")?;
                let close = Condition::Distance {
                    element: el,
                    within,
                };
                Some(if above {
                    // Farther than D: not within D.
                    Condition::Not(Box::new(Spanned::new(close, lhs.span)))
                } else {
                    close
                })
            }
            _ => {
                let threshold = self.eval(rhs);
                let (lv, inline) = match self.inline_probe(lhs, probes.len(), objects) {
                    Some(Some(i)) => (Value::Entity(Entity::Probe(i)), true),
                    // A probe call whose error is already reported.
                    Some(None) => return None,
                    None => (self.eval(lhs), false),
                };
                let kind_of = |r: &Self, i: usize| -> Option<ProbeKind> {
                    probes.get(i).map(|p| p.kind.clone()).or_else(|| {
                        let k = i.checked_sub(probes.len())?;
                        r.inline_probes.get(k).map(|p| p.kind.clone())
                    })
                };
                let probe = match lv {
                    Value::Entity(Entity::Probe(i)) => kind_of(self, i).map(|k| (i, k)),
                    _ => None,
                };
                let (th, relative) = match threshold {
                    Value::Num(th) => (th, None),
                    Value::Captured { read, offset, dim } => {
                        (crate::check::value::Q { v: offset, dim }, Some(read))
                    }
                    _ => {
                        self.expected(rhs.span, "threshold", "a quantity", &threshold);
                        return None;
                    }
                };
                let Some((pi, kind)) = probe.filter(|(_, k)| k.is_force() || th.dim != Dim::FORCE)
                else {
                    if th.dim == Dim::FORCE {
                        let d = ForceConditionWithoutSource {
                            found: &lv.describe(),
                        }
                        .diag(lhs.span);
                        self.push(d);
                    } else {
                        self.expected(
                            lhs.span,
                            "the left side of a condition",
                            "`time`, `elapsed`, a probe or `distance(ELEMENT)`",
                            &lv,
                        );
                    }
                    return None;
                };
                let want = self.probe_dim(&kind);
                if th.dim != want {
                    let name = if inline {
                        probe_text(lhs)
                    } else {
                        probes
                            .get(pi)
                            .map(|p| p.name.node.clone())
                            .unwrap_or_default()
                    };
                    self.dim_error(rhs.span, want, th.dim, &format!("threshold for `{name}`"));
                    return None;
                }
                Some(Condition::Probe {
                    probe: ProbeId(pi),
                    above,
                    threshold: th.v,
                    relative,
                })
            }
        }
    }

    /// Whether `n` names a constant or an item of the script.
    fn is_defined(&self, n: &str) -> bool {
        self.names.contains_key(n) || self.lets.contains_key(n)
    }

    /// A probe written inline in a condition, such as `tip_force(left).norm`: resolved, added to
    /// the inline probes (once per distinct signal) and its index returned (after the `named`
    /// probes). `None` when `e` is not a call of a probe function, `Some(None)` when it is one
    /// with an error (reported here).
    pub(super) fn inline_probe(
        &mut self,
        e: &Spanned<Expr>,
        named: usize,
        objects: &[SceneObject],
    ) -> Option<Option<usize>> {
        let (call, member) = match &e.node {
            Expr::Member {
                base,
                name,
                args: None,
            } => (&**base, Some(name)),
            _ => (e, None),
        };
        let Expr::Call { callee, .. } = &call.node else {
            return None;
        };
        if !super::probe::is_probe_function(&callee.node) || self.is_defined(&callee.node) {
            return None;
        }
        let Some(kind) = self.probe_kind(call, member, objects, e) else {
            return Some(None);
        };
        if let Some(k) = self.inline_probes.iter().position(|p| p.kind == kind) {
            return Some(Some(named + k));
        }
        self.inline_probes.push(Probe {
            name: Spanned::new(probe_text(e), e.span),
            kind,
            span: e.span,
        });
        Some(Some(named + self.inline_probes.len() - 1))
    }

    pub(super) fn after(&mut self, a: &Option<Spanned<Expr>>) -> f64 {
        a.as_ref()
            .and_then(|e| self.duration(e, "delay"))
            .unwrap_or(0.0)
    }

    pub(super) fn limit(&mut self, l: &ast::LimitStmt, robot: &Robot) -> Option<Limit> {
        let Some(&(_, kind, dim)) = LIMITS.iter().find(|k| k.0 == l.kind.node) else {
            let d = UnknownProperty::Limit { kind: &l.kind.node }.diag(l.kind.span);
            self.push(d);
            return None;
        };
        let value = self.limit_value(&l.value, dim, &format!("{} limit", l.kind.node));
        let Some(on) = &l.on else {
            let d = MissingProperty::LimitTarget.diag(l.kind.span);
            self.push(d);
            return None;
        };
        let target = match &on.node {
            Expr::Call { callee, args, .. } if callee.node == "sum" && args.len() == 1 => {
                LimitTarget::Sum(self.arm_of(&args[0])?)
            }
            _ => match self.eval(on) {
                Value::Entity(Entity::Element(i)) => LimitTarget::Element(ElementId(i)),
                Value::Entity(Entity::Arm(i)) => LimitTarget::Arm(ArmId(i)),
                other => {
                    self.expected(
                        on.span,
                        "limit target",
                        "`sum(ARM)`, an element or an arm",
                        &other,
                    );
                    return None;
                }
            },
        };
        let value = value?;
        if let (LimitTarget::Arm(a), LimitValue::PerAxis(v)) = (target, &value) {
            let n = robot.arms.get(a.0).map_or(0, |x| x.num_dof);
            if n > 0 && v.len() != n {
                let d = WrongLength::JointLimits {
                    arm: &robot.arms[a.0].name.node,
                    n,
                    found: v.len(),
                }
                .diag(l.value.span);
                self.push(d);
            }
        }
        Some(Limit {
            kind,
            value,
            target,
        })
    }
}

/// The text of a probe expression such as `tip_force(left).norm`, rebuilt from the syntax tree
/// (used as the name of a probe written inline in a condition).
pub(super) fn probe_text(e: &Spanned<Expr>) -> String {
    match &e.node {
        Expr::Name(n) => n.clone(),
        Expr::Str(s) => format!("\"{s}\""),
        Expr::Call { callee, args, .. } => format!(
            "{}({})",
            callee.node,
            args.iter().map(probe_text).collect::<Vec<_>>().join(", ")
        ),
        Expr::Member { base, name, .. } => format!("{}.{}", probe_text(base), name.node),
        _ => "signal".to_string(),
    }
}
