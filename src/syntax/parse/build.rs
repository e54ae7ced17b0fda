//! Building the typed AST from pest pairs: items, robots, phases, conditions, statements and
//! expressions (with the Pratt parser for operators).

use super::*;

/// Builds AST nodes from pest pairs of a piece that starts at byte `base` of the file.
pub(super) struct Builder {
    pub(super) base: usize,
}

fn pratt() -> PrattParser<Rule> {
    PrattParser::new()
        .op(Op::infix(Rule::add, Assoc::Left) | Op::infix(Rule::sub, Assoc::Left))
        .op(Op::infix(Rule::mul, Assoc::Left) | Op::infix(Rule::div, Assoc::Left))
        .op(Op::prefix(Rule::neg))
}

impl Builder {
    /// The span of a pair without the whitespace pest skips before an absent optional part.
    pub(super) fn span(&self, p: &Pair<Rule>) -> Span {
        let s = p.as_span();
        let len = p.as_str().trim_end().len();
        Span::from_range(self.base + s.start()..self.base + s.start() + len)
    }

    pub(super) fn name(&self, p: Pair<Rule>) -> Name {
        Spanned::new(p.as_str().to_string(), self.span(&p))
    }

    pub(super) fn item(&self, p: Pair<Rule>) -> Spanned<Item> {
        let span = self.span(&p);
        let inner = p.into_inner().next();
        let node = match inner {
            Some(i) => match i.as_rule() {
                Rule::let_item => {
                    let mut it = i.into_inner();
                    Item::Let(LetItem {
                        name: self.next_name(&mut it, span),
                        value: self.next_expr(&mut it, span),
                        param: None,
                    })
                }
                Rule::param_item => {
                    // `param_kw`, the name, the default and the optional `param_bounds`.
                    let mut it = i.into_inner();
                    it.next();
                    let name = self.next_name(&mut it, span);
                    let value = self.next_expr(&mut it, span);
                    let bounds = it
                        .next()
                        .and_then(|b| b.into_inner().next())
                        .map(|e| self.expr(e));
                    Item::Let(LetItem {
                        name,
                        value,
                        param: Some(ParamDecl { bounds }),
                    })
                }
                Rule::input_item => {
                    // `input_kw`, the name, the source and kind words, the topic, `max_age`.
                    let mut it = i.into_inner();
                    it.next();
                    let name = self.next_name(&mut it, span);
                    let source = self.next_name(&mut it, span);
                    let kind = self.next_name(&mut it, span);
                    let topic = it
                        .next()
                        .map(|s| self.string(s))
                        .unwrap_or(Spanned::new(String::new(), span));
                    let max_age = it
                        .next()
                        .and_then(|m| m.into_inner().nth(1))
                        .map(|e| self.expr(e));
                    Item::Input(InputItem {
                        name,
                        source,
                        kind,
                        topic,
                        max_age,
                    })
                }
                Rule::probe_item => {
                    let mut it = i.into_inner();
                    Item::Probe(ProbeItem {
                        name: self.next_name(&mut it, span),
                        value: self.next_expr(&mut it, span),
                    })
                }
                Rule::robot_item => self.robot(i, span),
                Rule::scene_item => Item::Scene(SceneItem {
                    objects: i
                        .into_inner()
                        .map(|o| {
                            let sp = self.span(&o);
                            let mut it = o.into_inner();
                            let kind = self.next_name(&mut it, sp);
                            let name = self.next_name(&mut it, sp);
                            let props = it.next().map(|b| self.body(b)).unwrap_or_default();
                            Spanned::new(SceneObjectDecl { kind, name, props }, sp)
                        })
                        .collect(),
                }),
                Rule::element_item => {
                    let mut it = i.into_inner();
                    let name = self.next_name(&mut it, span);
                    let kind = self.next_name(&mut it, span);
                    let mut args = Vec::new();
                    let mut props = Vec::new();
                    for rest in it {
                        match rest.as_rule() {
                            Rule::args => args = self.args(rest),
                            Rule::body => props = self.body(rest),
                            _ => {}
                        }
                    }
                    Item::Element(ElementItem {
                        name,
                        kind,
                        args,
                        props,
                    })
                }
                Rule::task_item => self.task(i, span),
                Rule::sequence_item => self.sequence(i, span),
                Rule::include_item => self.include(i, span),
                _ => Item::Let(LetItem {
                    name: Spanned::new(String::new(), span),
                    value: Spanned::new(Expr::Error, span),
                    param: None,
                }),
            },
            None => Item::Let(LetItem {
                name: Spanned::new(String::new(), span),
                value: Spanned::new(Expr::Error, span),
                param: None,
            }),
        };
        Spanned::new(node, span)
    }

