//! Every diagnostic code is registered and documented: the code literals in `src/**/*.rs`
//! (`"imp::…"`, and `[imp::…]` in hand-written messages) against `check::lints::ALL` and
//! `diagnostics::codes::ALL`, and each registered code against `docs/lints.md` / `docs/errors.md`.

use imp::check::lints;
use imp::diagnostics::codes;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The codes written in `text`: `imp::` plus a kebab-case name (or `sim::` and one, as in
/// `imp::sim::diverged`), right after `"` or `[` and right before `"` or `]`.
fn codes_in(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    let mut from = 0;
    while let Some(i) = text[from..].find("imp::") {
        let start = from + i;
        from = start + 5;
        if start == 0 || !matches!(bytes[start - 1], b'"' | b'[') {
            continue;
        }
        let name: String = text[from..]
            .chars()
            .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || matches!(c, '-' | ':'))
            .collect();
        let end = from + name.len();
        let closes = matches!(bytes.get(end), Some(b'"' | b']'));
        if !name.is_empty() && closes {
            out.push(format!("imp::{name}"));
        }
    }
    out
}

/// Every code raised in `src`, with the first file it appears in.
fn raised() -> BTreeMap<String, String> {
    let mut files = Vec::new();
    rust_files(&crate_dir().join("src"), &mut files);
    let mut out = BTreeMap::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        for c in codes_in(&text) {
            out.entry(c)
                .or_insert_with(|| f.strip_prefix(crate_dir()).unwrap().display().to_string());
        }
    }
    out
}

fn registered() -> BTreeSet<&'static str> {
    let mut all = BTreeSet::new();
    for code in lints::ALL
        .iter()
        .map(|l| l.code)
        .chain(codes::ALL.iter().map(|c| c.code))
    {
        assert!(all.insert(code), "{code} is registered twice");
    }
    all
}

#[test]
fn the_scanner_finds_code_literals_only() {
    let text = r#"Diagnostic::error("imp::urdf-empty", m); eprintln!("error[imp::emit]: x"); use imp::check; "imp::check::check(s)"; "imp::sim::diverged" "#;
    assert_eq!(
        codes_in(text),
        ["imp::urdf-empty", "imp::emit", "imp::sim::diverged"]
    );
}

#[test]
fn every_raised_code_is_registered() {
    let registered = registered();
    let missing: Vec<String> = raised()
        .into_iter()
        .filter(|(c, _)| !registered.contains(c.as_str()))
        .map(|(c, f)| format!("{c} (in {f})"))
        .collect();
    assert!(
        missing.is_empty(),
        "codes raised but in neither lints::ALL nor diagnostics::codes::ALL: {missing:?}"
    );
}

#[test]
fn every_registered_code_is_raised_and_documented() {
    let raised = raised();
    let lints_md = std::fs::read_to_string(crate_dir().join("docs/lints.md")).unwrap();
    let errors_md = std::fs::read_to_string(crate_dir().join("docs/errors.md")).unwrap();
    for c in codes::ALL {
        assert!(!c.meaning.is_empty(), "{} has no meaning", c.code);
        assert!(
            raised.contains_key(c.code),
            "{} is registered but never raised",
            c.code
        );
        assert!(
            errors_md.contains(&format!("### `{}`", c.code))
                || lints_md.contains(&format!("## `{}`", c.code)),
            "{} has no entry in docs/errors.md",
            c.code
        );
    }
    for l in lints::ALL {
        assert!(raised.contains_key(l.code), "{} is never raised", l.code);
        assert!(
            lints_md.contains(&format!("## `{}`", l.code)),
            "{} has no section in docs/lints.md",
            l.code
        );
    }
}
