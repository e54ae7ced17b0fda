//! `imp sysid` argument handling through the real binary: bad settings are clear errors.

use std::process::Command;

fn imp(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(args)
        .output()
        .expect("run imp");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

#[test]
fn issue_5_sysid_rejects_bad_settings() {
    let dir = std::env::temp_dir().join(format!("imp-sysid-cli-{}", std::process::id()));
    let dir = dir.to_str().unwrap();
    let (code, err) = imp(&["sysid", "--stiffness=-5", "--report", dir]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("imp::sysid") && err.contains("stiffness must be positive"),
        "{err}"
    );
    assert!(err.contains("--stiffness 500,400,300"), "{err}");
    let (code, err) = imp(&["sysid", "--trial", "sideways", "--report", dir]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("static") && err.contains("step"), "{err}");
    let (code, err) = imp(&["sysid", "--stiffness", "500,abc", "--report", dir]);
    assert_eq!(code, 2, "{err}");
    for bad in ["0", "-1", "25", "NaN"] {
        let arg = format!("--step-cm={bad}");
        let (code, err) = imp(&["sysid", &arg, "--report", dir]);
        assert_eq!(code, 1, "--step-cm {bad}: {err}");
        assert!(
            err.contains("imp::sysid") && err.contains("between 0 and 20 cm"),
            "{err}"
        );
        assert!(err.contains("--step-cm 5"), "{err}");
    }
    let (code, err) = imp(&["sysid", "--plant", "wooden", "--report", dir]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("urdf") && err.contains("ideal"), "{err}");
}
