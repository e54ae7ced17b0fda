//! Navigation into included files: go to an `include "FILE"`'s file, and to a name that an
//! included file declares (followed through its own includes, each file once).

use super::names::{Def, definitions};
use super::text::LineIndex;
use crate::syntax::Ast;
use crate::syntax::ast::Item;
use lsp_types as lt;
use std::path::{Path, PathBuf};

/// At most this many files are read to find a name (an include cycle is `imp::bad-include`).
const MAX_FILES: usize = 64;

/// The files `ast` (of the file at `path`) includes, resolved as the checker resolves them:
/// relative to the including file's folder.
fn includes_of(ast: &Ast, path: &Path) -> Vec<(PathBuf, usize, usize)> {
    let dir = path.parent().unwrap_or(Path::new("."));
    ast.items
        .iter()
        .filter_map(|i| match &i.node {
            Item::Include(f) => Some((
                dir.join(&f.node),
                i.span.start as usize,
                i.span.end as usize,
            )),
            _ => None,
        })
        .collect()
}

/// A `file://` URI for a local path (spaces, `%` and `#` escaped).
pub fn uri_of(path: &Path) -> Option<lt::Uri> {
    let abs = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    let mut s = String::from("file://");
    for c in abs.to_string_lossy().chars() {
        match c {
            ' ' => s.push_str("%20"),
            '%' => s.push_str("%25"),
            '#' => s.push_str("%23"),
            '?' => s.push_str("%3F"),
            c => s.push(c),
        }
    }
    s.parse().ok()
}

/// The file of the `include` item at byte `at` of the document at `path`, if any.
pub fn include_at(ast: &Ast, path: &Path, at: usize) -> Option<lt::Location> {
    let (file, _, _) = includes_of(ast, path)
        .into_iter()
        .find(|&(_, s, e)| s <= at && at <= e)?;
    if !file.is_file() {
        return None;
    }
    Some(lt::Location::new(uri_of(&file)?, lt::Range::default()))
}

/// Where the files that the document at `path` includes (directly or not) declare `word`.
pub fn definitions_in_includes(ast: &Ast, path: &Path, word: &str) -> Vec<lt::Location> {
    let mut queue: Vec<PathBuf> = includes_of(ast, path).into_iter().map(|x| x.0).collect();
    let mut seen: Vec<PathBuf> = Vec::new();
    let mut out = Vec::new();
    while let Some(file) = queue.pop() {
        let key = std::fs::canonicalize(&file).unwrap_or_else(|_| file.clone());
        if seen.contains(&key) || seen.len() >= MAX_FILES {
            continue;
        }
        seen.push(key);
        let Ok(text) = std::fs::read_to_string(&file) else {
            continue;
        };
        let (inc_ast, _) = crate::syntax::parse(&text);
        let index = LineIndex::new(&text);
        let defs: Vec<Def> = definitions(&inc_ast);
        if let Some(uri) = uri_of(&file) {
            for d in defs.iter().filter(|d| d.name == word) {
                let range =
                    index.range(&text, d.name_span.start as usize, d.name_span.end as usize);
                out.push(lt::Location::new(uri.clone(), range));
            }
        }
        queue.extend(includes_of(&inc_ast, &file).into_iter().map(|x| x.0));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_15_finds_names_declared_in_included_files_through_cycles() {
        let dir = std::env::temp_dir().join(format!("imp-lsp-includes-{}", std::process::id()));
        let lib = dir.join("lib");
        std::fs::create_dir_all(&lib).unwrap();
        std::fs::write(lib.join("a.imp"), "include \"b.imp\"\nlet kx = 40 N/m\n").unwrap();
        std::fs::write(lib.join("b.imp"), "include \"a.imp\"\nlet bx = 4 Ns/m\n").unwrap();
        let main = dir.join("main.imp");
        let text = "include \"lib/a.imp\"\nlet k = kx\n";
        std::fs::write(&main, text).unwrap();
        let (ast, _) = crate::syntax::parse(text);
        let kx = definitions_in_includes(&ast, &main, "kx");
        assert_eq!(kx.len(), 1, "{kx:?}");
        assert!(kx[0].uri.as_str().ends_with("lib/a.imp"), "{:?}", kx[0].uri);
        assert_eq!(kx[0].range.start, lt::Position::new(1, 4));
        // b.imp is reached through a.imp; the cycle back to a.imp ends the search.
        let bx = definitions_in_includes(&ast, &main, "bx");
        assert!(bx.len() == 1 && bx[0].uri.as_str().ends_with("lib/b.imp"));
        assert!(definitions_in_includes(&ast, &main, "nothing").is_empty());
        // On the include itself: its file.
        let file = include_at(&ast, &main, 10).expect("the included file");
        assert!(file.uri.as_str().ends_with("lib/a.imp"));
        assert!(include_at(&ast, &main, text.len() - 2).is_none());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
