//! UI tests of the checker: insta snapshots of every diagnostic rendered for the fixtures in
//! `tests/ui/err`, clean fixtures in `tests/ui/ok`, the `tasks/` scripts, and `imp check` itself.

#[path = "support/robots.rs"]
mod robots;

use imp::check::lints::ALL;
use imp::check::program::{Action, ElementKind, ObjectKind};
use imp::check::{CheckOptions, CheckResult, check_with};
use imp::model::resolve::PackagePath;
use imp::span::Spanned;
use std::path::Path;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn packages() -> PackagePath {
    robots::package_path()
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
        let r = check_path(&rel, packages());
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
        match robots::baxter_variant().filter(|_| MODEL_DEPENDENT.contains(&stem.as_str())) {
            Some(variant) => insta::with_settings!({ snapshot_suffix => variant }, {
                insta::assert_snapshot!(stem, render_all(&r));
            }),
            None => insta::assert_snapshot!(stem, render_all(&r)),
        }
    }
}

/// Fixtures whose rendered diagnostics depend on the Baxter model loaded (inertia estimates,
/// frame suggestions): their snapshot is `ui__NAME.snap` for the thesis's URDF and
/// `ui__NAME@VARIANT.snap` for the Baxter `scripts/setup.sh` installs (`hpp-baxter`).
const MODEL_DEPENDENT: &[&str] = &["near-unstable", "near-unstable.joint", "unknown-frame"];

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
        let r = check_path(&rel, packages());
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
            packages: packages(),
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
    "tasks/panda_wipe.imp",
    "tasks/panda_peg.imp",
    "tasks/baxter_box_carry.imp",
];

