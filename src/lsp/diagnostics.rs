//! `imp check`'s diagnostics as LSP diagnostics: the same code and severity, the primary span as
//! a UTF-16 range, the other labels and the help line as related information, and a link to the
//! code's documentation.

use super::state::Doc;
use crate::diagnostics::{Diagnostic, Severity};
use lsp_types as lt;

/// The documentation page of `code`: docs/lints.md for a lint, docs/errors.md otherwise.
pub fn docs_link(code: &str) -> String {
    let page = if crate::check::lints::ALL.iter().any(|l| l.code == code) {
        "lints.md"
    } else {
        "errors.md"
    };
    // GitHub's heading anchor of "`imp::near-unstable`".
    let anchor: String = code
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '-')
        .collect();
    format!("file://{}/docs/{page}#{anchor}", env!("CARGO_MANIFEST_DIR"))
}

/// The document's diagnostics for `textDocument/publishDiagnostics`.
pub fn to_lsp(doc: &Doc, uri: &lt::Uri) -> Vec<lt::Diagnostic> {
    doc.check
        .diagnostics
        .iter()
        .map(|d| one(doc, uri, d))
        .collect()
}

fn one(doc: &Doc, uri: &lt::Uri, d: &Diagnostic) -> lt::Diagnostic {
    // A diagnostic about another file (a broken URDF) is shown at the document's start.
    let here = d.source.as_ref().is_none_or(|s| s.text == doc.text);
    let range = match d.primary_span() {
        Some(s) if here => doc.index.range(&doc.text, s.start as usize, s.end as usize),
        _ => lt::Range::default(),
    };
    let mut related = Vec::new();
    if here {
        for l in d.labels.iter().skip(1) {
            related.push(lt::DiagnosticRelatedInformation {
                location: lt::Location::new(
                    uri.clone(),
                    doc.index
                        .range(&doc.text, l.span.start as usize, l.span.end as usize),
                ),
                message: l.message.clone(),
            });
        }
    }
    if let Some(h) = &d.help {
        related.push(lt::DiagnosticRelatedInformation {
            location: lt::Location::new(uri.clone(), range),
            message: format!("help: {h}"),
        });
    }
    let mut message = d.message.clone();
    if let Some(l) = d.labels.first().filter(|l| !l.message.is_empty() && here) {
        message = format!("{message}\n{}", l.message);
    }
    if !here && let Some(s) = &d.source {
        message = format!("{message}\n(in {})", s.name);
    }
    lt::Diagnostic {
        range,
        severity: Some(match d.severity {
            Severity::Error => lt::DiagnosticSeverity::ERROR,
            Severity::Warning => lt::DiagnosticSeverity::WARNING,
            Severity::Advice => lt::DiagnosticSeverity::INFORMATION,
        }),
        code: Some(lt::NumberOrString::String(d.code.to_string())),
        code_description: docs_link(&d.code)
            .parse()
            .ok()
            .map(|href| lt::CodeDescription { href }),
        source: Some("imp".into()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        tags: None,
        data: None,
    }
}
