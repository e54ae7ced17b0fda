//! The language's words, listed once: every keyword of the grammar with its category and
//! whether it is reserved, and the unit symbols.
//!
//! A **reserved** word can never be a name (the grammar's `keyword` rule). Every other word is
//! **contextual**: it is special only where it stands (`sequence` opening an item, `spiral`
//! opening a statement, `radius` inside a spiral), so an element, probe or phase may still be
//! called `spiral` or `radius`. New words are added as contextual words so that existing
//! scripts keep their names.
//!
//! The parser's recovery splits a script at the words of [`Category::Item`], a task at those of
//! [`Category::TaskEntry`] and a phase at those of [`Category::Statement`]; `imp lsp` completes
//! and highlights from this table. The pest grammar and the TextMate grammar cannot import it:
//! tests hold both to it (`cargo test --lib syntax::words` for `grammar/imp.pest`,
//! `cargo test --test editor_grammar` for the TextMate grammar), listing what is missing or extra.
//!
//! The words `check` defines stay where they are resolved: element kinds and their properties
//! (`check::elements::{KEYWORDS, TABLES}`), probe and value functions and limit kinds
//! (`check::resolve::{probe_functions, FUNCTIONS, limit_kinds}`).

/// What a word does in a script.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Category {
    /// Opens a top-level item: `let`, `element`, `task`, `sequence`, `include`, ...
    Item,
    /// Opens an entry of a task's body: `phase`, `limit`, `repeat`, `run`.
    TaskEntry,
    /// Opens a phase statement: `add`, `move`, `spiral`, `lissajous`, ...
    Statement,
    /// A word of the robot block: `arm`, `rate`, `start`, `chain`, `bridge`, ...
    Robot,
    /// A word inside a phase header, a statement or a condition: `for`, `over`, `amplitude`,
    /// `radius`, `and`, `on`, ...
    Clause,
    /// What follows a phase: `then`, `goto`, `succeed`, `fail`.
    Outcome,
    /// A unit symbol: `N`, `cm`, `kHz`, ...
    Unit,
}

impl Category {
    /// How completion and hover describe the category.
    pub fn describe(self) -> &'static str {
        match self {
            Category::Item => "item keyword",
            Category::TaskEntry => "task keyword",
            Category::Statement => "phase statement",
            Category::Robot => "robot keyword",
            Category::Clause => "keyword",
            Category::Outcome => "outcome",
            Category::Unit => "unit",
        }
    }
}

/// One word of the language.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Word {
    pub text: &'static str,
    pub category: Category,
    /// Whether it can never be a name (see the module's documentation).
    pub reserved: bool,
}

const fn r(text: &'static str, category: Category) -> Word {
    Word {
        text,
        category,
        reserved: true,
    }
}

const fn c(text: &'static str, category: Category) -> Word {
    Word {
        text,
        category,
        reserved: false,
    }
}

use Category::*;

/// Every word, grouped by category. A word may have a row in two categories (`limit` opens a
/// task entry and a statement).
pub const WORDS: &[Word] = &[
    r("let", Item),
    r("robot", Item),
    r("scene", Item),
    r("element", Item),
    r("probe", Item),
    r("task", Item),
    c("sequence", Item),
    c("include", Item),
    c("param", Item),
    r("phase", TaskEntry),
    r("limit", TaskEntry),
    r("repeat", TaskEntry),
    c("run", TaskEntry),
    c("parallel", TaskEntry),
    r("add", Statement),
    r("remove", Statement),
    r("retune", Statement),
    r("move", Statement),
    r("oscillate", Statement),
    r("grip", Statement),
    r("push", Statement),
    r("release", Statement),
    r("limit", Statement),
    r("when", Statement),
    c("capture", Statement),
    c("spiral", Statement),
    c("lissajous", Statement),
    r("arm", Robot),
    r("rate", Robot),
    c("urdf", Robot),
    c("chain", Robot),
    c("joints", Robot),
    c("start", Robot),
    c("armature", Robot),
    c("compensate", Robot),
    c("self_collision", Robot),
    c("xacro_args", Robot),
    c("bridge", Robot),
    r("for", Clause),
    r("until", Clause),
    r("timeout", Clause),
    c("done", Clause),
    c("end", Clause),
    c("max", Clause),
    c("branch", Clause),
    c("race", Clause),
    r("over", Clause),
    r("at", Clause),
    r("to", Clause),
    r("by", Clause),
    r("through", Clause),
    r("in", Clause),
    c("tool", Clause),
    c("linear", Clause),
    c("min_jerk", Clause),
    r("amplitude", Clause),
    r("along", Clause),
    c("angle", Clause),
    r("from", Clause),
    c("plane", Clause),
    c("phase_offset", Clause),
    r("ramp", Clause),
    c("radius", Clause),
    c("turns", Clause),
    c("open", Clause),
    c("close", Clause),
    r("with", Clause),
    r("after", Clause),
    c("object", Clause),
    // `on` opens a statement (`on timeout goto p`) but also ends `limit … on TARGET`, so the
    // recovery does not split a phase at it.
    r("on", Clause),
    r("or", Clause),
    r("and", Clause),
    r("not", Clause),
    r("then", Outcome),
    r("goto", Outcome),
    r("succeed", Outcome),
    r("fail", Outcome),
    // Inputs from outside, and a parallel gripper's width.
    c("input", Item),
    c("max_age", Clause),
    c("width", Clause),
    c("speed", Clause),
    c("force", Clause),
    c("Nms", Unit),
    c("Nm", Unit),
    c("Ns", Unit),
    c("N", Unit),
    c("kHz", Unit),
    c("Hz", Unit),
    c("kg", Unit),
    c("g", Unit),
    c("km", Unit),
    c("m", Unit),
    c("cm", Unit),
    c("mm", Unit),
    c("s", Unit),
    c("ms", Unit),
    c("min", Unit),
    c("rad", Unit),
    c("deg", Unit),
];

