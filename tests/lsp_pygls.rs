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

/// Semantic tokens under pytest-lsp (`tests/peers/test_lsp_semantic_tokens.py`, installed by
/// `scripts/setup.sh`): for the recorded capabilities of Neovim 0.10, Emacs 29.1's eglot and
/// VS Code 1.65, the full and range requests decoded with the server's legend, given tokens at
/// given positions of tasks/shoeshine.imp, and the token types against those each editor
/// declares. The range test is skipped for the editors that do not ask for ranges (Neovim,
/// eglot), the types test for the one that declares no semantic tokens (eglot 29.1).
#[test]
fn pytest_lsp_semantic_tokens_for_three_editors() {
    let py = python();
    let has = Command::new(&py)
        .args(["-c", "import pytest_lsp"])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        has,
        "pytest-lsp is not installed in {}: run `bash scripts/setup.sh`",
        py.display()
    );
    let out = Command::new(&py)
        .args(["-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider"])
        .args(["-o", "asyncio_default_fixture_loop_scope=function"])
        .arg(Path::new(ROOT).join("tests/peers/test_lsp_semantic_tokens.py"))
        .env("IMP_BINARY", env!("CARGO_BIN_EXE_imp"))
        .env("IMP_SCRIPT", Path::new(ROOT).join("tasks/shoeshine.imp"))
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .current_dir(Path::new(ROOT).join("tests/peers"))
        .output()
        .expect("run pytest");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "pytest failed ({:?}):\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("6 passed, 3 skipped"), "{stdout}");
}
