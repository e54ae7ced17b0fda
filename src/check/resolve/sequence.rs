//! Sequences: each `run NAME(ARGS)` of the task becomes the phases of sequence NAME, its
//! arguments checked against the parameters' units at the call and bound to their names.

use super::Resolver;
use crate::check::lints::duplicate_name::DuplicateName;
use crate::check::lints::unknown_name::UnknownName;
use crate::check::lints::wrong_length::WrongLength;
use crate::check::value::Value;
use crate::diagnostics::Label;
use crate::span::Spanned;
use crate::syntax::ast::{self, Expr, Outcome, Stmt};
use std::collections::HashMap;

impl Resolver<'_> {
    /// The task with each `run` replaced by the phases of its sequence. A phase of a sequence
    /// keeps its name in the sequence's first run and is named `PHASE_2` in its second run, and
    /// so on; a `goto` in a sequence to one of its own phases stays in the same run.
    pub(super) fn expand_runs(
        &mut self,
        t: &ast::TaskItem,
        seqs: &[&ast::SequenceItem],
    ) -> ast::TaskItem {
        self.duplicate_sequences(seqs);
        let mut out = ast::TaskItem {
            name: t.name.clone(),
            limits: t.limits.clone(),
            phases: Vec::with_capacity(t.phases.len()),
            runs: Vec::new(),
            blocks: t.blocks.clone(),
            guards: t.guards.clone(),
        };
        let mut calls: HashMap<String, usize> = HashMap::new();
        let mut runs = t.runs.iter().peekable();
        for k in 0..=t.phases.len() {
            while let Some(r) = runs.next_if(|r| r.at <= k) {
                let Some(seq) = seqs.iter().find(|s| s.name.node == r.sequence.node) else {
                    // A sequence that did not parse is reported there.
                    if self.broken.contains(&r.sequence.node) {
                        continue;
                    }
                    let suggestion =
                        super::closest(&r.sequence.node, seqs.iter().map(|s| s.name.node.as_str()));
                    let d = UnknownName::Sequence {
                        name: &r.sequence.node,
                        suggestion,
                    }
                    .diag(r.sequence.span);
                    self.push(d);
                    continue;
                };
                let n = calls.entry(seq.name.node.clone()).or_insert(0);
                *n += 1;
                let suffix = match *n {
                    1 => String::new(),
                    k => format!("_{k}"),
                };
                let Some(bind) = self.arguments(seq, r) else {
                    continue;
                };
                let mut phases = run_phases(seq, &suffix, &bind, r.repeat.as_ref());
                for ph in &mut phases {
                    ph.node.branch = r.branch.clone();
                }
                out.phases.extend(phases);
            }
            if let Some(ph) = t.phases.get(k) {
                out.phases.push(ph.clone());
            }
        }
        out
    }

    /// A sequence name given twice.
    fn duplicate_sequences(&mut self, seqs: &[&ast::SequenceItem]) {
        for (k, s) in seqs.iter().enumerate() {
            if let Some(first) = seqs[..k].iter().find(|f| f.name.node == s.name.node) {
                let d = DuplicateName::Name {
                    name: &s.name.node,
                    first: first.name.span,
                }
                .diag(s.name.span);
                self.push(d);
            }
        }
    }

    /// The arguments of `run`, checked against the sequence's parameters (their number, and the
    /// dimension of each), bound to the parameters' names; `None` (the run is left out) when
    /// their number is wrong. An argument in the wrong unit is bound to an error value, so that
    /// its uses in the sequence are not reported again.
    fn arguments(
        &mut self,
        seq: &ast::SequenceItem,
        r: &ast::RunAt,
    ) -> Option<Vec<(ast::Name, Spanned<Expr>)>> {
        if r.args.len() != seq.params.len() {
            let shape = format!(
                "{}({})",
                seq.name.node,
                seq.params
                    .iter()
                    .map(|p| p.name.node.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            let d = WrongLength::Args {
                n: seq.params.len(),
                found: r.args.len(),
                shape: &shape,
            }
            .diag(r.span)
            .with_label(seq.name.span, "the sequence is defined here");
            self.push(d);
            return None;
        }
        let mut bind = Vec::new();
        for (p, arg) in seq.params.iter().zip(&r.args) {
            let want = self.unit_of(&p.unit).1;
            let found = match self.peek(arg) {
                Value::Num(q) => Some(q.dim),
                Value::Vector(v) => v.iter().map(|q| q.dim).find(|d| *d != want).or(Some(want)),
                _ => None,
            };
            if let Some(found) = found
                && found != want
            {
                let n0 = self.diags.len();
                let what = format!("argument `{}` of `{}`", p.name.node, seq.name.node);
                self.dim_error(arg.span, want, found, &what);
                for d in self.diags.iter_mut().skip(n0) {
                    d.labels.push(Label {
                        span: p
                            .unit
                            .as_ref()
                            .map_or(p.name.span, |u| p.name.span.join(u.span)),
                        message: format!("`{}` is declared here", p.name.node),
                    });
                }
                bind.push((p.name.clone(), Spanned::new(Expr::Error, arg.span)));
                continue;
            }
            bind.push((p.name.clone(), arg.clone()));
        }
        Some(bind)
    }

    /// Runs `f` with each parameter of `bind` standing for its argument (as a `let` would).
    pub(super) fn bound<R>(
        &mut self,
        bind: &[(ast::Name, Spanned<Expr>)],
        f: impl FnOnce(&mut Self) -> R,
    ) -> R {
        if bind.is_empty() {
            return f(self);
        }
        let values: Vec<Value> = bind.iter().map(|(_, e)| self.peek(e)).collect();
        let mut saved = Vec::new();
        for ((n, e), v) in bind.iter().zip(values) {
            let old = self.lets.insert(n.node.clone(), (v, e.span));
            saved.push((n.node.clone(), old));
        }
        let r = f(self);
        for (n, old) in saved.into_iter().rev() {
            match old {
                Some(o) => self.lets.insert(n, o),
                None => self.lets.remove(&n),
            };
        }
        r
    }
}

/// The phases of one run of `seq`, named `PHASE` + `suffix`, bound to `bind`.
fn run_phases(
    seq: &ast::SequenceItem,
    suffix: &str,
    bind: &[(ast::Name, Spanned<Expr>)],
    repeat: Option<&ast::Repeat>,
) -> Vec<Spanned<ast::PhaseDecl>> {
    let own: Vec<&str> = seq
        .phases
        .iter()
        .map(|p| p.node.name.node.as_str())
        .collect();
    let rename = |o: &mut Outcome| {
        if let Outcome::Goto(n) = o
            && own.contains(&n.node.as_str())
        {
            n.node = format!("{}{suffix}", n.node);
        }
    };
    seq.phases
        .iter()
        .map(|ph| {
            let mut ph = ph.clone();
            ph.node.name.node = format!("{}{suffix}", ph.node.name.node);
            for st in &mut ph.node.stmts {
                if let Stmt::React { outcome, .. } = &mut st.node {
                    rename(&mut outcome.node);
                }
            }
            if let Some(th) = &mut ph.node.then {
                rename(&mut th.node);
            }
            ph.node.repeat = repeat.cloned();
            ph.node.bind = bind.to_vec();
            ph
        })
        .collect()
}
