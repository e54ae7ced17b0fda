//! Diagnostics shared by every stage: a code, a severity, labelled spans into a source file and a help line, rendered by miette or as JSON.

pub mod codes;

use crate::span::{Span, line_col};
use std::borrow::Cow;
use std::fmt;
use std::sync::Arc;

/// How serious a diagnostic is. Errors make `imp check` exit 1; warnings do not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    Error,
    Warning,
    Advice,
}

impl Severity {
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Advice => "advice",
        }
    }
}

/// A named source text: a script, a URDF file or a message dump.
#[derive(Debug, PartialEq, Eq)]
pub struct SourceFile {
    pub name: String,
    pub text: String,
}

impl SourceFile {
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Arc<Self> {
        Arc::new(SourceFile {
            name: name.into(),
            text: text.into(),
        })
    }
}

/// A span with the message shown under it.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    pub span: Span,
    pub message: String,
}

/// One problem found in some input. The first label is the primary one.
#[derive(Clone, Debug)]
pub struct Diagnostic {
    /// A stable code such as `imp::unknown-element`.
    pub code: Cow<'static, str>,
    pub severity: Severity,
    pub message: String,
    pub labels: Vec<Label>,
    pub help: Option<String>,
    pub source: Option<Arc<SourceFile>>,
    /// Notes in other files, each with its own source (a diagnostic in an included file names
    /// the file that includes it). When there are any, the files' names are shown. Boxed: most
    /// diagnostics have none, and `Result<_, Diagnostic>` stays small (one pointer).
    #[allow(clippy::box_collection)]
    pub related: Option<Box<Vec<Diagnostic>>>,
}

impl Diagnostic {
    pub fn new(
        code: impl Into<Cow<'static, str>>,
        severity: Severity,
        message: impl Into<String>,
    ) -> Self {
        Diagnostic {
            code: code.into(),
            severity,
            message: message.into(),
            labels: Vec::new(),
            help: None,
            source: None,
            related: None,
        }
    }

    pub fn error(code: impl Into<Cow<'static, str>>, message: impl Into<String>) -> Self {
        Self::new(code, Severity::Error, message)
    }

    pub fn warning(code: impl Into<Cow<'static, str>>, message: impl Into<String>) -> Self {
        Self::new(code, Severity::Warning, message)
    }

    pub fn with_label(mut self, span: Span, message: impl Into<String>) -> Self {
        self.labels.push(Label {
            span,
            message: message.into(),
        });
        self
    }

    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    pub fn with_source(mut self, source: Arc<SourceFile>) -> Self {
        self.source = Some(source);
        self
    }

    /// Adds a note in another file (see [`Diagnostic::related`]).
    pub fn with_related(mut self, note: Diagnostic) -> Self {
        self.related.get_or_insert_with(Box::default).push(note);
        self
    }

