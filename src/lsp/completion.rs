//! Completion: phase names after `goto`, sequences after `run`, limit kinds after `limit`,
//! property names inside an element's (or retune's) body, units after a number, element kinds
//! after `element NAME =`, probe functions after `probe NAME =`, and otherwise the names
//! declared in the script, every keyword of [`words`], the element kinds and the functions.

use super::names::{self, DefKind};
use super::state::Doc;
use crate::check::elements::{KEYWORDS as ELEMENT_KINDS, TABLES};
use crate::check::resolve::{FUNCTIONS, limit_kinds, probe_functions};
use crate::syntax::ast::Item;
use crate::syntax::words::{self, Category};
use lsp_types::{CompletionItem, CompletionItemKind};

/// Compound units offered after a number besides the unit symbols of [`words`].
const COMPOUND_UNITS: &[&str] = &[
    "N/m", "Nm/rad", "Ns/m", "Nms/rad", "kg*m^2", "m/s", "cm/s", "mm/s", "rad/s", "deg/s",
];

fn item(label: &str, kind: CompletionItemKind, detail: &str) -> CompletionItem {
    CompletionItem {
        label: label.to_string(),
        kind: Some(kind),
        detail: (!detail.is_empty()).then(|| detail.to_string()),
        ..CompletionItem::default()
    }
}

/// The completions at byte `at` of `doc`.
pub fn complete(doc: &Doc, at: usize) -> Vec<CompletionItem> {
    let text = &doc.text;
    let at = at.min(text.len());
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = &text[line_start..at];
    // The words before the one being typed.
    let typed_from = names::after_last(line, |c| !(c.is_ascii_alphanumeric() || c == '_'));
    let before = line[..typed_from].trim_end();
    let prev_word = before
        .rsplit(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .next()
        .unwrap_or("");
    let defs = names::definitions(&doc.ast);
    let declared = |kind: DefKind, as_kind: CompletionItemKind| -> Vec<CompletionItem> {
        defs.iter()
            .filter(|d| d.kind == kind)
            .map(|d| item(&d.name, as_kind, kind.word()))
            .collect()
    };
    match prev_word {
        "goto" => return declared(DefKind::Phase, CompletionItemKind::ENUM_MEMBER),
        "run" => return declared(DefKind::Sequence, CompletionItemKind::FUNCTION),
        "limit" => {
            return limit_kinds()
                .map(|k| item(k, CompletionItemKind::ENUM_MEMBER, "limit kind"))
                .collect();
        }
        _ => {}
    }
    if before.ends_with(|c: char| c.is_ascii_digit()) || before.ends_with(']') {
        return units()
            .map(|u| item(u, CompletionItemKind::UNIT, "unit"))
            .collect();
    }
    if before.starts_with("probe") && before.ends_with('=') {
        return probe_functions()
            .map(|f| item(f, CompletionItemKind::FUNCTION, "probe function"))
            .collect();
    }
    if before.starts_with("element") && before.ends_with('=') {
        return ELEMENT_KINDS
            .iter()
            .map(|k| item(k, CompletionItemKind::CLASS, "element kind"))
            .collect();
    }
    if let Some(kind) = element_body_kind(doc, at)
        && let Some((_, props)) = TABLES.iter().find(|(k, _)| *k == kind)
    {
        return props
            .iter()
            .map(|p| {
                let detail = if p.unit.is_empty() {
                    p.ty.to_string()
                } else {
                    format!("{} in {}", p.ty, p.unit)
                };
                item(p.name, CompletionItemKind::PROPERTY, &detail)
            })
            .collect();
    }
    let mut out: Vec<CompletionItem> = defs
        .iter()
        .map(|d| match d.kind {
            DefKind::ScriptParam => item(
                &d.name,
                CompletionItemKind::VARIABLE,
                &names::param_detail(&doc.ast, &doc.text, &d.name),
            ),
            k => item(&d.name, CompletionItemKind::VARIABLE, k.word()),
        })
        .collect();
    out.extend(
        words::keywords().map(|w| item(w.text, CompletionItemKind::KEYWORD, w.category.describe())),
    );
    out.extend(
        ELEMENT_KINDS
            .iter()
            .map(|k| item(k, CompletionItemKind::CLASS, "element kind")),
    );
    out.extend(
        FUNCTIONS
            .iter()
            .map(|f| item(f, CompletionItemKind::FUNCTION, "function")),
    );
    out.extend(probe_functions().map(|f| item(f, CompletionItemKind::FUNCTION, "probe function")));
    out
}

/// The unit symbols, then the common compound units.
fn units() -> impl Iterator<Item = &'static str> {
    words::of(Category::Unit).chain(COMPOUND_UNITS.iter().copied())
}

/// The kind of the element whose `{ ... }` body holds byte `at`, or of the element a `retune`
/// body at `at` changes.
fn element_body_kind(doc: &Doc, at: usize) -> Option<String> {
    // The innermost unclosed `{` before `at`.
    let mut depth = 0i32;
    let mut open = None;
    for (i, c) in doc.text[..at].char_indices().rev() {
        match c {
            '}' => depth += 1,
            '{' if depth == 0 => {
                open = Some(i);
                break;
            }
            '{' => depth -= 1,
            _ => {}
        }
    }
    let open = open?;
    let line_start = doc.text[..open].rfind('\n').map_or(0, |i| i + 1);
    let head = doc.text[line_start..open].trim();
    let kind_of = |name: &str| {
        doc.ast.items.iter().find_map(|i| match &i.node {
            Item::Element(e) if e.name.node == name => Some(e.kind.node.clone()),
            _ => None,
        })
    };
    if let Some(rest) = head.strip_prefix("element") {
        // `element NAME = KIND(ARGS)`
        let kind = rest.split('=').nth(1)?.split('(').next()?.trim();
        return Some(kind.to_string());
    }
    if let Some(rest) = head
        .rsplit("retune")
        .next()
        .filter(|_| head.contains("retune"))
    {
        let first = rest.split(',').next()?.trim();
        return kind_of(first);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_offered_unit_is_a_unit() {
        for u in units() {
            assert!(crate::check::units::parse_unit(u).is_ok(), "{u}");
        }
    }
}
