//! The parser: splits a script into pieces at item, phase and statement boundaries, parses each
//! piece with the pest grammar and builds the typed AST, collecting every syntax error.

use super::ast::*;
use super::names::{describe_found, rule_phrase};
use crate::diagnostics::Diagnostic;
use crate::span::{Span, Spanned};
use pest::Parser as _;
use pest::iterators::Pair;
use pest::pratt_parser::{Assoc, Op, PrattParser};

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/imp.pest"]
pub struct ImpParser;

/// Code of every syntax error.
pub const SYNTAX_ERROR: &str = "imp::syntax-error";

const ITEM_WORDS: &[&str] = &["let", "robot", "scene", "element", "probe", "task"];
const TASK_WORDS: &[&str] = &["phase", "limit"];
const STMT_WORDS: &[&str] = &[
    "add",
    "remove",
    "retune",
    "move",
    "oscillate",
    "grip",
    "push",
    "release",
    "limit",
];

/// Parses a whole script. Never fails: syntax errors come back as diagnostics and the AST holds
/// every item that parsed.
pub fn parse(src: &str) -> (Ast, Vec<Diagnostic>) {
    let mut diags = Vec::new();
    let mut items = Vec::new();
    let mut broken_names = Vec::new();
    let mut broken_kinds = Vec::new();
    if let Some(at) = too_deep(src) {
        diags.push(
            Diagnostic::error(
                SYNTAX_ERROR,
                format!("brackets are nested more than {MAX_DEPTH} deep"),
            )
            .with_label(Span::from_range(at..at + 1), "too deep")
            .with_help("split the value into `let` constants"),
        );
        return (Ast::default(), diags);
    }
    let pieces = split_at_words(src, 0, src.len(), ITEM_WORDS, ITEM_WORDS);
    if let Some(first) = pieces.first() {
        stray_text(
            src,
            0,
            first.0,
            "an item such as `let`, `robot`, `element` or `task`",
            &mut diags,
        );
    } else {
        stray_text(
            src,
            0,
            src.len(),
            "an item such as `let`, `robot`, `element` or `task`",
            &mut diags,
        );
    }
    for &(start, end) in &pieces {
        let text = &src[start..end];
        match ImpParser::parse(Rule::single_item, text) {
            Ok(mut pairs) => {
                if let Some(item) = pairs.next().and_then(|p| p.into_inner().next()) {
                    if let Some(d) = oversized(&item, start) {
                        diags.push(d);
                        continue;
                    }
                    let b = Builder { base: start };
                    items.push(b.item(item));
                }
            }
            Err(e) => {
                let is_task = text.trim_start().starts_with("task");
                if is_task && let Some(task) = recover_task(src, start, end, &mut diags) {
                    items.push(task);
                    continue;
                }
                diags.push(piece_diag(src, start, end, &e));
                let words: Vec<&str> = text
                    .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                    .filter(|w| !w.is_empty())
                    .collect();
                if let Some(kind) = words.first() {
                    broken_kinds.push(kind.to_string());
                }
                if let Some(name) = words.get(1) {
                    broken_names.push(name.to_string());
                }
                // Names declared inside the broken item: arms of a robot, objects of a scene.
                for w in words.windows(2) {
                    if w[0] == "arm" || matches!(w[0], "table" | "shoe" | "cloth" | "bar") {
                        broken_names.push(w[1].to_string());
                    }
                }
            }
        }
    }
    let first_item_line = items
        .first()
        .map(|i: &Spanned<Item>| crate::span::line_col(src, i.span.start as usize).0)
        .unwrap_or(usize::MAX);
    let allows = find_allows(src, first_item_line);
    (
        Ast {
            items,
            allows,
            broken_names,
            broken_kinds,
        },
        diags,
    )
}

/// Deepest bracket nesting the parser accepts (pest recurses once per level).
pub const MAX_DEPTH: usize = 32;

