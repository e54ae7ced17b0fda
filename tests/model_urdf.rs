//! URDF loading: real-world files (Baxter, hpp-baxter with mimic gripper fingers), the merged
//! tree, and a clear `imp::urdf-*` diagnostic with a span for every kind of bad file.

mod model_support;

use imp::model::resolve::PackagePath;
use imp::model::{Data, JointKind, LoadOptions, Model, calc_forward_kinematics};
use model_support::*;

fn err(text: &str) -> imp::diagnostics::Diagnostic {
    match Model::from_urdf_str(text, "bad.urdf") {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(d) => d,
    }
}

/// The diagnostic's primary span covers `needle` (or a tag containing it).
fn span_text(d: &imp::diagnostics::Diagnostic) -> String {
    let src = d.source.as_ref().expect("diagnostic has the URDF text");
    let sp = d.primary_span().expect("diagnostic has a span");
    src.text[sp.range()].to_string()
}

const TWO_LINKS: &str = r#"<robot name="r">
  <link name="a"/>
  <link name="b"/>
  <joint name="j" type="revolute">
    <parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="3" velocity="1"/>
  </joint>
</robot>"#;

#[test]
fn issue_3_baxter_tree_has_fifteen_dofs_and_every_link_as_frame() {
    let path = baxter_urdf();
    let model = Model::from_urdf_file(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let robot = urdf_rs::read_from_string(&text).unwrap();
    // Every moving joint without a <mimic> is a degree of freedom: the thesis's file has 15
    // (head pan, two 7-joint arms); hpp-baxter adds one prismatic finger per gripper.
    let moving = robot
        .joints
        .iter()
        .filter(|j| !matches!(j.joint_type, urdf_rs::JointType::Fixed) && j.mimic.is_none())
        .count();
    assert_eq!(model.num_dofs(), moving, "{:?}", model.dof_names());
    if baxter_is_thesis() {
        assert_eq!(model.num_dofs(), 15, "{:?}", model.dof_names());
    }
    assert_eq!(model.frames().len(), robot.links.len());
    for l in &robot.links {
        assert!(
            model.frame_id(&l.name).is_some(),
            "missing frame {}",
            l.name
        );
    }
    let s0 = model.find_dof("left_s0").unwrap();
    let lim = model.dof_limits(s0);
    let urdf_s0 = robot.joints.iter().find(|j| j.name == "left_s0").unwrap();
    assert_eq!(
        lim.damping,
        urdf_s0.dynamics.as_ref().map_or(0.0, |d| d.damping)
    );
    assert_eq!(lim.effort, urdf_s0.limit.effort);
    assert_eq!(lim.lower, urdf_s0.limit.lower);
    if baxter_is_thesis() {
        assert_eq!(lim.damping, 0.7);
        assert_eq!(lim.effort, 50.0);
        assert_eq!(lim.lower, -1.70167993878);
    }
    let chain = model.chain("torso", "left_gripper").unwrap();
    assert_eq!(
        chain.dof_names(&model),
        [
            "left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"
        ]
    );
}

#[test]
fn issue_3_package_uri_loads_baxter() {
    // Whichever Baxter the tests have, laid out as a ROS 1 package of its own.
    let src = baxter_urdf();
    let root = robots::temp_ros_package("baxter_description", &src);
    let pp = PackagePath {
        ros_package_path: vec![root.clone()],
        ament_prefix_path: vec![],
    };
    let model = Model::from_uri("package://baxter_description/urdf/baxter.urdf", &pp).unwrap();
    let direct = Model::from_urdf_file(&src).unwrap();
    assert_eq!(model.num_dofs(), direct.num_dofs());
    assert!(model.num_dofs() >= 15, "{}", model.num_dofs());
    std::fs::remove_dir_all(root).ok();
}

#[test]
fn issue_3_hpp_baxter_loads_with_mimic_fingers_as_dependent_coordinates() {
    let pp = robots::package_path();
    let model = Model::from_uri("package://hpp-baxter/urdf/baxter.urdf", &pp).unwrap();
    assert!(model.has_mimic());
    for f in [
        "left_hand_link",
        "right_hand_link",
        "left_gripper",
        "right_gripper",
    ] {
        model.find_frame(f).unwrap();
    }
    let mimic = model
        .joints()
        .iter()
        .find(|j| j.name == "l_gripper_r_finger_joint")
        .unwrap();
    assert!(matches!(mimic.kind, JointKind::Prismatic { .. }));
    let m = mimic.mimic.expect("r finger mimics l finger");
    assert_eq!(model.dof_names()[m.dof], "l_gripper_l_finger_joint");
    assert_eq!(m.multiplier, -1.0);
    let e = model.find_dof("l_gripper_r_finger_joint").unwrap_err();
    assert!(e.message.contains("mimic"), "{}", e.message);
    // Opening the master finger moves the two finger frames apart symmetrically.
    let mut data = Data::new(&model);
    let mut q = vec![0.0; model.num_dofs()];
    calc_forward_kinematics(&model, &mut data, &q);
    let l = model.find_frame("l_gripper_l_finger").unwrap();
    let r = model.find_frame("l_gripper_r_finger").unwrap();
    let gap = |data: &Data| {
        data.frame_placement(l).translation.vector - data.frame_placement(r).translation.vector
    };
    let g0 = gap(&data);
    q[m.dof] = 0.01;
    calc_forward_kinematics(&model, &mut data, &q);
    let g1 = gap(&data);
    // Each finger moved 1 cm along the same axis in opposite directions.
    assert!(
        ((g1 - g0).norm() - 0.02).abs() < 1e-12,
        "relative motion {}",
        (g1 - g0).norm()
    );
}

#[test]
fn issue_3_fixed_links_merge_into_their_body() {
    let text = r#"<robot name="r">
  <link name="a"/>
  <link name="b"><inertial><origin xyz="1 0 0"/><mass value="2"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <link name="c"><inertial><origin xyz="0 0 0"/><mass value="2"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 2"/></joint>
  <joint name="f" type="fixed"><origin xyz="3 0 0"/><parent link="b"/><child link="c"/></joint>
</robot>"#;
    let model = Model::from_urdf_str(text, "t.urdf").unwrap();
    assert_eq!(model.num_dofs(), 1);
    assert_eq!(model.num_bodies(), 2);
    let inertia = model.body_inertia(imp::model::BodyId(1));
    assert_eq!(inertia.mass, 4.0);
    assert!((inertia.com.x - 2.0).abs() < 1e-15);
    let lim = model.dof_limits(0);
    assert!(lim.lower.is_infinite() && lim.upper.is_infinite());
    // The axis is normalised.
    assert!(
        matches!(model.joints()[0].kind, JointKind::Revolute { axis } if (axis.z - 1.0).abs() < 1e-15)
    );
}

#[test]
fn issue_3_locking_a_joint_makes_it_fixed() {
    let opts = LoadOptions {
        locked: vec![("j".into(), 0.5)],
        gravity: None,
    };
    let model = Model::from_urdf_str_with(TWO_LINKS, "t.urdf", &opts).unwrap();
    assert_eq!(model.num_dofs(), 0);
    let mut data = Data::new(&model);
    calc_forward_kinematics(&model, &mut data, &[]);
    let b = model.find_frame("b").unwrap();
    let angle = data.frame_placement(b).rotation.angle();
    assert!((angle - 0.5).abs() < 1e-15);
}

#[test]
fn issue_3_malformed_xml_is_an_error_with_position() {
    let d = err("<robot name=\"r\">\n  <link name=\"a\">\n</robot>");
    assert_eq!(d.code, "imp::urdf-parse");
    assert!(d.message.contains("bad.urdf"), "{}", d.message);
    assert!(d.help.is_some());
    assert_eq!(span_text(&d), "</robot>");
    eprintln!("{}", d.render(100));
    let d = err("<robot name=\"r\">\n  <link name=\"a\"/>\n");
    assert_eq!(span_text(&d), "<robot name=\"r\">");
}

#[test]
fn issue_3_bad_number_points_at_the_value() {
    let d = err(&TWO_LINKS.replace("upper=\"1\"", "upper=\"1.0x\""));
    assert_eq!(d.code, "imp::urdf-parse");
    eprintln!("{}", d.render(100));
    assert!(span_text(&d).contains("1.0x"), "span {:?}", span_text(&d));
}

#[test]
fn issue_3_unknown_parent_names_joint_and_link() {
    let d = err(&TWO_LINKS.replace("<parent link=\"a\"/>", "<parent link=\"zz\"/>"));
    assert_eq!(d.code, "imp::urdf-unknown-link");
    assert!(
        d.message.contains("`zz`") && d.message.contains("`j`"),
        "{}",
        d.message
    );
    assert_eq!(span_text(&d), "<parent link=\"zz\"/>");
    assert_eq!(d.labels.len(), 2, "the joint is a secondary label");
    eprintln!("{}", d.render(100));
}

#[test]
fn issue_3_cycle_is_an_error() {
    let text = r#"<robot name="r">
  <link name="a"/><link name="b"/>
  <joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="j2" type="fixed"><parent link="b"/><child link="a"/></joint>
</robot>"#;
    let d = err(text);
    assert_eq!(d.code, "imp::urdf-cycle");
    assert!(span_text(&d).starts_with("<joint"), "{}", span_text(&d));
}

#[test]
fn issue_3_two_parents_and_many_roots_are_errors() {
    let text = r#"<robot name="r">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="fixed"><parent link="a"/><child link="c"/></joint>
  <joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint>
</robot>"#;
    assert_eq!(err(text).code, "imp::urdf-two-parents");
    let text = r#"<robot name="r"><link name="a"/><link name="b"/></robot>"#;
    let d = err(text);
    assert_eq!(d.code, "imp::urdf-many-roots");
    assert_eq!(span_text(&d), "<link name=\"b\"/>");
}

#[test]
fn issue_3_other_bad_files() {
    assert_eq!(err("<robot name=\"r\"></robot>").code, "imp::urdf-empty");
    let d = err(&TWO_LINKS.replace("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>"));
    assert_eq!(d.code, "imp::urdf-bad-axis");
    let d = err(&TWO_LINKS.replace("type=\"revolute\"", "type=\"floating\""));
    assert_eq!(d.code, "imp::urdf-unsupported-joint");
    let d = err(&TWO_LINKS.replace(
        "<link name=\"b\"/>",
        "<link name=\"b\"><inertial><mass value=\"-1\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial></link>",
    ));
    assert_eq!(d.code, "imp::urdf-bad-inertia");
    assert!(span_text(&d).starts_with("<link name=\"b\""));
    let d = err(&TWO_LINKS.replace("</joint>", "<mimic joint=\"nope\"/></joint>"));
    assert_eq!(d.code, "imp::urdf-bad-mimic");
    let d = err(&TWO_LINKS.replace("<link name=\"b\"/>", "<link name=\"b\"/><link name=\"a\"/>"));
    assert_eq!(d.code, "imp::urdf-duplicate-link");
}

#[test]
fn issue_3_missing_file_is_an_error() {
    let d = Model::from_urdf_file(std::path::Path::new("/no/such/robot.urdf")).unwrap_err();
    assert_eq!(d.code, "imp::urdf-unreadable");
    assert!(d.message.contains("/no/such/robot.urdf"));
    let d = Model::from_uri("package://nopkg/r.urdf", &PackagePath::default()).unwrap_err();
    assert_eq!(d.code, "imp::urdf-not-found");
    assert!(d.help.is_some());
}

#[test]
fn issue_3_unknown_frame_and_joint_suggest_names() {
    let path = baxter_urdf();
    let model = Model::from_urdf_file(&path).unwrap();
    let hand = robots::baxter_hand(&path, "left");
    let d = model.find_frame("left_hnd").unwrap_err();
    assert_eq!(d.code, "imp::unknown-frame");
    assert!(
        d.help.as_deref().unwrap().contains(&format!("`{hand}`")),
        "{:?}",
        d.help
    );
    let d = model.find_dof("left_s9").unwrap_err();
    assert_eq!(d.code, "imp::unknown-joint");
    let d = model.chain(&hand, "torso").unwrap_err();
    assert_eq!(d.code, "imp::chain-not-ancestor");
}

/// Truncated and corrupted copies of a real URDF load or fail with a diagnostic; nothing panics.
#[test]
fn issue_3_corrupted_urdfs_never_panic() {
    let text = std::fs::read_to_string(baxter_urdf()).unwrap();
    let mut rng = Rng(0xfeed);
    let mut errors = 0;
    for k in 0..60 {
        let mut bytes = text.clone().into_bytes();
        let cut = (rng.next_f64() * bytes.len() as f64) as usize;
        if k % 2 == 0 {
            bytes.truncate(cut);
        } else {
            for _ in 0..5 {
                let i = (rng.next_f64() * bytes.len() as f64) as usize;
                bytes[i] = b"<>\"/= x-9.e"[(rng.next_f64() * 11.0) as usize % 11];
            }
        }
        let s = String::from_utf8_lossy(&bytes).to_string();
        let r = std::panic::catch_unwind(|| Model::from_urdf_str(&s, "corrupt.urdf"));
        match r {
            Err(_) => panic!("loading corrupted URDF #{k} panicked"),
            Ok(Err(d)) => {
                errors += 1;
                assert!(d.code.starts_with("imp::urdf-"), "{}", d.code);
                assert!(d.help.is_some());
                let _ = d.render(80);
            }
            Ok(Ok(_)) => {}
        }
    }
    assert!(
        errors > 30,
        "most corrupted files should be rejected ({errors})"
    );
}
