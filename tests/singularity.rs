//! Manipulation into a singularity (issue 5, thesis Ch. 5.1): `tasks/singularity.imp` drives the
//! left arm (twice, under two joint impedances) and then the bolted closed chain 17 cm past the
//! workspace edge and back; every leg ends the same way on every run, and in the closed chain
//! and under the free-space joint impedance the joints come back to where they started.
#![cfg(feature = "sim")]

#[path = "support/robots.rs"]
mod robots;

use imp::experiments::singularity::{SingularityResult, run_singularity};
use std::path::PathBuf;

fn run(tag: &str) -> SingularityResult {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let urdf = robots::baxter_urdf();
    let dir = std::env::temp_dir().join(format!("imp-singularity-{}-{tag}", std::process::id()));
    run_singularity(&root.join("tasks/singularity.imp"), &dir, Some(urdf))
        .unwrap_or_else(|d| panic!("singularity run failed: {}", d.render(100)))
}

#[test]
fn issue_5_closed_chain_returns_to_q0_deterministically() {
    let a = run("a");
    eprintln!("{a:#?}");
    assert!(!a.safe_stop);
    for leg in [&a.single, &a.single_free, &a.chain] {
        // x0 goes 17 cm past the edge; the hand stops at the edge and the Jacobian degenerates.
        assert!(leg.max_x0[0] > leg.max_x[0] + 0.12, "{leg:?}");
        assert!(leg.peak_cond[0] > 100.0, "{leg:?}");
    }
    // Both hands reach the edge together in the closed chain, and all joints come back.
    assert!(
        (a.chain.max_x[0] - a.chain.max_x[1]).abs() < 0.01,
        "{:?}",
        a.chain
    );
    for e in a.chain.joint_error {
        assert!(e < 0.01, "closed-chain joint error {e} rad");
    }
    // The untouched right arm stays put while the left arm goes alone.
    assert!(a.single.joint_error[1] < 0.01, "{:?}", a.single);
    assert!(a.single_free.joint_error[1] < 0.01, "{:?}", a.single_free);
    // With the free-space joint impedance (5.3-5.4) the single arm comes back too. (With the
    // sysid gains (4.14) it comes back folded the other way; see docs/reproduction.md.)
    for e in a.single_free.joint_error {
        assert!(e < 0.01, "single-arm (5.3) joint error {e} rad");
    }
    let b = run("b");
    assert_eq!(
        a.final_q, b.final_q,
        "two runs of the same script and seed differ"
    );
    assert_eq!(a.chain, b.chain);
    assert_eq!(a.single, b.single);
    assert_eq!(a.single_free, b.single_free);
}
