//! Shared helpers for the model tests: robot file locations and running the Python peers.
#![allow(dead_code)]

use std::path::PathBuf;

#[path = "../support/robots.rs"]
pub mod robots;
#[allow(unused_imports)]
pub use robots::{
    baxter_is_thesis, baxter_urdf, crate_dir, hpp_baxter_urdf, planar_urdf, thesis_baxter_urdf,
};
use std::process::{Command, Stdio};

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