/// The offset of the first bracket nested deeper than [`MAX_DEPTH`], if any.
fn too_deep(src: &str) -> Option<usize> {
    let mut depth = 0usize;
    for (i, b) in src.bytes().enumerate() {
        match b {
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Some(i);
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    None
}

/// Most operands, operators and signs one expression may have: trees are walked recursively
/// later, so their depth is bounded here (together with [`MAX_DEPTH`]).
pub const MAX_TERMS: usize = 64;

/// An error if some expression in `p` has more than [`MAX_TERMS`] parts.
fn oversized(p: &Pair<Rule>, base: usize) -> Option<Diagnostic> {
    let big = p
        .clone()
        .into_inner()
        .flatten()
        .find(|q| q.as_rule() == Rule::expr && q.clone().into_inner().count() > MAX_TERMS)?;
    let s = big.as_span();
    Some(
        Diagnostic::error(
            SYNTAX_ERROR,
            format!("this expression has more than {MAX_TERMS} parts"),
        )
        .with_label(
            Span::from_range(base + s.start()..base + s.end()),
            "too long",
        )
        .with_help("split it into `let` constants"),
    )
}

/// Reports non-blank text between `start` and `end` that belongs to no piece.
fn stray_text(src: &str, start: usize, end: usize, expected: &str, diags: &mut Vec<Diagnostic>) {
    let mut i = start;
    let bytes = src.as_bytes();
    while i < end {
        match bytes[i] {
            b' ' | b'\t' | b'\r' | b'\n' => i += 1,
            b'#' => {
                while i < end && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            _ => {
                let found = describe_found(src, i);
                diags.push(
                    Diagnostic::error(
                        SYNTAX_ERROR,
                        format!("expected {expected}, found {}", found.0),
                    )
                    .with_label(
                        Span::from_range(i..i + found.1),
                        format!("expected {expected}"),
                    ),
                );
                return;
            }
        }
    }
}

/// Splits `src[start..end]` into pieces that each begin with one of `words` at bracket depth 0
/// (outside strings and comments). A word of `resync` that is the first token on its line also
/// starts a piece whatever the depth, so an unclosed bracket does not swallow the rest of the
/// file. Text before the first word is not part of any piece.
pub fn split_at_words(
    src: &str,
    start: usize,
    end: usize,
    words: &[&str],
    resync: &[&str],
) -> Vec<(usize, usize)> {
    let bytes = src.as_bytes();
    let mut starts = Vec::new();
    let mut depth: i32 = 0;
    let mut i = start;
    let is_word = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    while i < end {
        let b = bytes[i];
        match b {
            b'#' => {
                while i < end && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < end && bytes[i] != b'"' && bytes[i] != b'\n' {
                    i += 1;
                }
                i += 1;
                continue;
            }
            b'{' | b'(' | b'[' => depth += 1,
            b'}' | b')' | b']' => depth = (depth - 1).max(0),
            _ if is_word(b) => {
                let s = i;
                while i < end && is_word(bytes[i]) {
                    i += 1;
                }
                let prev_ok = s == start || !is_word(bytes[s - 1]) && bytes[s - 1] != b'.';
                let word = &src[s..i];
                let line_start = src[start..s]
                    .bytes()
                    .rev()
                    .find(|b| *b != b' ' && *b != b'\t')
                    .is_none_or(|b| b == b'\n');
                if depth > 0 && line_start && resync.contains(&word) {
                    depth = 0;
                }
                if depth == 0 && prev_ok && words.contains(&word) {
                    starts.push(s);
                }
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    let mut out = Vec::with_capacity(starts.len());
    for (k, &s) in starts.iter().enumerate() {
        let e = starts.get(k + 1).copied().unwrap_or(end);
        out.push((s, trim_end(src, s, e)));
    }
    out
}

/// For recovery: the first `{` at depth 0 of a piece, and its last `}` if the piece ends with one.
/// Taking the last brace (not the matching one) keeps a missing `{` inside the body from
/// ending the body early.
fn outer_braces(src: &str, start: usize, end: usize) -> Option<(usize, Option<usize>)> {
    let (open, _) = body_braces(src, start, end)?;
    let last = trim_end(src, start, end);
    let close = (last > open + 1 && src.as_bytes()[last - 1] == b'}').then(|| last - 1);
    Some((open, close))
}

/// The byte index of the first `{` at depth 0 in `src[start..end]`, and of its matching `}`.
fn body_braces(src: &str, start: usize, end: usize) -> Option<(usize, Option<usize>)> {
    let bytes = src.as_bytes();
    let mut depth = 0i32;
    let mut open = None;
    let mut i = start;
    while i < end {
        match bytes[i] {
            b'#' => {
                while i < end && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < end && bytes[i] != b'"' && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'{' | b'(' | b'[' => {
                if depth == 0 && bytes[i] == b'{' && open.is_none() {
                    open = Some(i);
                }
                depth += 1;
            }
            b'}' | b')' | b']' => {
                depth -= 1;
                if depth == 0 && bytes[i] == b'}' && open.is_some() {
                    return Some((open?, Some(i)));
                }
                depth = depth.max(0);
            }
            _ => {}
        }
        i += 1;
    }
    open.map(|o| (o, None))
}

/// Parses `header {` + `}` with `rule`, so a header can be checked apart from a broken body.
fn parse_header<'a>(
    src: &str,
    start: usize,
    open: usize,
    rule: Rule,
    buf: &'a mut String,
    diags: &mut Vec<Diagnostic>,
) -> Option<Pair<'a, Rule>> {
    buf.clear();
    buf.push_str(&src[start..=open]);
    buf.push('}');
    match ImpParser::parse(rule, buf) {
        Ok(mut p) => p.next()?.into_inner().next(),
        Err(e) => {
            diags.push(syntax_diag(src, start, &e));
            None
        }
    }
}

/// Parses a task whose text has errors phase by phase, and broken phases statement by statement.
fn recover_task(
    src: &str,
    start: usize,
    end: usize,
    diags: &mut Vec<Diagnostic>,
) -> Option<Spanned<Item>> {
    let (open, close) = outer_braces(src, start, end)?;
    let mut buf = String::new();
    let header = parse_header(src, start, open, Rule::single_item, &mut buf, diags)?;
    let b = Builder { base: start };
    let Spanned {
        node: Item::Task(mut task),
        ..
    } = b.item(header)
    else {
        return None;
    };
    let body_end = close.unwrap_or(end);
    if close.is_none() {
        diags.push(
            Diagnostic::error(SYNTAX_ERROR, "this task's `{` is never closed")
                .with_label(Span::from_range(open..open + 1), "opened here")
                .with_help("add a `}` at the end of the task"),
        );
    }
    let pieces = split_at_words(src, open + 1, body_end, TASK_WORDS, &["phase"]);
    stray_text(
        src,
        open + 1,
        pieces.first().map_or(body_end, |p| p.0),
        "`phase` or `limit`",
        diags,
    );
    for (s, e) in pieces {
        let text = &src[s..e];
        if text.starts_with("limit") {
            match ImpParser::parse(Rule::single_stmt, text) {
                Ok(mut p) => {
                    if let Some(stmt) = p.next().and_then(|p| p.into_inner().next()) {
                        if let Some(d) = oversized(&stmt, s) {
                            diags.push(d);
                            continue;
                        }
                        let b = Builder { base: s };
                        let span = b.span(&stmt);
                        if let Stmt::Limit(l) = b.stmt(stmt) {
                            task.limits.push(Spanned::new(l, span));
                        }
                    }
                }
                Err(err) => diags.push(piece_diag(src, s, e, &err)),
            }
            continue;
        }
        match ImpParser::parse(Rule::single_phase, text) {
            Ok(mut p) => {
                if let Some(ph) = p.next().and_then(|p| p.into_inner().next()) {
                    if let Some(d) = oversized(&ph, s) {
                        diags.push(d);
                        continue;
                    }
                    task.phases.push(Builder { base: s }.phase(ph));
                }
            }
            Err(err) => {
                if let Some(ph) = recover_phase(src, s, e, diags) {
                    task.phases.push(ph);
                } else {
                    diags.push(piece_diag(src, s, e, &err));
                }
            }
        }
    }
    Some(Spanned::new(
        Item::Task(task),
        Span::from_range(start..trim_end(src, start, end)),
    ))
}

fn recover_phase(
    src: &str,
    start: usize,
    end: usize,
    diags: &mut Vec<Diagnostic>,
) -> Option<Spanned<PhaseDecl>> {
    let (open, close) = outer_braces(src, start, end)?;
    let mut buf = String::new();
    let header = parse_header(src, start, open, Rule::single_phase, &mut buf, diags)?;
    if let Some(d) = oversized(&header, start) {
        diags.push(d);
        return None;
    }
    let mut phase = Builder { base: start }.phase(header);
    let body_end = close.unwrap_or(end);
    if close.is_none() {
        diags.push(
            Diagnostic::error(SYNTAX_ERROR, "this phase's `{` is never closed")
                .with_label(Span::from_range(open..open + 1), "opened here")
                .with_help("add a `}` at the end of the phase"),
        );
    }
    let pieces = split_at_words(src, open + 1, body_end, STMT_WORDS, STMT_WORDS);
    stray_text(
        src,
        open + 1,
        pieces.first().map_or(body_end, |p| p.0),
        "a statement such as `add`, `move` or `retune`",
        diags,
    );
    for (s, e) in pieces {
        match ImpParser::parse(Rule::single_stmt, &src[s..e]) {
            Ok(mut p) => {
                if let Some(st) = p.next().and_then(|p| p.into_inner().next()) {
                    if let Some(d) = oversized(&st, s) {
                        diags.push(d);
                        continue;
                    }
                    let b = Builder { base: s };
                    let span = b.span(&st);
                    phase.node.stmts.push(Spanned::new(b.stmt(st), span));
                }
            }
            Err(err) => diags.push(piece_diag(src, s, e, &err)),
        }
    }
    phase.span = Span::from_range(start..trim_end(src, start, end));
    Some(phase)
}

fn trim_end(src: &str, start: usize, end: usize) -> usize {
    start + src[start..end].trim_end().len()
}

/// The diagnostic for a piece `src[start..end]` that failed to parse: an unbalanced bracket if
/// there is one (pest's message would point far from it), else the pest error.
fn piece_diag(src: &str, start: usize, end: usize, e: &pest::error::Error<Rule>) -> Diagnostic {
    bracket_problem(src, start, end).unwrap_or_else(|| syntax_diag(src, start, e))
}

/// An unclosed or mismatched bracket in `src[start..end]`, outside strings and comments.
fn bracket_problem(src: &str, start: usize, end: usize) -> Option<Diagnostic> {
    let bytes = src.as_bytes();
    let mut stack: Vec<(u8, usize)> = Vec::new();
    let mut i = start;
    let closer = |o: u8| match o {
        b'(' => b')',
        b'[' => b']',
        _ => b'}',
    };
    while i < end {
        match bytes[i] {
            b'#' => {
                while i < end && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < end && bytes[i] != b'"' && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b @ (b'(' | b'[' | b'{') => stack.push((b, i)),
            b @ (b')' | b']' | b'}') => match stack.pop() {
                Some((o, _)) if closer(o) == b => {}
                Some((o, at)) => {
                    return Some(
                        Diagnostic::error(
                            SYNTAX_ERROR,
                            format!("this `{}` is never closed", o as char),
                        )
                        .with_label(Span::from_range(at..at + 1), "opened here")
                        .with_label(
                            Span::from_range(i..i + 1),
                            format!(
                                "`{}` found here instead of `{}`",
                                b as char,
                                closer(o) as char
                            ),
                        )
                        .with_help(format!("add the missing `{}`", closer(o) as char)),
                    );
                }
                None => {
                    return Some(
                        Diagnostic::error(SYNTAX_ERROR, format!("unmatched `{}`", b as char))
                            .with_label(Span::from_range(i..i + 1), "nothing to close here")
                            .with_help("remove it, or add the opening bracket"),
                    );
                }
            },
            _ => {}
        }
        i += 1;
    }
    stack.pop().map(|(o, at)| {
        Diagnostic::error(
            SYNTAX_ERROR,
            format!("this `{}` is never closed", o as char),
        )
        .with_label(Span::from_range(at..at + 1), "opened here")
        .with_help(format!("add a `{}`", closer(o) as char))
    })
}

/// Turns a pest error in a piece starting at `base` into a diagnostic with human rule names.
fn syntax_diag(src: &str, base: usize, e: &pest::error::Error<Rule>) -> Diagnostic {
    let pos = match e.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((s, _)) => s,
    };
    let at = (base + pos).min(src.len());
    let mut expected: Vec<&'static str> = Vec::new();
    if let pest::error::ErrorVariant::ParsingError { positives, .. } = &e.variant {
        for r in positives {
            if let Some(p) = rule_phrase(*r)
                && !expected.contains(&p)
            {
                expected.push(p);
            }
        }
    }
    let (found, len) = describe_found(src, at);
    let word = &src[at..at + len];
    let suggestion = super::names::closest(
        word,
        ITEM_WORDS
            .iter()
            .chain(STMT_WORDS)
            .chain(TASK_WORDS)
            .copied(),
    )
    .filter(|s| *s != word);
    if expected == ["the end of the input"] {
        let help = match suggestion {
            Some(s) => format!("did you mean `{s}`?"),
            None => "each item, phase and statement starts with a keyword such as `element`, `phase`, `add` or `move`".to_string(),
        };
        return Diagnostic::error(SYNTAX_ERROR, format!("unexpected {found}"))
            .with_label(Span::from_range(at..at + len), "not expected here")
            .with_help(help);
    }
    let want = match expected.len() {
        0 => "something else".to_string(),
        1 => expected[0].to_string(),
        n => {
            let shown = &expected[..n.min(6)];
            let (last, rest) = shown.split_last().unwrap_or((&"", &[]));
            format!("{} or {}", rest.join(", "), last)
        }
    };
    let d = Diagnostic::error(SYNTAX_ERROR, format!("expected {want}, found {found}"))
        .with_label(Span::from_range(at..at + len), format!("expected {want}"));
    if word == "," {
        d.with_help("commas only separate list entries and arguments; put properties and statements on their own lines or separate them with spaces")
    } else {
        d
    }
}

/// Finds `# allow(imp::a, imp::b)` comments. Those before the first item apply to the file.
fn find_allows(src: &str, first_item_line: usize) -> Vec<Allow> {
    let mut out = Vec::new();
    for (i, line) in src.lines().enumerate() {
        let Some(pos) = line.find('#') else { continue };
        let c = line[pos + 1..].trim();
        let Some(rest) = c.strip_prefix("allow(") else {
            continue;
        };
        let Some(inner) = rest.split(')').next() else {
            continue;
        };
        for code in inner.split(',') {
            let code = code.trim();
            if !code.is_empty() {
                out.push(Allow {
                    code: code.to_string(),
                    line: i + 1,
                    file_wide: i + 1 < first_item_line,
                });
            }
        }
    }
    out
}

/// Builds AST nodes from pest pairs of a piece that starts at byte `base` of the file.
struct Builder {
    base: usize,
}

fn pratt() -> PrattParser<Rule> {
    PrattParser::new()
        .op(Op::infix(Rule::add, Assoc::Left) | Op::infix(Rule::sub, Assoc::Left))
        .op(Op::infix(Rule::mul, Assoc::Left) | Op::infix(Rule::div, Assoc::Left))
        .op(Op::prefix(Rule::neg))
}

impl Builder {
    /// The span of a pair without the whitespace pest skips before an absent optional part.
    fn span(&self, p: &Pair<Rule>) -> Span {
        let s = p.as_span();
        let len = p.as_str().trim_end().len();
        Span::from_range(self.base + s.start()..self.base + s.start() + len)
    }

    fn name(&self, p: Pair<Rule>) -> Name {
        Spanned::new(p.as_str().to_string(), self.span(&p))
    }

    fn item(&self, p: Pair<Rule>) -> Spanned<Item> {
        let span = self.span(&p);
        let inner = p.into_inner().next();
        let node = match inner {
            Some(i) => match i.as_rule() {
                Rule::let_item => {
                    let mut it = i.into_inner();
                    Item::Let(LetItem {
                        name: self.next_name(&mut it, span),
                        value: self.next_expr(&mut it, span),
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
                Rule::task_item => {
                    let mut it = i.into_inner();
                    let name = self.next_name(&mut it, span);
                    let mut task = TaskItem {
                        name,
                        limits: Vec::new(),
                        phases: Vec::new(),
                    };
                    for entry in it {
                        let Some(e) = entry.into_inner().next() else {
                            continue;
                        };
                        let sp = self.span(&e);
                        match e.as_rule() {
                            Rule::phase => task.phases.push(self.phase(e)),
                            _ => {
                                if let Stmt::Limit(l) = self.stmt_inner(e) {
                                    task.limits.push(Spanned::new(l, sp));
                                }
                            }
                        }
                    }
                    Item::Task(task)
                }
                _ => Item::Let(LetItem {
                    name: Spanned::new(String::new(), span),
                    value: Spanned::new(Expr::Error, span),
                }),
            },
            None => Item::Let(LetItem {
                name: Spanned::new(String::new(), span),
                value: Spanned::new(Expr::Error, span),
            }),
        };
        Spanned::new(node, span)
    }

    fn next_name(&self, it: &mut pest::iterators::Pairs<Rule>, fallback: Span) -> Name {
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

    fn string(&self, p: Pair<Rule>) -> Spanned<String> {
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

    fn args(&self, p: Pair<Rule>) -> Vec<Spanned<Expr>> {
        p.into_inner().map(|e| self.expr(e)).collect()
    }

    fn phase(&self, p: Pair<Rule>) -> Spanned<PhaseDecl> {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let name = self.next_name(&mut it, span);
        let mut ph = PhaseDecl {
            name,
            duration: Vec::new(),
            until: Vec::new(),
            timeout: Vec::new(),
            stmts: Vec::new(),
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
                _ => {}
            }
        }
        Spanned::new(ph, span)
    }

    fn condition(&self, p: Pair<Rule>) -> Spanned<Condition> {
        let span = self.span(&p);
        let mut atoms: Vec<Spanned<Condition>> = p
            .into_inner()
            .filter_map(|a| {
                let sp = self.span(&a);
                let inner = a.into_inner().next()?;
                Some(match inner.as_rule() {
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
                    _ => Spanned::new(Condition::Test(self.expr(inner)), sp),
                })
            })
            .collect();
        if atoms.len() == 1 {
            atoms
                .pop()
                .unwrap_or(Spanned::new(Condition::Any(Vec::new()), span))
        } else {
            Spanned::new(Condition::Any(atoms), span)
        }
    }

    /// A `stmt` pair (wrapping one statement rule).
    fn stmt(&self, p: Pair<Rule>) -> Stmt {
        match p.into_inner().next() {
            Some(i) => self.stmt_inner(i),
            None => Stmt::Add(Vec::new()),
        }
    }

    fn names(&self, p: Option<Pair<Rule>>) -> Vec<Name> {
        p.map(|l| l.into_inner().map(|n| self.name(n)).collect())
            .unwrap_or_default()
    }

    fn clause(&self, p: Pair<Rule>) -> Spanned<Expr> {
        let sp = self.span(&p);
        let mut it = p.into_inner();
        self.next_expr(&mut it, sp)
    }

    fn stmt_inner(&self, p: Pair<Rule>) -> Stmt {
        let span = self.span(&p);
        let rule = p.as_rule();
        let mut it = p.into_inner();
        match rule {
            Rule::add_stmt => Stmt::Add(self.names(it.next())),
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
                let kind = it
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
                let direction = it
                    .next()
                    .and_then(|d| {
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
                    })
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
    fn expr(&self, p: Pair<Rule>) -> Spanned<Expr> {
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

    fn call_args(&self, p: Pair<Rule>) -> Vec<Spanned<Expr>> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_hello() {
        let src = include_str!("../../tasks/hello.imp");
        let (ast, diags) = parse(src);
        assert!(diags.is_empty(), "{diags:#?}");
        assert_eq!(ast.items.len(), 3);
    }

    #[test]
    fn reports_errors_in_several_items_and_statements() {
        let src = "let a = 5 N/\nlet b = 3 m\nelement e = cartesian(left) { stiffness }\n\
                   task t {\n phase p for 1 s {\n add e\n move e.reference by [0, 1 cm, 0] over\n add b b\n }\n}\n";
        let (ast, diags) = parse(src);
        assert_eq!(diags.len(), 4, "{diags:#?}");
        for d in &diags {
            assert!(!d.message.contains("Rule"), "{}", d.message);
            assert!(
                !d.message.contains('_') || d.message.contains('`'),
                "{}",
                d.message
            );
        }
        // `let b` and the task (with its good statement) survive.
        assert_eq!(ast.items.len(), 2, "{:#?}", ast.items);
    }
}