#[test]
fn issue_2_tasks_check_clean() {
    for rel in TASKS {
        let r = check_path(rel, packages());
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
    let r = check_path("tasks/shoeshine.imp", packages());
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

use robots::run_imp as imp;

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
    let baxter = robots::baxter_urdf();
    let (code, _, err) = imp(&[
        "check",
        "--urdf",
        baxter.to_str().expect("UTF-8 path"),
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

#[test]
fn issue_2_every_construct_is_evaluated_to_si() {
    use imp::check::program::*;
    let r = check_path("tests/ui/ok/every-construct.imp", packages());
    let p = r.program.expect("program");
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
    let el = |n: &str| &p.elements[p.element_id(n).expect(n).0];
    // Scene.
    let bench = &p.objects[p.object_id("bench").expect("bench").0];
    let shoe = &p.objects[p.object_id("shoe").expect("shoe").0];
    let ObjectKind::Shoe {
        on,
        position,
        length,
        ..
    } = &shoe.kind
    else {
        panic!("shoe")
    };
    assert_eq!(*on, p.object_id("bench"));
    assert!(close(position.z, -0.20 + 0.025) && close(*length, 0.28));
    assert!(matches!(bench.kind, ObjectKind::Table { .. }));
    let ObjectKind::Cloth { size, grid, .. } =
        &p.objects[p.object_id("cloth").expect("cloth").0].kind
    else {
        panic!("cloth")
    };
    assert!(close(size[0], 0.6) && close(size[1], 0.2) && *grid == [24, 8]);
    let ObjectKind::Bar {
        between,
        mass,
        attach_phase,
        ..
    } = &p.objects[p.object_id("link").expect("link").0].kind
    else {
        panic!("bar")
    };
    assert_eq!(*between, [ArmId(0), ArmId(1)]);
    assert!(close(*mass, 0.265));
    let bolted = p.task.phases.iter().position(|ph| ph.name.node == "bolted");
    assert_eq!(*attach_phase, bolted);
    // Elements.
    let ElementKind::Cartesian(h) = &el("hold_l").kind else {
        panic!()
    };
    assert_eq!(h.damping_mode, DampingMode::Reference);
    assert!(close(h.damping[(5, 5)], 0.8) && close(h.stiffness[(1, 1)], 300.0));
    assert_eq!(el("hold_l").saturation.force, Some(LimitValue::Norm(60.0)));
    let ElementKind::Cartesian(hr) = &el("hold_r").kind else {
        panic!()
    };
    assert_eq!(hr.stiffness, h.stiffness);
    let Some(LimitValue::PerAxis(v)) = &el("firm").saturation.force else {
        panic!("per axis")
    };
    assert_eq!(v.as_slice(), &[30.0, 30.0, 50.0]);
    let ElementKind::Cartesian(f) = &el("firm").kind else {
        panic!()
    };
    assert!(close(f.stiffness[(0, 1)], 20.0) && close(f.stiffness[(3, 3)], 0.0));
    let ElementKind::Nullspace(ns) = &el("ns_p").kind else {
        panic!()
    };
    assert_eq!(ns.stiffness.nrows(), 7);
    assert!(
        matches!(&ns.method, NullspaceMethod::Projected { pinv_threshold, weight } if close(*pinv_threshold, 1e-3) && weight.nrows() == 7)
    );
    let ElementKind::Nullspace(ni) = &el("ns_i").kind else {
        panic!()
    };
    assert!(matches!(ni.method, NullspaceMethod::ImpedanceBased { ramp, .. } if close(ramp, 0.5)));
    let ElementKind::Spring(s) = &el("hands").kind else {
        panic!()
    };
    assert!(close(s.rest_length, 0.27) && close(s.stiffness, 40.0));
    assert_eq!(s.b.frame.as_deref(), Some("right_wrist"));
    let ElementKind::Wall(w) = &el("floor").kind else {
        panic!()
    };
    assert!(close(w.normal.z, 1.0) && close(w.point.z, -0.1));
    let ElementKind::Field(fi) = &el("keep_out").kind else {
        panic!()
    };
    assert!(close(fi.radius, 0.1));
    let ElementKind::InertiaShaping(i) = &el("light").kind else {
        panic!()
    };
    assert!(close(i.inertia[(3, 3)], 0.05) && close(i.impedance.stiffness[(0, 0)], 300.0));
    // Probes.
    assert!(matches!(
        p.probes[0].kind,
        ProbeKind::ContactForce {
            component: ForceComponent::Normal,
            ..
        }
    ));
    // Task.
    assert_eq!(p.task.limits.len(), 4);
    assert!(
        matches!(&p.task.limits[1].node, Limit { kind: LimitKind::JointTorque, value: LimitValue::PerAxis(v), target: LimitTarget::Arm(ArmId(0)) } if v.len() == 7)
    );
    assert!(
        matches!(&p.task.limits[3].node, Limit { kind: LimitKind::ForceRate, value: LimitValue::Norm(v), target: LimitTarget::Sum(ArmId(1)) } if close(*v, 200.0))
    );
    let phase = |n: &str| p.task.phases.iter().find(|ph| ph.name.node == n).expect(n);
    let begin = phase("begin");
    let moves: Vec<&Motion> = begin
        .actions
        .iter()
        .filter_map(|a| match &a.node {
            Action::Move { motion, .. } => Some(motion),
            _ => None,
        })
        .collect();
    let MoveTarget::To(PoseRef {
        base: RefBase::Fixed(home),
        ..
    }) = &moves[0].target
    else {
        panic!("pose")
    };
    let (_, pitch, _) = home.orientation.euler_angles();
    assert!(close(pitch, std::f64::consts::FRAC_PI_2));
    assert_eq!(moves[0].profile, Profile::MinJerk);
    assert!(matches!(moves[1].target, MoveTarget::Position(_)));
    assert_eq!(moves[1].timing, Timing::Speed(0.05));
    assert!(matches!(&moves[2].target, MoveTarget::Joints(q) if q.len() == 7));
    let route = phase("route");
    let Some(Spanned {
        node: Condition::Any(c),
        ..
    }) = &route.until
    else {
        panic!("any")
    };
    // `time > 4 s and settled(...) or time > 10 s`: `and` binds tighter.
    let Condition::All(first) = &c[0].node else {
        panic!("all")
    };
    assert!(matches!(first[0].node, Condition::Time(t) if close(t, 4.0)));
    assert!(
        matches!(first[1].node, Condition::Settled { within, speed, .. } if close(within, 0.005) && close(speed, 0.01))
    );
    assert!(matches!(c[1].node, Condition::Time(t) if close(t, 10.0)));
    assert_eq!(route.timeout, Some(12.0));
    assert!(route.actions.iter().any(|a| matches!(&a.node, Action::Move { motion: Motion { target: MoveTarget::Through(pts), .. }, .. } if pts.len() == 2)));
    assert!(
        route.actions.iter().any(
            |a| matches!(a.node, Action::Grip { close: true, after, .. } if close(after, 3.0))
        )
    );
    let reach = phase("reach");
    assert!(
        matches!(reach.actions[0].node, Action::Move { motion: Motion { target: MoveTarget::To(PoseRef { base: RefBase::ObjectPoint { index: 1, .. }, offset }), .. }, .. } if close(offset.z, 0.02))
    );
    let shake = phase("shake");
    let osc: Vec<&Oscillation> = shake
        .actions
        .iter()
        .filter_map(|a| match &a.node {
            Action::Oscillate { oscillation, .. } => Some(oscillation),
            _ => None,
        })
        .collect();
    assert!(close(osc[0].phase_offset, std::f64::consts::FRAC_PI_2) && close(osc[0].ramp, 1.0));
    assert!(close(osc[0].direction.norm(), 1.0) && close(osc[0].direction.y, osc[0].direction.z));
    assert!(shake.actions.iter().any(|a| matches!(a.node, Action::Push { force, duration, .. } if close(force.z, -50.0) && close(duration, 0.3))));
    assert!(
        shake
            .actions
            .iter()
            .any(|a| matches!(a.node, Action::Release { .. }))
    );
    assert!(
        shake
            .actions
            .iter()
            .any(|a| matches!(a.node, Action::RemoveObject { after, .. } if close(after, 3.0)))
    );
    let press = phase("press");
    assert!(press.actions.iter().any(|a| matches!(&a.node, Action::Retune { over: Some(t), gains, .. } if close(*t, 1.0) && gains.stiffness.as_ref().is_some_and(|k| close(k[(4, 4)], 8.0)))));
    assert!(p.robot.rate_hz == 1000.0);
}

#[test]
fn issue_2_frame_alternatives_pick_the_first_present_in_the_urdf() {
    let dir = std::env::temp_dir().join(format!("imp-ui-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let urdf = dir.join("two_link.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="two_link">
  <link name="base"/>
  <link name="upper"><inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="hand_link"><inertial><mass value="1"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="hand_link"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
</robot>"#,
    )
    .expect("write urdf");
    let text = "robot r = urdf(\"package://nowhere/r.urdf\") {\n    arm left = chain(base -> left_gripper | hand_link)\n}\n\
                element posture = joint(left) { stiffness [1, 1] Nm/rad  damping [0.1, 0.1] Nms/rad }\n\
                task t { phase p for 1 s { add posture } }\n";
    let r = check_with(
        text,
        &CheckOptions {
            file_name: "alt.imp".into(),
            urdf_override: Some(urdf.clone()),
            ..CheckOptions::default()
        },
    );
    assert!(r.diagnostics.is_empty(), "{}", render_all(&r));
    let p = r.program.expect("program");
    let arm = &p.robot.arms[0];
    assert_eq!(arm.tip.node, "hand_link");
    assert_eq!(arm.tip_alternatives, ["left_gripper", "hand_link"]);
    assert_eq!(arm.joints, ["shoulder", "elbow"]);
    assert_eq!(p.robot.urdf_path.as_deref(), Some(urdf.as_path()));
    // A joint vector of the wrong length for this two-joint arm is an error.
    let bad = text.replace("[1, 1] Nm/rad", "[1, 1, 1] Nm/rad");
    let r = check_with(
        &bad,
        &CheckOptions {
            file_name: "alt.imp".into(),
            urdf_override: Some(urdf),
            ..CheckOptions::default()
        },
    );
    assert!(
        r.diagnostics.iter().any(|d| d.code == "imp::wrong-length"),
        "{}",
        render_all(&r)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A malformed URDF given with `--urdf` is reported as what it is, the URDF loader's parse error
/// at its line in that file, by `imp check` and `imp run` alike, not as a model not found.
#[test]
fn issue_10_malformed_urdf_reports_its_parse_error_with_its_line() {
    let dir = std::env::temp_dir().join(format!("imp-bad-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.urdf");
    std::fs::write(
        &bad,
        "<robot name=\"r\">\n  <link name=\"a\"/>\n  <joint name=\"j\" type=\"revolute\">\n    <parent link=\"a\"/><child link=\"b\"/>\n</robot>\n",
    )
    .unwrap();
    let bad = bad.to_str().unwrap();
    for cmd in [
        vec!["check", "--urdf", bad, "tasks/hello.imp"],
        vec!["run", "--urdf", bad, "tasks/hello.imp", "--max-time", "0.1"],
    ] {
        let (code, _, err) = imp(&cmd);
        assert_eq!(code, 1, "{cmd:?}: {err}");
        assert!(err.contains("imp::urdf-parse"), "{cmd:?}: {err}");
        assert!(
            err.contains("5 │ </robot>"),
            "{cmd:?}: the line is shown: {err}"
        );
        assert!(!err.contains("could be found"), "{cmd:?}: {err}");
        assert!(!err.contains("model-not-found"), "{cmd:?}: {err}");
    }
    let (code, out, _) = imp(&[
        "check",
        "--format",
        "json",
        "--urdf",
        bad,
        "tasks/hello.imp",
    ]);
    assert_eq!(code, 1);
    let j: serde_json::Value = serde_json::from_str(&out).expect("json");
    let d = &j["diagnostics"][0];
    assert_eq!(d["code"], "imp::urdf-parse");
    assert_eq!(d["file"], bad);
    assert_eq!(d["line"], 5);
    assert!(d["help"].is_string());
    std::fs::remove_dir_all(&dir).ok();
}

/// The checker loads the same `model::Model` that compiling uses (issue 11), so a URDF that
/// parses but that the model rejects (here a revolute joint with a zero axis) is reported by
/// `imp check` with the model's own code and line, not only later by `imp compile` or `imp run`.
#[test]
fn issue_11_check_reports_a_urdf_the_model_rejects() {
    let dir = std::env::temp_dir().join(format!("imp-axis-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("zero_axis.urdf");
    std::fs::write(
        &bad,
        "<robot name=\"r\">\n  <link name=\"base\"/>\n  <link name=\"hand\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\n  <joint name=\"j\" type=\"revolute\">\n    <parent link=\"base\"/><child link=\"hand\"/><axis xyz=\"0 0 0\"/>\n  </joint>\n</robot>\n",
    )
    .unwrap();
    let text = "robot r = urdf(\"package://nowhere/r.urdf\") {\n    arm left = chain(base -> hand)\n}\n\
                element posture = joint(left) { stiffness [1] Nm/rad  damping [0.1] Nms/rad }\n\
                task t { phase p for 1 s { add posture } }\n";
    let r = check_with(
        text,
        &CheckOptions {
            file_name: "axis.imp".into(),
            urdf_override: Some(bad.clone()),
            ..CheckOptions::default()
        },
    );
    let codes: Vec<&str> = r.diagnostics.iter().map(|d| d.code.as_ref()).collect();
    assert_eq!(codes, ["imp::urdf-bad-axis"], "{}", render_all(&r));
    assert!(r.diagnostics[0].is_error());
    assert!(r.program.is_none() && r.model.is_none());
    // The same file with an axis loads, and the check hands its model on.
    std::fs::write(
        &bad,
        std::fs::read_to_string(&bad)
            .unwrap()
            .replace("0 0 0", "0 0 1"),
    )
    .unwrap();
    let r = check_with(
        text,
        &CheckOptions {
            file_name: "axis.imp".into(),
            urdf_override: Some(bad.clone()),
            ..CheckOptions::default()
        },
    );
    assert!(r.diagnostics.is_empty(), "{}", render_all(&r));
    let m = r.model.expect("the model the script was checked against");
    assert_eq!(m.path, bad);
    assert_eq!(m.num_dofs(), 1);
    assert_eq!(
        m.chain_joints("base", "hand").as_deref(),
        Some(&["j".to_string()][..])
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn issue_14_repeat_unrolls_passes_and_keeps_gotos_in_their_pass() {
    use imp::check::program::{Outcome, Trigger};
    let r = check_path("tests/ui/ok/repeat.imp", packages());
    let p = r.program.expect("program");
    let labels: Vec<String> = p
        .task
        .phases
        .iter()
        .map(|ph| match ph.pass {
            Some(k) => format!("{}#{k}", ph.name.node),
            None => ph.name.node.clone(),
        })
        .collect();
    assert_eq!(
        labels,
        [
            "home", "out#1", "back#1", "out#2", "back#2", "out#3", "back#3", "rest"
        ]
    );
    for (k, ph) in p.task.phases.iter().enumerate() {
        if ph.name.node != "out" {
            continue;
        }
        let r = &ph.reactions[0];
        assert!(matches!(r.trigger, Trigger::When(_)));
        // `goto back` from `out#k` goes to `back#k`, the next phase.
        assert_eq!(r.outcome, Outcome::Goto(k + 1), "{}", labels[k]);
    }
}

#[test]
fn issue_14_a_diagnostic_in_an_included_file_names_both_files() {
    let (code, out, _) = imp(&[
        "check",
        "--format",
        "json",
        "tests/ui/err/unknown-name.included.imp",
    ]);
    assert_eq!(code, 1);
    let j: serde_json::Value = serde_json::from_str(&out).expect("json");
    let d = &j["diagnostics"][0];
    assert_eq!(d["code"], "imp::unknown-name");
    // In the included file, at its line 2 ...
    assert_eq!(d["file"], "tests/ui/lib/unknown_gain.imp");
    assert_eq!(d["line"], 2);
    // ... with a note at the `include` of the script that brings it in (its line 5).
    let note = &d["related"][0];
    assert_eq!(
        note["file"], "tests/ui/err/unknown-name.included.imp",
        "{d}"
    );
    assert_eq!(note["line"], 5);
    assert!(
        note["message"]
            .as_str()
            .is_some_and(|m| m.contains("is included by")),
        "{note}"
    );
}
