//! The TextMate grammar (issue 15): `editors/vscode/test/tokenize.js` runs
//! `editors/vscode/syntaxes/imp.tmLanguage.json` through vscode-textmate with vscode-oniguruma
//! (VS Code's own tokenizer, from npm; `scripts/setup.sh` installs them) over
//! tasks/shoeshine.imp (with the file it includes) and checks the scopes of keywords, units, numbers, strings, comments and
//! lint codes. Skipped, saying so, only where there is no `node`.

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
