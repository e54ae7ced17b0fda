//! Semantic tokens (`textDocument/semanticTokens/full` and `/range`): every keyword, name,
//! number, unit, string, comment, property and operator of a script, classified from the pest
//! parse tree and cut by the formatter's lexer (`fmt::tokens`).
//!
//! The script is parsed whole; when it has errors, item by item, then a broken task or sequence
//! entry by entry and a broken phase statement by statement, as the recovering parser does, so
//! one error leaves the rest highlighted. A word the parse tree does not cover is a keyword if
//! [`words`] lists it, or a declared name (its kind from the syntax tree).

use super::names::{self, DefKind};
use super::state::Doc;
use crate::check::elements::KEYWORDS as ELEMENT_KINDS;
use crate::check::resolve::{FUNCTIONS, probe_functions};
use crate::fmt::tokens::{self, Kind, Tree};
use crate::syntax::parse::{ImpParser, Rule, split_at_words};
use crate::syntax::words::{self, Category};
use lsp_types::{
    SemanticToken, SemanticTokenModifier, SemanticTokenType, SemanticTokensLegend,
    SemanticTokensOptions,
};
use pest::Parser as _;
use pest::iterators::Pair;
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// The token types, in legend order. `unit` is this server's own type (a unit symbol such as
/// `N/m`); the rest are the protocol's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    Keyword,
    /// An element, a `let` constant, a probe, a scene object or a URDF frame.
    Variable,
    /// A sequence's parameter.
    Parameter,
    /// A called function (`tip_force(left)`, `diag(...)`) or a sequence.
    Function,
    /// A property (`stiffness`), a member (`.reference`) or a bridge setting.
    Property,
    /// An element kind or a scene object kind.
    Class,
    /// A phase, a limit kind, or a word value such as `on`, `gravity`, `xy`.
    EnumMember,
    /// The robot, an arm or the task.
    Namespace,
    Number,
    String,
    Comment,
    Operator,
    Unit,
}

const TYPES: [(Ty, &str); 13] = [
    (Ty::Keyword, "keyword"),
    (Ty::Variable, "variable"),
    (Ty::Parameter, "parameter"),
    (Ty::Function, "function"),
    (Ty::Property, "property"),
    (Ty::Class, "class"),
    (Ty::EnumMember, "enumMember"),
    (Ty::Namespace, "namespace"),
    (Ty::Number, "number"),
    (Ty::String, "string"),
    (Ty::Comment, "comment"),
    (Ty::Operator, "operator"),
    (Ty::Unit, "unit"),
];

/// Modifier bits, in legend order.
pub const DECLARATION: u32 = 1;
pub const DEFINITION: u32 = 2;
pub const READONLY: u32 = 4;
pub const DEFAULT_LIBRARY: u32 = 8;
const MODIFIERS: [&str; 4] = ["declaration", "definition", "readonly", "defaultLibrary"];

/// The legend the server advertises.
pub fn options() -> SemanticTokensOptions {
    SemanticTokensOptions {
        legend: SemanticTokensLegend {
            token_types: TYPES
                .iter()
                .map(|(_, n)| SemanticTokenType::new(n))
                .collect(),
            token_modifiers: MODIFIERS
                .iter()
                .map(|n| SemanticTokenModifier::new(n))
                .collect(),
        },
        range: Some(true),
        full: Some(lsp_types::SemanticTokensFullOptions::Bool(true)),
        ..SemanticTokensOptions::default()
    }
}

/// One classified token: bytes `start..end` of the document.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Token {
    pub start: usize,
    pub end: usize,
    pub ty: Ty,
    pub mods: u32,
}

