//! `imp analyze` through the real binary: the thesis's Baxter numbers (Table 4.3-4.5 expected
//! values), the Table 4.1 endpoint frame, planar task subsets, singular fields and bad arguments.

mod model_support;

use model_support::*;
use std::process::Command;

const LEFT: &str = "left_s0,left_s1,left_e0,left_e1,left_w0,left_w1,left_w2";
const RIGHT: &str = "right_s0,right_s1,right_e0,right_e1,right_w0,right_w1,right_w2";
/// Table 4.2 nominal angles, left arm (signs per the ± / ∓ rows) and right arm.
const Q_LEFT: &str = "-0.0820,0.2963,-1.3254,1.7641,0.4177,-1.1360,-1.7603";
const Q_RIGHT: &str = "0.0820,0.2963,1.3254,1.7641,-0.4177,-1.1360,1.7603";
/// Eqns 4.11, 4.14, 4.15, 4.16, 4.6.
const KX: &str = "500,500,500,5,5,5";
const KQ: &str = "0.005,12,5,0.005,0.005,0.005,0.005";
const BX: &str = "20,30,20,0.3,0.5,0.8";
const BQ: &str = "0.01,0.01,0.01,0.01,0.01,0.01,0.01";
const IR: &str = "0.60,0.60,0.60,0.60,0.044,0.044,0.044";

fn imp(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(args)
        .output()
        .expect("run imp")
}

fn json(args: &[&str]) -> (serde_json::Value, String) {
    let mut a = args.to_vec();
    a.extend(["--format", "json"]);
    let out = imp(&a);
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "imp {a:?} failed: {stderr}");
    (
        serde_json::from_slice(&out.stdout).expect("one JSON object"),
        stderr,
    )
}

fn thesis_args<'a>(urdf: &'a str, tip: &'a str, joints: &'a str, q: &'a str) -> Vec<&'a str> {
    vec![
        "analyze",
        "--urdf",
        urdf,
        "--tip",
        tip,
        "--joints",
        joints,
        "--q",
        q,
        "--kx",
        KX,
        "--kq",
        KQ,
        "--bx",
        BX,
        "--bq",
        BQ,
        "--joint-friction-from-urdf",
        "--reflected-inertia",
        IR,
    ]
}

/// `imp analyze --format json` has exactly the documented fields.
fn assert_documented_fields(v: &serde_json::Value) {
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "b_net",
            "cond_jacobian",
            "jacobian",
            "k_net",
            "m_x",
            "m_x_total",
            "mass_matrix_joint",
            "quat_xyzw",
            "x"
        ]
    );
}

fn upper_left(v: &serde_json::Value, field: &str) -> f64 {
    v[field][0][0]
        .as_f64()
        .unwrap_or_else(|| panic!("{field} is {}", v[field]))
}