    pub(super) fn next_name(&self, it: &mut pest::iterators::Pairs<Rule>, fallback: Span) -> Name {
        it.next()
            .map(|p| self.name(p))
            .unwrap_or_else(|| Spanned::new(String::new(), fallback))
    }

    fn next_expr(&self, it: &mut pest::iterators::Pairs<Rule>, fallback: Span) -> Spanned<Expr> {
        it.next()
            .map(|p| self.expr(p))
            .unwrap_or_else(|| Spanned::new(Expr::Error, fallback))
    }

    fn robot(&self, p: Pair<Rule>, span: Span) -> Item {
        let mut it = p.into_inner();
        let name = self.next_name(&mut it, span);
        let mut robot = RobotItem {
            name,
            sources: Vec::new(),
            arms: Vec::new(),
            rates: Vec::new(),
            starts: Vec::new(),
            armatures: Vec::new(),
            compensate: Vec::new(),
            self_collision: Vec::new(),
            xacro_args: Vec::new(),
            bridges: Vec::new(),
        };
        for part in it {
            match part.as_rule() {
                Rule::urdf_source => {
                    for s in part.into_inner() {
                        robot.sources.push(self.string(s));
                    }
                }
                Rule::robot_entry => {
                    let Some(e) = part.into_inner().next() else {
                        continue;
                    };
                    let sp = self.span(&e);
                    match e.as_rule() {
                        Rule::arm_decl => {
                            let mut it = e.into_inner();
                            let name = self.next_name(&mut it, sp);
                            let alts = |it: &mut pest::iterators::Pairs<Rule>| -> Vec<Name> {
                                it.next()
                                    .map(|f| f.into_inner().map(|w| self.name(w)).collect())
                                    .unwrap_or_default()
                            };
                            let base = alts(&mut it);
                            let tip = alts(&mut it);
                            let joints = it
                                .next()
                                .map(|j| j.into_inner().map(|s| self.string(s)).collect());
                            robot.arms.push(Spanned::new(
                                ArmDecl {
                                    name,
                                    base,
                                    tip,
                                    joints,
                                },
                                sp,
                            ));
                        }
                        Rule::start_decl | Rule::armature_decl => {
                            let rule = e.as_rule();
                            let mut it = e.into_inner();
                            it.next(); // the keyword
                            let setting = ArmSetting {
                                arm: self.next_name(&mut it, sp),
                                value: self.next_expr(&mut it, sp),
                            };
                            let list = if rule == Rule::start_decl {
                                &mut robot.starts
                            } else {
                                &mut robot.armatures
                            };
                            list.push(Spanned::new(setting, sp));
                        }
                        Rule::gravity_decl => {
                            let mut it = e.into_inner();
                            it.next(); // the keyword
                            robot.compensate.push(self.next_name(&mut it, sp));
                        }
                        Rule::self_collision_decl => {
                            let mut it = e.into_inner();
                            it.next(); // the keyword
                            robot.self_collision.push(self.next_name(&mut it, sp));
                        }
                        Rule::xacro_decl => {
                            let mut it = e.into_inner();
                            it.next(); // the keyword
                            if let Some(s) = it.next() {
                                robot.xacro_args.push(self.string(s));
                            }
                        }
                        Rule::bridge_decl => robot.bridges.push(self.bridge(e, sp)),
                        _ => {
                            let mut it = e.into_inner();
                            robot.rates.push(self.next_expr(&mut it, sp));
                        }
                    }
                }
                _ => {}
            }
        }
        Item::Robot(robot)
    }

