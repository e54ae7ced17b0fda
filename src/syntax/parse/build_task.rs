//! Building tasks, `repeat` blocks, sequences, `run` statements and includes from pest pairs.

use super::build::Builder;
use super::*;
use pest::iterators::Pairs;

impl Builder {
    /// `task NAME { ... }`: its limits, phases (those of `repeat` blocks marked with the block)
    /// and `run` statements.
    pub(super) fn task(&self, i: Pair<Rule>, span: Span) -> Item {
        let mut it = i.into_inner();
        let name = self.next_name(&mut it, span);
        let mut task = TaskItem {
            name,
            limits: Vec::new(),
            phases: Vec::new(),
            runs: Vec::new(),
            blocks: Vec::new(),
            guards: Vec::new(),
        };
        let mut groups = 0;
        for entry in it {
            let Some(e) = entry.into_inner().next() else {
                continue;
            };
            let sp = self.span(&e);
            match e.as_rule() {
                Rule::phase => task.phases.push(self.phase(e)),
                Rule::run_stmt => {
                    let run = self.run(e, sp, task.phases.len(), None);
                    task.runs.push(run);
                }
                Rule::repeat_block => {
                    let group = groups;
                    groups += 1;
                    let (count, until) = self.repeat_head(&mut e.clone().into_inner(), sp);
                    let repeat = Repeat {
                        group,
                        count,
                        until,
                        span: sp,
                    };
                    for q in e.into_inner() {
                        match q.as_rule() {
                            Rule::phase => {
                                let mut ph = self.phase(q);
                                ph.node.repeat = Some(repeat.clone());
                                task.phases.push(ph);
                            }
                            Rule::run_stmt => {
                                let qs = self.span(&q);
                                let at = task.phases.len();
                                let run = self.run(q, qs, at, Some(repeat.clone()));
                                task.runs.push(run);
                            }
                            _ => {}
                        }
                    }
                }
                Rule::parallel_block => self.parallel(e, sp, &mut task),
                Rule::when_stmt => {
                    let guard = self.stmt_inner(e);
                    task.guards.push(Spanned::new(guard, sp));
                }
                _ => {
                    if let Stmt::Limit(l) = self.stmt_inner(e) {
                        task.limits.push(Spanned::new(l, sp));
                    }
                }
            }
        }
        Item::Task(task)
    }

    /// `parallel [race] { branch NAME { ... } ... }`: its phases and runs go into the task,
    /// each marked with its branch.
    fn parallel(&self, p: Pair<Rule>, span: Span, task: &mut TaskItem) {
        let block = task.blocks.len();
        let first_branch: usize = task.blocks.iter().map(|b| b.branches.len()).sum();
        let mut decl = ParallelDecl {
            race: false,
            branches: Vec::new(),
            span,
        };
        for q in p.into_inner() {
            match q.as_rule() {
                Rule::race_kw => decl.race = true,
                Rule::branch_block => {
                    let mut parts = q.into_inner();
                    parts.next();
                    let name = self.next_name(&mut parts, span);
                    let at = BranchAt {
                        block,
                        index: first_branch + decl.branches.len(),
                        name: name.clone(),
                        race: decl.race,
                        span,
                    };
                    decl.branches.push(name);
                    for r in parts {
                        let rs = self.span(&r);
                        match r.as_rule() {
                            Rule::phase => {
                                let mut ph = self.phase(r);
                                ph.node.branch = Some(at.clone());
                                task.phases.push(ph);
                            }
                            Rule::run_stmt => {
                                let mut run = self.run(r, rs, task.phases.len(), None);
                                run.branch = Some(at.clone());
                                task.runs.push(run);
                            }
                            _ => {}
                        }
                    }
                }
                _ => {}
            }
        }
        task.blocks.push(decl);
    }

