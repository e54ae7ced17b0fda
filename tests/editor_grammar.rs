//! The TextMate grammar (issue 15): `editors/vscode/test/tokenize.js` runs
//! `editors/vscode/syntaxes/imp.tmLanguage.json` through vscode-textmate with vscode-oniguruma
//! (VS Code's own tokenizer, from npm; `scripts/setup.sh` installs them) over
//! tasks/shoeshine.imp (with the file it includes) and checks the scopes of keywords, units, numbers, strings, comments and
//! lint codes. Skipped, saying so, only where there is no `node`. And, without node, the
//! grammar's keyword, unit and element-kind lists against `syntax::words` and the element kinds.

use imp::check::elements::KEYWORDS as KINDS;
use imp::syntax::words::{self, Category};
use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

#[test]
fn issue_15_textmate_grammar_scopes_shoeshine() {
    let node = std::env::var("IMP_NODE").unwrap_or_else(|_| "node".into());
    if Command::new(&node).arg("--version").output().is_err() {
        eprintln!(
            "SKIPPED issue_15_textmate_grammar_scopes_shoeshine: no `{node}` on PATH (set IMP_NODE)"
        );
        return;
    }
    let test_dir = Path::new(ROOT).join("editors/vscode/test");
    assert!(
        test_dir.join("node_modules/vscode-textmate").is_dir(),
        "vscode-textmate is not installed: run `bash scripts/setup.sh` (npm ci in {})",
        test_dir.display()
    );
    let out = Command::new(&node)
        .arg(test_dir.join("tokenize.js"))
        .arg(Path::new(ROOT).join("editors/vscode/syntaxes/imp.tmLanguage.json"))
        .arg(Path::new(ROOT).join("tasks/shoeshine.imp"))
        // The robot, elements and gains that shoeshine includes.
        .arg(Path::new(ROOT).join("tasks/lib/shoeshine_setup.imp"))
        .output()
        .expect("run node");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_str(stdout.trim()).expect("JSON");
    assert_eq!(r["failures"], serde_json::json!([]), "{r}");
    for scope in [
        "keyword.control.imp",
        "keyword.other.unit.imp",
        "constant.numeric.imp",
        "string.quoted.double.imp",
        "comment.line.number-sign.imp",
    ] {
        assert!(
            r["counts"][scope].as_u64().unwrap_or(0) > 0,
            "no {scope}: {r}"
        );
    }
}

/// The alternatives of every group `(a|b|c)` or `(?:a|b|c)` in `regex` whose alternatives are
/// all plain words.
fn word_groups(regex: &str) -> Vec<BTreeSet<String>> {
    let mut out = Vec::new();
    for (i, _) in regex.match_indices('(') {
        let rest = regex[i + 1..].strip_prefix("?:").unwrap_or(&regex[i + 1..]);
        let Some(end) = rest.find(')') else { continue };
        let alts: Vec<&str> = rest[..end].split('|').collect();
        let plain =
            |a: &&str| !a.is_empty() && a.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if alts.len() > 1 && alts.iter().all(plain) {
            out.push(alts.iter().map(|a| a.to_string()).collect());
        }
    }
    out
}

fn compare(what: &str, grammar: &BTreeSet<String>, table: &BTreeSet<String>) -> Vec<String> {
    let missing: Vec<_> = table.difference(grammar).collect();
    let extra: Vec<_> = grammar.difference(table).collect();
    let mut out = Vec::new();
    if !missing.is_empty() {
        out.push(format!(
            "{what}: missing from the TextMate grammar: {missing:?}"
        ));
    }
    if !extra.is_empty() {
        out.push(format!(
            "{what}: in the TextMate grammar, not in the table: {extra:?}"
        ));
    }
    out
}

/// The TextMate grammar cannot import `syntax::words`: its keyword, unit and element-kind
/// regexes are held to the table (and to `check::elements::KEYWORDS`) here.
#[test]
fn textmate_grammar_words_match_the_table() {
    let path = Path::new(ROOT).join("editors/vscode/syntaxes/imp.tmLanguage.json");
    let g: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("read")).expect("JSON");
    let regex = |name: &str| {
        g["repository"][name]["match"]
            .as_str()
            .unwrap_or_else(|| panic!("no repository.{name}.match"))
            .to_string()
    };
    let keywords: BTreeSet<String> = words::keywords().map(|w| w.text.to_string()).collect();
    let units: BTreeSet<String> = words::of(Category::Unit).map(String::from).collect();
    let kinds: BTreeSet<String> = KINDS.iter().map(|k| k.to_string()).collect();
    let one_group = |name: &str| {
        let groups = word_groups(&regex(name));
        assert_eq!(groups.len(), 1, "{name}: {groups:?}");
        groups[0].clone()
    };
    let mut problems = compare("keywords", &one_group("keyword"), &keywords);
    problems.extend(compare("element kinds", &one_group("element-kind"), &kinds));
    for name in ["quantity", "vector-unit"] {
        let groups = word_groups(&regex(name));
        assert!(!groups.is_empty(), "{name}: no unit group");
        for gr in groups {
            problems.extend(compare(&format!("{name} units"), &gr, &units));
        }
    }
    let declared = one_group("declaration");
    let unknown: Vec<_> = declared.difference(&keywords).collect();
    if !unknown.is_empty() {
        problems.push(format!("declaration: not keywords: {unknown:?}"));
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