    /// `bridge KIND { SETTING [ARM =] VALUE ... }`.
    fn bridge(&self, p: Pair<Rule>, span: Span) -> Spanned<BridgeDecl> {
        let mut it = p.into_inner();
        it.next(); // the keyword
        let kind = self.next_name(&mut it, span);
        let settings = it
            .filter(|s| s.as_rule() == Rule::bridge_setting)
            .map(|s| {
                let sp = self.span(&s);
                let mut parts = s.into_inner();
                let name = self.next_name(&mut parts, sp);
                let mut arm = None;
                let mut value = Spanned::new(Expr::Error, sp);
                for part in parts {
                    match part.as_rule() {
                        Rule::bridge_arm => {
                            arm = part.into_inner().next().map(|a| self.name(a));
                        }
                        _ => value = self.expr(part),
                    }
                }
                Spanned::new(BridgeSetting { name, arm, value }, sp)
            })
            .collect();
        Spanned::new(BridgeDecl { kind, settings }, span)
    }

    pub(super) fn string(&self, p: Pair<Rule>) -> Spanned<String> {
        let span = self.span(&p);
        let text = p
            .into_inner()
            .next()
            .map(|i| i.as_str().to_string())
            .unwrap_or_default();
        Spanned::new(text, span)
    }

    fn body(&self, p: Pair<Rule>) -> Vec<Property> {
        p.into_inner()
            .map(|prop| {
                let sp = self.span(&prop);
                let mut it = prop.into_inner();
                Property {
                    name: self.next_name(&mut it, sp),
                    value: self.next_expr(&mut it, sp),
                }
            })
            .collect()
    }

    pub(super) fn args(&self, p: Pair<Rule>) -> Vec<Spanned<Expr>> {
        p.into_inner().map(|e| self.expr(e)).collect()
    }

