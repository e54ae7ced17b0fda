//! `include "FILE"`: the script and every file it includes (relative to the including file,
//! each once, cycles reported) joined into one text that is checked as a whole; diagnostics are
//! then moved back into the file they point at, with notes naming the including files.

use super::lints::bad_include::BadInclude;
use crate::diagnostics::{Diagnostic, Label, Severity, SourceFile};
use crate::span::Span;
use crate::syntax::ast::Item;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// How deep includes may nest.
const MAX_DEPTH: usize = 32;

/// One file of the joined text.
#[derive(Debug)]
struct Part {
    file: Arc<SourceFile>,
    /// Where the file's text starts in the joined text.
    start: usize,
    /// The including part and the span (in that part) of its `include` string.
    from: Option<(usize, Span)>,
}

/// The script with its includes: the joined text and where each file lies in it.
#[derive(Debug)]
pub struct Sources {
    /// The script's text followed by each included file's (one line break between).
    pub text: String,
    parts: Vec<Part>,
    /// Problems with the includes themselves (already placed in their files).
    pub diags: Vec<Diagnostic>,
}

impl Sources {
    /// Reads every file `text` (named `name`, in folder `dir`) includes, and theirs.
    pub fn gather(name: &str, text: &str, dir: Option<&Path>) -> Sources {
        let mut s = Sources {
            text: text.to_string(),
            parts: vec![Part {
                file: SourceFile::new(name, text),
                start: 0,
                from: None,
            }],
            diags: Vec::new(),
        };
        let own = dir.map(|d| d.join(file_name(name)));
        let mut stack: Vec<PathBuf> = own.iter().map(|p| canonical(p)).collect();
        let mut done = stack.clone();
        s.visit(0, dir, &mut stack, &mut done);
        s
    }

    /// Where each file's text starts in the joined text, and the file (the script first).
    pub fn files(&self) -> Vec<(usize, Arc<SourceFile>)> {
        self.parts
            .iter()
            .map(|p| (p.start, Arc::clone(&p.file)))
            .collect()
    }

    /// Whether the script includes anything.
    pub fn has_includes(&self) -> bool {
        self.parts.len() > 1
    }

    /// Brings in the files that part `k` (in folder `dir`) includes.
    fn visit(
        &mut self,
        k: usize,
        dir: Option<&Path>,
        stack: &mut Vec<PathBuf>,
        done: &mut Vec<PathBuf>,
    ) {
        let file = Arc::clone(&self.parts[k].file);
        let (ast, _) = crate::syntax::parse(&file.text);
        for item in &ast.items {
            let Item::Include(inc) = &item.node else {
                continue;
            };
            let path = match dir {
                Some(d) => d.join(&inc.node),
                None => PathBuf::from(&inc.node),
            };
            let canon = canonical(&path);
            // Shown relative to how the script was named, not to the folder read from.
            let shown = shown_name(&file.name, &inc.node);
            if stack.contains(&canon) || stack.len() >= MAX_DEPTH {
                let mut names: Vec<String> = self.chain(k);
                names.push(inc.node.clone());
                let chain = names.join(" → ");
                let d = BadInclude::Cycle { chain: &chain }.diag(inc.span);
                self.diags.push(d.with_source(Arc::clone(&file)));
                continue;
            }
            if done.contains(&canon) {
                continue;
            }
            let text = match std::fs::read_to_string(&path) {
                Ok(t) => t,
                Err(e) => {
                    let error = e.to_string();
                    let d = BadInclude::Unreadable {
                        path: &shown,
                        error: &error,
                    }
                    .diag(inc.span);
                    self.diags.push(d.with_source(Arc::clone(&file)));
                    continue;
                }
            };
            let child = SourceFile::new(shown.clone(), text.clone());
            let (_, errors) = crate::syntax::parse(&text);
            if errors.iter().any(Diagnostic::is_error) {
                // Its own text: joined, an unclosed brace would swallow what follows.
                for e in errors {
                    self.diags.push(e.with_source(Arc::clone(&child)));
                }
                let d = BadInclude::Broken { path: &shown }.diag(inc.span);
                self.diags.push(d.with_source(Arc::clone(&file)));
                continue;
            }
            done.push(canon.clone());
            self.text.push('\n');
            let start = self.text.len();
            self.text.push_str(&text);
            self.parts.push(Part {
                file: child,
                start,
                from: Some((k, inc.span)),
            });
            let idx = self.parts.len() - 1;
            stack.push(canon);
            self.visit(idx, path.parent(), stack, done);
            stack.pop();
        }
    }