/// The thesis reports k_x = 504.0 N/m, b_x = 31.4 Ns/m, m_x,URDF = 4.40 kg and m_x = 11.53 kg
/// (Tables 4.3-4.5). At the nominal angles the right arm reproduces all four to the digits
/// printed (tolerance: half a unit in the last printed digit). The left arm of the same URDF is
/// not an exact mirror of the right (inertias and mounts differ slightly): its stiffness and
/// damping agree to the printed digits and its inertias to within 1%.
///
/// Ignored by default: `scripts/test.sh` runs it with `--ignored` where the thesis's file is found
/// (its `thesis` line in `tests/baxter_dependent.txt`), and it fails where that file is missing.
#[test]
#[ignore = "needs the thesis's Baxter URDF (scripts/test.sh runs it where that file is found)"]
fn issue_3_thesis_expected_impedance_at_nominal_pose() {
    let urdf = thesis_baxter_urdf();
    let urdf = urdf.to_str().unwrap();
    let (r, stderr) = json(&thesis_args(urdf, "right_hand", RIGHT, Q_RIGHT));
    assert!(stderr.is_empty(), "no warnings expected: {stderr}");
    let (k, b, mu, m) = (
        upper_left(&r, "k_net"),
        upper_left(&r, "b_net"),
        upper_left(&r, "m_x"),
        upper_left(&r, "m_x_total"),
    );
    eprintln!(
        "right arm: k_x {k:.4}  b_x {b:.4}  m_x,URDF {mu:.4}  m_x {m:.4}  cond {}",
        r["cond_jacobian"]
    );
    assert!((k - 504.0).abs() <= 0.05, "k_x {k}");
    assert!((b - 31.4).abs() <= 0.05, "b_x {b}");
    assert!((mu - 4.40).abs() <= 0.005, "m_x,URDF {mu}");
    assert!((m - 11.53).abs() <= 0.005, "m_x {m}");

    let (l, _) = json(&thesis_args(urdf, "left_hand", LEFT, Q_LEFT));
    let (k, b, mu, m) = (
        upper_left(&l, "k_net"),
        upper_left(&l, "b_net"),
        upper_left(&l, "m_x"),
        upper_left(&l, "m_x_total"),
    );
    eprintln!(
        "left arm:  k_x {k:.4}  b_x {b:.4}  m_x,URDF {mu:.4}  m_x {m:.4}  cond {}",
        l["cond_jacobian"]
    );
    assert!((k - 504.0).abs() <= 0.05, "k_x {k}");
    assert!((b - 31.4).abs() <= 0.05, "b_x {b}");
    assert!((mu - 4.40).abs() / 4.40 < 0.01, "m_x,URDF {mu}");
    assert!((m - 11.53).abs() / 11.53 < 0.01, "m_x {m}");
    // Table 4.3: the other two stiffness settings give 404.0 and 304.0 N/m.
    for (kx, expect) in [("400,400,400,5,5,5", 404.0), ("300,300,300,5,5,5", 304.0)] {
        let mut a = thesis_args(urdf, "right_hand", RIGHT, Q_RIGHT);
        let i = a.iter().position(|s| *s == "--kx").unwrap();
        a[i + 1] = kx;
        let (v, _) = json(&a);
        let k = upper_left(&v, "k_net");
        assert!((k - expect).abs() <= 0.05, "k_x {k} for Kx {kx}");
    }
    // Matrices have the documented shapes and exactly the documented fields.
    assert_documented_fields(&l);
    assert_eq!(l["jacobian"].as_array().unwrap().len(), 6);
    assert_eq!(l["jacobian"][0].as_array().unwrap().len(), 7);
    assert_eq!(l["mass_matrix_joint"].as_array().unwrap().len(), 7);
}

/// Table 4.1's endpoint (0.80, ±0.135, 0.211), quaternion [√2/2, 0, √2/2, 0] (xyzw), is the
/// `*_hand` frame at the Table 4.2 nominal angles; `*_gripper` sits 2.5 cm further along x.
#[test]
fn issue_3_table_4_1_endpoint_is_the_hand_frame() {
    let path = baxter_urdf();
    let urdf = path.to_str().unwrap();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let (left, right) = (
        robots::baxter_hand(&path, "left"),
        robots::baxter_hand(&path, "right"),
    );
    for (tip, side, joints, q, sign) in [
        (left.as_str(), "left", LEFT, Q_LEFT, 1.0),
        (right.as_str(), "right", RIGHT, Q_RIGHT, -1.0),
    ] {
        let (v, _) = json(&[
            "analyze", "--urdf", urdf, "--tip", tip, "--joints", joints, "--q", q,
        ]);
        let x = vec(&v["x"]);
        let quat = vec(&v["quat_xyzw"]);
        eprintln!("{tip}: x {x:?} quat_xyzw {quat:?}");
        assert!((x[0] - 0.80).abs() < 0.005, "{tip} x {x:?}");
        assert!((x[1] - sign * 0.135).abs() < 0.005, "{tip} y {x:?}");
        assert!((x[2] - 0.211).abs() < 0.005, "{tip} z {x:?}");
        let dot = (quat[0] * h + quat[2] * h).abs();
        assert!(
            dot > 0.9999,
            "{tip} orientation {quat:?} is not [√2/2,0,√2/2,0] (|dot| {dot})"
        );
        // The gripper sits along the hand's z axis, which points along base x here: 2.5 cm in
        // the thesis's file, at hpp-baxter's finger tips in that file (from the model).
        let gripper = format!("{side}_gripper");
        let along = robots::frame_offset(&path, tip, &gripper)
            .translation
            .vector
            .z;
        if baxter_is_thesis() {
            assert!((along - 0.025).abs() < 1e-9, "{along}");
        }
        let (g, _) = json(&[
            "analyze", "--urdf", urdf, "--tip", &gripper, "--joints", joints, "--q", q,
        ]);
        let gx = vec(&g["x"]);
        assert!((gx[0] - x[0] - along).abs() < 1e-3, "{gripper} {gx:?}");
    }
}