/// The words of `category`, in table order.
pub fn of(category: Category) -> impl Iterator<Item = &'static str> {
    WORDS
        .iter()
        .filter(move |w| w.category == category)
        .map(|w| w.text)
}

/// Every keyword (every word but the units), each once, in table order.
pub fn keywords() -> impl Iterator<Item = &'static Word> {
    WORDS.iter().enumerate().filter_map(|(i, w)| {
        let first = !WORDS[..i].iter().any(|x| x.text == w.text);
        (w.category != Unit && first).then_some(w)
    })
}

/// Whether `word` is a keyword (reserved or contextual).
pub fn is_keyword(word: &str) -> bool {
    WORDS.iter().any(|w| w.text == word && w.category != Unit)
}

/// Whether `word` can never be a name.
pub fn is_reserved(word: &str) -> bool {
    WORDS.iter().any(|w| w.text == word && w.reserved)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::{BTreeMap, BTreeSet};

    /// Each rule of `grammar/imp.pest` and the word-like string literals in its body.
    fn grammar_literals() -> BTreeMap<String, BTreeSet<String>> {
        let src = include_str!("../../grammar/imp.pest");
        let mut rules: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        let mut current = String::new();
        for line in src.lines() {
            if line.trim_start().starts_with("//") {
                continue;
            }
            if let Some((name, _)) = line.split_once(" = ")
                && !line.starts_with(' ')
                && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            {
                current = name.to_string();
            }
            let mut rest = line;
            while let Some(open) = rest.find('"') {
                let Some(len) = rest[open + 1..].find('"') else {
                    break;
                };
                let lit = &rest[open + 1..open + 1 + len];
                let wordlike = lit.starts_with(|c: char| c.is_ascii_alphabetic())
                    && lit.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
                if wordlike {
                    rules
                        .entry(current.clone())
                        .or_default()
                        .insert(lit.to_string());
                }
                rest = &rest[open + len + 2..];
            }
        }
        rules
    }

    fn diff(what: &str, grammar: &BTreeSet<String>, table: &BTreeSet<String>) -> Vec<String> {
        let missing: Vec<_> = grammar.difference(table).collect();
        let extra: Vec<_> = table.difference(grammar).collect();
        let mut out = Vec::new();
        if !missing.is_empty() {
            out.push(format!(
                "{what}: in grammar/imp.pest, not in WORDS: {missing:?}"
            ));
        }
        if !extra.is_empty() {
            out.push(format!(
                "{what}: in WORDS, not in grammar/imp.pest: {extra:?}"
            ));
        }
        out
    }

    #[test]
    fn the_pest_grammar_has_exactly_the_table_s_words() {
        let rules = grammar_literals();
        let set = |f: &dyn Fn(&Word) -> bool| -> BTreeSet<String> {
            WORDS
                .iter()
                .filter(|w| f(w))
                .map(|w| w.text.to_string())
                .collect()
        };
        let reserved = rules.get("keyword").cloned().unwrap_or_default();
        let units = rules.get("unit_symbol").cloned().unwrap_or_default();
        // `number` has its exponent letters, `ident`/`word` no literal words.
        let skip = [
            "keyword",
            "unit_symbol",
            "number",
            "ident_char",
            "ident",
            "word",
        ];
        let used: BTreeSet<String> = rules
            .iter()
            .filter(|(r, _)| !skip.contains(&r.as_str()))
            .flat_map(|(_, l)| l.iter().cloned())
            .collect();
        let mut problems = diff("reserved words", &reserved, &set(&|w| w.reserved));
        problems.extend(diff("units", &units, &set(&|w| w.category == Unit)));
        let keywords: BTreeSet<String> = keywords().map(|w| w.text.to_string()).collect();
        problems.extend(diff("keywords", &(&used | &reserved), &keywords));
        assert!(problems.is_empty(), "{}", problems.join("\n"));
        assert!(
            reserved.len() > 40 && units.len() > 15,
            "{reserved:?} {units:?}"
        );
    }

    #[test]
    fn no_word_is_listed_twice_in_one_category() {
        for (i, w) in WORDS.iter().enumerate() {
            assert!(
                !WORDS[..i]
                    .iter()
                    .any(|x| x.text == w.text
                        && (x.category == w.category || x.reserved != w.reserved)),
                "{w:?}"
            );
        }
    }

    #[test]
    fn the_language_reference_lists_the_reserved_words() {
        let doc = include_str!("../../docs/language.md");
        let start = doc
            .find("Keywords (`")
            .expect("the keyword list in docs/language.md")
            + 11;
        let end = start + doc[start..].find('`').expect("its closing backtick");
        let listed: BTreeSet<&str> = doc[start..end].split_whitespace().collect();
        let reserved: BTreeSet<&str> = WORDS
            .iter()
            .filter(|w| w.reserved)
            .map(|w| w.text)
            .collect();
        assert_eq!(listed, reserved, "docs/language.md vs WORDS");
    }
}