/// The tokens of `doc` whose start lies in bytes `from..to`, encoded for the protocol.
pub fn encode(doc: &Doc, from: usize, to: usize) -> Vec<SemanticToken> {
    let mut out = Vec::new();
    let (mut line, mut col) = (0u32, 0u32);
    for t in classify(doc)
        .into_iter()
        .filter(|t| (from..to).contains(&t.start))
    {
        let p = doc.index.position(&doc.text, t.start);
        let length: usize = doc.text[t.start..t.end].chars().map(char::len_utf16).sum();
        let delta_start = if p.line == line {
            p.character - col
        } else {
            p.character
        };
        out.push(SemanticToken {
            delta_line: p.line - line,
            delta_start,
            length: length as u32,
            token_type: TYPES.iter().position(|(ty, _)| *ty == t.ty).unwrap_or(0) as u32,
            token_modifiers_bitset: t.mods,
        });
        (line, col) = (p.line, p.character);
    }
    out
}

/// Every token of `doc`, in order.
pub fn classify(doc: &Doc) -> Vec<Token> {
    let src = doc.text.as_str();
    let mut defs: HashMap<String, DefKind> = HashMap::new();
    for d in names::definitions(&doc.ast) {
        defs.entry(d.name).or_insert(d.kind);
    }
    let mut cx = Marks {
        defs,
        marks: BTreeMap::new(),
        signs: BTreeSet::new(),
    };
    walk_parsed(src, &mut cx);
    let tree = Tree {
        atoms: cx
            .marks
            .iter()
            .filter(|(_, m)| matches!(m.ty, Ty::Number | Ty::Unit | Ty::String))
            .map(|(s, m)| (*s, m.end))
            .collect(),
        signs: cx.signs.clone(),
        pairs: Vec::new(),
        shape: Vec::new(),
    };
    tokens::all_tokens(src, &tree)
        .iter()
        .filter_map(|t| cx.token(src, t))
        .collect()
}

/// Walks the parts of `src` that parse, each with its offset: the whole file, or else each
/// item, and inside a broken item its header and each task entry, and inside a broken entry
/// its header and each statement.
fn walk_parsed(src: &str, cx: &mut Marks) {
    if let Ok(p) = ImpParser::parse(Rule::file, src) {
        for p in p {
            cx.walk(p, 0, None, false);
        }
        return;
    }
    let items: Vec<&str> = words::of(Category::Item).collect();
    let entries: Vec<&str> = words::of(Category::TaskEntry).collect();
    let stmts: Vec<&str> = words::of(Category::Statement).collect();
    for (s, e) in split_at_words(src, 0, src.len(), &items, &items) {
        let Some(open) = parse_or_header(src, s, e, Rule::item, cx) else {
            continue;
        };
        for (ps, pe) in split_at_words(src, open, e, &entries, &["phase"]) {
            let rule = match &src[ps..pe] {
                t if t.starts_with("limit") => Rule::limit_stmt,
                t if t.starts_with("run") => Rule::run_stmt,
                t if t.starts_with("repeat") => Rule::repeat_block,
                _ => Rule::phase,
            };
            let Some(open) = parse_or_header(src, ps, pe, rule, cx) else {
                continue;
            };
            for (ss, se) in split_at_words(src, open, pe, &stmts, &stmts) {
                parse_or_header(src, ss, se, Rule::stmt, cx);
            }
        }
    }
}

/// Walks the start of `src[s..e]` parsed as `rule`. If it does not parse, walks its header
/// (the text up to its first `{`, closed with `}`) and returns where its body starts.
fn parse_or_header(src: &str, s: usize, e: usize, rule: Rule, cx: &mut Marks) -> Option<usize> {
    if let Ok(p) = ImpParser::parse(rule, &src[s..e]) {
        for p in p {
            cx.walk(p, s, None, false);
        }
        return None;
    }
    let open = s + src[s..e].find('{')? + 1;
    let header = format!("{}}}", &src[s..open]);
    if let Ok(p) = ImpParser::parse(rule, &header) {
        for p in p {
            cx.walk(p, s, None, false);
        }
    }
    Some(open)
}

/// What the parse tree says: a classification for the start offset of each piece it names.
struct Marks {
    defs: HashMap<String, DefKind>,
    marks: BTreeMap<usize, Token>,
    signs: BTreeSet<usize>,
}