    /// The pass count of a `repeat` block (its `max` with `until`) and its `until` condition.
    fn repeat_head(
        &self,
        parts: &mut Pairs<Rule>,
        sp: Span,
    ) -> (Spanned<Expr>, Option<Spanned<Condition>>) {
        let error = Spanned::new(Expr::Error, sp);
        for q in parts {
            match q.as_rule() {
                Rule::expr => return (self.expr(q), None),
                Rule::repeat_until => {
                    let mut it = q.into_inner();
                    let cond = it
                        .find(|r| r.as_rule() == Rule::condition)
                        .map(|r| self.condition(r));
                    let max = it
                        .find(|r| r.as_rule() == Rule::expr)
                        .map_or(error.clone(), |r| self.expr(r));
                    return (max, cond);
                }
                _ => {}
            }
        }
        (error, None)
    }

    /// `run NAME(ARGS)`, standing before phase `at`.
    fn run(&self, p: Pair<Rule>, span: Span, at: usize, repeat: Option<Repeat>) -> RunAt {
        let mut it = p.into_inner().filter(|q| q.as_rule() != Rule::run_kw);
        let sequence = it
            .next()
            .map_or(Spanned::new(String::new(), span), |q| self.name(q));
        let args = it.next().map(|a| self.call_args(a)).unwrap_or_default();
        RunAt {
            at,
            sequence,
            args,
            repeat,
            branch: None,
            span,
        }
    }

    /// `sequence NAME(PARAM: UNIT, ...) { phase ... }`.
    pub(super) fn sequence(&self, p: Pair<Rule>, span: Span) -> Item {
        let mut it = p.into_inner().filter(|q| q.as_rule() != Rule::sequence_kw);
        let name = it
            .next()
            .map_or(Spanned::new(String::new(), span), |q| self.name(q));
        let mut seq = SequenceItem {
            name,
            params: Vec::new(),
            phases: Vec::new(),
        };
        for q in it {
            match q.as_rule() {
                Rule::seq_param => {
                    let mut parts = q.into_inner();
                    let name = self.next_name(&mut parts, span);
                    let unit = parts.next().map(|u| self.name(u));
                    seq.params.push(SeqParam { name, unit });
                }
                Rule::phase => seq.phases.push(self.phase(q)),
                _ => {}
            }
        }
        Item::Sequence(seq)
    }

    /// `include "FILE"`.
    pub(super) fn include(&self, p: Pair<Rule>, span: Span) -> Item {
        let file = p
            .into_inner()
            .find(|q| q.as_rule() == Rule::string)
            .map_or(Spanned::new(String::new(), span), |q| self.string(q));
        Item::Include(file)
    }
}

impl Builder {
    /// `spiral REFS radius R turns N over T in plane P` or `lissajous REFS amplitude A at F in
    /// plane P`.
    pub(super) fn pattern(&self, rule: Rule, it: Pairs<Rule>, span: Span) -> Stmt {
        let mut it = it.filter(|q| {
            !matches!(
                q.as_rule(),
                Rule::spiral_kw | Rule::lissajous_kw | Rule::radius_kw | Rule::turns_kw
            )
        });
        let targets = it.next().map(|t| self.args(t)).unwrap_or_default();
        let error = Spanned::new(Expr::Error, span);
        let mut exprs = Vec::new();
        let mut plane = Spanned::new(String::new(), span);
        for q in it {
            match q.as_rule() {
                Rule::expr => exprs.push(self.expr(q)),
                Rule::over_clause | Rule::at_clause => exprs.push(self.clause(q)),
                Rule::in_plane => {
                    if let Some(w) = q.into_inner().next() {
                        plane = self.name(w);
                    }
                }
                _ => {}
            }
        }
        let mut next = || {
            if exprs.is_empty() {
                error.clone()
            } else {
                exprs.remove(0)
            }
        };
        if rule == Rule::spiral_stmt {
            Stmt::Spiral {
                targets,
                radius: next(),
                turns: next(),
                over: next(),
                plane,
            }
        } else {
            Stmt::Lissajous {
                targets,
                amplitude: next(),
                frequency: next(),
                plane,
            }
        }
    }
}