    pub(super) fn phase(&self, p: Pair<Rule>) -> Spanned<PhaseDecl> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let name = self.next_name(&mut it, span);
        let mut ph = PhaseDecl {
            name,
            duration: Vec::new(),
            until: Vec::new(),
            timeout: Vec::new(),
            stmts: Vec::new(),
            then: None,
            repeat: None,
            branch: None,
            bind: Vec::new(),
        };
        for part in it {
            match part.as_rule() {
                Rule::phase_end => {
                    let Some(e) = part.into_inner().next() else {
                        continue;
                    };
                    let sp = self.span(&e);
                    let rule = e.as_rule();
                    let mut inner = e.into_inner();
                    match rule {
                        Rule::phase_for => ph.duration.push(self.next_expr(&mut inner, sp)),
                        Rule::phase_timeout => ph.timeout.push(self.next_expr(&mut inner, sp)),
                        _ => {
                            if let Some(c) = inner.next() {
                                ph.until.push(self.condition(c));
                            }
                        }
                    }
                }
                Rule::stmt => {
                    let sp = self.span(&part);
                    ph.stmts.push(Spanned::new(self.stmt(part), sp));
                }
                Rule::then_clause => {
                    if let Some(o) = part.into_inner().find(|q| q.as_rule() == Rule::outcome) {
                        ph.then = Some(self.outcome(o));
                    }
                }
                _ => {}
            }
        }
        Spanned::new(ph, span)
    }

    /// A `condition` (`or` of `cond_and`s), `cond_and` (`and` of `cond_not`s), `cond_not` or
    /// `cond_atom` pair. A list of one is the condition itself.
    pub(super) fn condition(&self, p: Pair<Rule>) -> Spanned<Condition> {
        let span = self.span(&p);
        match p.as_rule() {
            Rule::condition | Rule::cond_and => {
                let any = p.as_rule() == Rule::condition;
                let mut parts: Vec<Spanned<Condition>> = p
                    .into_inner()
                    .filter(|q| matches!(q.as_rule(), Rule::cond_and | Rule::cond_not))
                    .map(|q| self.condition(q))
                    .collect();
                if parts.len() == 1 {
                    parts
                        .pop()
                        .unwrap_or(Spanned::new(Condition::Any(Vec::new()), span))
                } else if any {
                    Spanned::new(Condition::Any(parts), span)
                } else {
                    Spanned::new(Condition::All(parts), span)
                }
            }
            Rule::cond_not => {
                let mut nots = 0;
                let mut atom = None;
                for q in p.into_inner() {
                    match q.as_rule() {
                        Rule::not_kw => nots += 1,
                        _ => atom = Some(self.condition(q)),
                    }
                }
                let mut c = atom.unwrap_or(Spanned::new(Condition::Any(Vec::new()), span));
                for _ in 0..nots {
                    c = Spanned::new(Condition::Not(Box::new(c)), span);
                }
                c
            }
            _ => self.cond_atom(p),
        }
    }

    /// A `cond_atom` pair: a comparison, a parenthesised condition or a test.
    fn cond_atom(&self, a: Pair<Rule>) -> Spanned<Condition> {
        let sp = self.span(&a);
        let Some(inner) = a.into_inner().next() else {
            return Spanned::new(Condition::Any(Vec::new()), sp);
        };
        match inner.as_rule() {
            Rule::comparison => {
                let mut it = inner.into_inner();
                let lhs = self.next_expr(&mut it, sp);
                let op = it.next().map(|o| {
                    let s = self.span(&o);
                    let op = match o.as_str() {
                        ">=" => CmpOp::Ge,
                        "<=" => CmpOp::Le,
                        "<" => CmpOp::Lt,
                        _ => CmpOp::Gt,
                    };
                    Spanned::new(op, s)
                });
                let rhs = self.next_expr(&mut it, sp);
                Spanned::new(
                    Condition::Compare {
                        lhs,
                        op: op.unwrap_or(Spanned::new(CmpOp::Gt, sp)),
                        rhs,
                    },
                    sp,
                )
            }
            Rule::condition => {
                let c = self.condition(inner);
                Spanned::new(c.node, sp)
            }
            _ => Spanned::new(Condition::Test(self.expr(inner)), sp),
        }
    }

    /// A `stmt` pair (wrapping one statement rule).
    pub(super) fn stmt(&self, p: Pair<Rule>) -> Stmt {
        match p.into_inner().next() {
            Some(i) => self.stmt_inner(i),
            None => Stmt::Add(Vec::new()),
        }
    }

    fn names(&self, p: Option<Pair<Rule>>) -> Vec<Name> {
        p.map(|l| l.into_inner().map(|n| self.name(n)).collect())
            .unwrap_or_default()
    }

    /// `width W [speed V] [force F]` of a `grip`: the three values (each clause's first pair is
    /// its word).
    #[allow(clippy::type_complexity)]
    fn grip_width(
        &self,
        p: Pair<Rule>,
        fallback: Span,
    ) -> (Spanned<Expr>, Option<Spanned<Expr>>, Option<Spanned<Expr>>) {
        let mut it = p.into_inner();
        it.next();
        let width = self.next_expr(&mut it, fallback);
        let (mut speed, mut force) = (None, None);
        for c in it {
            let rule = c.as_rule();
            let sp = self.span(&c);
            let mut inner = c.into_inner();
            inner.next();
            let e = self.next_expr(&mut inner, sp);
            if rule == Rule::grip_speed {
                speed = Some(e);
            } else {
                force = Some(e);
            }
        }
        (width, speed, force)
    }

    pub(super) fn clause(&self, p: Pair<Rule>) -> Spanned<Expr> {
        let sp = self.span(&p);
        let mut it = p.into_inner();
        self.next_expr(&mut it, sp)
    }

    /// An oscillation's direction: `along DIR`, or `angle A from AXIS in plane PLANE`.
    fn osc_direction(&self, d: Pair<Rule>) -> Option<Spanned<OscDirection>> {
        let sp = self.span(&d);
        let inner = d.into_inner().next()?;
        let node = if inner.as_rule() == Rule::osc_along {
            OscDirection::Along(self.clause(inner))
        } else {
            let mut i = inner.into_inner();
            let angle = self.next_expr(&mut i, sp);
            let from = self.next_name(&mut i, sp);
            let plane = self.next_name(&mut i, sp);
            OscDirection::Angle { angle, from, plane }
        };
        Some(Spanned::new(node, sp))
    }

    /// An `outcome` pair: `goto PHASE`, `succeed` or `fail "MESSAGE"`.
    pub(super) fn outcome(&self, p: Pair<Rule>) -> Spanned<Outcome> {
        let span = self.span(&p);
        let Some(inner) = p.into_inner().next() else {
            return Spanned::new(Outcome::Succeed, span);
        };
        let o = match inner.as_rule() {
            Rule::goto_outcome => {
                let target = inner.into_inner().find(|q| q.as_rule() == Rule::ident);
                Outcome::Goto(
                    target
                        .map(|q| self.name(q))
                        .unwrap_or_else(|| Spanned::new(String::new(), span)),
                )
            }
            Rule::fail_outcome => Outcome::Fail(
                inner
                    .into_inner()
                    .find(|q| q.as_rule() == Rule::string)
                    .map(|q| self.string(q).node)
                    .unwrap_or_default(),
            ),
            _ => Outcome::Succeed,
        };
        Spanned::new(o, span)
    }

    /// `when COND OUTCOME` or `on timeout|done OUTCOME`.
    fn react(&self, it: pest::iterators::Pairs<Rule>, span: Span) -> Stmt {
        let mut trigger = Trigger::Done;
        let mut outcome = Spanned::new(Outcome::Succeed, span);
        for q in it {
            match q.as_rule() {
                Rule::condition => trigger = Trigger::When(Box::new(self.condition(q))),
                Rule::on_event if q.as_str().starts_with("timeout") => trigger = Trigger::Timeout,
                Rule::outcome => outcome = self.outcome(q),
                _ => {}
            }
        }
        Stmt::React { trigger, outcome }
    }

    pub(super) fn stmt_inner(&self, p: Pair<Rule>) -> Stmt {
        let span = self.span(&p);
        let rule = p.as_rule();
        let mut it = p.into_inner();
        match rule {
            Rule::when_stmt | Rule::on_stmt => self.react(it, span),
            Rule::add_stmt => Stmt::Add(self.names(it.next())),
            Rule::capture_stmt => {
                let mut name = Spanned::new(String::new(), span);
                let mut value = Spanned::new(Expr::Error, span);
                let mut at_start = false;
                for q in it {
                    match q.as_rule() {
                        Rule::capture_kw => {}
                        Rule::ident => name = self.name(q),
                        Rule::capture_when => at_start = q.as_str().ends_with("start"),
                        _ => value = self.expr(q),
                    }
                }
                Stmt::Capture {
                    name,
                    value,
                    at_start,
                }
            }
            Rule::remove_stmt => Stmt::Remove(self.names(it.next())),
            Rule::retune_stmt => {
                let targets = self.names(it.next());
                let props = it.next().map(|b| self.body(b)).unwrap_or_default();
                let over = it.next().map(|o| self.clause(o));
                Stmt::Retune {
                    targets,
                    props,
                    over,
                }
            }
            Rule::move_stmt => {
                let targets = it.next().map(|t| self.args(t)).unwrap_or_default();
                let mut kind = it
                    .next()
                    .map(|k| {
                        let s = self.span(&k);
                        let kind = match k.as_str() {
                            "by" => MoveKind::By,
                            "through" => MoveKind::Through,
                            _ => MoveKind::To,
                        };
                        Spanned::new(kind, s)
                    })
                    .unwrap_or(Spanned::new(MoveKind::To, span));
                let value = self.next_expr(&mut it, span);
                let mut timing = None;
                let mut profile = None;
                for rest in it {
                    match rest.as_rule() {
                        Rule::move_timing => {
                            let sp = self.span(&rest);
                            if let Some(t) = rest.into_inner().next() {
                                let is_over = t.as_rule() == Rule::over_clause;
                                let e = self.clause(t);
                                timing = Some(Spanned::new(
                                    if is_over {
                                        MoveTiming::Over(e)
                                    } else {
                                        MoveTiming::Speed(e)
                                    },
                                    sp,
                                ));
                            }
                        }
                        Rule::profile => profile = Some(self.name(rest)),
                        Rule::move_frame => {
                            let sp = self.span(&rest);
                            kind = if kind.node == MoveKind::By {
                                Spanned::new(MoveKind::ByTool, kind.span.join(sp))
                            } else {
                                Spanned::new(MoveKind::MisplacedTool, sp)
                            };
                        }
                        _ => {}
                    }
                }
                Stmt::Move {
                    targets,
                    kind,
                    value,
                    timing,
                    profile,
                }
            }
            Rule::oscillate_stmt => {
                let targets = it.next().map(|t| self.args(t)).unwrap_or_default();
                let amplitude = self.next_expr(&mut it, span);
                let frequency = it
                    .next()
                    .map(|a| self.clause(a))
                    .unwrap_or(Spanned::new(Expr::Error, span));
                let direction =
                    it.next()
                        .and_then(|d| self.osc_direction(d))
                        .unwrap_or(Spanned::new(
                            OscDirection::Along(Spanned::new(Expr::Error, span)),
                            span,
                        ));
                let mut phase_offset = None;
                let mut ramp = None;
                for opt in it {
                    if let Some(o) = opt.into_inner().next() {
                        let is_phase = o.as_rule() == Rule::osc_phase;
                        let e = self.clause(o);
                        if is_phase {
                            phase_offset = Some(e);
                        } else {
                            ramp = Some(e);
                        }
                    }
                }
                Stmt::Oscillate {
                    targets,
                    amplitude,
                    frequency,
                    direction,
                    phase_offset,
                    ramp,
                }
            }
            Rule::spiral_stmt | Rule::lissajous_stmt => self.pattern(rule, it, span),
            Rule::grip_stmt
                if it
                    .clone()
                    .nth(1)
                    .is_some_and(|p| p.as_rule() == Rule::grip_width) =>
            {
                let arm = self.next_name(&mut it, span);
                let (width, speed, force) = match it.next() {
                    Some(w) => self.grip_width(w, span),
                    None => (Spanned::new(Expr::Error, span), None, None),
                };
                let after = it.next().map(|a| self.clause(a));
                Stmt::GripWidth {
                    arm,
                    width,
                    speed,
                    force,
                    after,
                }
            }
            Rule::grip_stmt => {
                let arm = self.next_name(&mut it, span);
                let close = it
                    .next()
                    .map(|a| Spanned::new(a.as_str() == "close", self.span(&a)))
                    .unwrap_or(Spanned::new(true, span));
                let after = it.next().map(|a| self.clause(a));
                Stmt::Grip { arm, close, after }
            }
            Rule::push_stmt => {
                let arm = self.next_name(&mut it, span);
                let force = self.next_expr(&mut it, span);
                let duration = self.next_expr(&mut it, span);
                let after = it.next().map(|a| self.clause(a));
                Stmt::Push {
                    arm,
                    force,
                    duration,
                    after,
                }
            }
            Rule::release_stmt => {
                let object = self.next_name(&mut it, span);
                let arm = self.next_name(&mut it, span);
                let after = it.next().map(|a| self.clause(a));
                Stmt::Release { object, arm, after }
            }
            Rule::remove_object_stmt => {
                let _kw = it.next();
                let object = self.next_name(&mut it, span);
                let after = it.next().map(|a| self.clause(a));
                Stmt::RemoveObject { object, after }
            }
            _ => {
                let kind = self.next_name(&mut it, span);
                let value = self.next_expr(&mut it, span);
                let on = it.next().map(|e| self.expr(e));
                Stmt::Limit(LimitStmt { kind, value, on })
            }
        }
    }

    fn unit(&self, p: Option<Pair<Rule>>) -> Option<Spanned<String>> {
        p.map(|u| self.name(u))
    }

    /// An `expr` pair.
    pub(super) fn expr(&self, p: Pair<Rule>) -> Spanned<Expr> {
        if p.as_rule() != Rule::expr {
            return self.postfix(p);
        }
        pratt()
            .map_primary(|prim| self.postfix(prim))
            .map_prefix(|op, rhs| {
                let sp = self.span(&op).join(rhs.span);
                Spanned::new(Expr::Neg(Box::new(rhs)), sp)
            })
            .map_infix(|lhs, op, rhs| {
                let op = match op.as_rule() {
                    Rule::add => BinOp::Add,
                    Rule::sub => BinOp::Sub,
                    Rule::mul => BinOp::Mul,
                    _ => BinOp::Div,
                };
                let sp = lhs.span.join(rhs.span);
                Spanned::new(
                    Expr::Binary {
                        op,
                        lhs: Box::new(lhs),
                        rhs: Box::new(rhs),
                    },
                    sp,
                )
            })
            .parse(p.into_inner())
    }

    fn postfix(&self, p: Pair<Rule>) -> Spanned<Expr> {
        let span = self.span(&p);
        match p.as_rule() {
            Rule::postfix_expr => {
                let mut it = p.into_inner();
                let mut e = match it.next() {
                    Some(prim) => self.primary(prim),
                    None => Spanned::new(Expr::Error, span),
                };
                for m in it {
                    let msp = self.span(&m);
                    let mut mi = m.into_inner();
                    let name = self.next_name(&mut mi, msp);
                    let args = mi.next().map(|a| self.call_args(a));
                    let sp = e.span.join(msp);
                    e = Spanned::new(
                        Expr::Member {
                            base: Box::new(e),
                            name,
                            args,
                        },
                        sp,
                    );
                }
                e
            }
            _ => self.primary(p),
        }
    }

    pub(super) fn call_args(&self, p: Pair<Rule>) -> Vec<Spanned<Expr>> {
        p.into_inner()
            .next()
            .map(|a| self.args(a))
            .unwrap_or_default()
    }

    fn primary(&self, p: Pair<Rule>) -> Spanned<Expr> {
        let span = self.span(&p);
        let p = if p.as_rule() == Rule::primary {
            match p.into_inner().next() {
                Some(i) => i,
                None => return Spanned::new(Expr::Error, span),
            }
        } else {
            p
        };
        let node = match p.as_rule() {
            Rule::quantity => {
                let mut it = p.into_inner();
                let value = it
                    .next()
                    .and_then(|n| n.as_str().parse::<f64>().ok())
                    .unwrap_or(f64::NAN);
                Expr::Number {
                    value,
                    unit: self.unit(it.next()),
                }
            }
            Rule::vector => {
                let mut items = Vec::new();
                let mut unit = None;
                for part in p.into_inner() {
                    match part.as_rule() {
                        Rule::vector_items => items = self.args(part),
                        Rule::unit => unit = Some(self.name(part)),
                        _ => {}
                    }
                }
                Expr::Vector { items, unit }
            }
            Rule::string => Expr::Str(self.string(p).node),
            Rule::call => {
                let mut it = p.into_inner();
                let callee = self.next_name(&mut it, span);
                let args = it.next().map(|a| self.call_args(a)).unwrap_or_default();
                let unit = it.next().map(|u| self.name(u));
                Expr::Call { callee, args, unit }
            }
            Rule::ident => Expr::Name(p.as_str().to_string()),
            Rule::expr => return self.expr(p),
            _ => Expr::Error,
        };
        Spanned::new(node, span)
    }
}