/// The rules whose first name is the one they declare.
fn declares(rule: Rule) -> Option<(Ty, u32)> {
    let decl = DECLARATION | DEFINITION;
    Some(match rule {
        Rule::let_item => (Ty::Variable, decl | READONLY),
        Rule::element_item | Rule::probe_item | Rule::scene_object => (Ty::Variable, decl),
        Rule::robot_item | Rule::arm_decl | Rule::task_item => (Ty::Namespace, decl),
        Rule::sequence_item => (Ty::Function, decl),
        Rule::seq_param => (Ty::Parameter, decl),
        Rule::phase => (Ty::EnumMember, decl),
        _ => return None,
    })
}

/// How a name declared as `kind` is highlighted where it is used.
fn reference(kind: DefKind) -> (Ty, u32) {
    match kind {
        DefKind::Let | DefKind::ScriptParam | DefKind::Capture | DefKind::Input => {
            (Ty::Variable, READONLY)
        }
        DefKind::Element | DefKind::Probe | DefKind::Object => (Ty::Variable, 0),
        DefKind::Robot | DefKind::Arm | DefKind::Task => (Ty::Namespace, 0),
        DefKind::Phase => (Ty::EnumMember, 0),
        DefKind::Sequence => (Ty::Function, 0),
        DefKind::Param => (Ty::Parameter, 0),
    }
}

/// The modifier of a word the language defines (an element kind, a function).
fn library(listed: bool) -> u32 {
    if listed { DEFAULT_LIBRARY } else { 0 }
}

impl Marks {
    fn mark(&mut self, start: usize, end: usize, ty: Ty, mods: u32) {
        self.marks.insert(
            start,
            Token {
                start,
                end,
                ty,
                mods,
            },
        );
    }

    /// Marks `p` (at offset `base`), a child of `parent`; `first` when it is its parent's first
    /// name.
    fn walk(&mut self, p: Pair<'_, Rule>, base: usize, parent: Option<Rule>, first: bool) {
        let (s, e) = (base + p.as_span().start(), base + p.as_span().end());
        let rule = p.as_rule();
        let text = p.as_str();
        match rule {
            Rule::ident => {
                let used = || {
                    self.defs
                        .get(text)
                        .map_or((Ty::Variable, 0), |k| reference(*k))
                };
                let (ty, mods) = match parent {
                    Some(Rule::call) => {
                        let listed =
                            FUNCTIONS.contains(&text) || probe_functions().any(|f| f == text);
                        (Ty::Function, library(listed))
                    }
                    Some(r) if first => declares(r).unwrap_or_else(used),
                    _ => used(),
                };
                return self.mark(s, e, ty, mods);
            }
            Rule::word => {
                let (ty, mods) = match parent {
                    Some(Rule::element_item) => (Ty::Class, library(ELEMENT_KINDS.contains(&text))),
                    Some(Rule::scene_object) => (Ty::Class, 0),
                    Some(Rule::property | Rule::member | Rule::bridge_setting) => (Ty::Property, 0),
                    Some(Rule::frame_alts) => (Ty::Variable, 0),
                    _ => (Ty::EnumMember, 0),
                };
                return self.mark(s, e, ty, mods);
            }
            Rule::number => return self.mark(s, e, Ty::Number, 0),
            Rule::unit => return self.mark(s, e, Ty::Unit, 0),
            Rule::string => return self.mark(s, e, Ty::String, 0),
            Rule::cmp_op => return self.mark(s, e, Ty::Operator, 0),
            // These span the whitespace after their one character.
            Rule::add | Rule::sub | Rule::mul | Rule::div => {
                return self.mark(s, s + 1, Ty::Operator, 0);
            }
            Rule::neg => {
                self.signs.insert(s);
                return self.mark(s, s + 1, Ty::Operator, 0);
            }
            Rule::move_kind | Rule::profile | Rule::grip_action | Rule::on_event => {
                return self.mark(s, e, Ty::Keyword, 0);
            }
            r if format!("{r:?}").ends_with("_kw") => return self.mark(s, e, Ty::Keyword, 0),
            _ => {}
        }
        let mut named = false;
        for child in p.into_inner() {
            let is_name = child.as_rule() == Rule::ident;
            self.walk(child, base, Some(rule), is_name && !named);
            named |= is_name;
        }
    }

