//! Error recovery: splitting a script into item, phase and statement pieces, finding stray
//! text and unbalanced brackets, and turning pest errors into syntax diagnostics.

use super::*;

/// Reports non-blank text between `start` and `end` that belongs to no piece.
pub(super) fn stray_text(
    src: &str,
    start: usize,
    end: usize,
    expected: &str,
    diags: &mut Vec<Diagnostic>,
) {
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
                let opens = opens_construct(word, &src[i..end]);
                if depth > 0 && line_start && opens && resync.contains(&word) {
                    depth = 0;
                }
                if depth == 0 && prev_ok && opens && words.contains(&word) {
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

/// Whether `word`, followed by `rest`, can open an item or a statement: a reserved word always
/// does; a contextual word (see [`crate::syntax::words`]) only when a name or a string follows
/// it that is not a reserved word, as in `sequence wipe(...)`, `include "x.imp"` or
/// `spiral hold.reference ...`, so that `let include = 1 s`, `element spiral = ...` and
/// `add spiral` keep `include` and `spiral` as names.
fn opens_construct(word: &str, rest: &str) -> bool {
    if crate::syntax::words::is_reserved(word) {
        return true;
    }
    let next = rest.trim_start();
    if next.starts_with('"') {
        return true;
    }
    let name: &str = next
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .next()
        .unwrap_or("");
    name.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
        && !crate::syntax::words::is_reserved(name)
}

/// For recovery: the first `{` at depth 0 of a piece, and its last `}` if the piece ends with one.
/// Taking the last brace (not the matching one) keeps a missing `{` inside the body from
/// ending the body early.
pub(super) fn outer_braces(src: &str, start: usize, end: usize) -> Option<(usize, Option<usize>)> {
    let (open, _) = body_braces(src, start, end)?;
    let last = trim_end(src, start, end);
    let close = (last > open + 1 && src.as_bytes()[last - 1] == b'}').then(|| last - 1);
    Some((open, close))
}

/// The byte index of the first `{` at depth 0 in `src[start..end]`, and of its matching `}`.
pub(super) fn body_braces(src: &str, start: usize, end: usize) -> Option<(usize, Option<usize>)> {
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
pub(super) fn parse_header<'a>(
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
pub(super) fn recover_task(
    src: &str,
    start: usize,
    end: usize,
    diags: &mut Vec<Diagnostic>,
) -> Option<Spanned<Item>> {
    // Phase-by-phase recovery does not know `repeat` blocks (their phases would be split out of
    // them) nor `run` statements: such a task is reported as one piece.
    if !split_at_words(src, start, end, &["repeat", "run"], &[]).is_empty() {
        return None;
    }
    let (open, close) = outer_braces(src, start, end)?;
    // Nor `parallel` blocks and task-wide `when` guards.
    let body = open + 1..close.unwrap_or(end);
    if !split_at_words(src, body.start, body.end, &["when"], &[]).is_empty()
        || has_parallel(&src[body])
    {
        return None;
    }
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
    let pieces = split_at_words(src, open + 1, body_end, &TASK_WORDS, &["phase"]);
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
                let before = diags.len();
                if let Some(ph) = recover_phase(src, s, e, diags) {
                    task.phases.push(ph);
                } else if diags.len() == before {
                    // `recover_phase` reports a broken header itself: one report per problem.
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

/// Whether `text` has a `parallel {` or `parallel race` block opening.
fn has_parallel(text: &str) -> bool {
    text.match_indices("parallel").any(|(i, _)| {
        let before_ok = text[..i]
            .chars()
            .next_back()
            .is_none_or(|c| !(c.is_ascii_alphanumeric() || c == '_' || c == '.'));
        let rest = text[i + "parallel".len()..].trim_start();
        before_ok && (rest.starts_with('{') || rest.starts_with("race"))
    })
}

pub(super) fn recover_phase(
    src: &str,
    start: usize,
    end: usize,
    diags: &mut Vec<Diagnostic>,
) -> Option<Spanned<PhaseDecl>> {
    let (open, mut close) = outer_braces(src, start, end)?;
    // `phase ... { ... } then OUTCOME`: the body ends at the brace matching the first `{`.
    if close.is_none()
        && let Some((_, Some(c))) = body_braces(src, start, end)
        && src[c + 1..end].trim_start().starts_with("then")
    {
        close = Some(c);
    }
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
    let pieces = split_at_words(src, open + 1, body_end, &STMT_WORDS, &STMT_WORDS);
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
    if let Some(c) = close {
        phase.node.then = recover_then(src, c, end, diags);
    }
    phase.span = Span::from_range(start..trim_end(src, start, end));
    Some(phase)
}

/// The `then OUTCOME` after a phase's closing brace at `close`, if one is written.
fn recover_then(
    src: &str,
    close: usize,
    end: usize,
    diags: &mut Vec<Diagnostic>,
) -> Option<Spanned<Outcome>> {
    let c = close;
    let tail_start = c + 1 + (src[c + 1..end].len() - src[c + 1..end].trim_start().len());
    let tail_end = trim_end(src, tail_start, end);
    if tail_end > tail_start {
        match ImpParser::parse(Rule::single_then, &src[tail_start..tail_end]) {
            Ok(mut p) => {
                let outcome = p
                    .next()
                    .and_then(|p| p.into_inner().next())
                    .and_then(|t| t.into_inner().find(|q| q.as_rule() == Rule::outcome));
                if let Some(o) = outcome {
                    return Some(Builder { base: tail_start }.outcome(o));
                }
            }
            Err(err) => diags.push(piece_diag(src, tail_start, tail_end, &err)),
        }
    }
    None
}

pub(super) fn trim_end(src: &str, start: usize, end: usize) -> usize {
    start + src[start..end].trim_end().len()
}

/// The diagnostic for a piece `src[start..end]` that failed to parse: an unbalanced bracket if
/// there is one (pest's message would point far from it), else the pest error.
pub(super) fn piece_diag(
    src: &str,
    start: usize,
    end: usize,
    e: &pest::error::Error<Rule>,
) -> Diagnostic {
    bracket_problem(src, start, end).unwrap_or_else(|| syntax_diag(src, start, e))
}

/// An unclosed or mismatched bracket in `src[start..end]`, outside strings and comments.
pub(super) fn bracket_problem(src: &str, start: usize, end: usize) -> Option<Diagnostic> {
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
pub(super) fn syntax_diag(src: &str, base: usize, e: &pest::error::Error<Rule>) -> Diagnostic {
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
    if expected.contains(&"a name")
        && let Some(d) = keyword_as_name(src, at, word)
    {
        return d;
    }
    let suggestion = crate::syntax::names::closest(
        word,
        ITEM_WORDS
            .iter()
            .chain(STMT_WORDS.iter())
            .chain(TASK_WORDS.iter())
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

/// "`push` is a keyword and cannot name a probe" when a name was expected at `at` and `word` is
/// a keyword; what it would have named comes from the word before it.
fn keyword_as_name(src: &str, at: usize, word: &str) -> Option<Diagnostic> {
    if !crate::syntax::words::is_reserved(word) {
        return None;
    }
    let before = src[..at].trim_end();
    let prev: String = before
        .chars()
        .rev()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    let (what, suffix) = match prev.as_str() {
        "let" => ("a constant", "value"),
        "robot" => ("a robot", "robot"),
        "arm" => ("a robot arm", "arm"),
        "element" => ("an element", "element"),
        "probe" => ("a probe", "probe"),
        "task" => ("a task", "task"),
        "phase" => ("a phase", "phase"),
        "table" | "shoe" | "cloth" | "box" | "cylinder" | "plate" | "peg" | "bar" => {
            ("a scene object", "object")
        }
        _ => ("anything", "name"),
    };
    Some(
        Diagnostic::error(
            SYNTAX_ERROR,
            format!("`{word}` is a keyword and cannot name {what}"),
        )
        .with_label(
            Span::from_range(at..at + word.len()),
            "a keyword, not a name",
        )
        .with_help(if word == suffix {
            format!("choose another name, such as `{word}_1` or `my_{word}`")
        } else {
            format!("choose another name, such as `{word}_{suffix}` or `my_{word}`")
        }),
    )
}
