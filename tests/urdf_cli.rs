//! `imp urdf` against Pinocchio (the suggested start pose's tip, the total mass), its errors,
//! `.xacro` descriptions expanded by the PyPI xacro with imp's package lookup, and
//! `imp completions`.

#[path = "model_support/mod.rs"]
mod model_support;

use model_support::{python, robots, run_peer};
use std::path::{Path, PathBuf};
use std::process::Command;

fn imp_with(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_imp"));
    robots::apply_env(&mut cmd)
        .env("IMP_PYTHON", python())
        .args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("imp runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn imp(args: &[&str]) -> (i32, String, String) {
    imp_with(args, &[])
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("imp-urdf-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn urdf_survey_matches_pinocchio_on_the_ur5() {
    let (code, out, err) = imp(&["urdf", robots::UR5_URI, "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let s: serde_json::Value = serde_json::from_str(&out).unwrap();
    let joints = s["joints"].as_array().unwrap();
    let movable: Vec<&str> = joints
        .iter()
        .filter(|j| j["type"] != "fixed")
        .map(|j| j["name"].as_str().unwrap())
        .collect();
    assert_eq!(movable.len(), 6, "{movable:?}");
    let chain = s["chains"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["tip"] == "tool0")
        .expect("a chain to tool0");
    assert_eq!(chain["dofs"], 6);
    let start = &chain["start"];
    let q: Vec<f64> = start["q"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    // Inside the limits, in the middle 70% of each range, and well-conditioned.
    for (name, v) in chain["joints"].as_array().unwrap().iter().zip(&q) {
        let j = joints.iter().find(|j| j["name"] == *name).unwrap();
        let (lo, hi) = (j["lower"].as_f64().unwrap(), j["upper"].as_f64().unwrap());
        assert!(
            *v >= lo + 0.149 * (hi - lo) && *v <= hi - 0.149 * (hi - lo),
            "{name} = {v} in [{lo}, {hi}]"
        );
    }
    let cond = start["condition"].as_f64().unwrap();
    assert!(cond.is_finite() && cond < 50.0, "condition {cond}");
    assert_eq!(start["tip_down"], true);
    // The tip pose imp prints is Pinocchio's forward kinematics at that q.
    let file = s["file"].as_str().unwrap();
    let peer = run_peer(
        "pinocchio_model.py",
        &serde_json::json!({
            "urdf": file, "dof_names": chain["joints"], "frames": ["tool0"], "configs": [q],
        }),
    );
    let t = &peer["configs"][0]["frames"]["tool0"]["translation"];
    for i in 0..3 {
        let (a, b) = (
            start["tip_position"][i].as_f64().unwrap(),
            t[i].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 1e-9, "axis {i}: imp {a}, Pinocchio {b}");
    }
    let mass = Command::new(python())
        .args([
            "-c",
            // Every body's mass, the universe's too (the links fixed to the root, which
            // computeTotalMass leaves out).
            "import sys, pinocchio as pin; m = pin.buildModelFromUrdf(sys.argv[1]); \
             print(sum(i.mass for i in m.inertias))",
            file,
        ])
        .output()
        .unwrap();
    let pin_mass: f64 = String::from_utf8_lossy(&mass.stdout)
        .trim()
        .parse()
        .unwrap();
    let ours = s["total_mass"].as_f64().unwrap();
    assert!(
        (ours - pin_mass).abs() < 1e-9,
        "imp {ours}, Pinocchio {pin_mass}"
    );
}

#[test]
fn urdf_prints_the_tree_joints_links_and_chains() {
    let (code, out, err) = imp(&["urdf", robots::PANDA_URI]);
    assert_eq!(code, 0, "{err}");
    for want in [
        "tree",
        "panda_joint4",
        "-3.072",
        "movable joints",
        "links (mass, collision shapes)",
        "panda_link0 -> panda_hand_tcp: 7 DOF",
        "start a = [",
        "pointing down",
        "total mass",
    ] {
        assert!(out.contains(want), "missing `{want}` in:\n{out}");
    }
}

#[test]
fn urdf_errors_are_reported_as_imp_check_reports_them() {
    let dir = scratch("bad");
    let bad = dir.join("bad.urdf");
    std::fs::write(
        &bad,
        "<robot name='r'><link name='a'/><joint name='j' type='revolute'>",
    )
    .unwrap();
    let (code, _, err) = imp(&["urdf", bad.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("imp::urdf-parse"), "{err}");
    let (code, _, err) = imp(&["urdf", "package://no_such_package/x.urdf"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("imp::urdf-not-found") && err.contains("help"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A ROS package `imp_xacro_arm` under `root`: a two-link arm in xacro whose links take a
/// `prefix` argument, whose upper link's length is an argument, and whose macros come from
/// `$(find imp_xacro_arm)` and from a `package://` include.
fn xacro_package(root: &Path) -> PathBuf {
    let pkg = root.join("src/imp_xacro_arm");
    std::fs::create_dir_all(pkg.join("urdf")).unwrap();
    std::fs::write(
        pkg.join("package.xml"),
        "<package format='3'><name>imp_xacro_arm</name></package>",
    )
    .unwrap();
    std::fs::write(
        pkg.join("urdf/link.xacro"),
        r#"<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="box_link" params="name mass length">
    <link name="${name}">
      <inertial><origin xyz="0 0 ${length/2}"/><mass value="${mass}"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial>
      <collision><origin xyz="0 0 ${length/2}"/><geometry><box size="0.05 0.05 ${length}"/></geometry></collision>
    </link>
  </xacro:macro>
</robot>"#,
    )
    .unwrap();
    std::fs::write(
        pkg.join("urdf/joint.xacro"),
        r#"<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="hinge" params="name parent child z">
    <joint name="${name}" type="revolute"><parent link="${parent}"/><child link="${child}"/>
      <origin xyz="0 0 ${z}"/><axis xyz="0 1 0"/>
      <limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  </xacro:macro>
</robot>"#,
    )
    .unwrap();
    let arm = pkg.join("urdf/arm.urdf.xacro");
    std::fs::write(
        &arm,
        r#"<?xml version="1.0"?>
<robot name="xacro_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="prefix" default=""/>
  <xacro:arg name="upper" default="0.4"/>
  <xacro:property name="p" value="$(arg prefix)"/>
  <xacro:include filename="$(find imp_xacro_arm)/urdf/link.xacro"/>
  <xacro:include filename="package://imp_xacro_arm/urdf/joint.xacro"/>
  <link name="${p}base"/>
  <xacro:box_link name="${p}upper" mass="2" length="$(arg upper)"/>
  <xacro:box_link name="${p}lower" mass="1" length="0.3"/>
  <link name="${p}tip"/>
  <xacro:hinge name="${p}shoulder" parent="${p}base" child="${p}upper" z="0.1"/>
  <xacro:hinge name="${p}elbow" parent="${p}upper" child="${p}lower" z="$(arg upper)"/>
  <joint name="${p}tip_joint" type="fixed"><parent link="${p}lower"/><child link="${p}tip"/>
    <origin xyz="0 0 0.3"/></joint>
</robot>"#,
    )
    .unwrap();
    arm
}

#[test]
fn xacro_descriptions_expand_with_args_find_and_package_includes() {
    let root = scratch("xacro");
    xacro_package(&root);
    let path = std::env::join_paths(
        std::iter::once(root.clone()).chain(robots::package_path().ros_package_path),
    )
    .unwrap();
    let path = path.to_str().unwrap();
    let env = [("ROS_PACKAGE_PATH", path)];
    let uri = "package://imp_xacro_arm/urdf/arm.urdf.xacro";
    let (code, out, err) = imp_with(
        &[
            "urdf",
            uri,
            "--format",
            "json",
            "--xacro-arg",
            "prefix:=left_",
            "--xacro-arg",
            "upper:=0.5",
        ],
        &env,
    );
    assert_eq!(code, 0, "{err}");
    let s: serde_json::Value = serde_json::from_str(&out).unwrap();
    let chain = s["chains"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["tip"] == "left_tip")
        .unwrap_or_else(|| panic!("no left_tip chain: {s:#}"));
    assert_eq!(
        chain["joints"],
        serde_json::json!(["left_shoulder", "left_elbow"])
    );
    assert!((s["total_mass"].as_f64().unwrap() - 3.0).abs() < 1e-12);
    // A script names the xacro file and gives its arguments in the robot block.
    let script = root.join("arm.imp");
    std::fs::write(
        &script,
        format!(
            r#"robot bot = urdf("{uri}") {{
    xacro_args "prefix:=left_ upper:=0.5"
    arm a = chain(left_base -> left_tip)
    start a = [0.5, 0.8] rad
}}
element hold = joint(a) {{ stiffness 20 Nm/rad  damping 2 Nms/rad  reference start }}
task t {{ phase hold for 0.2 s {{ add hold }} }}
"#
        ),
    )
    .unwrap();
    let s = script.to_str().unwrap();
    let (code, _, err) = imp_with(&["check", s], &env);
    assert_eq!(code, 0, "{err}");
    let report = root.join("report");
    let (code, _, err) = imp_with(&["run", s, "--report", report.to_str().unwrap()], &env);
    assert_eq!(code, 0, "{err}");
    let trace = std::fs::read_to_string(report.join("trace.csv")).unwrap();
    assert!(
        trace.lines().next().unwrap().contains("q.left_elbow"),
        "{trace}"
    );
    // Without the block's arguments the links are unprefixed, and the chain is not found.
    let (code, _, err) = imp_with(&["check", s, "--xacro-arg", "prefix:="], &env);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("imp::unknown-frame"), "{err}");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn xacro_problems_are_clear_errors() {
    let root = scratch("xacro-bad");
    let arm = xacro_package(&root);
    let a = arm.to_str().unwrap();
    let ros = root.to_str().unwrap();
    // A package the xacro needs is not on the search path.
    let (code, _, err) = imp_with(&["urdf", a], &[("ROS_PACKAGE_PATH", "/nonexistent")]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("imp::xacro-failed") && err.contains("imp_xacro_arm"),
        "{err}"
    );
    // xacro's own message for an error in the file.
    let broken = arm.with_file_name("broken.urdf.xacro");
    let text = std::fs::read_to_string(&arm).unwrap().replace(
        "$(arg upper)\"/>\n  <xacro:box_link name=\"${p}lower\"",
        "$(arg nope)\"/>\n  <xacro:box_link name=\"${p}lower\"",
    );
    std::fs::write(&broken, text).unwrap();
    let (code, _, err) = imp_with(
        &["urdf", broken.to_str().unwrap()],
        &[("ROS_PACKAGE_PATH", ros)],
    );
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("imp::xacro-failed") && err.contains("nope"),
        "{err}"
    );
    // A Python without the xacro package, and one that cannot start.
    let bare = root.join("bare-python");
    std::fs::write(
        &bare,
        format!("#!/bin/sh\nexec {} -I -S \"$@\"\n", python().display()),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&bare, std::fs::Permissions::from_mode(0o755)).unwrap();
    for py in [bare.to_str().unwrap(), "/nonexistent/python3"] {
        let (code, _, err) = imp_with(
            &["urdf", a, "--width", "400"],
            &[("ROS_PACKAGE_PATH", ros), ("IMP_PYTHON", py)],
        );
        assert_eq!(code, 1, "{err}");
        assert!(
            err.contains("imp::xacro-missing") && err.contains("pip install xacro"),
            "{py}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn completions_for_bash_zsh_and_fish() {
    let dir = scratch("completions");
    let (code, bash, err) = imp(&["completions", "bash"]);
    assert_eq!(code, 0, "{err}");
    let file = dir.join("imp.bash");
    std::fs::write(&file, &bash).unwrap();
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "source {} && complete -p imp && COMP_WORDS=(imp ur) && COMP_CWORD=1 \
             && _imp imp ur imp && printf '%s\\n' \"${{COMPREPLY[@]}}\"",
            file.display()
        ))
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(said.contains("-F _imp imp"), "{said}");
    assert_eq!(said.lines().last(), Some("urdf"), "{said}");
    let (code, zsh, _) = imp(&["completions", "zsh"]);
    assert_eq!(code, 0);
    assert!(
        zsh.starts_with("#compdef imp") && zsh.contains("'new:"),
        "{zsh}"
    );
    let (code, fish, _) = imp(&["completions", "fish"]);
    assert_eq!(code, 0);
    assert!(
        fish.contains("complete -c imp") && fish.contains("urdf"),
        "{fish}"
    );
    let (code, _, err) = imp(&["completions", "tcsh"]);
    assert_eq!(code, 2, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
