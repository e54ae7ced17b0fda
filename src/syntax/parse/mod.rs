//! The parser: splits a script into pieces at item, phase and statement boundaries, parses each
//! piece with the pest grammar and builds the typed AST, collecting every syntax error.

use super::ast::*;
use super::names::{describe_found, rule_phrase};
use super::words::{self, Category};
use crate::diagnostics::Diagnostic;
use crate::span::{Span, Spanned};
use pest::Parser as _;
use pest::iterators::Pair;
use pest::pratt_parser::{Assoc, Op, PrattParser};
use std::sync::LazyLock;

mod build;
mod build_task;
mod recover;
mod slash_comments;

use build::Builder;
pub use recover::split_at_words;
use recover::*;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/imp.pest"]
pub struct ImpParser;

/// Code of every syntax error.
pub const SYNTAX_ERROR: &str = "imp::syntax-error";

/// The words that open an item, a task entry and a statement (see [`super::words`]); the
/// recovery splits a script, a task and a phase at them.
static ITEM_WORDS: LazyLock<Vec<&str>> = LazyLock::new(|| words::of(Category::Item).collect());
static TASK_WORDS: LazyLock<Vec<&str>> = LazyLock::new(|| words::of(Category::TaskEntry).collect());
static STMT_WORDS: LazyLock<Vec<&str>> = LazyLock::new(|| words::of(Category::Statement).collect());

/// Parses a whole script. Never fails: syntax errors come back as diagnostics and the AST holds
/// every item that parsed.
pub fn parse(src: &str) -> (Ast, Vec<Diagnostic>) {
    // A `//` comment is reported and blanked first: its words must not start items.
    let (masked, mut diags) = slash_comments::mask_slash_comments(src);
    let src: &str = &masked;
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
    let pieces = split_at_words(src, 0, src.len(), &ITEM_WORDS, &ITEM_WORDS);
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
                let before = diags.len();
                if is_task && let Some(task) = recover_task(src, start, end, &mut diags) {
                    items.push(task);
                    continue;
                }
                // A task header that failed was reported by `recover_task`: one report per problem.
                if diags.len() == before {
                    diags.push(piece_diag(src, start, end, &e));
                }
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
    dedup_reports(&mut diags);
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

/// Parses `text` as one expression, such as the value of `--set k=1200 N/m`; the spans count
/// from the start of `text`. A text that is not one expression gives the syntax error.
pub fn parse_expr(text: &str) -> Result<Spanned<Expr>, Diagnostic> {
    if let Some(at) = too_deep(text) {
        return Err(Diagnostic::error(
            SYNTAX_ERROR,
            format!("brackets are nested more than {MAX_DEPTH} deep"),
        )
        .with_label(Span::from_range(at..at + 1), "too deep"));
    }
    let pairs = ImpParser::parse(Rule::single_expr, text).map_err(|e| syntax_diag(text, 0, &e))?;
    let Some(expr) = pairs.into_iter().next().and_then(|p| p.into_inner().next()) else {
        return Err(Diagnostic::error(SYNTAX_ERROR, "expected a value"));
    };
    if let Some(d) = oversized(&expr, 0) {
        return Err(d);
    }
    Ok(Builder { base: 0 }.expr(expr))
}

/// Drops a diagnostic whose code, message and primary span repeat an earlier one.
fn dedup_reports(diags: &mut Vec<Diagnostic>) {
    let mut seen: Vec<(String, String, Option<Span>)> = Vec::new();
    diags.retain(|d| {
        let key = (d.code.to_string(), d.message.clone(), d.primary_span());
        if seen.contains(&key) {
            false
        } else {
            seen.push(key);
            true
        }
    });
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_hello() {
        let src = include_str!("../../../tasks/hello.imp");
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

    #[test]
    fn issue_14_one_report_per_problem() {
        // A broken phase header and a broken task header used to be reported twice each.
        for src in [
            "task t {\n phase hold until a > 2 N extra { add h }\n}\n",
            "task push { phase p for 1 s { add h } }\n",
            "task t {\n phase push for 1 s { add h }\n phase q for { add h }\n}\n",
        ] {
            let (_, diags) = parse(src);
            let mut keys: Vec<_> = diags
                .iter()
                .map(|d| (d.message.clone(), d.primary_span()))
                .collect();
            let n = keys.len();
            keys.dedup();
            assert_eq!(keys.len(), n, "{src}: {diags:#?}");
            assert!(n >= 1, "{src}");
        }
    }

    #[test]
    fn issue_14_broken_phase_keeps_its_then() {
        let src =
            "task t {\n phase a for 1 s { add h\n move }\n then goto b\n phase b for 1 s { }\n}\n";
        let (ast, diags) = parse(src);
        assert_eq!(diags.len(), 1, "{diags:#?}");
        let Some(Item::Task(t)) = ast.items.first().map(|i| &i.node) else {
            panic!("no task: {:#?}", ast.items)
        };
        assert_eq!(t.phases.len(), 2);
        assert!(
            matches!(&t.phases[0].node.then, Some(o) if matches!(&o.node, Outcome::Goto(n) if n.node == "b")),
            "{:#?}",
            t.phases[0]
        );
    }

    #[test]
    fn issue_14_keyword_as_name_says_so() {
        let (_, diags) = parse("probe push = tip_force(left)\n");
        assert_eq!(diags.len(), 1, "{diags:#?}");
        assert_eq!(
            diags[0].message,
            "`push` is a keyword and cannot name a probe"
        );
        let (_, diags) = parse("robot r = urdf(\"x\") {\n arm arm = chain(a -> b)\n}\n");
        assert_eq!(diags.len(), 1, "{diags:#?}");
        assert_eq!(
            diags[0].message,
            "`arm` is a keyword and cannot name a robot arm"
        );
    }

    #[test]
    fn contextual_words_still_name_things() {
        // `sequence`, `include`, `run`, `spiral`, `lissajous` and `radius` are special only where
        // they open their construct; elsewhere they are names, as before they were words.
        let src = "let include = 2 s\nlet sequence = 1 cm\n\
                   element spiral = cartesian(left) { stiffness 1 N/m }\n\
                   probe lissajous = tip_force(left)\nprobe radius = tip_force(left)\n\
                   task run {\n phase spiral for include {\n add spiral\n \
                   move spiral.reference by [0, sequence, 0] over 1 s\n \
                   spiral spiral.reference radius 1 cm turns 2 over 1 s in plane xy\n }\n \
                   then goto spiral\n}\n";
        let (ast, diags) = parse(src);
        assert!(diags.is_empty(), "{diags:#?}");
        assert_eq!(ast.items.len(), 6, "{:#?}", ast.items);
        let Some(Item::Task(t)) = ast.items.last().map(|i| &i.node) else {
            panic!("no task: {:#?}", ast.items)
        };
        assert_eq!(t.name.node, "run");
        assert_eq!(t.phases[0].node.name.node, "spiral");
        assert_eq!(t.phases[0].node.stmts.len(), 3, "{:#?}", t.phases[0]);
        // A reserved word still cannot.
        let (_, diags) = parse("let phase = 2 s\n");
        assert_eq!(diags.len(), 1, "{diags:#?}");
        // And the contextual words still open their items where they stand.
        let (ast, diags) =
            parse("let a = 1 cm\nsequence s(d: cm) { phase p for 1 s { } }\ninclude \"x.imp\"\n");
        assert!(diags.is_empty(), "{diags:#?}");
        assert_eq!(ast.items.len(), 3, "{:#?}", ast.items);
    }
}