#[test]
fn issue_3_planar_arm_task_subset_and_singular_six_d() {
    let urdf = planar_urdf(3);
    let urdf = urdf.to_str().unwrap();
    let base = [
        "analyze",
        "--urdf",
        urdf,
        "--tip",
        "tip",
        "--joints",
        "j1,j2,j3",
        "--q",
        "0.3,-0.5,0.9",
    ];
    let mut a = base.to_vec();
    a.extend(["--task", "x,y,rz", "--kx", "100,100,1", "--kq", "2,2,2"]);
    let (v, stderr) = json(&a);
    assert!(stderr.is_empty(), "{stderr}");
    assert_eq!(v["k_net"].as_array().unwrap().len(), 3);
    assert_eq!(v["m_x"].as_array().unwrap().len(), 3);
    // 3-link planar arm with 3 task axes: square J, so (J Kq⁻¹ Jᵀ)⁻¹ = J⁻ᵀ Kq J⁻¹.
    let x = vec(&v["x"]);
    let (c1, c12, c123) = (0.3f64.cos(), (-0.2f64).cos(), 0.7f64.cos());
    assert!((x[0] - (c1 + c12 + c123)).abs() < 1e-12);
    assert!(v["cond_jacobian"].as_f64().unwrap() > 1.0);
    // In 6-D the planar arm's task matrices are singular: null fields, warnings, success.
    let (v, stderr) = json(&base);
    for f in ["m_x", "m_x_total"] {
        assert!(v[f].is_null(), "{f} should be null");
        assert!(stderr.contains(&format!("`{f}` is null")), "{stderr}");
    }
    // J is 6×3 of full column rank, so its condition number (over min(m, n) singular values) exists.
    assert!(v["cond_jacobian"].as_f64().unwrap().is_finite());
    assert!(v["mass_matrix_joint"].is_array());
    // Human output is a table naming the fields.
    let out = imp(&base);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for f in [
        "x ",
        "quat_xyzw",
        "jacobian",
        "cond_jacobian",
        "mass_matrix_joint",
        "k_net",
        "b_net",
        "m_x ",
        "m_x_total",
    ] {
        assert!(text.contains(f), "human output lacks {f}:\n{text}");
    }
    assert!(String::from_utf8_lossy(&out.stderr).contains("imp::analyze-singular"));
}

#[test]
fn issue_3_singular_pose_gives_null_with_reason() {
    // A stretched-out planar arm is singular in x,y,rz.
    let urdf = planar_urdf(3);
    let (v, stderr) = json(&[
        "analyze",
        "--urdf",
        urdf.to_str().unwrap(),
        "--tip",
        "tip",
        "--joints",
        "j1,j2,j3",
        "--q",
        "0,0,0",
        "--task",
        "x,y,rz",
        "--kq",
        "1,1,1",
    ]);
    assert!(v["m_x"].is_null() && v["k_net"].is_null(), "{v}");
    assert!(
        stderr.contains("`k_net` is null") && stderr.contains("singular"),
        "{stderr}"
    );
}

