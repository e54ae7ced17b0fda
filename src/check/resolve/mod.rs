//! Lowering the AST to a [`Program`]: resolving names, evaluating constants and quantities to
//! SI, checking units, shapes and URDF frames, and reporting every problem found on the way.

use super::RobotModel;
use super::lints::duplicate_name::DuplicateName;
use super::lints::invalid_value::InvalidValue;
use super::lints::missing_item::MissingItem;
use super::lints::unknown_name::UnknownName;
use super::program::*;
use super::value::{Entity, Value};
use crate::diagnostics::Diagnostic;
use crate::span::{Span, Spanned};
use crate::syntax::ast::{self, Expr, Item};
pub use crate::syntax::names::closest;
use std::collections::HashMap;

mod bridge;
mod capture;
mod element;
mod expr;
mod grip;
mod input;
mod input_flag;
mod parallel;
mod param;
mod pattern;
mod probe;
mod quantity;
mod robot;
mod scene;
mod sequence;
mod stmt;
mod task;

pub use expr::FUNCTIONS;
pub use input_flag::read_input_flags;
pub use probe::probe_functions;

/// The kinds of `limit KIND VALUE` (`force`, `torque`, ...).
pub fn limit_kinds() -> impl Iterator<Item = &'static str> {
    task::LIMITS.iter().map(|l| l.0)
}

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
    model: Option<&'a RobotModel>,
    names: HashMap<String, (Entity, Span)>,
    lets: HashMap<String, (Value, Span)>,
    /// Degrees of freedom per arm: from the model, else from the first joint vector seen.
    dof: Vec<Option<usize>>,
    /// Movable joints of each arm's chain, from the model (empty without one).
    arm_joints: Vec<Vec<String>>,
    /// Kind word of each element as written (`cartesian`, `joint`...).
    element_kinds: Vec<String>,
    /// The task's captures by name: their index and what they measure.
    captures: HashMap<String, (CaptureId, CaptureSource)>,
    /// The name of each element's first argument as written (`hand` of `cartesian(hand)`).
    element_first_arg: Vec<Option<String>>,
    /// Kind of each scene object (`cloth`, `table`...), once the scene is resolved.
    object_kinds: Vec<&'static str>,
    /// Names of items that did not parse: uses of them are not reported.
    broken: Vec<String>,
    /// Bars bolted from a named phase: (object index, phase name).
    bar_phases: Vec<(usize, Spanned<String>)>,
    /// Probes written inline in conditions (`tip_force(left).norm > 30 N`), appended after the
    /// named probes.
    inline_probes: Vec<Probe>,
    /// `--set NAME=VALUE` pairs, and whether each named a param.
    sets: Vec<(String, String)>,
    sets_used: Vec<bool>,
    /// The params found so far.
    params: Vec<Param>,
    /// The kind of each `input` item, in the order written (`None`: an unknown kind word).
    input_kinds: Vec<Option<InputKind>>,
}

const NO_SPAN: Span = Span::new(0, 0);

/// Names the language defines itself; a `let` cannot take them.
pub const BUILTIN_NAMES: &[&str] = &["start"];

