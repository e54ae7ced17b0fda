//! `imp lsp` against a real client (issue 15): `tests/peers/lsp_client.py`, built on pygls'
//! LanguageClient and lsprotocol (from PyPI, installed by `scripts/setup.sh`), drives the
//! server over stdio on tasks/shoeshine.imp the way an editor does and fails on the first
//! expectation that does not hold.

use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn python() -> PathBuf {
    let p = std::env::var_os("IMP_PYTHON")
        .map_or_else(|| Path::new(ROOT).join(".venv/bin/python"), PathBuf::from);
    assert!(
        p.exists(),
        "Python venv not found at {}; run `bash scripts/setup.sh` (or set IMP_PYTHON)",
        p.display()
    );
    p
}

#[test]
fn issue_15_pygls_client_drives_imp_lsp_on_shoeshine() {
    let out = Command::new(python())
        .arg(Path::new(ROOT).join("tests/peers/lsp_client.py"))
        .arg(env!("CARGO_BIN_EXE_imp"))
        .arg(Path::new(ROOT).join("tasks/shoeshine.imp"))
        .output()
        .expect("run the pygls peer; run `bash scripts/setup.sh`");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "peer failed ({:?}):\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let seen: serde_json::Value = serde_json::from_str(stdout.trim()).expect("peer JSON");
    assert_eq!(seen["error"]["code"], "imp::unknown-name", "{seen}");
    assert_eq!(seen["fixed"], seen["initial"], "{seen}");
    assert!(
        seen["hover"].as_str().is_some_and(|h| h.contains("40 N/m")),
        "{seen}"
    );
    assert!(
        seen["goto_completion"]
            .as_array()
            .is_some_and(|l| l.iter().any(|x| x == "home")),
        "{seen}"
    );
}
