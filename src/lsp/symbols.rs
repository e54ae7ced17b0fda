//! The document outline: robot (with its arms), scene objects, constants and params, elements, probes and
//! the task with its phases and captures.

use super::names::{DefKind, definitions};
use super::state::Doc;
use lsp_types::{DocumentSymbol, SymbolKind};

/// The outline of `doc`.
#[allow(deprecated)] // `DocumentSymbol::deprecated` must be written out.
pub fn outline(doc: &Doc) -> Vec<DocumentSymbol> {
    let mut out: Vec<DocumentSymbol> = Vec::new();
    for d in definitions(&doc.ast) {
        let range = doc.index.range(
            &doc.text,
            d.full_span.start as usize,
            d.full_span.end as usize,
        );
        let selection = doc.index.range(
            &doc.text,
            d.name_span.start as usize,
            d.name_span.end as usize,
        );
        let kind = match d.kind {
            DefKind::Let => SymbolKind::CONSTANT,
            DefKind::Robot => SymbolKind::MODULE,
            DefKind::Arm => SymbolKind::FIELD,
            DefKind::Object => SymbolKind::OBJECT,
            DefKind::Element => SymbolKind::CLASS,
            DefKind::Probe => SymbolKind::EVENT,
            DefKind::Task => SymbolKind::NAMESPACE,
            DefKind::Phase => SymbolKind::FUNCTION,
            DefKind::Sequence => SymbolKind::METHOD,
            DefKind::Param => SymbolKind::VARIABLE,
            DefKind::ScriptParam => SymbolKind::PROPERTY,
            DefKind::Capture => SymbolKind::KEY,
            DefKind::Input => SymbolKind::INTERFACE,
        };
        let detail = match d.kind {
            DefKind::ScriptParam => super::names::param_detail(&doc.ast, &doc.text, &d.name),
            k => k.word().to_string(),
        };
        let sym = DocumentSymbol {
            name: d.name.clone(),
            detail: Some(detail),
            kind,
            tags: None,
            deprecated: None,
            range,
            selection_range: selection,
            children: None,
        };
        // Arms go under the robot, phases under the task or sequence they stand in, a
        // sequence's parameters under it.
        let parent = match d.kind {
            DefKind::Arm => out.iter_mut().rev().find(|s| s.kind == SymbolKind::MODULE),
            DefKind::Phase => out.iter_mut().rev().find(|s| {
                matches!(s.kind, SymbolKind::NAMESPACE | SymbolKind::METHOD)
                    && s.range.start <= range.start
                    && range.end <= s.range.end
            }),
            DefKind::Param => out.iter_mut().rev().find(|s| s.kind == SymbolKind::METHOD),
            // A capture goes under the task it is taken in.
            DefKind::Capture => out.iter_mut().rev().find(|s| {
                s.kind == SymbolKind::NAMESPACE
                    && s.range.start <= range.start
                    && range.end <= s.range.end
            }),
            _ => None,
        };
        match parent {
            Some(p) => p.children.get_or_insert_with(Vec::new).push(sym),
            None => out.push(sym),
        }
    }
    out
}
