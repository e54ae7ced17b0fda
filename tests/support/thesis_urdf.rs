//! How the tests recognise the thesis's Baxter URDF: by the content of the file that
//! `package://baxter_description/urdf/baxter.urdf` resolves to, never by where it lives.
//!
//! Included with `#[path]` by `tests/support/robots.rs`.
#![allow(dead_code)]

use std::path::Path;

/// The URI under which the thesis's file is looked up (Rethink's `baxter_description` package).
pub const THESIS_URI: &str = "package://baxter_description/urdf/baxter.urdf";

/// Length and FNV-1a (64-bit) hash of Rethink's `baxter.urdf` from baxter_common, the version
/// whose numbers the thesis reports (frames `left_hand` / `right_hand`).
const THESIS_LEN: usize = 52_314;
const THESIS_FNV1A: u64 = 0x595e_7137_06f3_b623;

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Whether `path` holds exactly the thesis's Baxter URDF.
pub fn is_thesis_urdf(path: &Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.len() == THESIS_LEN && fnv1a(&b) == THESIS_FNV1A)
}

/// Whether `IMP_NO_SHARED=1` asks to leave the thesis's models off the search path (CI's second
/// pass, which stands in for a fresh machine).
pub fn thesis_hidden() -> bool {
    std::env::var("IMP_NO_SHARED").is_ok_and(|v| !v.is_empty() && v != "0")
}