#[test]
fn issue_3_package_uri_and_base_frame() {
    // Whichever Baxter the tests have, as a ROS 1 package found through ROS_PACKAGE_PATH.
    let src = baxter_urdf();
    let hand = robots::baxter_hand(&src, "left");
    let root = robots::temp_ros_package("baxter_description", &src);
    let urdf = "package://baxter_description/urdf/baxter.urdf";
    let out = Command::new(env!("CARGO_BIN_EXE_imp"))
        .env("ROS_PACKAGE_PATH", &root)
        .env_remove("AMENT_PREFIX_PATH")
        .args([
            "analyze",
            "--urdf",
            urdf,
            "--tip",
            &hand,
            "--base",
            "left_arm_mount",
            "--joints",
            LEFT,
            "--q",
            Q_LEFT,
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // Relative to the arm mount the pose differs from the torso-relative one.
    assert!(vec(&v["x"])[0] < 0.8);
    std::fs::remove_dir_all(root).ok();
}

#[test]
fn issue_3_bad_arguments_are_clear_errors() {
    let path = baxter_urdf();
    let urdf = path.to_str().unwrap();
    let hand = robots::baxter_hand(&path, "left");
    let hand = hand.as_str();
    let cases: [(&[&str], &str); 7] = [
        (
            &["--tip", "left_hnd", "--joints", LEFT, "--q", Q_LEFT],
            "imp::unknown-frame",
        ),
        (
            &["--tip", hand, "--joints", "left_s0,left_s9", "--q", "0,0"],
            "imp::unknown-joint",
        ),
        (
            &["--tip", hand, "--joints", LEFT, "--q", "0,0"],
            "imp::analyze-count",
        ),
        (
            &[
                "--tip", hand, "--joints", LEFT, "--q", Q_LEFT, "--kx", "1,2",
            ],
            "imp::analyze-count",
        ),
        (
            &["--tip", hand, "--joints", LEFT, "--q", Q_LEFT, "--kq", "1"],
            "imp::analyze-count",
        ),
        (
            &[
                "--tip", hand, "--joints", LEFT, "--q", Q_LEFT, "--task", "x,w",
            ],
            "imp::analyze-bad-task",
        ),
        (
            &["--tip", hand, "--joints", LEFT, "--q", "a,b,c,d,e,f,g"],
            "imp::analyze-bad-number",
        ),
    ];
    for (extra, code) in cases {
        let mut a = vec!["analyze", "--urdf", urdf];
        a.extend_from_slice(extra);
        let out = imp(&a);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{a:?}: {stderr}");
        assert!(stderr.contains(code), "{a:?}: expected {code} in {stderr}");
    }
    let out = imp(&[
        "analyze",
        "--urdf",
        "/no/such.urdf",
        "--tip",
        "t",
        "--joints",
        "j",
        "--q",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("imp::urdf-not-found"));
}

/// On whichever Baxter the tests have, `imp analyze`'s endpoint inertias at the Table 4.2
/// right-arm angles are Pinocchio's on the same file: m_x,URDF = (J M⁻¹ Jᵀ)⁻¹ and
/// m_x = (J (M + I_r)⁻¹ Jᵀ)⁻¹, with J the hand's LOCAL_WORLD_ALIGNED Jacobian over the arm's
/// joints and M their block of the mass matrix (every other joint at zero). hpp-baxter's gripper
/// makes these differ from the thesis's 4.40 and 11.53 kg; the stiffness k_x, which needs only
/// the arm's kinematics, is the thesis's 504.0 N/m on both.
#[test]
fn issue_10_analyze_inertias_match_pinocchio_on_the_loaded_baxter() {
    use nalgebra::DMatrix;
    let path = baxter_urdf();
    let hand = robots::baxter_hand(&path, "right");
    let (r, stderr) = json(&thesis_args(path.to_str().unwrap(), &hand, RIGHT, Q_RIGHT));
    assert!(stderr.is_empty(), "no warnings expected: {stderr}");
    let model = imp::model::Model::from_urdf_file(&path).unwrap();
    let arm: Vec<usize> = RIGHT
        .split(',')
        .map(|n| model.dof_index(n).expect("arm joint"))
        .collect();
    let mut q = vec![0.0; model.num_dofs()];
    for (&d, v) in arm.iter().zip(Q_RIGHT.split(',')) {
        q[d] = v.parse().unwrap();
    }
    let peer = run_peer(
        "pinocchio_model.py",
        &serde_json::json!({
            "urdf": path.to_str().unwrap(), "dof_names": model.dof_names(), "frames": [hand],
            "configs": [q], "gravity": [0.0, 0.0, -9.81], "mimic": model.has_mimic(),
        }),
    );
    let cfg = &peer["configs"][0];
    let (m_full, j_full) = (
        mat(&cfg["mass_matrix"]),
        mat(&cfg["frames"][hand.as_str()]["jacobian_world"]),
    );
    let n = arm.len();
    let m = DMatrix::from_fn(n, n, |i, k| m_full[arm[i]][arm[k]]);
    let j = DMatrix::from_fn(6, n, |i, k| j_full[i][arm[k]]);
    let ir: Vec<f64> = IR.split(',').map(|v| v.parse().unwrap()).collect();
    let m_r = &m + DMatrix::from_diagonal(&nalgebra::DVector::from_vec(ir));
    let task = |m: &DMatrix<f64>| {
        let lambda_inv = &j * m.clone().try_inverse().unwrap() * j.transpose();
        lambda_inv.try_inverse().unwrap()
    };
    for (field, expect) in [("m_x", task(&m)), ("m_x_total", task(&m_r))] {
        let got = mat(&r[field]);
        let scale = expect.amax();
        for i in 0..6 {
            for k in 0..6 {
                assert!(
                    (got[i][k] - expect[(i, k)]).abs() <= 1e-6 * scale,
                    "{field}[{i}][{k}]: imp {} vs Pinocchio {}",
                    got[i][k],
                    expect[(i, k)]
                );
            }
        }
        eprintln!(
            "{}: {field}[0][0] = {:.4} kg",
            robots::rel(&path),
            expect[(0, 0)]
        );
    }
    let k = upper_left(&r, "k_net");
    assert!((k - 504.0).abs() <= 0.05, "k_x {k}");
    assert_documented_fields(&r);
}

/// The stability lint's rough estimates (`model::analysis::estimate_*`, moved there from the
/// checker's own URDF reader in issue 11): Baxter's left chain, its endpoint mass and the
/// inertia about each joint.
#[test]
fn issue_11_baxter_inertia_estimates_from_the_model() {
    use imp::model::Model;
    use imp::model::analysis::{estimate_endpoint_inertia, estimate_joint_inertias};
    let m = Model::from_urdf_file(&baxter_urdf()).expect("Baxter URDF");
    let joints = m.chain_joints("base", "left_gripper").expect("chain");
    assert_eq!(
        joints,
        [
            "left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"
        ]
    );
    let e = estimate_endpoint_inertia(&m, "base", "left_gripper").expect("inertia");
    // Same order as the thesis's m_x,URDF = 4.40 kg (Table 4.5).
    assert!(e.mass > 2.0 && e.mass < 12.0, "{e:?}");
    let ji = estimate_joint_inertias(&m, "base", "left_gripper").expect("joint inertias");
    assert_eq!(ji.len(), 7);
    // The shoulder carries the whole arm, the last wrist joint only the hand.
    assert!(ji[1].1 > 1.0, "{ji:?}");
    assert!(ji[6].1 < 0.1, "{ji:?}");
    assert!(ji[1].1 > ji[3].1 && ji[3].1 > ji[6].1, "{ji:?}");
    // A tip above the base is no chain.
    assert!(m.chain_joints("left_gripper", "base").is_none());
    assert!(estimate_endpoint_inertia(&m, "left_gripper", "base").is_none());
    // Fixed joints and links merged into bodies are still known by name.
    assert!(m.has_frame("left_gripper") && m.has_joint("left_w2"));
    assert!(!m.has_frame("no_such_link") && !m.has_joint("no_such_joint"));
}