impl<'a> Resolver<'a> {
    pub fn new(model: Option<&'a RobotModel>) -> Self {
        Resolver {
            diags: Vec::new(),
            spans: SpanTable::default(),
            model,
            names: HashMap::new(),
            lets: HashMap::new(),
            dof: Vec::new(),
            arm_joints: Vec::new(),
            bar_phases: Vec::new(),
            inline_probes: Vec::new(),
            broken: Vec::new(),
            object_kinds: Vec::new(),
            element_kinds: Vec::new(),
            element_first_arg: Vec::new(),
            captures: HashMap::new(),
            sets: Vec::new(),
            sets_used: Vec::new(),
            params: Vec::new(),
            input_kinds: Vec::new(),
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
            let d = DuplicateName::Name {
                name: &name.node,
                first: *first,
            }
            .diag(name.span);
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
                    self.element_first_arg
                        .push(match e.args.first().map(|a| &a.node) {
                            Some(Expr::Name(n)) => Some(n.clone()),
                            _ => None,
                        });
                    n_el += 1;
                }
                Item::Probe(p) => {
                    self.declare(&p.name, Entity::Probe(n_pr));
                    n_pr += 1;
                }
                Item::Input(i) => {
                    // `start` is the language's own; an input cannot take it.
                    if BUILTIN_NAMES.contains(&i.name.node.as_str()) {
                        let d = DuplicateName::Builtin { name: &i.name.node }.diag(i.name.span);
                        self.push(d);
                    } else {
                        self.declare(&i.name, Entity::Input(self.input_kinds.len()));
                    }
                    self.input_kinds.push(Self::input_kind_word(&i.kind.node));
                }
                Item::Task(t) => tasks.push((t, item.span)),
                Item::Let(_) | Item::Sequence(_) | Item::Include(_) => {}
            }
        }
        let robot_names: Vec<Span> = robots.iter().map(|r| r.0.name.span).collect();
        let task_names: Vec<Span> = tasks.iter().map(|t| t.0.name.span).collect();
        self.second_items(&robot_names, &task_names);
        self.constants(ast);
        let robot_broken = ast.broken_kinds.iter().any(|k| k == "robot");
        let task_broken = ast.broken_kinds.iter().any(|k| k == "task");
        let mut robot = match robots.first() {
            Some((r, span)) => self.robot(r, *span),
            None => {
                let d = MissingItem::Robot.diag(whole);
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
                    compensate_gravity: None,
                    self_collision: false,
                    bridge: None,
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
                ObjectKind::Box { .. } => "box",
                ObjectKind::Cylinder { .. } => "cylinder",
                ObjectKind::Plate { .. } => "plate",
                ObjectKind::Peg { .. } => "peg",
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
        let mut inputs = Vec::new();
        for item in &ast.items {
            if let Item::Input(i) = &item.node
                && let Some(def) = self.input_item(i, item.span)
            {
                inputs.push(def);
            }
        }
        let mut probes = Vec::new();
        for item in &ast.items {
            if let Item::Probe(p) = &item.node {
                probes.push(self.probe(p, item.span, &objects));
            }
        }
        let seqs: Vec<&ast::SequenceItem> = ast
            .items
            .iter()
            .filter_map(|i| match &i.node {
                Item::Sequence(s) => Some(s),
                _ => None,
            })
            .collect();
        let task = match tasks.first() {
            Some((t, _)) => {
                let t = self.expand_runs(t, &seqs);
                self.task(&t, &robot, &elements, &objects, &probes)
            }
            None => {
                let d = MissingItem::Task.diag(whole);
                if !task_broken {
                    self.push(d);
                }
                Task {
                    name: Spanned::new(String::new(), NO_SPAN),
                    limits: Vec::new(),
                    phases: Vec::new(),
                    captures: Vec::new(),
                    blocks: Vec::new(),
                    guards: Vec::new(),
                }
            }
        };
        self.attach_bar_phases(&task, &mut objects);
        probes.append(&mut self.inline_probes);
        Program {
            robot,
            objects,
            elements,
            probes,
            task,
            params: self.params.clone(),
            inputs,
        }
    }

    /// Reports a second robot or task (a script has one of each), naming the first.
    fn second_items(&mut self, robots: &[Span], tasks: &[Span]) {
        for extra in robots.iter().skip(1) {
            let d = DuplicateName::SecondRobot { first: robots[0] }.diag(*extra);
            self.push(d);
        }
        for extra in tasks.iter().skip(1) {
            let d = DuplicateName::SecondTask { first: tasks[0] }.diag(*extra);
            self.push(d);
        }
    }

    /// Evaluates the `let` and `param` constants in order (a param's value may come from
    /// `--set`); a built-in name (`start`) or a name already taken is reported, and so is a
    /// `--set` that names no param.
    fn constants(&mut self, ast: &ast::Ast) {
        self.params.clear();
        for item in &ast.items {
            if let Item::Let(l) = &item.node {
                if l.name.node.is_empty() {
                    continue;
                }
                let v = self.eval(&l.value);
                if BUILTIN_NAMES.contains(&l.name.node.as_str()) {
                    let d = DuplicateName::Builtin { name: &l.name.node }.diag(l.name.span);
                    self.push(d);
                    continue;
                }
                if let Some((_, first)) = self.names.get(&l.name.node) {
                    let d = DuplicateName::ConstantShadows {
                        name: &l.name.node,
                        first: *first,
                    }
                    .diag(l.name.span);
                    self.push(d);
                    continue;
                }
                if let Some((_, first)) = self.lets.get(&l.name.node) {
                    let d = DuplicateName::Constant {
                        name: &l.name.node,
                        first: *first,
                    }
                    .diag(l.name.span);
                    self.push(d);
                    continue;
                }
                let v = match &l.param {
                    Some(decl) => self.param(l, decl, v, item.span),
                    None => v,
                };
                self.lets.insert(l.name.node.clone(), (v, l.name.span));
            }
        }
        self.unused_sets();
    }

    /// Points each bar bolted `from` a phase at that phase of `task`; unknown phases are reported.
    fn attach_bar_phases(&mut self, task: &Task, objects: &mut [SceneObject]) {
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
                    let d = UnknownName::Phase { name: &name.node }.diag(name.span);
                    self.push(d);
                }
            }
        }
    }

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
        let suggestion = closest(name, candidates.into_iter());
        let d = UnknownName::Name { name, suggestion }.diag(span);
        self.push(d);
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
                    let d = InvalidValue::WrongEntity {
                        want,
                        found: ent.describe(),
                    }
                    .diag(e.span);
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

    pub(crate) fn arm_of(&mut self, e: &Spanned<Expr>) -> Option<ArmId> {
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
    pub(crate) fn arm_dof(&mut self, arm: ArmId, e: &Spanned<Expr>) -> usize {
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
}

fn quote_list(options: &[&str]) -> String {
    options
        .iter()
        .map(|o| format!("`{o}`"))
        .collect::<Vec<_>>()
        .join(", ")
}
