//! Shared helpers for the model tests: robot file locations and running the Python peers.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Stdio};

pub fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared/robots` relative to the crate root (or to the main checkout when this crate is a
/// worktree under `wt/`). Fails loudly when absent.
pub fn shared_robots() -> PathBuf {
    let candidates = [
        crate_dir().join("../shared/robots"),
        crate_dir().join("../../shared/robots"),
    ];
    for c in &candidates {
        if c.join("baxter/baxter.urdf").is_file() {
            return c.clone();
        }
    }
    panic!(
        "Baxter URDF not found at {:?}; these tests need ../shared/robots next to the crate",
        candidates
    );
}

pub fn baxter_urdf() -> PathBuf {
    shared_robots().join("baxter/baxter.urdf")
}

pub fn planar_urdf(n: usize) -> PathBuf {
    crate_dir().join(format!("tests/models/planar{n}.urdf"))
}

/// The venv's Python: `$IMP_PYTHON` or `.venv/bin/python`. Panics with setup instructions if missing.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("IMP_PYTHON") {
        return PathBuf::from(p);
    }
    let p = crate_dir().join(".venv/bin/python");
    assert!(
        p.exists(),
        "Python venv with Pinocchio not found at {}; run `bash scripts/setup.sh` (or set IMP_PYTHON)",
        p.display()
    );
    p
}

/// The cmeel prefix holding the hpp-baxter URDF installed by scripts/setup.sh.
pub fn hpp_baxter_prefix() -> PathBuf {
    let py = python();
    let venv = py
        .parent()
        .and_then(|b| b.parent())
        .map(PathBuf::from)
        .unwrap_or_else(|| crate_dir().join(".venv"));
    let lib = venv.join("lib");
    let found = std::fs::read_dir(&lib).ok().and_then(|entries| {
        entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .map(|p| p.join("site-packages/cmeel.prefix"))
            .find(|p| p.join("share/hpp-baxter/urdf/baxter.urdf").is_file())
    });
    found.unwrap_or_else(|| {
        panic!(
            "hpp-baxter URDF not found under {}/python3.*/site-packages/cmeel.prefix; run `bash scripts/setup.sh`",
            lib.display()
        )
    })
}

/// Runs `tests/peers/<script>` with `input` as JSON on stdin and parses its JSON output.
pub fn run_peer(script: &str, input: &serde_json::Value) -> serde_json::Value {
    use std::io::Write;
    let mut child = Command::new(python())
        .arg(crate_dir().join("tests/peers").join(script))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| {
            panic!("cannot run the Python peer ({e}); run `bash scripts/setup.sh`")
        });
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "peer {script} failed (run `bash scripts/setup.sh` if Pinocchio is missing):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("peer printed invalid JSON")
}

/// A deterministic pseudo-random generator (xorshift) so failures reproduce.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

pub fn mat(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

pub fn vec(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}
