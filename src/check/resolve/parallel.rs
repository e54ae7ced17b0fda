//! Parallel blocks and task-wide guards: each block's branches as ranges of the task's phases,
//! the guards' conditions and outcomes, and what `imp::parallel-conflict` holds (no two
//! branches acting on one element, no `limit` in a branch, no `goto` into another branch).

use super::Resolver;
use crate::check::lints::parallel_conflict::ParallelConflict;
use crate::check::program::*;
use crate::span::Span;
use crate::syntax::ast;

impl Resolver<'_> {
    /// Fills `task.blocks` and `task.guards` and reports what the branches may not do.
    pub(super) fn parallel(
        &mut self,
        t: &ast::TaskItem,
        task: &mut Task,
        elements: &[Element],
        (probes, objects): (&[Probe], &[SceneObject]),
    ) {
        let mut index = 0;
        for (bi, decl) in t.blocks.iter().enumerate() {
            let mut block = ParallelBlock {
                race: decl.race,
                branches: Vec::new(),
                span: decl.span,
            };
            for name in &decl.branches {
                let gi = index;
                index += 1;
                let of = |p: &Phase| p.branch == Some((bi, gi));
                let (Some(first), Some(last)) = (
                    task.phases.iter().position(of),
                    task.phases.iter().rposition(of),
                ) else {
                    let d = ParallelConflict::Empty {
                        branch: Some(&name.node),
                    }
                    .diag(name.span);
                    self.push(d);
                    continue;
                };
                block.branches.push(Branch {
                    name: name.clone(),
                    first,
                    end: last + 1,
                });
            }
            if decl.branches.is_empty() {
                self.push(ParallelConflict::Empty { branch: None }.diag(decl.span));
            }
            if !block.branches.is_empty() {
                task.blocks.push(block);
            }
        }
        self.guards(t, task, probes, objects);
        self.branch_gotos(task);
        self.branch_conflicts(task, elements);
    }

    /// The task-wide `when` guards, their `goto`s resolved against the task's phases.
    fn guards(
        &mut self,
        t: &ast::TaskItem,
        task: &mut Task,
        probes: &[Probe],
        objects: &[SceneObject],
    ) {
        if t.guards.is_empty() {
            return;
        }
        let decl = ast::PhaseDecl {
            name: t.name.clone(),
            duration: Vec::new(),
            until: Vec::new(),
            timeout: Vec::new(),
            stmts: t.guards.clone(),
            then: None,
            repeat: None,
            branch: None,
            bind: Vec::new(),
        };
        let mut holder = Phase {
            name: t.name.clone(),
            duration: None,
            until: None,
            timeout: None,
            actions: Vec::new(),
            reactions: Vec::new(),
            then: None,
            pass: None,
            loop_exit: None,
            branch: None,
            span: t.name.span,
        };
        let names: Vec<String> = task.phases.iter().map(|p| p.name.node.clone()).collect();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        self.reactions(&decl, &names, probes, objects, &mut holder);
        for r in &holder.reactions {
            if let Outcome::Goto(k) = r.outcome
                && task.branch_of(k).is_some()
            {
                let d = ParallelConflict::GuardGoto {
                    phase: &task.phases[k].name.node,
                }
                .diag(r.span);
                self.push(d);
            }
        }
        task.guards = holder.reactions;
    }

    /// A `goto` reaches its own branch's phases or phases outside every block.
    fn branch_gotos(&mut self, task: &Task) {
        let name_of = |bb: Option<(usize, usize)>| {
            bb.map(|(bi, j)| task.blocks[bi].branches[j].name.node.as_str())
        };
        for (k, ph) in task.phases.iter().enumerate() {
            let from = task.branch_of(k);
            let outcomes = ph
                .reactions
                .iter()
                .map(|r| (&r.outcome, r.span))
                .chain(ph.then.iter().map(|t| (&t.node, t.span)));
            for (o, span) in outcomes {
                let Outcome::Goto(j) = o else { continue };
                let into = task.branch_of(*j);
                if into.is_some() && into != from {
                    let d = ParallelConflict::Goto {
                        phase: &task.phases[*j].name.node,
                        from: name_of(from),
                        into: name_of(into).unwrap_or_default(),
                    }
                    .diag(span);
                    self.push(d);
                }
            }
        }
    }

    /// Two branches of a block acting on one element, and limits inside branches.
    fn branch_conflicts(&mut self, task: &Task, elements: &[Element]) {
        for block in &task.blocks {
            // (element, branch, where) of the first action of each branch on each element.
            let mut owner: Vec<(usize, usize, Span)> = Vec::new();
            for (j, br) in block.branches.iter().enumerate() {
                for ph in &task.phases[br.first..br.end] {
                    for a in &ph.actions {
                        if let Action::Limit(_) = a.node {
                            let d = ParallelConflict::Limit {
                                branch: &br.name.node,
                            }
                            .diag(a.span);
                            self.push(d);
                            continue;
                        }
                        let Some(e) = a.node.element() else { continue };
                        match owner.iter().find(|(x, _, _)| *x == e) {
                            Some(&(_, other, first)) if other != j => {
                                let element = elements.get(e).map_or("", |x| &x.name.node);
                                let d = ParallelConflict::Element {
                                    element,
                                    branch: &br.name.node,
                                    other: &block.branches[other].name.node,
                                    first,
                                }
                                .diag(a.span);
                                self.push(d);
                            }
                            Some(_) => {}
                            None => owner.push((e, j, a.span)),
                        }
                    }
                }
            }
        }
    }
}
