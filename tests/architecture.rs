//! `docs/architecture.md` names every folder and file of `src/`: a folder by its path (`check/resolve/`),
//! a file by its path or, in a section that names its folder, by its file name (`bridge.rs`).
//! A folder whose page entry is a pattern (`check/lints/<rule>.rs`) covers its files; `mod.rs`
//! files go with their folder.

use std::path::{Path, PathBuf};

/// Every folder (relative to `src/`, with `/` separators) and the `.rs` files in each.
fn tree(root: &Path, rel: &str, out: &mut Vec<(String, Vec<String>)>) {
    let dir = if rel.is_empty() {
        root.to_path_buf()
    } else {
        root.join(rel)
    };
    let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    let mut files = Vec::new();
    let mut subdirs = Vec::new();
    for p in entries {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.is_dir() {
            subdirs.push(if rel.is_empty() {
                name
            } else {
                format!("{rel}/{name}")
            });
        } else if name.ends_with(".rs") && name != "mod.rs" {
            files.push(name);
        }
    }
    out.push((rel.to_string(), files));
    for d in subdirs {
        tree(root, &d, out);
    }
}

/// The page's sections (split at `##` and `###` headings).
fn sections(doc: &str) -> Vec<&str> {
    let mut starts: Vec<usize> = doc.match_indices("\n##").map(|(i, _)| i + 1).collect();
    starts.insert(0, 0);
    starts.push(doc.len());
    starts.windows(2).map(|w| &doc[w[0]..w[1]]).collect()
}

fn names_dir(section: &str, rel: &str) -> bool {
    section.contains(&format!("{rel}/")) || section.contains(&format!("`{rel}`"))
}

/// What the page leaves out, as paths relative to `src/`.
fn unnamed(doc: &str, src: &Path) -> Vec<String> {
    let secs = sections(doc);
    let mut dirs = Vec::new();
    tree(src, "", &mut dirs);
    let mut missing = Vec::new();
    for (rel, files) in &dirs {
        if rel.is_empty() {
            for f in files {
                if !doc.contains(&format!("src/{f}")) && !doc.contains(&format!("`{f}`")) {
                    missing.push(f.clone());
                }
            }
            continue;
        }
        if !secs.iter().any(|s| names_dir(s, rel)) {
            missing.push(format!("{rel}/"));
        }
        if doc.contains(&format!("{rel}/<")) {
            continue;
        }
        let last = rel.rsplit('/').next().unwrap_or(rel);
        for f in files {
            let named = secs.iter().any(|s| {
                names_dir(s, rel)
                    && (s.contains(&format!("{rel}/{f}"))
                        || s.contains(&format!("{last}/{f}"))
                        || s.contains(&format!("`{f}`")))
            });
            if !named {
                missing.push(format!("{rel}/{f}"));
            }
        }
    }
    missing
}

#[test]
fn architecture_md_names_every_folder_and_file_of_src() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("docs/architecture.md")).expect("architecture.md");
    let missing = unnamed(&doc, &root.join("src"));
    assert!(
        missing.is_empty(),
        "docs/architecture.md does not name these parts of src/ (add them to the code map): {}",
        missing.join(", ")
    );
}

#[test]
fn a_file_named_only_in_another_folders_section_is_reported() {
    let dir = std::env::temp_dir().join(format!("imp-architecture-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("a")).unwrap();
    std::fs::create_dir_all(dir.join("b")).unwrap();
    for f in ["lib.rs", "a/x.rs", "a/mod.rs", "b/x.rs", "b/y.rs"] {
        std::fs::write(dir.join(f), "").unwrap();
    }
    let doc =
        "## Map\n`src/lib.rs`\n### `src/a`\n`a/` has `x.rs`.\n### `src/b`\n`b/` has `y.rs`.\n";
    assert_eq!(unnamed(doc, &dir), vec!["b/x.rs".to_string()]);
    let doc = "## Map\n### `src/a`\n`a/<thing>.rs` each.\n";
    assert_eq!(
        unnamed(doc, &dir),
        vec![
            "lib.rs".to_string(),
            "b/".to_string(),
            "b/x.rs".to_string(),
            "b/y.rs".to_string()
        ]
    );
    let _ = std::fs::remove_dir_all(&dir);
}