    /// The names of the files from the script down to part `k`.
    fn chain(&self, mut k: usize) -> Vec<String> {
        let mut out = vec![self.parts[k].file.name.clone()];
        while let Some((up, _)) = self.parts[k].from {
            out.push(self.parts[up].file.name.clone());
            k = up;
        }
        out.reverse();
        out
    }

    /// Which file a placed diagnostic is in (0: the script, or a file that is not an include,
    /// such as the URDF).
    pub fn part_index(&self, d: &Diagnostic) -> usize {
        d.source.as_ref().map_or(0, |s| {
            self.parts
                .iter()
                .position(|p| Arc::ptr_eq(&p.file, s))
                .unwrap_or(0)
        })
    }

    /// The part whose text holds byte `at` of the joined text.
    fn part_of(&self, at: usize) -> usize {
        self.parts.iter().rposition(|p| p.start <= at).unwrap_or(0)
    }

    /// The span `s` of the joined text, as a span of part `k`.
    fn local(&self, k: usize, s: Span) -> Span {
        let off = u32::try_from(self.parts[k].start).unwrap_or(u32::MAX);
        Span::new(s.start.saturating_sub(off), s.end.saturating_sub(off))
            .clamp_to(self.parts[k].file.text.len())
    }

    /// Moves a diagnostic of the joined text into the file it points at: its labels in that
    /// file stay, those in other files become notes there, and each file that includes it
    /// gets a note at its `include`.
    pub fn place(&self, d: Diagnostic) -> Diagnostic {
        if d.source.is_some() {
            return d;
        }
        let main = Arc::clone(&self.parts[0].file);
        let Some(first) = d.labels.first().map(|l| l.span) else {
            return d.with_source(main);
        };
        if !self.has_includes() {
            return d.with_source(main);
        }
        let k = self.part_of(first.start as usize);
        let mut out = d.clone();
        out.labels = Vec::new();
        out.source = Some(Arc::clone(&self.parts[k].file));
        let mut notes: Vec<(usize, Vec<Label>)> = Vec::new();
        for l in d.labels {
            let j = self.part_of(l.span.start as usize);
            let label = Label {
                span: self.local(j, l.span),
                message: l.message,
            };
            if j == k {
                out.labels.push(label);
            } else if let Some(n) = notes.iter_mut().find(|n| n.0 == j) {
                n.1.push(label);
            } else {
                notes.push((j, vec![label]));
            }
        }
        for (j, labels) in notes {
            let file = Arc::clone(&self.parts[j].file);
            let mut n = Diagnostic::new(
                d.code.clone(),
                Severity::Advice,
                format!("in `{}`", file.name),
            )
            .with_source(file);
            n.labels = labels;
            out = out.with_related(n);
        }
        let mut at = k;
        while let Some((up, span)) = self.parts[at].from {
            let name = &self.parts[at].file.name;
            let n = Diagnostic::new(
                d.code.clone(),
                Severity::Advice,
                format!("`{name}` is included by `{}`", self.parts[up].file.name),
            )
            .with_label(span, "included here")
            .with_source(Arc::clone(&self.parts[up].file));
            out = out.with_related(n);
            at = up;
        }
        out
    }
}

/// The name of the file `inc` included by the file named `from`: `from`'s folder joined with
/// `inc`, with `..` folded where it can be (`tests/ui/err/../lib/a.imp` → `tests/ui/lib/a.imp`).
fn shown_name(from: &str, inc: &str) -> String {
    use std::path::Component;
    let joined = Path::new(from)
        .parent()
        .map_or_else(|| PathBuf::from(inc), |d| d.join(inc));
    let mut out: Vec<Component> = Vec::new();
    for c in joined.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.last(), Some(Component::Normal(_))) => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out.iter().collect::<PathBuf>().display().to_string()
}

/// The last component of a file name as given (`tasks/a.imp` → `a.imp`).
fn file_name(name: &str) -> PathBuf {
    Path::new(name)
        .file_name()
        .map_or_else(|| PathBuf::from(name), PathBuf::from)
}

/// The canonical path, or the path itself when it does not exist.
fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}
