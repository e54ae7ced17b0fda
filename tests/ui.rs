//! UI tests of the checker: insta snapshots of every diagnostic rendered for the fixtures in
//! `tests/ui/err`, clean fixtures in `tests/ui/ok`, the `tasks/` scripts, and `imp check` itself.

use imp::check::lints::ALL;
use imp::check::program::{Action, ElementKind, ObjectKind};
use imp::check::{CheckOptions, CheckResult, check_with};
use imp::model::resolve::PackagePath;
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn robots() -> PackagePath {
    PackagePath {
        ros_package_path: vec![PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/robots"
        ))],
        ament_prefix_path: Vec::new(),
    }
}

fn check_path(rel: &str, packages: PackagePath) -> CheckResult {
    let path = Path::new(ROOT).join(rel);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{rel}: {e}"));
    check_with(
        &text,
        &CheckOptions {
            file_name: rel.to_string(),
            packages,
            base_dir: path.parent().map(Path::to_path_buf),
            ..CheckOptions::default()
        },
    )
}

fn fixtures(dir: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(Path::new(ROOT).join(dir))
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".imp"))
        .map(|n| format!("{dir}/{n}"))
        .collect();
    v.sort();
    v
}

fn render_all(r: &CheckResult) -> String {
    r.diagnostics
        .iter()
        .map(|d| d.render(100))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn issue_2_err_fixtures_match_snapshots() {
    let files = fixtures("tests/ui/err");
    assert!(
        files.len() >= ALL.len(),
        "expected one err fixture per lint"
    );
    for rel in files {
        let r = check_path(&rel, robots());
        let stem = Path::new(&rel)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default()
            .to_string();
        // `CODE.imp` or `CODE.variant.imp`.
        let code = format!("imp::{}", stem.split('.').next().unwrap_or_default());
        assert!(
            r.diagnostics.iter().any(|d| d.code == code),
            "{rel} does not produce {code}:\n{}",
            render_all(&r)
        );
        for d in &r.diagnostics {
            let span = d.primary_span().expect("every diagnostic has a span");
            let len = d.source.as_ref().map_or(0, |s| s.text.len());
            assert!(
                span.end as usize <= len,
                "{rel}: span {span:?} outside the file"
            );
        }
        insta::assert_snapshot!(stem, render_all(&r));
    }
}

#[test]
fn issue_2_every_lint_has_an_err_fixture() {
    for l in ALL {
        let name = l.code.trim_start_matches("imp::");
        let p = Path::new(ROOT).join(format!("tests/ui/err/{name}.imp"));
        assert!(p.is_file(), "no fixture {} for {}", p.display(), l.code);
    }
}

#[test]
fn issue_2_ok_fixtures_are_clean() {
    for rel in fixtures("tests/ui/ok") {
        let r = check_path(&rel, robots());
        assert!(r.diagnostics.is_empty(), "{rel}:\n{}", render_all(&r));
        assert!(r.program.is_some(), "{rel}: no program");
    }
}

#[test]
fn issue_2_allow_comment_silences_only_the_named_warning() {
    let text = std::fs::read_to_string(Path::new(ROOT).join("tests/ui/ok/suppressed.imp"))
        .expect("fixture");
    let without: String = text
        .lines()
        .filter(|l| !l.contains("allow("))
        .map(|l| format!("{l}\n"))
        .collect();
    let r = check_with(
        &without,
        &CheckOptions {
            file_name: "suppressed.imp".into(),
            packages: robots(),
            ..CheckOptions::default()
        },
    );
    let codes: Vec<&str> = r.diagnostics.iter().map(|d| d.code.as_ref()).collect();
    assert!(codes.contains(&"imp::gain-jump"), "{codes:?}");
    assert!(codes.contains(&"imp::endless-phase"), "{codes:?}");
}

const TASKS: &[&str] = &[
    "tasks/hello.imp",
    "tasks/shoeshine.imp",
    "tasks/shoeshine_disturbed.imp",
    "tasks/sysid_static.imp",
    "tasks/sysid_step.imp",
    "tasks/singularity.imp",
];

#[test]
fn issue_2_tasks_check_clean() {
    for rel in TASKS {
        let r = check_path(rel, robots());
        assert!(r.diagnostics.is_empty(), "{rel}:\n{}", render_all(&r));
        let p = r.program.expect("program");
        assert!(p.robot.urdf_path.is_some(), "{rel}: URDF not loaded");
        for arm in &p.robot.arms {
            assert_eq!(arm.joints.len(), 7, "{rel}: arm {}", arm.name.node);
        }
    }
}

#[test]
fn issue_2_tasks_without_model_only_warn() {
    for rel in TASKS {
        let r = check_path(rel, PackagePath::default());
        assert!(!r.diagnostics.is_empty());
        for d in &r.diagnostics {
            assert_eq!(d.code, "imp::model-not-found", "{rel}:\n{}", render_all(&r));
            assert!(!d.is_error());
        }
        assert!(r.program.is_some());
    }
}

#[test]
fn issue_2_shoeshine_has_the_thesis_numbers() {
    let r = check_path("tasks/shoeshine.imp", robots());
    let p = r.program.expect("program");
    let el = |n: &str| {
        p.elements
            .iter()
            .position(|e| e.name.node == n)
            .unwrap_or_else(|| panic!("no element {n}"))
    };
    let ElementKind::Cartesian(hold) = &p.elements[el("hold_l")].kind else {
        panic!("hold_l is Cartesian")
    };
    let k: Vec<f64> = (0..6).map(|i| hold.stiffness[(i, i)]).collect();
    assert_eq!(k, [500.0, 300.0, 500.0, 5.0, 5.0, 5.0]);
    assert_eq!(
        hold.damping_mode,
        imp::check::program::DampingMode::Reference
    );
    let ElementKind::Cartesian(t) = &p.elements[el("tension_l")].kind else {
        panic!("tension_l is Cartesian")
    };
    assert_eq!(t.stiffness[(1, 1)], 40.0);
    assert_eq!(t.stiffness[(3, 3)], 0.0);
    let buff = p
        .task
        .phases
        .iter()
        .find(|ph| ph.name.node == "buff")
        .expect("phase buff");
    assert!(buff.duration.unwrap_or(0.0) >= 20.0);
    let osc = buff
        .actions
        .iter()
        .find_map(|a| match &a.node {
            Action::Oscillate { oscillation, .. } => Some(oscillation.clone()),
            _ => None,
        })
        .expect("an oscillation");
    assert!((osc.frequency - 1.25).abs() < 1e-12);
    assert!((osc.amplitude - 0.07).abs() < 1e-12);
    let a = 85f64.to_radians();
    assert!((osc.direction - nalgebra::Vector3::new(0.0, a.cos(), a.sin())).norm() < 1e-12);
    let names: Vec<&str> = p.probes.iter().map(|p| p.name.node.as_str()).collect();
    for n in ["shoe_normal_force", "cloth_tension", "stroke"] {
        assert!(names.contains(&n), "probe {n}");
    }
    let tension_moves = p
        .task
        .phases
        .iter()
        .flat_map(|ph| &ph.actions)
        .filter(|a| matches!(&a.node, Action::Move { element, .. } if element.0 == el("tension_l")))
        .count();
    assert_eq!(tension_moves, 1);
    assert!(
        p.objects
            .iter()
            .any(|o| matches!(o.kind, ObjectKind::Cloth { .. }))
    );
}

fn imp(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(args)
        .current_dir(ROOT)
        .env(
            "ROS_PACKAGE_PATH",
            concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/robots"),
        )
        .env_remove("AMENT_PREFIX_PATH")
        .output()
        .expect("run imp");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn issue_2_imp_check_exit_codes_and_json() {
    let (code, _, err) = imp(&["check", "tasks/hello.imp", "tasks/shoeshine.imp"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = imp(&["check", "tests/ui/err/gain-jump.imp"]);
    assert_eq!(code, 0, "warnings only: {err}");
    assert!(err.contains("imp::gain-jump"), "{err}");
    let (code, out, _) = imp(&[
        "check",
        "--format",
        "json",
        "tests/ui/err/unit-mismatch.imp",
    ]);
    assert_eq!(code, 1);
    let j: serde_json::Value = serde_json::from_str(&out).expect("json");
    let d = &j["diagnostics"][0];
    for key in [
        "code", "severity", "message", "file", "line", "column", "span", "help",
    ] {
        assert!(d.get(key).is_some(), "missing {key} in {d}");
    }
    assert_eq!(d["file"], "tests/ui/err/unit-mismatch.imp");
    assert!(d["span"]["offset"].is_u64() && d["span"]["length"].is_u64());
    let (code, _, err) = imp(&[
        "check",
        "--urdf",
        "../shared/robots/baxter/baxter.urdf",
        "tasks/singularity.imp",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
    let (code, _, _) = imp(&["check", "--urdf", "no/such.urdf", "tasks/hello.imp"]);
    assert_eq!(code, 2);
    let (code, _, _) = imp(&["check", "no/such/file.imp"]);
    assert_eq!(code, 2);
    let (code, _, _) = imp(&["check"]);
    assert_eq!(code, 2);
    let (code, _, _) = imp(&["check", "--format", "yaml", "tasks/hello.imp"]);
    assert_eq!(code, 2);
}

#[test]
fn issue_2_without_model_the_first_joint_vector_sets_the_dof() {
    let r = check_path("tasks/shoeshine.imp", PackagePath::default());
    let p = r.program.expect("program");
    for arm in &p.robot.arms {
        assert!(arm.joints.is_empty());
        assert_eq!(arm.num_dof, 7, "arm {}", arm.name.node);
    }
    assert!(p.robot.urdf_path.is_none());
    assert_eq!(p.robot.urdf_candidates.len(), 2);
}