    /// The classification of the lexer's token `t`.
    fn token(&self, src: &str, t: &tokens::Token) -> Option<Token> {
        if let Some(m) = self.marks.get(&t.start)
            && m.end == t.end
        {
            return Some(*m);
        }
        let text = t.text(src);
        let ty = match t.kind {
            Kind::Comment => Ty::Comment,
            Kind::Op | Kind::Sign => Ty::Operator,
            Kind::Atom if text.starts_with('"') => Ty::String,
            Kind::Atom if text.starts_with(|c: char| c.is_ascii_digit()) => Ty::Number,
            Kind::Word if words::is_keyword(text) => Ty::Keyword,
            Kind::Word => {
                let (ty, mods) = reference(*self.defs.get(text)?);
                return Some(Token {
                    start: t.start,
                    end: t.end,
                    ty,
                    mods,
                });
            }
            _ => return None,
        };
        Some(Token {
            start: t.start,
            end: t.end,
            ty,
            mods: 0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lsp::state::World;

    const SCRIPT: &str = "# a comment\nlet k = 40 N/m\nelement spiral = cartesian(left) { stiffness k }\n\
        task t {\n  phase p for 2 s {\n    add spiral\n    spiral spiral.reference radius 2 cm turns 3 over 4 s in plane xy\n  }\n  then goto p\n}\n";

    fn doc(text: &str) -> Doc {
        World::new().analyse("file:///tmp/semantic_test.imp", text.to_string(), 1)
    }

    /// The token at the `nth` occurrence of `needle` (its first byte).
    fn at<'t>(toks: &'t [Token], text: &str, needle: &str, nth: usize) -> Option<&'t Token> {
        let start = text.match_indices(needle).nth(nth)?.0;
        toks.iter().find(|t| t.start == start)
    }

    fn kind(toks: &[Token], text: &str, needle: &str, nth: usize) -> (Ty, u32, &'static str) {
        let t =
            at(toks, text, needle, nth).unwrap_or_else(|| panic!("no token at {needle} #{nth}"));
        // The token covers the needle's first word exactly.
        let word = if needle.starts_with('#') {
            needle
        } else {
            needle.split([' ', '\n', '.']).next().unwrap_or(needle)
        };
        assert_eq!(&text[t.start..t.end], word, "{t:?}");
        (t.ty, t.mods, "")
    }

    #[test]
    fn classifies_keywords_names_numbers_units_and_comments() {
        let d = doc(SCRIPT);
        let toks = classify(&d);
        let k = |n, i| {
            let (ty, mods, _) = kind(&toks, SCRIPT, n, i);
            (ty, mods)
        };
        let decl = DECLARATION | DEFINITION;
        assert_eq!(k("# a comment", 0).0, Ty::Comment);
        assert_eq!(k("let", 0), (Ty::Keyword, 0));
        assert_eq!(k("k =", 0), (Ty::Variable, decl | READONLY));
        assert_eq!(k("40", 0), (Ty::Number, 0));
        assert_eq!(k("N/m", 0), (Ty::Unit, 0));
        // An element named like a contextual keyword is a name where it names.
        assert_eq!(k("spiral =", 0), (Ty::Variable, decl));
        assert_eq!(k("cartesian", 0), (Ty::Class, DEFAULT_LIBRARY));
        assert_eq!(k("left", 0), (Ty::Variable, 0));
        assert_eq!(k("stiffness", 0), (Ty::Property, 0));
        assert_eq!(k("k }", 0), (Ty::Variable, READONLY));
        assert_eq!(k("t {", 0), (Ty::Namespace, decl));
        assert_eq!(k("phase", 0), (Ty::Keyword, 0));
        assert_eq!(k("p for", 0), (Ty::EnumMember, decl));
        assert_eq!(k("add", 0), (Ty::Keyword, 0));
        assert_eq!(k("spiral\n", 0), (Ty::Variable, 0));
        // ... and a keyword where it opens the statement.
        assert_eq!(k("spiral spiral", 0), (Ty::Keyword, 0));
        assert_eq!(k("spiral.reference", 0), (Ty::Variable, 0));
        assert_eq!(k("reference", 0), (Ty::Property, 0));
        assert_eq!(k("radius", 0), (Ty::Keyword, 0));
        assert_eq!(k("cm", 0), (Ty::Unit, 0));
        assert_eq!(k("xy", 0), (Ty::EnumMember, 0));
        assert_eq!(k("goto", 0), (Ty::Keyword, 0));
        assert_eq!(k("p\n", 0), (Ty::EnumMember, 0));
        assert_eq!(k("=", 0), (Ty::Operator, 0));
    }

    #[test]
    fn a_broken_item_leaves_the_others_highlighted() {
        let text =
            SCRIPT.replace("add spiral", "add spiral spiral") + "probe f = tip_force(left)\n";
        let d = doc(&text);
        assert!(d.check.has_errors());
        let toks = classify(&d);
        let k = |n, i| {
            let (ty, mods, _) = kind(&toks, &text, n, i);
            (ty, mods)
        };
        assert_eq!(k("N/m", 0), (Ty::Unit, 0));
        assert_eq!(k("probe", 0), (Ty::Keyword, 0));
        assert_eq!(k("tip_force", 0), (Ty::Function, DEFAULT_LIBRARY));
        // Inside the broken task, the statements that parse.
        assert_eq!(k("radius", 0), (Ty::Keyword, 0));
        assert_eq!(k("4 s", 0), (Ty::Number, 0));
        assert_eq!(k("p for", 0), (Ty::EnumMember, DECLARATION | DEFINITION));
    }

    #[test]
    fn every_keyword_token_of_the_shipped_scripts_is_in_the_table() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tasks");
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .expect("tasks/")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "imp"))
            .collect();
        files.push(format!("{dir}/lib/shoeshine_setup.imp").into());
        assert!(files.len() > 5);
        for f in files {
            let text = std::fs::read_to_string(&f).expect("read");
            let d = doc(&text);
            let toks = classify(&d);
            assert!(toks.len() > 50, "{}", f.display());
            for t in toks.iter().filter(|t| t.ty == Ty::Keyword) {
                let w = &text[t.start..t.end];
                assert!(
                    words::is_keyword(w),
                    "{}: `{w}` at {}",
                    f.display(),
                    t.start
                );
            }
            // Tokens are in order and do not overlap.
            assert!(
                toks.windows(2).all(|w| w[0].end <= w[1].start),
                "{}",
                f.display()
            );
        }
    }

    #[test]
    fn encoding_is_relative_and_in_utf16() {
        let text = "# é\nlet a = 1 m\n";
        let d = doc(text);
        let data = encode(&d, 0, text.len());
        let rows: Vec<_> = data
            .iter()
            .map(|t| (t.delta_line, t.delta_start, t.length, t.token_type))
            .collect();
        let ty = |t: Ty| TYPES.iter().position(|(x, _)| *x == t).unwrap_or(99) as u32;
        assert_eq!(
            rows,
            vec![
                (0, 0, 3, ty(Ty::Comment)),
                (1, 0, 3, ty(Ty::Keyword)),
                (0, 4, 1, ty(Ty::Variable)),
                (0, 2, 1, ty(Ty::Operator)),
                (0, 2, 1, ty(Ty::Number)),
                (0, 2, 1, ty(Ty::Unit)),
            ]
        );
        // A range: the second line only.
        assert_eq!(encode(&d, 5, text.len()).len(), 5);
    }
}
