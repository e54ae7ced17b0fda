//! Lowering the AST to a [`Program`]: resolving names, evaluating constants and quantities to
//! SI, checking units, shapes and URDF frames, and reporting every problem found on the way.

use super::lints::{self, Lint};
use super::model_info::ModelInfo;
use super::program::*;
use super::units::{Dim, parse_unit};
use super::value::{self, ArithError, Entity, Q, Value};
use crate::diagnostics::Diagnostic;
use crate::span::{Span, Spanned};
use crate::syntax::ast::{self, Expr, Item, Property, Stmt};
pub use crate::syntax::names::closest;
use nalgebra::{DMatrix, DVector, Matrix6, UnitQuaternion, Vector3};
use std::collections::HashMap;

/// Side information the lints need that is not part of the program: spans of gain values.
#[derive(Debug, Default)]
pub struct SpanTable {
    /// Span of each element's `stiffness` value.
    pub stiffness: HashMap<usize, Span>,
    /// Span of each element's `reference` value.
    pub reference: HashMap<usize, Span>,
    /// Span of each element's `max_force` value.
    pub max_force: HashMap<usize, Span>,
}

pub struct Resolver<'a> {
    pub diags: Vec<Diagnostic>,
    pub spans: SpanTable,
    model: Option<&'a ModelInfo>,
    names: HashMap<String, (Entity, Span)>,
    lets: HashMap<String, (Value, Span)>,
    /// Degrees of freedom per arm: from the model, else from the first joint vector seen.
    dof: Vec<Option<usize>>,
    /// Kind word of each element as written (`cartesian`, `joint`...).
    element_kinds: Vec<String>,
    /// Kind of each scene object (`cloth`, `table`...), once the scene is resolved.
    object_kinds: Vec<&'static str>,
    /// Names of items that did not parse: uses of them are not reported.
    broken: Vec<String>,
    /// Bars bolted from a named phase: (object index, phase name).
    bar_phases: Vec<(usize, Spanned<String>)>,
}

fn report(
    l: &Lint,
    span: Span,
    message: impl Into<String>,
    label: impl Into<String>,
) -> Diagnostic {
    l.diag(message).with_label(span, label)
}

const NO_SPAN: Span = Span::new(0, 0);

impl<'a> Resolver<'a> {
    pub fn new(model: Option<&'a ModelInfo>) -> Self {
        Resolver {
            diags: Vec::new(),
            spans: SpanTable::default(),
            model,
            names: HashMap::new(),
            lets: HashMap::new(),
            dof: Vec::new(),
            bar_phases: Vec::new(),
            broken: Vec::new(),
            object_kinds: Vec::new(),
            element_kinds: Vec::new(),
        }
    }

