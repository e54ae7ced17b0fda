//! The formatter's tokens: a script cut into words, numbers, units, strings, punctuation and
//! comments, line by line. The pest parse tree says where the grammar's atomic pieces (units,
//! strings, numbers, comparison operators) and unary minus signs are, so the lexer needs no
//! knowledge of individual constructs.

use crate::syntax::parse::{ImpParser, Rule};
use pest::Parser as _;
use std::collections::{BTreeMap, BTreeSet};

/// What a token is, as far as spacing cares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A name, keyword or property word.
    Word,
    /// A number, a unit or a string: kept verbatim.
    Atom,
    /// `(`, `[` or `{`.
    Open,
    /// `)`, `]` or `}`.
    Close,
    /// `,`.
    Comma,
    /// `.` (member access).
    Dot,
    /// A `-` that is a sign, not a subtraction.
    Sign,
    /// An operator the formatter spaces on both sides: `=`, `+`, `-`, `*`, `/`, `->`, `|`, `>`, ...
    Op,
    /// Any other punctuation (a construct the formatter does not know): spaced as written.
    Other,
    /// A `#` comment to the end of the line.
    Comment,
}

/// One token with its byte range in the source.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Token {
    pub kind: Kind,
    pub start: usize,
    pub end: usize,
    /// Whether whitespace separated it from the previous token on its line.
    pub space_before: bool,
}

impl Token {
    pub fn text<'a>(&self, src: &'a str) -> &'a str {
        &src[self.start..self.end]
    }
}

/// What the parse tree says about a script, for the lexer and the layout.
pub struct Tree {
    /// Start offset → end offset of every atomic piece that must stay one token.
    pub atoms: BTreeMap<usize, usize>,
    /// Offsets of `-` signs (unary minus).
    pub signs: BTreeSet<usize>,
    /// `(start, end)` of every pair of the tree below the whole file.
    pub pairs: Vec<(usize, usize)>,
    /// `(rule, leaf text)` of every pair in order: two trees with the same list mean the same.
    pub shape: Vec<(Rule, String)>,
}

/// Parses the whole script with the grammar's `file` rule; `None` if it does not parse.
pub fn tree(src: &str) -> Option<Tree> {
    let file = ImpParser::parse(Rule::file, src).ok()?;
    let mut t = Tree {
        atoms: BTreeMap::new(),
        signs: BTreeSet::new(),
        pairs: Vec::new(),
        shape: Vec::new(),
    };
    for p in file.flatten() {
        let (s, e) = (p.as_span().start(), p.as_span().end());
        match p.as_rule() {
            Rule::unit | Rule::string | Rule::number | Rule::cmp_op => {
                t.atoms.insert(s, e);
            }
            Rule::neg => {
                t.signs.insert(s);
            }
            _ => {}
        }
        if !matches!(p.as_rule(), Rule::file | Rule::EOI) {
            t.pairs.push((s, e));
        }
        let leaf = p.clone().into_inner().next().is_none();
        t.shape.push((
            p.as_rule(),
            // A leaf such as `sub` (`"-" ~ !">"`) takes in the whitespace after it.
            if leaf && p.as_rule() == Rule::string_inner {
                p.as_str().to_string()
            } else if leaf {
                leaf_text(p.as_str())
            } else {
                String::new()
            },
        ));
    }
    Some(t)
}

/// A leaf's text without its whitespace and comments: a leaf such as an empty block `{ }`
/// spans the trivia inside it, which the layout may re-indent.
fn leaf_text(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let code = match line.find('#') {
            Some(i) => &line[..i],
            None => line,
        };
        out.extend(code.chars().filter(|c| !c.is_whitespace()));
    }
    out
}

/// The tokens of one line `src[start..end]` (without its line break).
pub fn line_tokens(src: &str, start: usize, end: usize, tree: &Tree) -> Vec<Token> {
    let bytes = src.as_bytes();
    let mut out = Vec::new();
    let mut i = start;
    let mut space = false;
    while i < end {
        let c = bytes[i];
        if c == b' ' || c == b'\t' || c == b'\r' {
            space = true;
            i += 1;
            continue;
        }
        let (kind, len) = if let Some(&e) = tree.atoms.get(&i).filter(|&&e| e <= end) {
            (Kind::Atom, e - i)
        } else {
            lex_one(&src[i..end], tree.signs.contains(&i))
        };
        let len = len.max(1);
        let mut stop = (i + len).min(end);
        while !src.is_char_boundary(stop) {
            stop += 1;
        }
        out.push(Token {
            kind,
            start: i,
            end: stop,
            space_before: space,
        });
        space = false;
        i = stop;
    }
    out
}

/// The kind and byte length of the token at the start of `rest`.
fn lex_one(rest: &str, is_sign: bool) -> (Kind, usize) {
    let b = rest.as_bytes();
    let c = b[0];
    let word_len = |from: usize| {
        b[from..]
            .iter()
            .take_while(|x| x.is_ascii_alphanumeric() || **x == b'_')
            .count()
            + from
    };
    match c {
        b'#' => (Kind::Comment, rest.len()),
        b'"' => {
            let close = rest[1..].find('"').map_or(rest.len(), |k| k + 2);
            (Kind::Atom, close)
        }
        b'0'..=b'9' => {
            let n = b
                .iter()
                .take_while(|x| x.is_ascii_alphanumeric() || matches!(x, b'.' | b'_'))
                .count();
            (Kind::Atom, n)
        }
        b'a'..=b'z' | b'A'..=b'Z' | b'_' => (Kind::Word, word_len(0)),
        b'(' | b'[' | b'{' => (Kind::Open, 1),
        b')' | b']' | b'}' => (Kind::Close, 1),
        b',' => (Kind::Comma, 1),
        b'.' => (Kind::Dot, 1),
        b'-' if rest.starts_with("->") => (Kind::Op, 2),
        b'-' if is_sign => (Kind::Sign, 1),
        b'>' | b'<' if rest[1..].starts_with('=') => (Kind::Op, 2),
        b'=' | b'+' | b'-' | b'*' | b'/' | b'|' | b'>' | b'<' => (Kind::Op, 1),
        _ => {
            let n = rest.chars().next().map_or(1, char::len_utf8);
            (Kind::Other, n)
        }
    }
}

/// The text of every comment in `src`, in order (for checking that formatting kept them all).
pub fn comments(src: &str, tree: &Tree) -> Vec<String> {
    all_tokens(src, tree)
        .iter()
        .filter(|t| t.kind == Kind::Comment)
        .map(|t| t.text(src).trim_end().to_string())
        .collect()
}

/// The tokens of every line of `src`, in order (none spans a line break).
pub fn all_tokens(src: &str, tree: &Tree) -> Vec<Token> {
    let mut out = Vec::new();
    let mut at = 0;
    for line in src.split_inclusive('\n') {
        let end = at + line.trim_end_matches(['\n', '\r']).len();
        out.extend(line_tokens(src, at, end, tree));
        at += line.len();
    }
    out
}
