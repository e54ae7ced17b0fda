//! The names a script declares (`let` constants, `param`s, elements, probes, phases, arms, scene objects,
//! the robot, the task, sequences and their parameters) from the syntax tree, and where each name is written, from a scan of
//! the words outside comments and strings.

use crate::span::Span;
use crate::syntax::Ast;
use crate::syntax::ast::Item;

/// What a declared name is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DefKind {
    Let,
    Robot,
    Arm,
    Object,
    Element,
    Probe,
    Task,
    Phase,
    Sequence,
    Param,
    /// A script's `param NAME = DEFAULT` (a constant `--set` can change).
    ScriptParam,
    /// `capture NAME = MEASUREMENT` in a phase (its first occurrence).
    Capture,
    /// `input NAME = ros2 KIND "TOPIC"`.
    Input,
}

impl DefKind {
    pub fn word(self) -> &'static str {
        match self {
            DefKind::Let => "constant",
            DefKind::Robot => "robot",
            DefKind::Arm => "arm",
            DefKind::Object => "scene object",
            DefKind::Element => "element",
            DefKind::Probe => "probe",
            DefKind::Task => "task",
            DefKind::Phase => "phase",
            DefKind::Sequence => "sequence",
            DefKind::Param => "sequence parameter",
            DefKind::ScriptParam => "param",
            DefKind::Capture => "captured value",
            DefKind::Input => "input",
        }
    }
}

/// A declaration: the name, its span, and the span of the whole declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct Def {
    pub name: String,
    pub kind: DefKind,
    pub name_span: Span,
    pub full_span: Span,
}

/// Every declaration of the script, in source order.
pub fn definitions(ast: &Ast) -> Vec<Def> {
    let mut out = Vec::new();
    let mut captures: Vec<String> = Vec::new();
    let mut def = |name: &crate::syntax::ast::Name, kind, full: Span| {
        out.push(Def {
            name: name.node.clone(),
            kind,
            name_span: name.span,
            full_span: full,
        })
    };
    for item in &ast.items {
        match &item.node {
            Item::Let(l) if l.param.is_some() => def(&l.name, DefKind::ScriptParam, item.span),
            Item::Let(l) => def(&l.name, DefKind::Let, item.span),
            Item::Element(e) => def(&e.name, DefKind::Element, item.span),
            Item::Probe(p) => def(&p.name, DefKind::Probe, item.span),
            Item::Input(i) => def(&i.name, DefKind::Input, item.span),
            Item::Robot(r) => {
                def(&r.name, DefKind::Robot, item.span);
                for a in &r.arms {
                    def(&a.node.name, DefKind::Arm, a.span);
                }
            }
            Item::Scene(s) => {
                for o in &s.objects {
                    def(&o.node.name, DefKind::Object, o.span);
                }
            }
            Item::Task(t) => {
                def(&t.name, DefKind::Task, item.span);
                for p in &t.phases {
                    def(&p.node.name, DefKind::Phase, p.span);
                }
                for p in &t.phases {
                    for st in &p.node.stmts {
                        if let crate::syntax::ast::Stmt::Capture { name, .. } = &st.node
                            && !name.node.is_empty()
                            && !captures.contains(&name.node)
                        {
                            captures.push(name.node.clone());
                            def(name, DefKind::Capture, st.span);
                        }
                    }
                }
            }
            Item::Sequence(s) => {
                def(&s.name, DefKind::Sequence, item.span);
                for p in &s.params {
                    def(&p.name, DefKind::Param, p.name.span);
                }
                for p in &s.phases {
                    def(&p.node.name, DefKind::Phase, p.span);
                }
            }
            Item::Include(_) => {}
        }
    }
    out
}

/// A `param`'s default and bounds as written in `text` (`0.10 m`, `[0.1, 1.0]`), for hover,
/// completion and the outline.
pub fn param_default(ast: &Ast, text: &str, name: &str) -> Option<(String, Option<String>)> {
    let cut = |s: Span| {
        text.get(s.start as usize..s.end as usize)
            .unwrap_or("")
            .trim()
            .to_string()
    };
    ast.items.iter().find_map(|i| match &i.node {
        Item::Let(l) if l.name.node == name => l
            .param
            .as_ref()
            .map(|p| (cut(l.value.span), p.bounds.as_ref().map(|b| cut(b.span)))),
        _ => None,
    })
}

/// The detail of a param for completion and the outline: `param, default 0.10 m in [..]`.
pub fn param_detail(ast: &Ast, text: &str, name: &str) -> String {
    match param_default(ast, text, name) {
        Some((d, Some(b))) => format!("param, default {d} in {b}"),
        Some((d, None)) => format!("param, default {d}"),
        None => "param".into(),
    }
}

/// The byte range of every word of `text` outside comments and strings, except those right
/// after a `.` (member names such as `reference`).
pub fn words(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'#' {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' && b[i] != b'\n' {
                i += 1;
            }
            i += 1;
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let s = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            let after_dot = text[..s].trim_end().ends_with('.');
            if !after_dot {
                out.push((s, i));
            }
        } else if c.is_ascii_digit() {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'.') {
                i += 1;
            }
        } else {
            i += 1;
        }
    }
    out
}

/// The word (as [`words`] finds them) that contains byte `at` or ends there.
pub fn word_at(text: &str, at: usize) -> Option<(usize, usize)> {
    words(text).into_iter().find(|&(s, e)| s <= at && at <= e)
}

/// The byte offset just after the last character of `s` that `pred` accepts (0 if none).
pub fn after_last(s: &str, pred: impl Fn(char) -> bool) -> usize {
    s.char_indices()
        .rev()
        .find(|&(_, c)| pred(c))
        .map_or(0, |(i, c)| i + c.len_utf8())
}

/// Every place `name` is written as a word.
pub fn occurrences(text: &str, name: &str) -> Vec<(usize, usize)> {
    words(text)
        .into_iter()
        .filter(|&(s, e)| &text[s..e] == name)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_skip_comments_strings_and_members() {
        let t = "let a = b.reference # a b\nprobe p = \"a\" + a\n";
        let w: Vec<&str> = words(t).iter().map(|&(s, e)| &t[s..e]).collect();
        assert_eq!(w, ["let", "a", "b", "probe", "p", "a"]);
        assert_eq!(occurrences(t, "a").len(), 2);
    }

    #[test]
    fn a_capture_is_declared_once_where_it_is_first_taken() {
        let t = "task t {\n  phase a for 1 s { capture p = tip_pose(hand) }\n  phase b for 1 s { capture p = tip_pose(hand) }\n}\n";
        let (ast, _) = crate::syntax::parse(t);
        let caps: Vec<Def> = definitions(&ast)
            .into_iter()
            .filter(|d| d.kind == DefKind::Capture)
            .collect();
        assert_eq!(caps.len(), 1);
        assert_eq!(
            &t[caps[0].name_span.start as usize..caps[0].name_span.end as usize],
            "p"
        );
        assert!(t[..caps[0].name_span.start as usize].ends_with("phase a for 1 s { capture "));
        assert_eq!(DefKind::Capture.word(), "captured value");
    }
}
