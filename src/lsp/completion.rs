//! Completion: phase names after `goto`, property names inside an element's (or retune's) body,
//! unit symbols after a number, element kinds after `element NAME =`, and otherwise the
//! keywords and the names declared in the script.

use super::names::{self, DefKind};
use super::state::Doc;
use crate::check::elements::{KEYWORDS as ELEMENT_KINDS, TABLES};
use crate::syntax::ast::Item;
use lsp_types::{CompletionItem, CompletionItemKind};

/// Unit symbols and the common compound units.
const UNITS: &[&str] = &[
    "N", "Nm", "Ns", "Nms", "N/m", "Nm/rad", "Ns/m", "Nms/rad", "kHz", "Hz", "kg", "g", "kg*m^2",
    "m", "cm", "mm", "km", "m/s", "cm/s", "s", "ms", "min", "rad", "deg",
];

/// Words that start items and statements.
const KEYWORDS: &[&str] = &[
    "let",
    "robot",
    "scene",
    "element",
    "probe",
    "task",
    "phase",
    "add",
    "remove",
    "retune",
    "move",
    "oscillate",
    "grip",
    "push",
    "release",
    "limit",
    "when",
    "on",
    "then",
    "goto",
    "succeed",
    "fail",
    "repeat",
    "for",
    "until",
    "timeout",
    "over",
    "to",
    "by",
    "through",
    "at",
    "after",
    "amplitude",
    "along",
    "ramp",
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
    if prev_word == "goto" {
        return defs
            .iter()
            .filter(|d| d.kind == DefKind::Phase)
            .map(|d| item(&d.name, CompletionItemKind::ENUM_MEMBER, "phase"))
            .collect();
    }
    if before.ends_with(|c: char| c.is_ascii_digit()) || before.ends_with(']') {
        return UNITS
            .iter()
            .map(|u| item(u, CompletionItemKind::UNIT, "unit"))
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
        .map(|d| item(&d.name, CompletionItemKind::VARIABLE, d.kind.word()))
        .collect();
    out.extend(
        KEYWORDS
            .iter()
            .map(|k| item(k, CompletionItemKind::KEYWORD, "keyword")),
    );
    out.extend(
        ELEMENT_KINDS
            .iter()
            .map(|k| item(k, CompletionItemKind::CLASS, "element kind")),
    );
    out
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
