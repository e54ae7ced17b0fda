//! The canonical layout, generic over the grammar: the line breaks as written, each line
//! indented by four spaces per line that opened a bracket still open (plus one level for a line
//! that continues a construct begun on an earlier line), one space between tokens where the
//! grammar allows any (none inside brackets and before commas), two between the items of a
//! block written on one line, trailing comments two spaces after the code (aligned in a run of
//! consecutive lines that all have one, as gofmt does), no trailing whitespace and at most one
//! blank line in a row.

use super::tokens::{Kind, Token, Tree, line_tokens};

const INDENT: &str = "    ";

/// One output line: its code (indented) and its trailing comment; a comment-only line is code.
struct Line {
    code: String,
    comment: Option<String>,
}

/// Lays `src` out; `tree` is its parse tree.
pub fn layout(src: &str, tree: &Tree) -> String {
    // `None` is a blank line.
    let mut lines: Vec<Option<Line>> = Vec::new();
    // Open brackets: (byte offset, index of the line that opened it).
    let mut open: Vec<(usize, usize)> = Vec::new();
    let mut at = 0usize;
    for (index, raw) in src.split_inclusive('\n').enumerate() {
        let line_start = at;
        let line_end = at + raw.trim_end_matches(['\n', '\r']).len();
        at += raw.len();
        let tokens = line_tokens(src, line_start, line_end, tree);
        if tokens.is_empty() {
            if matches!(lines.last(), Some(Some(_))) {
                lines.push(None);
            }
            continue;
        }
        let leading_closers = tokens.iter().take_while(|t| t.kind == Kind::Close).count();
        let depth_after_closers = open.len().saturating_sub(leading_closers);
        let level = distinct_lines(&open[..depth_after_closers])
            + usize::from(is_continuation(
                &tokens,
                line_start,
                &open[..depth_after_closers],
                tree,
            ));
        let mut code = INDENT.repeat(level);
        let (code_tokens, comment) = match tokens.split_last() {
            Some((last, rest)) if last.kind == Kind::Comment && !rest.is_empty() => {
                (rest, Some(last.text(src).trim_end().to_string()))
            }
            _ => (&tokens[..], None),
        };
        write_tokens(src, code_tokens, &mut open, index, tree, &mut code);
        lines.push(Some(Line { code, comment }));
    }
    if matches!(lines.last(), Some(None)) {
        lines.pop();
    }
    join(&lines)
}

/// The lines as text, trailing comments of consecutive lines aligned two spaces after the
/// longest code among them.
fn join(lines: &[Option<Line>]) -> String {
    let mut out = String::new();
    let width = |l: &Line| l.code.chars().count();
    let mut i = 0;
    while i < lines.len() {
        let run_end = (i..lines.len())
            .find(|&k| {
                !matches!(
                    &lines[k],
                    Some(Line {
                        comment: Some(_),
                        ..
                    })
                )
            })
            .unwrap_or(lines.len());
        if run_end > i {
            let col = lines[i..run_end]
                .iter()
                .flatten()
                .map(width)
                .max()
                .unwrap_or(0)
                + 2;
            for l in lines[i..run_end].iter().flatten() {
                out.push_str(&l.code);
                out.push_str(&" ".repeat(col - width(l)));
                out.push_str(l.comment.as_deref().unwrap_or(""));
                out.push('\n');
            }
            i = run_end;
            continue;
        }
        if let Some(l) = &lines[i] {
            out.push_str(&l.code);
        }
        out.push('\n');
        i += 1;
    }
    out
}

/// How many different lines opened the brackets in `open` (brackets opened on one line indent once).
fn distinct_lines(open: &[(usize, usize)]) -> usize {
    let mut n = 0;
    let mut last = None;
    for &(_, line) in open {
        if last != Some(line) {
            n += 1;
            last = Some(line);
        }
    }
    n
}

/// Whether the line's first code token lies inside a construct that began on an earlier line
/// within the innermost open bracket (as the second line of a long `oscillate`).
fn is_continuation(
    tokens: &[Token],
    line_start: usize,
    open: &[(usize, usize)],
    tree: &Tree,
) -> bool {
    let Some(first) = tokens.first() else {
        return false;
    };
    if matches!(first.kind, Kind::Close | Kind::Comment) {
        return false;
    }
    let inside = open.last().map(|&(o, _)| o + 1).unwrap_or(0);
    tree.pairs
        .iter()
        .any(|&(s, e)| s >= inside && s < line_start && e > first.start)
}

/// Writes one line's tokens with canonical spacing, keeping `open` (the open brackets) current.
fn write_tokens(
    src: &str,
    tokens: &[Token],
    open: &mut Vec<(usize, usize)>,
    line: usize,
    tree: &Tree,
    out: &mut String,
) {
    let mut prev: Option<&Token> = None;
    for t in tokens {
        if let Some(p) = prev
            && space_between(src, p, t)
        {
            // Two spaces between the items of a block written on one line, as in
            // `{ stiffness 40 N/m  reference start }`.
            let block = open.last().is_none_or(|&(o, _)| &src[o..o + 1] == "{");
            if block && p.kind != Kind::Open && starts_block_item(t, open, tree) {
                out.push(' ');
            }
            out.push(' ');
        }
        out.push_str(t.text(src).trim_end());
        match t.kind {
            Kind::Open => open.push((t.start, line)),
            Kind::Close => {
                open.pop();
            }
            _ => {}
        }
        prev = Some(t);
    }
}

/// Whether `t` begins one of the items directly inside the innermost open bracket (or the
/// file): some construct starts at `t` and none that started before it inside the bracket
/// goes on past it.
fn starts_block_item(t: &Token, open: &[(usize, usize)], tree: &Tree) -> bool {
    if t.kind == Kind::Close {
        return false;
    }
    let inside = open.last().map(|&(o, _)| o + 1).unwrap_or(0);
    tree.pairs.iter().any(|&(s, _)| s == t.start)
        && !tree
            .pairs
            .iter()
            .any(|&(s, e)| s >= inside && s < t.start && e > t.start)
}

/// Whether one space goes between `a` and `b` on a line.
fn space_between(src: &str, a: &Token, b: &Token) -> bool {
    use Kind::*;
    let (at, bt) = (a.text(src), b.text(src));
    match (a.kind, b.kind) {
        (Other, _) | (_, Other) => a.end < b.start && b.space_before,
        (_, Comma | Dot) | (Dot | Sign, _) => false,
        (Open, Close) if at == "{" && bt == "}" => false,
        (Open, _) if at == "{" => true,
        (_, Close) if bt == "}" => true,
        (Open, _) | (_, Close) => false,
        // A call `diag(` or `chain(` keeps its name and bracket together, as written.
        (Word | Close, Open) if bt == "(" => b.space_before,
        _ => true,
    }
}