    fn push(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn declare(&mut self, name: &ast::Name, e: Entity) {
        if name.node.is_empty() {
            return;
        }
        if let Some((_, first)) = self.names.get(&name.node) {
            let d = report(
                &lints::duplicate_name::LINT,
                name.span,
                format!("the name `{}` is defined twice", name.node),
                "defined again here",
            )
            .with_label(*first, "first defined here")
            .with_help("give each robot, arm, constant, object, element and probe its own name");
            self.push(d);
        } else {
            self.names.insert(name.node.clone(), (e, name.span));
        }
    }

    /// Resolves a whole script.
    /// Resolves a whole script; `first_char_len` is the byte length of its first character
    /// (where file-level problems are shown).
    pub fn program(&mut self, ast: &ast::Ast, first_char_len: usize) -> Program {
        self.broken = ast.broken_names.clone();
        let whole = Span::from_range(0..first_char_len);
        // Pass 1: declare every name so that items may refer to later ones.
        let mut robots = Vec::new();
        let mut tasks = Vec::new();
        let (mut n_arms, mut n_obj, mut n_el, mut n_pr) = (0, 0, 0, 0);
        for item in &ast.items {
            match &item.node {
                Item::Robot(r) => {
                    robots.push((r, item.span));
                    self.declare(&r.name, Entity::Robot);
                    for a in &r.arms {
                        if robots.len() == 1 {
                            self.declare(&a.node.name, Entity::Arm(n_arms));
                            n_arms += 1;
                        }
                    }
                }
                Item::Scene(s) => {
                    for o in &s.objects {
                        self.declare(&o.node.name, Entity::Object(n_obj));
                        n_obj += 1;
                    }
                }
                Item::Element(e) => {
                    self.declare(&e.name, Entity::Element(n_el));
                    self.element_kinds.push(e.kind.node.clone());
                    n_el += 1;
                }
                Item::Probe(p) => {
                    self.declare(&p.name, Entity::Probe(n_pr));
                    n_pr += 1;
                }
                Item::Task(t) => tasks.push((t, item.span)),
                Item::Let(_) => {}
            }
        }
        for extra in robots.iter().skip(1) {
            let d = report(
                &lints::duplicate_name::LINT,
                extra.0.name.span,
                "a script describes one robot",
                "second robot here",
            )
            .with_label(robots[0].0.name.span, "first robot here");
            self.push(d);
        }
        for extra in tasks.iter().skip(1) {
            let d = report(
                &lints::duplicate_name::LINT,
                extra.0.name.span,
                "a script has one task",
                "second task here",
            )
            .with_label(tasks[0].0.name.span, "first task here")
            .with_help("put all phases into one task");
            self.push(d);
        }
        // Constants, in order.
        for item in &ast.items {
            if let Item::Let(l) = &item.node {
                if l.name.node.is_empty() {
                    continue;
                }
                let v = self.eval(&l.value);
                if let Some((_, first)) = self.names.get(&l.name.node) {
                    let d = report(
                        &lints::duplicate_name::LINT,
                        l.name.span,
                        format!("the name `{}` is defined twice", l.name.node),
                        "defined again here",
                    )
                    .with_label(*first, "first defined here");
                    self.push(d);
                    continue;
                }
                if let Some((_, first)) = self.lets.get(&l.name.node) {
                    let d = report(
                        &lints::duplicate_name::LINT,
                        l.name.span,
                        format!("the constant `{}` is defined twice", l.name.node),
                        "defined again here",
                    )
                    .with_label(*first, "first defined here");
                    self.push(d);
                    continue;
                }
                self.lets.insert(l.name.node.clone(), (v, l.name.span));
            }
        }
        let robot_broken = ast.broken_kinds.iter().any(|k| k == "robot");
        let task_broken = ast.broken_kinds.iter().any(|k| k == "task");
        let mut robot = match robots.first() {
            Some((r, span)) => self.robot(r, *span),
            None => {
                let d = report(
                    &lints::missing_item::LINT,
                    whole,
                    "this script has no `robot`",
                    "expected a robot in this file",
                )
                .with_help("start with `robot NAME = urdf(\"package://...\") { arm left = chain(base -> left_gripper) }`");
                if !robot_broken {
                    self.push(d);
                }
                Robot {
                    name: Spanned::new(String::new(), NO_SPAN),
                    urdf_candidates: Vec::new(),
                    urdf_path: None,
                    arms: Vec::new(),
                    rate_hz: 1000.0,
                    rate_span: NO_SPAN,
                    span: NO_SPAN,
                }
            }
        };
        let mut objects = Vec::new();
        for item in &ast.items {
            if let Item::Scene(s) = &item.node {
                for o in &s.objects {
                    let obj = self.object(&o.node, o.span, &objects);
                    objects.push(obj);
                }
            }
        }
        self.object_kinds = objects
            .iter()
            .map(|o: &SceneObject| match o.kind {
                ObjectKind::Table { .. } => "table",
                ObjectKind::Shoe { .. } => "shoe",
                ObjectKind::Cloth { .. } => "cloth",
                ObjectKind::Bar { .. } => "bar",
            })
            .collect();
        let mut elements = Vec::new();
        for item in &ast.items {
            if let Item::Element(e) = &item.node {
                let idx = elements.len();
                elements.push(self.element(e, item.span, idx, &robot));
            }
        }
        for (arm, dof) in robot.arms.iter_mut().zip(&self.dof) {
            if arm.num_dof == 0 {
                arm.num_dof = dof.unwrap_or(0);
            }
        }
        let mut probes = Vec::new();
        for item in &ast.items {
            if let Item::Probe(p) = &item.node {
                probes.push(self.probe(p, item.span, &objects));
            }
        }
        let task = match tasks.first() {
            Some((t, _)) => self.task(t, &robot, &elements, &objects, &probes),
            None => {
                let d = report(
                    &lints::missing_item::LINT,
                    whole,
                    "this script has no `task`",
                    "expected a task in this file",
                )
                .with_help("add `task NAME { phase NAME for 5 s { add ELEMENT } }`");
                if !task_broken {
                    self.push(d);
                }
                Task {
                    name: Spanned::new(String::new(), NO_SPAN),
                    limits: Vec::new(),
                    phases: Vec::new(),
                }
            }
        };
        for (obj, name) in std::mem::take(&mut self.bar_phases) {
            match task.phases.iter().position(|ph| ph.name.node == name.node) {
                Some(i) => {
                    if let Some(SceneObject {
                        kind: ObjectKind::Bar { attach_phase, .. },
                        ..
                    }) = objects.get_mut(obj)
                    {
                        *attach_phase = Some(i);
                    }
                }
                None => {
                    let d = report(
                        &lints::unknown_name::LINT,
                        name.span,
                        format!("there is no phase `{}`", name.node),
                        "not a phase of the task",
                    );
                    self.push(d);
                }
            }
        }
        Program {
            robot,
            objects,
            elements,
            probes,
            task,
        }
    }

    // ------------------------------------------------------------ robot

    fn pick_frame(&mut self, alts: &[ast::Name], arm: &str) -> Spanned<String> {
        let Some(first) = alts.first() else {
            return Spanned::new(String::new(), NO_SPAN);
        };
        let Some(model) = self.model else {
            return first.clone();
        };
        if let Some(found) = alts.iter().find(|a| model.has_frame(&a.node)) {
            return found.clone();
        }
        let span = alts
            .iter()
            .map(|a| a.span)
            .reduce(Span::join)
            .unwrap_or(first.span);
        let names: Vec<String> = alts.iter().map(|a| format!("`{}`", a.node)).collect();
        let suggestion = closest(&first.node, model.links.keys().map(|s| s.as_str()));
        let mut d = report(
            &lints::unknown_frame::LINT,
            span,
            format!(
                "arm `{arm}`: frame {} is not in the URDF `{}`",
                names.join(" | "),
                model.source
            ),
            "no such link",
        );
        d = d.with_help(match suggestion {
            Some(s) => format!(
                "did you mean `{s}`? (list alternatives as `a | b` to support several URDFs)"
            ),
            None => "list alternatives as `a | b` to support several URDFs".into(),
        });
        self.push(d);
        first.clone()
    }

    fn robot(&mut self, r: &ast::RobotItem, span: Span) -> Robot {
        let mut arms = Vec::new();
        for a in &r.arms {
            let base = self.pick_frame(&a.node.base, &a.node.name.node);
            let tip = self.pick_frame(&a.node.tip, &a.node.name.node);
            let mut joints = Vec::new();
            if let Some(m) = self.model
                && m.has_frame(&base.node)
                && m.has_frame(&tip.node)
            {
                match m.chain_joints(&base.node, &tip.node) {
                    Some(j) => joints = j,
                    None => {
                        let d = report(
                            &lints::unknown_frame::LINT,
                            tip.span,
                            format!(
                                "arm `{}`: `{}` does not hang below `{}` in the URDF",
                                a.node.name.node, tip.node, base.node
                            ),
                            "not reachable from the base",
                        )
                        .with_label(base.span, "base frame")
                        .with_help("choose a tip frame below the base in the URDF tree");
                        self.push(d);
                    }
                }
            }
            if let Some(list) = &a.node.joints {
                joints = self.explicit_joints(list, &joints, &a.node.name.node);
            }
            // Without a model (or a chain) the first joint vector written sets the DOF.
            self.dof.push((!joints.is_empty()).then_some(joints.len()));
            arms.push(Arm {
                name: a.node.name.clone(),
                base,
                tip,
                tip_alternatives: a.node.tip.iter().map(|t| t.node.clone()).collect(),
                num_dof: joints.len(),
                joints,
                span: a.span,
            });
        }
        let mut rate_hz = 1000.0;
        let mut rate_span = r.name.span;
        for (i, rate) in r.rates.iter().enumerate() {
            if i > 0 {
                let d = report(
                    &lints::duplicate_name::LINT,
                    rate.span,
                    "the control rate is given twice",
                    "second rate here",
                )
                .with_label(r.rates[0].span, "first rate here");
                self.push(d);
                continue;
            }
            if let Some(v) = self.scalar(rate, Dim::FREQUENCY, "the control rate") {
                if v > 0.0 {
                    rate_hz = v;
                } else {
                    let d = report(
                        &lints::invalid_value::LINT,
                        rate.span,
                        "the control rate must be positive",
                        "not positive",
                    );
                    self.push(d);
                }
            }
            rate_span = rate.span;
        }
        Robot {
            name: r.name.clone(),
            urdf_candidates: r.sources.clone(),
            urdf_path: self.model.map(|m| m.path.clone()),
            arms,
            rate_hz,
            rate_span,
            span,
        }
    }

    /// Checks a written joint list against the chain's movable joints (when the model is loaded).
    fn explicit_joints(
        &mut self,
        list: &[Spanned<String>],
        chain: &[String],
        arm: &str,
    ) -> Vec<String> {
        if let Some(m) = self.model {
            for j in list {
                let problem = if !m.has_joint(&j.node) {
                    Some(("is not in the URDF", "no such joint"))
                } else if !chain.is_empty() && !chain.contains(&j.node) {
                    Some(("is not a movable joint of this chain", "not on the chain"))
                } else {
                    None
                };
                if let Some((what, label)) = problem {
                    let mut d = report(
                        &lints::unknown_frame::LINT,
                        j.span,
                        format!("arm `{arm}`: joint `{}` {what}", j.node),
                        label,
                    );
                    if let Some(s) = closest(&j.node, chain.iter().map(String::as_str)) {
                        d = d.with_help(format!("did you mean `{s}`?"));
                    } else if !chain.is_empty() {
                        d = d.with_help(format!("the chain's joints are {}", chain.join(", ")));
                    }
                    self.push(d);
                }
            }
        }
        let missing: Vec<&str> = chain
            .iter()
            .filter(|c| !list.iter().any(|j| &j.node == *c))
            .map(String::as_str)
            .collect();
        if !missing.is_empty() && self.model.is_some() {
            let span = list
                .iter()
                .map(|j| j.span)
                .reduce(Span::join)
                .unwrap_or(NO_SPAN);
            let d = report(
                &lints::invalid_value::LINT,
                span,
                format!(
                    "arm `{arm}`: the joint list leaves out {}",
                    missing.join(", ")
                ),
                "incomplete joint list",
            )
            .with_help(
                "list every movable joint of the chain once, in the order joint vectors use",
            );
            self.push(d);
        }
        let mut seen: Vec<&str> = Vec::new();
        for j in list {
            if seen.contains(&j.node.as_str()) {
                let d = report(
                    &lints::duplicate_name::LINT,
                    j.span,
                    format!("joint `{}` is listed twice", j.node),
                    "listed again",
                );
                self.push(d);
            }
            seen.push(&j.node);
        }
        list.iter().map(|j| j.node.clone()).collect()
    }

    // ------------------------------------------------------------ evaluation

    fn unknown_name(&mut self, name: &str, span: Span) {
        if self.broken.iter().any(|b| b == name) {
            return;
        }
        let candidates: Vec<&str> = self
            .names
            .keys()
            .chain(self.lets.keys())
            .map(|s| s.as_str())
            .collect();
        let mut d = report(
            &lints::unknown_name::LINT,
            span,
            format!("unknown name `{name}`"),
            "not defined",
        );
        if let Some(s) = closest(name, candidates.into_iter()) {
            d = d.with_help(format!("did you mean `{s}`?"));
        } else {
            d = d.with_help("define it with `let`, `element`, `probe`, `arm` or in the `scene`");
        }
        self.push(d);
    }

    fn arith_error(&mut self, e: ArithError, span: Span, op: &str) {
        let d = match e {
            ArithError::Units(a, b) => report(
                &lints::unit_mismatch::LINT,
                span,
                format!("cannot {op} {a} and {b}"),
                "units differ",
            )
            .with_help("both sides must have the same unit"),
            ArithError::Shapes(a, b) => report(
                &lints::invalid_value::LINT,
                span,
                format!("cannot {op} {a} and {b}"),
                "these do not combine",
            ),
        };
        self.push(d);
    }

    fn unit_of(&mut self, u: &Option<Spanned<String>>) -> (f64, Dim) {
        match u {
            None => (1.0, Dim::NONE),
            Some(u) => match parse_unit(&u.node) {
                Ok(x) => x,
                Err(msg) => {
                    let d = report(&lints::unit_mismatch::LINT, u.span, msg, "unknown unit");
                    self.push(d);
                    (f64::NAN, Dim::NONE)
                }
            },
        }
    }

    /// Evaluates an expression; errors are reported and give [`Value::Bad`].
    pub fn eval(&mut self, e: &Spanned<Expr>) -> Value {
        match &e.node {
            Expr::Error => Value::Bad,
            Expr::Number { value, unit } => {
                let (s, dim) = self.unit_of(unit);
                Value::Num(Q { v: value * s, dim })
            }
            Expr::Vector { items, unit } => {
                let (s, udim) = self.unit_of(unit);
                let vals: Vec<Value> = items.iter().map(|i| self.eval(i)).collect();
                if vals.iter().any(|v| matches!(v, Value::Bad)) {
                    return Value::Bad;
                }
                if vals.iter().all(|v| matches!(v, Value::Num(_))) {
                    let mut out = Vec::with_capacity(vals.len());
                    for (v, item) in vals.iter().zip(items) {
                        if let Value::Num(q) = v {
                            if unit.is_some() && !q.dim.is_none() {
                                let d = report(
                                    &lints::unit_mismatch::LINT,
                                    item.span,
                                    "this entry has its own unit and the vector has one too",
                                    "unit given twice",
                                )
                                .with_help("write the unit once, after `]`, or on every entry");
                                self.push(d);
                                return Value::Bad;
                            }
                            out.push(Q {
                                v: q.v * s,
                                dim: q.dim.times(udim),
                            });
                        }
                    }
                    Value::Vector(out)
                } else if unit.is_some() {
                    let d = report(
                        &lints::invalid_value::LINT,
                        e.span,
                        "only a vector of numbers can have a unit",
                        "not all entries are numbers",
                    );
                    self.push(d);
                    Value::Bad
                } else if vals
                    .iter()
                    .all(|v| matches!(v, Value::Vector(r) if r.len() == vals.len()))
                {
                    // `[[..], [..]]` with as many rows as columns: a matrix given row by row.
                    self.matrix_rows(&vals, e.span)
                } else {
                    Value::List(vals)
                }
            }
            Expr::Str(s) => Value::Str(s.clone()),
            Expr::Name(n) => {
                if let Some((v, _)) = self.lets.get(n) {
                    return v.clone();
                }
                if let Some((ent, _)) = self.names.get(n) {
                    return Value::Entity(*ent);
                }
                if n == "start" {
                    return Value::Ref(PoseRef {
                        base: RefBase::Start,
                        offset: Vector3::zeros(),
                    });
                }
                Value::Word(n.clone())
            }
            Expr::Neg(inner) => {
                let v = self.eval(inner);
                match value::neg(&v) {
                    Some(v) => v,
                    None => {
                        let d = report(
                            &lints::invalid_value::LINT,
                            e.span,
                            format!("cannot negate {}", v.describe()),
                            "not a number",
                        );
                        self.push(d);
                        Value::Bad
                    }
                }
            }
            Expr::Binary { op, lhs, rhs } => {
                let a = self.eval(lhs);
                let b = self.eval(rhs);
                if matches!(a, Value::Bad) || matches!(b, Value::Bad) {
                    return Value::Bad;
                }
                for (v, s) in [(&a, lhs.span), (&b, rhs.span)] {
                    if let Value::Word(w) = v {
                        let w = w.clone();
                        self.unknown_name(&w, s);
                        return Value::Bad;
                    }
                }
                let r = match op {
                    ast::BinOp::Add => value::add(&a, &b, 1.0),
                    ast::BinOp::Sub => value::add(&a, &b, -1.0),
                    ast::BinOp::Mul => value::mul(&a, &b, false),
                    ast::BinOp::Div => value::mul(&a, &b, true),
                };
                match r {
                    Ok(v) => v,
                    Err(err) => {
                        let verb = match op {
                            ast::BinOp::Add => "add",
                            ast::BinOp::Sub => "subtract",
                            ast::BinOp::Mul => "multiply",
                            ast::BinOp::Div => "divide",
                        };
                        self.arith_error(err, e.span, verb);
                        Value::Bad
                    }
                }
            }
            Expr::Member { base, name, args } => {
                let b = self.eval(base);
                match (&b, name.node.as_str(), args) {
                    (Value::Entity(Entity::Element(i)), "reference", None) => {
                        let kind = self.element_kinds.get(*i).map_or("", String::as_str);
                        if kind != "cartesian" {
                            let d = report(
                                &lints::invalid_value::LINT,
                                e.span,
                                format!(
                                    "only a Cartesian element's reference is a pose; this is a `{kind}` element"
                                ),
                                "not a Cartesian reference",
                            );
                            self.push(d);
                            return Value::Bad;
                        }
                        Value::Ref(PoseRef {
                            base: RefBase::Element(ElementId(*i)),
                            offset: Vector3::zeros(),
                        })
                    }
                    (Value::Entity(Entity::Object(i)), "corner" | "point", Some(a)) => {
                        let idx = a
                            .first()
                            .and_then(|x| self.count(x, "a corner index"))
                            .unwrap_or(0);
                        let kind = self.object_kinds.get(*i).copied().unwrap_or("cloth");
                        if kind != "cloth" || idx > 3 || a.len() != 1 {
                            let d = report(
                                &lints::invalid_value::LINT,
                                e.span,
                                if kind == "cloth" {
                                    "a cloth has corners 0 to 3, written `.corner(N)`".to_string()
                                } else {
                                    format!("only a cloth has corners; this is a {kind}")
                                },
                                "no such corner",
                            )
                            .with_help(
                                "cloth corners count counter-clockwise from (+x, +y): 0, 1, 2, 3",
                            );
                            self.push(d);
                            return Value::Bad;
                        }
                        Value::Ref(PoseRef {
                            base: RefBase::ObjectPoint {
                                object: ObjectId(*i),
                                index: idx,
                            },
                            offset: Vector3::zeros(),
                        })
                    }
                    (Value::Bad, _, _) => Value::Bad,
                    (Value::Word(w), _, _) => {
                        let w = w.clone();
                        self.unknown_name(&w, base.span);
                        Value::Bad
                    }
                    _ => {
                        let d = report(
                            &lints::invalid_value::LINT,
                            name.span,
                            format!("{} has no `.{}` here", b.describe(), name.node),
                            "unknown member",
                        )
                        .with_help("elements have `.reference`; cloths have `.corner(N)`");
                        self.push(d);
                        Value::Bad
                    }
                }
            }
            Expr::Call { callee, args, unit } => {
                let v = self.call(callee, args, e.span);
                if unit.is_none() || matches!(v, Value::Bad) {
                    return v;
                }
                let (scale, dim) = self.unit_of(unit);
                let already = match &v {
                    Value::Num(q) => !q.dim.is_none(),
                    Value::Vector(x) | Value::Matrix(_, x) => x.iter().any(|q| !q.dim.is_none()),
                    _ => false,
                };
                if already {
                    let d = report(
                        &lints::unit_mismatch::LINT,
                        e.span,
                        "these values have units of their own and a unit after them",
                        "unit given twice",
                    )
                    .with_help("write the unit once: after the call, or on every entry");
                    self.push(d);
                    return Value::Bad;
                }
                match value::mul(&v, &Value::Num(Q { v: scale, dim }), false) {
                    Ok(x) => x,
                    Err(_) => {
                        let d = report(
                            &lints::invalid_value::LINT,
                            e.span,
                            format!(
                                "only numbers, vectors and matrices take a unit, found {}",
                                v.describe()
                            ),
                            "cannot have a unit",
                        );
                        self.push(d);
                        Value::Bad
                    }
                }
            }
        }
    }

    /// When `e` names a constant, points the diagnostics added since `n0` at its definition too.
    fn note_origin(&mut self, e: &Spanned<Expr>, n0: usize) {
        let Expr::Name(n) = &e.node else { return };
        let Some((_, def)) = self.lets.get(n) else {
            return;
        };
        let def = *def;
        for d in self.diags.iter_mut().skip(n0) {
            if d.labels.iter().all(|l| l.span != def) {
                d.labels.push(crate::diagnostics::Label {
                    span: def,
                    message: format!("`{n}` is defined here"),
                });
            }
        }
    }

    /// Evaluates `e` without keeping its diagnostics (they come again when it is evaluated for real).
    fn peek(&mut self, e: &Spanned<Expr>) -> Value {
        let n = self.diags.len();
        let v = self.eval(e);
        self.diags.truncate(n);
        v
    }

    fn matrix_rows(&mut self, rows: &[Value], span: Span) -> Value {
        let n = rows.len();
        let mut data = Vec::with_capacity(n * n);
        for r in rows {
            if let Value::Vector(v) = r {
                if v.len() != n {
                    let d = report(
                        &lints::wrong_length::LINT,
                        span,
                        format!(
                            "a matrix with {n} rows needs {n} entries in each row, found {}",
                            v.len()
                        ),
                        "not square",
                    );
                    self.push(d);
                    return Value::Bad;
                }
                data.extend_from_slice(v);
            }
        }
        Value::Matrix(n, data)
    }

    fn count(&mut self, e: &Spanned<Expr>, what: &str) -> Option<usize> {
        let v = self.scalar(e, Dim::NONE, what)?;
        if v >= 0.0 && v.fract() == 0.0 && v < 1e6 {
            Some(v as usize)
        } else {
            let d = report(
                &lints::invalid_value::LINT,
                e.span,
                format!("{what} must be a whole number ≥ 0"),
                "not a count",
            );
            self.push(d);
            None
        }
    }

    fn call(&mut self, callee: &ast::Name, args: &[Spanned<Expr>], span: Span) -> Value {
        match callee.node.as_str() {
            "diag" => {
                let mut entries = Vec::new();
                for a in args {
                    match self.eval(a) {
                        Value::Num(q) => entries.push(q),
                        Value::Vector(v) => entries.extend(v),
                        Value::Bad => return Value::Bad,
                        other => {
                            let d = report(
                                &lints::invalid_value::LINT,
                                a.span,
                                format!(
                                    "`diag` takes numbers or vectors, found {}",
                                    other.describe()
                                ),
                                "not a number",
                            );
                            self.push(d);
                            return Value::Bad;
                        }
                    }
                }
                let n = entries.len();
                let mut data = vec![
                    Q {
                        v: 0.0,
                        dim: Dim::NONE
                    };
                    n * n
                ];
                for (i, q) in entries.into_iter().enumerate() {
                    data[i * n + i] = q;
                }
                Value::Matrix(n, data)
            }
            "matrix" => {
                let rows: Vec<Value> = args.iter().map(|a| self.eval(a)).collect();
                if rows.iter().any(|r| matches!(r, Value::Bad)) {
                    return Value::Bad;
                }
                if let Some((r, a)) = rows
                    .iter()
                    .zip(args)
                    .find(|(r, _)| !matches!(r, Value::Vector(_)))
                {
                    let d = report(
                        &lints::invalid_value::LINT,
                        a.span,
                        format!("`matrix` takes one vector per row, found {}", r.describe()),
                        "not a row",
                    );
                    self.push(d);
                    return Value::Bad;
                }
                self.matrix_rows(&rows, span)
            }
            "quat_xyzw" => {
                let v = self.numbers(args, 4, Dim::NONE, "quat_xyzw(x, y, z, w)", span);
                let Some(v) = v else { return Value::Bad };
                let q = nalgebra::Quaternion::new(v[3], v[0], v[1], v[2]);
                if q.norm() < 1e-9 {
                    let d = report(
                        &lints::invalid_value::LINT,
                        span,
                        "a rotation quaternion cannot be zero",
                        "zero quaternion",
                    );
                    self.push(d);
                    return Value::Bad;
                }
                Value::Rot(UnitQuaternion::from_quaternion(q))
            }
            "rpy" => {
                let v = self.numbers(args, 3, Dim::ANGLE, "rpy(roll, pitch, yaw)", span);
                let Some(v) = v else { return Value::Bad };
                Value::Rot(UnitQuaternion::from_euler_angles(v[0], v[1], v[2]))
            }
            "pose" => {
                if args.len() != 2 {
                    let d = report(
                        &lints::wrong_length::LINT,
                        span,
                        format!(
                            "`pose` takes a position and a rotation, found {} arguments",
                            args.len()
                        ),
                        "expected `pose([x, y, z] m, quat_xyzw(..))`",
                    );
                    self.push(d);
                    return Value::Bad;
                }
                let p = self.vec3(&args[0], Dim::LENGTH, "a position");
                let r = match self.eval(&args[1]) {
                    Value::Rot(r) => Some(r),
                    Value::Bad => None,
                    other => {
                        let d = report(
                            &lints::invalid_value::LINT,
                            args[1].span,
                            format!("expected a rotation, found {}", other.describe()),
                            "write `quat_xyzw(x, y, z, w)` or `rpy(r, p, y)`",
                        );
                        self.push(d);
                        None
                    }
                };
                match (p, r) {
                    (Some(position), Some(orientation)) => Value::Pose(Pose {
                        position,
                        orientation,
                    }),
                    _ => Value::Bad,
                }
            }
            "sqrt" => {
                let [a] = args else {
                    let d = report(
                        &lints::wrong_length::LINT,
                        span,
                        "`sqrt` takes one number",
                        "one argument expected",
                    );
                    self.push(d);
                    return Value::Bad;
                };
                match self.eval(a) {
                    Value::Num(q) if q.dim.is_none() && q.v >= 0.0 => Value::Num(Q {
                        v: q.v.sqrt(),
                        dim: Dim::NONE,
                    }),
                    Value::Bad => Value::Bad,
                    other => {
                        let d = report(
                            &lints::invalid_value::LINT,
                            a.span,
                            format!(
                                "`sqrt` takes a plain number ≥ 0, found {}",
                                other.describe()
                            ),
                            "not a plain number",
                        );
                        self.push(d);
                        Value::Bad
                    }
                }
            }
            "identity" => {
                let Some(n) = args.first().and_then(|a| self.count(a, "the size")) else {
                    return Value::Bad;
                };
                let mut data = vec![
                    Q {
                        v: 0.0,
                        dim: Dim::NONE
                    };
                    n * n
                ];
                for i in 0..n {
                    data[i * n + i].v = 1.0;
                }
                Value::Matrix(n, data)
            }
            _ => {
                let d = report(
                    &lints::unknown_name::LINT,
                    callee.span,
                    format!("unknown function `{}`", callee.node),
                    "not a function",
                )
                .with_help("functions are `diag`, `matrix`, `identity`, `quat_xyzw`, `rpy`, `pose` and `sqrt`; probes use `contact_force`, `tension`, `stroke`, `tip_force`, `tip_position` and `joint_torque`");
                self.push(d);
                Value::Bad
            }
        }
    }

    fn numbers(
        &mut self,
        args: &[Spanned<Expr>],
        n: usize,
        dim: Dim,
        shape: &str,
        span: Span,
    ) -> Option<Vec<f64>> {
        if args.len() != n {
            let d = report(
                &lints::wrong_length::LINT,
                span,
                format!("expected {n} arguments, found {}", args.len()),
                format!("write `{shape}`"),
            );
            self.push(d);
            return None;
        }
        let mut out = Vec::with_capacity(n);
        for a in args {
            out.push(self.scalar(a, dim, "this argument")?);
        }
        Some(out)
    }

    // ------------------------------------------------------------ expectations

    fn dim_error(&mut self, span: Span, expected: Dim, found: Dim, what: &str) {
        let d = if found.is_none() {
            report(
                &lints::unit_mismatch::LINT,
                span,
                format!("{what} needs a unit: expected {expected}"),
                "no unit",
            )
            .with_help(format!(
                "write the unit after the number, as in `5 {expected}`"
            ))
        } else {
            let mut d = report(
                &lints::unit_mismatch::LINT,
                span,
                format!("{what}: expected {expected}, found {found}"),
                format!("this is in {found}"),
            );
            if (expected == Dim::ROT_STIFFNESS && found == Dim::LIN_STIFFNESS)
                || (expected == Dim::ROT_DAMPING && found == Dim::LIN_DAMPING)
            {
                d = d.with_help("rotational gains are per radian: use Nm/rad and Nms/rad for the last three entries");
            } else if (expected == Dim::LIN_STIFFNESS && found == Dim::ROT_STIFFNESS)
                || (expected == Dim::LIN_DAMPING && found == Dim::ROT_DAMPING)
            {
                d = d.with_help("translational gains are per metre: use N/m and Ns/m for the first three entries");
            }
            d
        };
        self.push(d);
    }

    fn expected(&mut self, span: Span, what: &str, wanted: &str, v: &Value) {
        if matches!(v, Value::Bad) {
            return;
        }
        if let Value::Word(w) = v {
            let w = w.clone();
            self.unknown_name(&w, span);
            return;
        }
        let d = report(
            &lints::invalid_value::LINT,
            span,
            format!("{what}: expected {wanted}, found {}", v.describe()),
            format!("expected {wanted}"),
        );
        self.push(d);
    }

    /// A scalar of dimension `dim`, in SI; errors are reported.
    pub fn scalar(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str) -> Option<f64> {
        let n0 = self.diags.len();
        let r = self.scalar_inner(e, dim, what);
        self.note_origin(e, n0);
        r
    }

    /// A scalar of dimension `dim`, in SI.
    fn scalar_inner(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str) -> Option<f64> {
        let v = self.eval(e);
        match v {
            Value::Num(q) if q.dim == dim => Some(q.v),
            // Zero is zero in any unit.
            Value::Num(q) if q.v == 0.0 && q.dim.is_none() => Some(0.0),
            Value::Num(q) => {
                self.dim_error(e.span, dim, q.dim, what);
                None
            }
            other => {
                self.expected(e.span, what, &format!("a quantity in {dim}"), &other);
                None
            }
        }
    }

    /// A scalar that must be positive (`strict`) or at least zero.
    fn at_least(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str, strict: bool) -> Option<f64> {
        let v = self.scalar(e, dim, what)?;
        if v > 0.0 || (!strict && v == 0.0) {
            return Some(v);
        }
        let want = if strict { "positive" } else { "zero or more" };
        let d = report(
            &lints::invalid_value::LINT,
            e.span,
            format!("{what} must be {want}"),
            format!("not {want}"),
        );
        self.push(d);
        None
    }

    fn check_entries(
        &mut self,
        span: Span,
        v: &[Q],
        dims: &dyn Fn(usize) -> Dim,
        what: &str,
    ) -> bool {
        for (i, q) in v.iter().enumerate() {
            let want = dims(i);
            if q.dim != want && !(q.v == 0.0 && q.dim.is_none()) {
                self.dim_error(span, want, q.dim, &format!("{what} (entry {})", i + 1));
                return false;
            }
        }
        true
    }

    /// A 3-vector of dimension `dim`; errors are reported.
    pub fn vec3(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str) -> Option<Vector3<f64>> {
        let n0 = self.diags.len();
        let r = self.vec3_inner(e, dim, what);
        self.note_origin(e, n0);
        r
    }

    /// A 3-vector of dimension `dim`.
    fn vec3_inner(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str) -> Option<Vector3<f64>> {
        let v = self.eval(e);
        match v {
            Value::Vector(v) if v.len() == 3 => {
                if self.check_entries(e.span, &v, &|_| dim, what) {
                    Some(Value::as_vec3(&v))
                } else {
                    None
                }
            }
            Value::Vector(v) => {
                let d = report(
                    &lints::wrong_length::LINT,
                    e.span,
                    format!("{what}: expected 3 entries (x, y, z), found {}", v.len()),
                    format!("{} entries", v.len()),
                );
                self.push(d);
                None
            }
            other => {
                self.expected(e.span, what, &format!("a vector `[x, y, z] {dim}`"), &other);
                None
            }
        }
    }

    /// A vector of any length with entries of `dim`.
    fn dvec(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str) -> Option<DVector<f64>> {
        let v = self.eval(e);
        match v {
            Value::Vector(v) => {
                if self.check_entries(e.span, &v, &|_| dim, what) {
                    Some(DVector::from_iterator(v.len(), v.iter().map(|q| q.v)))
                } else {
                    None
                }
            }
            other => {
                self.expected(e.span, what, &format!("a vector in {dim}"), &other);
                None
            }
        }
    }

    /// A gain matrix of size `n` (a scalar for all axes, a vector for the diagonal, or a full
    /// matrix), with `dims(i)` the unit of diagonal entry `i`.
    /// A gain matrix of size `n`; see [`Self::gain_inner`].
    fn gain(
        &mut self,
        e: &Spanned<Expr>,
        n: usize,
        dims: &dyn Fn(usize) -> Dim,
        what: &str,
    ) -> Option<DMatrix<f64>> {
        let n0 = self.diags.len();
        let r = self.gain_inner(e, n, dims, what);
        self.note_origin(e, n0);
        r
    }

    fn gain_inner(
        &mut self,
        e: &Spanned<Expr>,
        n: usize,
        dims: &dyn Fn(usize) -> Dim,
        what: &str,
    ) -> Option<DMatrix<f64>> {
        let v = self.eval(e);
        let (size, data): (usize, Vec<Q>) = match v {
            Value::Num(q) => {
                if !self.check_entries(e.span, &[q], &|_| dims(0), what) {
                    return None;
                }
                return Some(DMatrix::from_diagonal_element(n, n, q.v));
            }
            Value::Vector(v) => {
                let k = v.len();
                let mut data = vec![
                    Q {
                        v: 0.0,
                        dim: Dim::NONE
                    };
                    k * k
                ];
                for (i, q) in v.into_iter().enumerate() {
                    data[i * k + i] = q;
                }
                (k, data)
            }
            Value::Matrix(k, data) => (k, data),
            other => {
                self.expected(e.span, what, "a number, vector or matrix", &other);
                return None;
            }
        };
        if size != n {
            let d = report(
                &lints::wrong_length::LINT,
                e.span,
                format!("{what}: expected {n} entries, found {size}"),
                format!("{size} entries"),
            )
            .with_help(format!("give one entry per axis ({n})"));
            self.push(d);
            return None;
        }
        let diag: Vec<Q> = (0..n).map(|i| data[i * n + i]).collect();
        if !self.check_entries(e.span, &diag, dims, what) {
            return None;
        }
        Some(DMatrix::from_row_iterator(n, n, data.iter().map(|q| q.v)))
    }

    fn word(&mut self, e: &Spanned<Expr>, options: &[&str], what: &str) -> Option<String> {
        match &e.node {
            Expr::Name(n) if options.contains(&n.as_str()) => Some(n.clone()),
            _ => {
                let d = report(
                    &lints::invalid_value::LINT,
                    e.span,
                    format!("{what}: expected {}", quote_list(options)),
                    "not one of the choices",
                );
                self.push(d);
                None
            }
        }
    }

    fn entity(
        &mut self,
        e: &Spanned<Expr>,
        want: &str,
        pick: fn(Entity) -> Option<usize>,
    ) -> Option<usize> {
        let v = self.eval(e);
        match v {
            Value::Entity(ent) => match pick(ent) {
                Some(i) => Some(i),
                None => {
                    let d = report(
                        &lints::invalid_value::LINT,
                        e.span,
                        format!("expected {want}, found {}", ent.describe()),
                        format!("not {want}"),
                    );
                    self.push(d);
                    None
                }
            },
            other => {
                self.expected(e.span, "this", want, &other);
                None
            }
        }
    }

    fn arm_of(&mut self, e: &Spanned<Expr>) -> Option<ArmId> {
        self.entity(e, "an arm", |x| match x {
            Entity::Arm(i) => Some(i),
            _ => None,
        })
        .map(ArmId)
    }

    fn arm_name(&mut self, n: &ast::Name) -> Option<ArmId> {
        let e = Spanned::new(Expr::Name(n.node.clone()), n.span);
        self.arm_of(&e)
    }

    fn object_name(&mut self, n: &ast::Name) -> Option<ObjectId> {
        let e = Spanned::new(Expr::Name(n.node.clone()), n.span);
        self.object_of(&e)
    }

    fn object_of(&mut self, e: &Spanned<Expr>) -> Option<ObjectId> {
        self.entity(e, "a scene object", |x| match x {
            Entity::Object(i) => Some(i),
            _ => None,
        })
        .map(ObjectId)
    }

    fn element_name(&mut self, n: &ast::Name) -> Option<ElementId> {
        let e = Spanned::new(Expr::Name(n.node.clone()), n.span);
        self.entity(&e, "an element", |x| match x {
            Entity::Element(i) => Some(i),
            _ => None,
        })
        .map(ElementId)
    }

    /// Degrees of freedom of an arm: from the model, or set by the first joint vector seen.
    fn arm_dof(&mut self, arm: ArmId, e: &Spanned<Expr>) -> usize {
        if let Some(Some(n)) = self.dof.get(arm.0) {
            return *n;
        }
        // No model: take the length of this value.
        let n = match self.peek(e) {
            Value::Vector(v) => v.len(),
            Value::Matrix(n, _) => n,
            _ => 0,
        };
        if n > 0
            && let Some(slot) = self.dof.get_mut(arm.0)
        {
            *slot = Some(n);
        }
        n
    }

    // ------------------------------------------------------------ properties

    fn props<'p>(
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

    fn require<'p>(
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

    fn saturation(&mut self, props: &HashMap<&str, &Property>, idx: usize) -> Saturation {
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

    fn limit_value(&mut self, e: &Spanned<Expr>, dim: Dim, what: &str) -> Option<LimitValue> {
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
            let d = report(
                &lints::invalid_value::LINT,
                e.span,
                format!("{what} must be positive"),
                "not positive",
            );
            self.push(d);
            return None;
        }
        Some(lv)
    }

    fn damping_mode(&mut self, props: &HashMap<&str, &Property>) -> DampingMode {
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

    fn pose_ref(&mut self, e: &Spanned<Expr>, what: &str) -> Option<PoseRef> {
        match self.eval(e) {
            Value::Ref(r) => Some(r),
            Value::Pose(p) => Some(PoseRef {
                base: RefBase::Fixed(p),
                offset: Vector3::zeros(),
            }),
            other => {
                self.expected(
                    e.span,
                    what,
                    "a pose, `start`, `ELEMENT.reference` or one of these plus an offset",
                    &other,
                );
                None
            }
        }
    }

    fn joint_ref(&mut self, e: &Spanned<Expr>, n: usize, what: &str) -> Option<JointRef> {
        match self.eval(e) {
            Value::Ref(PoseRef {
                base: RefBase::Start,
                offset,
            }) if offset == Vector3::zeros() => Some(JointRef::Start),
            Value::Vector(v) => {
                if v.len() != n && n > 0 {
                    let d = report(
                        &lints::wrong_length::LINT,
                        e.span,
                        format!("{what}: the arm has {n} joints, found {} angles", v.len()),
                        format!("{} entries", v.len()),
                    );
                    self.push(d);
                    return None;
                }
                if !self.check_entries(e.span, &v, &|_| Dim::ANGLE, what) {
                    return None;
                }
                Some(JointRef::Fixed(DVector::from_iterator(
                    v.len(),
                    v.iter().map(|q| q.v),
                )))
            }
            other => {
                self.expected(e.span, what, "`start` or joint angles `[..] rad`", &other);
                None
            }
        }
    }

    fn lint_gains(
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

    // ------------------------------------------------------------ scene

    fn object(
        &mut self,
        o: &ast::SceneObjectDecl,
        span: Span,
        prev: &[SceneObject],
    ) -> SceneObject {
        let kind_name = o.kind.node.as_str();
        let owner = format!("{kind_name} `{}`", o.name.node);
        let kind = match kind_name {
            "table" => {
                let p = self.props(&o.props, &["at", "size"], &owner);
                let position = self
                    .require(&p, "at", &owner, o.name.span, "[0.75, 0, -0.2] m")
                    .and_then(|x| self.vec3(&x.value, Dim::LENGTH, "table position"));
                let size = self
                    .require(&p, "size", &owner, o.name.span, "[0.6, 1.0, 0.05] m")
                    .and_then(|x| self.vec3(&x.value, Dim::LENGTH, "table size"));
                ObjectKind::Table {
                    position: position.unwrap_or_default(),
                    size: size.unwrap_or_default(),
                }
            }
            "shoe" => {
                let p = self.props(&o.props, &["on", "at", "length", "width", "height"], &owner);
                let on = p.get("on").and_then(|x| self.object_of(&x.value));
                let top = on.and_then(|ObjectId(i)| match prev.get(i).map(|o| &o.kind) {
                    Some(ObjectKind::Table { position, size }) => Some(position.z + size.z / 2.0),
                    _ => None,
                });
                let position = match self.require(&p, "at", &owner, o.name.span, "[0.78, 0] m") {
                    Some(x) => match self.eval(&x.value) {
                        Value::Vector(v) if v.len() == 2 && top.is_some() => {
                            if self.check_entries(
                                x.value.span,
                                &v,
                                &|_| Dim::LENGTH,
                                "shoe position",
                            ) {
                                Vector3::new(v[0].v, v[1].v, top.unwrap_or(0.0))
                            } else {
                                Vector3::zeros()
                            }
                        }
                        _ => self
                            .vec3(&x.value, Dim::LENGTH, "shoe position")
                            .unwrap_or_default(),
                    },
                    None => Vector3::zeros(),
                };
                let len = |s: &mut Self, key: &str, default: f64| {
                    p.get(key)
                        .and_then(|x| s.at_least(&x.value, Dim::LENGTH, key, true))
                        .unwrap_or(default)
                };
                ObjectKind::Shoe {
                    on,
                    position,
                    length: len(self, "length", 0.28),
                    width: len(self, "width", 0.10),
                    height: len(self, "height", 0.08),
                }
            }
            "cloth" => {
                let p = self.props(&o.props, &["at", "size", "grid", "mass"], &owner);
                let position = self
                    .require(&p, "at", &owner, o.name.span, "[0.7, 0, 0.05] m")
                    .and_then(|x| self.vec3(&x.value, Dim::LENGTH, "cloth position"))
                    .unwrap_or_default();
                let size = self
                    .require(&p, "size", &owner, o.name.span, "[60, 20] cm")
                    .and_then(|x| {
                        self.dvec(&x.value, Dim::LENGTH, "cloth size")
                            .map(|v| (v, x.value.span))
                    });
                let size = match size {
                    Some((v, _)) if v.len() == 2 => [v[0], v[1]],
                    Some((v, s)) => {
                        let d = report(
                            &lints::wrong_length::LINT,
                            s,
                            format!(
                                "cloth size: expected [width, depth], found {} entries",
                                v.len()
                            ),
                            "expected 2 entries",
                        );
                        self.push(d);
                        [0.0; 2]
                    }
                    None => [0.0; 2],
                };
                let grid = match p.get("grid") {
                    Some(x) => match self.dvec(&x.value, Dim::NONE, "cloth grid") {
                        Some(v)
                            if v.len() == 2
                                && v.iter()
                                    .all(|c| *c >= 2.0 && c.fract() == 0.0 && *c < 1000.0) =>
                        {
                            [v[0] as usize, v[1] as usize]
                        }
                        Some(_) => {
                            let d = report(
                                &lints::invalid_value::LINT,
                                x.value.span,
                                "cloth grid: expected two whole numbers ≥ 2, as in `[24, 8]`",
                                "not a grid",
                            );
                            self.push(d);
                            [2, 2]
                        }
                        None => [2, 2],
                    },
                    None => [24, 8],
                };
                let mass = p
                    .get("mass")
                    .and_then(|x| self.at_least(&x.value, Dim::MASS, "cloth mass", true))
                    .unwrap_or(0.1);
                ObjectKind::Cloth {
                    position,
                    size,
                    grid,
                    mass,
                }
            }
            "bar" => {
                let p = self.props(&o.props, &["between", "mass", "length", "from"], &owner);
                if let Some(x) = p.get("from") {
                    match &x.value.node {
                        Expr::Name(n) => self
                            .bar_phases
                            .push((prev.len(), Spanned::new(n.clone(), x.value.span))),
                        _ => {
                            let d = report(
                                &lints::invalid_value::LINT,
                                x.value.span,
                                "`from` takes the name of a phase",
                                "not a phase name",
                            );
                            self.push(d);
                        }
                    }
                }
                let mut between = [ArmId(0), ArmId(0)];
                if let Some(x) = self.require(&p, "between", &owner, o.name.span, "[left, right]") {
                    match self.eval(&x.value) {
                        Value::List(items) if items.len() == 2 => {
                            for (k, it) in items.iter().enumerate() {
                                match it {
                                    Value::Entity(Entity::Arm(a)) => between[k] = ArmId(*a),
                                    other => {
                                        let other = other.clone();
                                        self.expected(
                                            x.value.span,
                                            "a bar joins",
                                            "two arms",
                                            &other,
                                        )
                                    }
                                }
                            }
                        }
                        other => self.expected(
                            x.value.span,
                            "a bar joins",
                            "two arms `[left, right]`",
                            &other,
                        ),
                    }
                }
                let mass = p
                    .get("mass")
                    .and_then(|x| self.at_least(&x.value, Dim::MASS, "bar mass", true))
                    .unwrap_or(0.265);
                let length = p
                    .get("length")
                    .and_then(|x| self.at_least(&x.value, Dim::LENGTH, "bar length", true))
                    .unwrap_or(0.27);
                ObjectKind::Bar {
                    between,
                    mass,
                    length,
                    attach_phase: None,
                }
            }
            other => {
                let d = report(
                    &lints::unknown_name::LINT,
                    o.kind.span,
                    format!("unknown kind of scene object `{other}`"),
                    "not an object kind",
                )
                .with_help("scene objects are `table`, `shoe`, `cloth` and `bar`");
                self.push(d);
                ObjectKind::Table {
                    position: Vector3::zeros(),
                    size: Vector3::zeros(),
                }
            }
        };
        SceneObject {
            name: o.name.clone(),
            kind,
            span,
        }
    }

    // ------------------------------------------------------------ elements

    fn element(&mut self, e: &ast::ElementItem, span: Span, idx: usize, robot: &Robot) -> Element {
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

    fn scalar_gains(&mut self, k: Option<(f64, Span)>, b: Option<(f64, Span)>) {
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
    fn cart_gain(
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

    fn frame_ref(&mut self, e: &Spanned<Expr>) -> FrameRef {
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

    // ------------------------------------------------------------ probes

    fn probe(&mut self, p: &ast::ProbeItem, span: Span, objects: &[SceneObject]) -> Probe {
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
                    let d = report(
                        &lints::invalid_value::LINT,
                        name.span,
                        format!("unknown force component `.{}`", name.node),
                        "not a component",
                    )
                    .with_help("use `.normal`, `.tangential` or `.norm`");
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
                            let d = report(
                                &lints::invalid_value::LINT,
                                args[0].span,
                                "`tension` measures a cloth",
                                "not a cloth",
                            );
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
                    let d = report(
                        &lints::wrong_length::LINT,
                        call.span,
                        format!(
                            "`{}` takes {want} argument(s), found {}",
                            callee.node,
                            args.len()
                        ),
                        "wrong number of arguments",
                    );
                    self.push(d);
                    fallback
                }
                other => {
                    let d = report(&lints::unknown_name::LINT, callee.span, format!("unknown probe `{other}`"), "not a probe")
                            .with_help("probes are `contact_force(a, b)`, `tension(cloth)`, `stroke(arm)`, `tip_force(arm)`, `tip_position(arm)` and `joint_torque(arm)`");
                    self.push(d);
                    fallback
                }
            },
            _ => {
                let d = report(
                    &lints::invalid_value::LINT,
                    p.value.span,
                    "a probe is a measurement such as `contact_force(cloth, shoe).normal`",
                    "not a measurement",
                );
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
            let d = report(
                &lints::invalid_value::LINT,
                p.value.span,
                "only `contact_force` and `tip_force` have force components",
                "no components here",
            );
            self.push(d);
        }
        Probe {
            name: p.name.clone(),
            kind,
            span,
        }
    }

    // ------------------------------------------------------------ task

    fn task(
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
        let mut phases = Vec::new();
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for ph in &t.phases {
            if let Some(first) = seen.get(ph.node.name.node.as_str()) {
                let d = report(
                    &lints::duplicate_name::LINT,
                    ph.node.name.span,
                    format!("phase `{}` is defined twice", ph.node.name.node),
                    "defined again here",
                )
                .with_label(*first, "first defined here");
                self.push(d);
            } else {
                seen.insert(&ph.node.name.node, ph.node.name.span);
            }
            phases.push(self.phase(&ph.node, ph.span, robot, elements, objects, probes));
        }
        Task {
            name: t.name.clone(),
            limits,
            phases,
        }
    }

    fn duration(&mut self, e: &Spanned<Expr>, what: &str) -> Option<f64> {
        let v = self.scalar(e, Dim::TIME, what)?;
        if v < 0.0 || !v.is_finite() {
            let d = report(
                &lints::invalid_value::LINT,
                e.span,
                format!("{what} cannot be negative"),
                "negative time",
            );
            self.push(d);
            return None;
        }
        Some(v)
    }

    fn once<'e>(&mut self, list: &'e [Spanned<Expr>], what: &str) -> Option<&'e Spanned<Expr>> {
        for extra in list.iter().skip(1) {
            let d = report(
                &lints::duplicate_name::LINT,
                extra.span,
                format!("`{what}` is given twice"),
                "given again here",
            )
            .with_label(list[0].span, "first given here");
            self.push(d);
        }
        list.first()
    }

    fn phase(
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
            let d = report(
                &lints::duplicate_name::LINT,
                extra.span,
                "`until` is given twice",
                "given again here",
            )
            .with_help("join conditions with `or`");
            self.push(d);
        }
        let until = ph.until.first().map(|c| {
            let cond = self.condition(c, probes).unwrap_or(Condition::Time(0.0));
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
            span,
        }
    }

    fn condition(&mut self, c: &Spanned<ast::Condition>, probes: &[Probe]) -> Option<Condition> {
        match &c.node {
            ast::Condition::Any(list) => {
                let v: Vec<_> = list
                    .iter()
                    .filter_map(|x| self.condition(x, probes).map(|y| Spanned::new(y, x.span)))
                    .collect();
                Some(Condition::Any(v))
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
                    let d = report(&lints::invalid_value::LINT, e.span, "expected a condition", "not a condition")
                        .with_help("write `PROBE > 2 N`, `time > 3 s`, `distance(ELEMENT) < 1 cm` or `settled(ELEMENT)`");
                    self.push(d);
                    None
                }
            },
            ast::Condition::Compare { lhs, op, rhs } => {
                let above = matches!(op.node, ast::CmpOp::Gt | ast::CmpOp::Ge);
                match &lhs.node {
                    Expr::Name(n) if n == "time" && !self.names.contains_key(n) => {
                        if !above {
                            let d = report(
                                &lints::invalid_value::LINT,
                                op.span,
                                "time only grows: use `time > T`",
                                "use `>`",
                            );
                            self.push(d);
                        }
                        Some(Condition::Time(self.duration(rhs, "time")?))
                    }
                    Expr::Call { callee, args, .. }
                        if callee.node == "distance" && args.len() == 1 =>
                    {
                        let el = self.cartesian_element(&args[0])?;
                        if above {
                            let d = report(
                                &lints::invalid_value::LINT,
                                op.span,
                                "a distance condition ends the phase when close: use `distance(E) < D`",
                                "use `<`",
                            );
                            self.push(d);
                        }
                        Some(Condition::Distance {
                            element: el,
                            within: self.scalar(rhs, Dim::LENGTH, "distance")?,
                        })
                    }
                    _ => {
                        let threshold = self.eval(rhs);
                        let lv = self.eval(lhs);
                        let probe = match lv {
                            Value::Entity(Entity::Probe(i)) => Some(i),
                            _ => None,
                        };
                        let Value::Num(th) = threshold else {
                            self.expected(rhs.span, "threshold", "a quantity", &threshold);
                            return None;
                        };
                        let Some(pi) = probe.filter(|i| {
                            probes.get(*i).is_some_and(|p| p.kind.is_force())
                                || th.dim != Dim::FORCE
                        }) else {
                            if th.dim == Dim::FORCE {
                                let d = report(
                                    &lints::force_condition_without_source::LINT,
                                    lhs.span,
                                    "this phase waits for a force, but nothing here measures one",
                                    format!("{} is not a force probe", lv.describe()),
                                )
                                .with_help("define `probe NAME = contact_force(a, b).normal` (or `tip_force(arm)`) and compare that");
                                self.push(d);
                            } else {
                                self.expected(
                                    lhs.span,
                                    "the left side of a condition",
                                    "`time`, a probe or `distance(ELEMENT)`",
                                    &lv,
                                );
                            }
                            return None;
                        };
                        let probe = probes.get(pi)?;
                        let want = match probe.kind {
                            ProbeKind::Stroke { .. } | ProbeKind::TipPosition { .. } => Dim::LENGTH,
                            ProbeKind::JointTorque { .. } => Dim::TORQUE,
                            _ => Dim::FORCE,
                        };
                        if th.dim != want {
                            self.dim_error(
                                rhs.span,
                                want,
                                th.dim,
                                &format!("threshold for `{}`", probe.name.node),
                            );
                            return None;
                        }
                        Some(Condition::Probe {
                            probe: ProbeId(pi),
                            above,
                            threshold: th.v,
                        })
                    }
                }
            }
        }
    }

    /// An element that must be Cartesian (its tip distance is measured in metres).
    fn cartesian_element(&mut self, e: &Spanned<Expr>) -> Option<ElementId> {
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

    fn element_expr(&mut self, e: &Spanned<Expr>) -> Option<ElementId> {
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

    fn after(&mut self, a: &Option<Spanned<Expr>>) -> f64 {
        a.as_ref()
            .and_then(|e| self.duration(e, "delay"))
            .unwrap_or(0.0)
    }

    fn limit(&mut self, l: &ast::LimitStmt, robot: &Robot) -> Option<Limit> {
        let (kind, dim) = match l.kind.node.as_str() {
            "force" => (LimitKind::Force, Dim::FORCE),
            "torque" => (LimitKind::Torque, Dim::TORQUE),
            "joint_torque" => (LimitKind::JointTorque, Dim::TORQUE),
            "joint_torque_rate" => (LimitKind::JointTorqueRate, Dim::TORQUE_RATE),
            "force_rate" => (LimitKind::ForceRate, Dim::FORCE_RATE),
            other => {
                let d = report(&lints::unknown_property::LINT, l.kind.span, format!("unknown limit `{other}`"), "not a limit kind")
                    .with_help("limits are `force`, `torque`, `joint_torque`, `joint_torque_rate` and `force_rate`");
                self.push(d);
                return None;
            }
        };
        let value = self.limit_value(&l.value, dim, &format!("{} limit", l.kind.node));
        let Some(on) = &l.on else {
            let d = report(
                &lints::missing_property::LINT,
                l.kind.span,
                "a limit needs a target",
                "limit on what?",
            )
            .with_help("add `on sum(ARM)`, `on ELEMENT` or `on ARM`");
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
                let d = report(
                    &lints::wrong_length::LINT,
                    l.value.span,
                    format!(
                        "arm `{}` has {n} joints, found {} limits",
                        robot.arms[a.0].name.node,
                        v.len()
                    ),
                    format!("{} entries", v.len()),
                );
                self.push(d);
            }
        }
        Some(Limit {
            kind,
            value,
            target,
        })
    }

    fn stmt(
        &mut self,
        s: &Stmt,
        span: Span,
        robot: &Robot,
        elements: &[Element],
        objects: &[SceneObject],
    ) -> Vec<Action> {
        let _ = span;
        match s {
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
            } => {
                let over = over.as_ref().and_then(|e| self.duration(e, "retune time"));
                let mut out = Vec::new();
                for t in targets {
                    let Some(el) = self.element_name(t) else {
                        continue;
                    };
                    let Some(element) = elements.get(el.0) else {
                        continue;
                    };
                    let owner = format!("retune of `{}`", t.node);
                    let p = self.props(props, &["stiffness", "damping"], &owner);
                    let mut gains = Gains::default();
                    let (ks, bs) = (
                        p.get("stiffness").map(|x| x.value.span),
                        p.get("damping").map(|x| x.value.span),
                    );
                    match &element.kind {
                        ElementKind::Cartesian(_) => {
                            gains.stiffness = p.get("stiffness").and_then(|x| {
                                self.cart_gain(
                                    &x.value,
                                    Dim::LIN_STIFFNESS,
                                    Dim::ROT_STIFFNESS,
                                    "stiffness",
                                )
                            });
                            gains.damping = p.get("damping").and_then(|x| {
                                self.cart_gain(
                                    &x.value,
                                    Dim::LIN_DAMPING,
                                    Dim::ROT_DAMPING,
                                    "damping",
                                )
                            });
                        }
                        ElementKind::Joint(j) => {
                            let n = j.stiffness.nrows();
                            gains.stiffness = p.get("stiffness").and_then(|x| {
                                self.gain(&x.value, n, &|_| Dim::ROT_STIFFNESS, "joint stiffness")
                            });
                            gains.damping = p.get("damping").and_then(|x| {
                                self.gain(&x.value, n, &|_| Dim::ROT_DAMPING, "joint damping")
                            });
                        }
                        ElementKind::Nullspace(j) => {
                            let n = j.stiffness.nrows();
                            gains.stiffness = p.get("stiffness").and_then(|x| {
                                self.gain(&x.value, n, &|_| Dim::ROT_STIFFNESS, "joint stiffness")
                            });
                            gains.damping = p.get("damping").and_then(|x| {
                                self.gain(&x.value, n, &|_| Dim::ROT_DAMPING, "joint damping")
                            });
                        }
                        ElementKind::Spring(_) | ElementKind::Wall(_) | ElementKind::Field(_) => {
                            gains.stiffness = p
                                .get("stiffness")
                                .and_then(|x| {
                                    self.scalar(&x.value, Dim::LIN_STIFFNESS, "stiffness")
                                })
                                .map(|v| DMatrix::from_element(1, 1, v));
                            gains.damping = p
                                .get("damping")
                                .and_then(|x| self.scalar(&x.value, Dim::LIN_DAMPING, "damping"))
                                .map(|v| DMatrix::from_element(1, 1, v));
                        }
                        ElementKind::InertiaShaping(_) => {
                            let d = report(
                                &lints::invalid_value::LINT,
                                t.span,
                                "an inertia element has no stiffness or damping to retune",
                                "inertia element",
                            );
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
            Stmt::Move {
                targets,
                kind,
                value,
                timing,
                profile,
            } => {
                let timing = match timing.as_ref().map(|t| &t.node) {
                    Some(ast::MoveTiming::Over(e)) => {
                        self.duration(e, "move time").map(Timing::Over)
                    }
                    Some(ast::MoveTiming::Speed(e)) => {
                        let v = self.eval(e);
                        match v {
                            Value::Num(q) if q.dim == Dim::SPEED || q.dim == Dim::ANGULAR_SPEED => {
                                if q.v > 0.0 {
                                    Some(Timing::Speed(q.v))
                                } else {
                                    let d = report(
                                        &lints::invalid_value::LINT,
                                        e.span,
                                        "a speed must be positive",
                                        "not positive",
                                    );
                                    self.push(d);
                                    None
                                }
                            }
                            Value::Num(q) => {
                                self.dim_error(e.span, Dim::SPEED, q.dim, "move speed");
                                None
                            }
                            other => {
                                self.expected(
                                    e.span,
                                    "move speed",
                                    "a speed such as `2 cm/s`",
                                    &other,
                                );
                                None
                            }
                        }
                    }
                    None => Some(Timing::Instant),
                }
                .unwrap_or(Timing::Instant);
                let profile = match profile.as_ref().map(|p| p.node.as_str()) {
                    Some("min_jerk") => Profile::MinJerk,
                    _ => Profile::Linear,
                };
                let mut out = Vec::new();
                for t in targets {
                    let Some(el) = self.element_expr(t) else {
                        continue;
                    };
                    let is_joint = matches!(
                        elements.get(el.0).map(|e| &e.kind),
                        Some(ElementKind::Joint(_) | ElementKind::Nullspace(_))
                    );
                    let is_cart = matches!(
                        elements.get(el.0).map(|e| &e.kind),
                        Some(ElementKind::Cartesian(_))
                    );
                    if !is_joint && !is_cart {
                        let d = report(
                            &lints::invalid_value::LINT,
                            t.span,
                            "only Cartesian and joint elements have a reference to move",
                            "no reference",
                        );
                        self.push(d);
                        continue;
                    }
                    let target = match (kind.node, is_joint) {
                        (ast::MoveKind::By, false) => self
                            .vec3(value, Dim::LENGTH, "move offset")
                            .map(MoveTarget::By),
                        (ast::MoveKind::To, false) => {
                            if matches!(self.peek(value), Value::Vector(_)) {
                                self.vec3(value, Dim::LENGTH, "move target")
                                    .map(MoveTarget::Position)
                            } else {
                                self.pose_ref(value, "move target").map(MoveTarget::To)
                            }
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
                        (_, true) => {
                            let d = report(
                                &lints::invalid_value::LINT,
                                kind.span,
                                "joint references move with `to [..] rad`",
                                "use `to`",
                            );
                            self.push(d);
                            None
                        }
                    };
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
                let a = self.at_least(amplitude, Dim::LENGTH, "amplitude", true);
                let f = self.at_least(frequency, Dim::FREQUENCY, "frequency", true);
                let dir = match &direction.node {
                    ast::OscDirection::Along(e) => {
                        self.vec3(e, Dim::NONE, "direction").and_then(|v| {
                            if v.norm() < 1e-9 {
                                let d = report(
                                    &lints::invalid_value::LINT,
                                    e.span,
                                    "an oscillation direction cannot be zero",
                                    "zero vector",
                                );
                                self.push(d);
                                None
                            } else {
                                Some(v.normalize())
                            }
                        })
                    }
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
                            let d = report(&lints::invalid_value::LINT, from.span.join(plane.span), format!("`from {} in plane {}`: the axis must be one of the plane's two axes", from.node, plane.node), "not a plane and axis")
                                .with_help("write, for example, `angle 85 deg from y in plane zy`");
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
                };
                let phase = phase_offset
                    .as_ref()
                    .and_then(|e| self.scalar(e, Dim::ANGLE, "phase_offset"))
                    .unwrap_or(0.0);
                let ramp = ramp
                    .as_ref()
                    .and_then(|e| self.duration(e, "ramp"))
                    .unwrap_or(0.0);
                let mut out = Vec::new();
                for t in targets {
                    let Some(el) = self.element_expr(t) else {
                        continue;
                    };
                    if !matches!(
                        elements.get(el.0).map(|e| &e.kind),
                        Some(ElementKind::Cartesian(_))
                    ) {
                        let d = report(
                            &lints::invalid_value::LINT,
                            t.span,
                            "only a Cartesian element's reference can oscillate",
                            "not Cartesian",
                        );
                        self.push(d);
                        continue;
                    }
                    if let (Some(a), Some(f), Some(d)) = (a, f, dir) {
                        out.push(Action::Oscillate {
                            element: el,
                            oscillation: Oscillation {
                                amplitude: a,
                                frequency: f,
                                direction: d,
                                phase_offset: phase,
                                ramp,
                            },
                        });
                    }
                }
                out
            }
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

    fn waypoints(&mut self, v: Value, span: Span) -> Option<MoveTarget> {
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
                let d = report(
                    &lints::wrong_length::LINT,
                    span,
                    format!("a waypoint has 3 entries (x, y, z), found {}", r.len()),
                    "not a position",
                );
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

fn quote_list(options: &[&str]) -> String {
    options
        .iter()
        .map(|o| format!("`{o}`"))
        .collect::<Vec<_>>()
        .join(", ")
}