    /// The notes in other files.
    pub fn related(&self) -> &[Diagnostic] {
        self.related.as_deref().map_or(&[], Vec::as_slice)
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// The primary span, clamped into the source text when there is one.
    pub fn primary_span(&self) -> Option<Span> {
        let span = self.labels.first()?.span;
        Some(match &self.source {
            Some(src) => span.clamp_to(src.text.len()),
            None => span,
        })
    }

    /// Renders the diagnostic as miette's graphical report, without colour, at `width` columns.
    pub fn render(&self, width: usize) -> String {
        let handler =
            miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
                .with_width(width)
                .with_links(false);
        let mut out = String::new();
        let view = MietteView::new(self, !self.related().is_empty());
        if handler.render_report(&mut out, &view).is_err() {
            out = format!(
                "{}[{}]: {}\n",
                self.severity.as_str(),
                self.code,
                self.message
            );
        }
        out
    }

    /// The JSON object used by `--format json`.
    pub fn to_json(&self) -> serde_json::Value {
        let file = self.source.as_ref().map(|s| s.name.clone());
        let (line, column, span) = match (self.primary_span(), &self.source) {
            (Some(sp), Some(src)) => {
                let (l, c) = line_col(&src.text, sp.start as usize);
                (
                    serde_json::json!(l),
                    serde_json::json!(c),
                    serde_json::json!({"offset": sp.start, "length": sp.len()}),
                )
            }
            (Some(sp), None) => (
                serde_json::Value::Null,
                serde_json::Value::Null,
                serde_json::json!({"offset": sp.start, "length": sp.len()}),
            ),
            _ => (
                serde_json::Value::Null,
                serde_json::Value::Null,
                serde_json::Value::Null,
            ),
        };
        let mut j = serde_json::json!({
            "code": self.code,
            "severity": self.severity.as_str(),
            "message": self.message,
            "file": file,
            "line": line,
            "column": column,
            "span": span,
            "help": self.help,
        });
        if !self.related().is_empty() {
            j["related"] = self.related().iter().map(Diagnostic::to_json).collect();
        }
        j
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Diagnostic {}

/// `{"diagnostics":[...]}` for a list of diagnostics.
pub fn diagnostics_json(diags: &[Diagnostic]) -> serde_json::Value {
    serde_json::json!({ "diagnostics": diags.iter().map(Diagnostic::to_json).collect::<Vec<_>>() })
}

/// A diagnostic as miette sees it; `named`: its source is shown with the file's name.
struct MietteView<'a> {
    d: &'a Diagnostic,
    named: Option<miette::NamedSource<String>>,
    related: Vec<MietteView<'a>>,
}

impl<'a> MietteView<'a> {
    fn new(d: &'a Diagnostic, named: bool) -> Self {
        MietteView {
            d,
            named: named
                .then_some(d.source.as_ref())
                .flatten()
                .map(|s| miette::NamedSource::new(&s.name, s.text.clone())),
            related: d
                .related()
                .iter()
                .map(|r| MietteView::new(r, true))
                .collect(),
        }
    }
}

impl fmt::Debug for MietteView<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.d, f)
    }
}

impl fmt::Display for MietteView<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.d.message)
    }
}

impl std::error::Error for MietteView<'_> {}

impl miette::Diagnostic for MietteView<'_> {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(&self.d.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.d.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
            Severity::Advice => miette::Severity::Advice,
        })
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.d
            .help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        if let Some(n) = &self.named {
            return Some(n as &dyn miette::SourceCode);
        }
        self.d
            .source
            .as_ref()
            .map(|s| &s.text as &dyn miette::SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        self.d.source.as_ref()?;
        let len = self.d.source.as_ref().map_or(0, |s| s.text.len());
        Some(Box::new(self.d.labels.iter().enumerate().map(
            move |(i, l)| {
                let sp = l.span.clamp_to(len);
                let msg = (!l.message.is_empty()).then(|| l.message.clone());
                if i == 0 {
                    miette::LabeledSpan::new_primary_with_span(msg, sp)
                } else {
                    miette::LabeledSpan::new_with_span(msg, sp)
                }
            },
        )))
    }

    fn related<'a>(&'a self) -> Option<Box<dyn Iterator<Item = &'a dyn miette::Diagnostic> + 'a>> {
        if self.related.is_empty() {
            return None;
        }
        Some(Box::new(
            self.related.iter().map(|r| r as &dyn miette::Diagnostic),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_has_line_and_column_of_primary_span() {
        let src = SourceFile::new("a.imp", "let x = 1\nlet y = q\n");
        let d = Diagnostic::error("imp::unknown-name", "unknown name `q`")
            .with_label(Span::new(18, 19), "not defined")
            .with_help("define it with `let`")
            .with_source(src);
        let j = d.to_json();
        assert_eq!(j["line"], 2);
        assert_eq!(j["column"], 9);
        assert_eq!(j["span"]["offset"], 18);
        assert_eq!(j["span"]["length"], 1);
        assert_eq!(j["code"], "imp::unknown-name");
        let r = d.render(80);
        assert!(r.contains("imp::unknown-name"), "{r}");
        assert!(r.contains("not defined"), "{r}");
        assert!(r.contains("define it with"), "{r}");
    }
}
