//! Where the tests find robot models: `package://` lookup through `ROS_PACKAGE_PATH` and
//! `AMENT_PREFIX_PATH`, as users do (`scripts/env.sh` sets them up), in one place.
//!
//! - The thesis's Baxter URDF is used where it is on the search path ([`thesis_baxter`], looked
//!   up when a test runs). A test whose numbers belong to that exact file carries
//!   `#[ignore = "needs the thesis's Baxter URDF ..."]`, is listed as `thesis` in
//!   `tests/baxter_dependent.txt`, and `scripts/test.sh` runs it (`--ignored`) where the file is
//!   found; a plain `cargo test` reports it as ignored.
//! - Otherwise the Baxter that `scripts/setup.sh` installs: `hpp-baxter`, then example-robot-data's.
//! - `IMP_NO_SHARED=1` hides the thesis's file from this helper and from the `imp` processes the
//!   tests start ([`apply_env`]), as on a fresh machine.
//! - A test target that loads Baxter through this lookup is listed as `baxter` in
//!   `tests/baxter_dependent.txt`, so that CI reruns it with the thesis's file hidden
//!   (`tests/test_passes.rs` fails otherwise).
#![allow(dead_code)]

#[path = "thesis_urdf.rs"]
mod thesis_urdf;

use imp::model::resolve::PackagePath;
use std::path::{Path, PathBuf};
use std::process::Command;

pub use thesis_urdf::is_thesis_urdf;

/// The Baxter models, in the order the tests prefer them.
pub const BAXTER_URIS: [&str; 3] = [
    thesis_urdf::THESIS_URI,
    "package://hpp-baxter/urdf/baxter.urdf",
    "package://example-robot-data/robots/baxter_description/urdf/baxter.urdf",
];
pub const PANDA_URI: &str = "package://example-robot-data/robots/panda_description/urdf/panda.urdf";
pub const UR5_URI: &str = "package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf";

pub fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The project venv's cmeel prefix (`scripts/setup.sh`), where `hpp-baxter` and
/// example-robot-data install their `share/` folders.
fn venv_prefix() -> Option<PathBuf> {
    let lib = crate_dir().join(".venv/lib");
    let mut found: Vec<PathBuf> = std::fs::read_dir(lib)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path().join("site-packages/cmeel.prefix")))
        .filter(|p| p.is_dir())
        .collect();
    found.sort();
    found.pop()
}

/// The search path the tests use: the environment's, less the thesis's package under
/// `IMP_NO_SHARED=1`. With neither variable set (a bare `cargo test`), the project venv's prefix.
pub fn package_path() -> PackagePath {
    let mut pp = PackagePath::from_env();
    if pp.ros_package_path.is_empty() && pp.ament_prefix_path.is_empty() {
        pp.ament_prefix_path.extend(venv_prefix());
    }
    if thesis_urdf::thesis_hidden() {
        pp.ros_package_path.retain(|root| {
            let one = PackagePath {
                ros_package_path: vec![root.clone()],
                ament_prefix_path: vec![],
            };
            !one.resolve(thesis_urdf::THESIS_URI, None)
                .is_ok_and(|p| is_thesis_urdf(&p))
        });
    }
    pp
}

/// Resolves a model URI through [`package_path`].
pub fn resolve(uri: &str) -> Option<PathBuf> {
    package_path().resolve(uri, None).ok()
}

/// Resolves a model URI, or fails with the setup instructions.
pub fn require(uri: &str) -> PathBuf {
    resolve(uri).unwrap_or_else(|| {
        panic!(
            "`{uri}` did not resolve on ROS_PACKAGE_PATH / AMENT_PREFIX_PATH; run \
             `bash scripts/setup.sh` and `source scripts/env.sh` (README, Install)"
        )
    })
}

/// The thesis's Baxter URDF, where `package://baxter_description/urdf/baxter.urdf` resolves on
/// [`package_path`] to that exact file (never under `IMP_NO_SHARED=1`). Looked up once per test
/// binary.
pub fn thesis_baxter() -> Option<PathBuf> {
    static FOUND: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    FOUND
        .get_or_init(|| resolve(thesis_urdf::THESIS_URI).filter(|p| is_thesis_urdf(p)))
        .clone()
}

/// The thesis's Baxter URDF, for a test that is ignored by default and run with `--ignored`
/// where the file is found (`scripts/test.sh`); fails where it is not.
pub fn thesis_baxter_urdf() -> PathBuf {
    thesis_baxter().expect(
        "needs the thesis's Baxter URDF on ROS_PACKAGE_PATH or AMENT_PREFIX_PATH \
         (README, Two commands)",
    )
}

/// The Baxter URDF the behaviour tests run on: the thesis's where available, else the one
/// `scripts/setup.sh` installs.
pub fn baxter_urdf() -> PathBuf {
    thesis_baxter()
        .or_else(|| BAXTER_URIS[1..].iter().find_map(|u| resolve(u)))
        .unwrap_or_else(|| require(BAXTER_URIS[1]))
}

/// Whether [`baxter_urdf`] is the thesis's file.
pub fn baxter_is_thesis() -> bool {
    thesis_baxter().is_some()
}

/// hpp-baxter's URDF (prismatic, mimic fingers), which `scripts/setup.sh` installs.
pub fn hpp_baxter_urdf() -> PathBuf {
    require(BAXTER_URIS[1])
}

pub fn panda_urdf() -> PathBuf {
    require(PANDA_URI)
}

pub fn ur5_urdf() -> PathBuf {
    require(UR5_URI)
}

/// The thesis's planar test arms, which the project writes itself.
pub fn planar_urdf(n: usize) -> PathBuf {
    crate_dir().join(format!("tests/models/planar{n}.urdf"))
}

fn join(paths: &[PathBuf]) -> std::ffi::OsString {
    std::env::join_paths(paths).unwrap_or_default()
}

/// Gives an `imp` child process the tests' search path, so that it resolves the same models.
pub fn apply_env(cmd: &mut Command) -> &mut Command {
    let pp = package_path();
    cmd.env("ROS_PACKAGE_PATH", join(&pp.ros_package_path))
        .env("AMENT_PREFIX_PATH", join(&pp.ament_prefix_path))
}

/// The `imp` binary in the crate root with the tests' search path, and without the caller's
/// `ROS_DOMAIN_ID` (each ROS 2 test names its own domain).
pub fn imp_command() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_imp"));
    apply_env(&mut c);
    c.env_remove("ROS_DOMAIN_ID");
    c.current_dir(crate_dir());
    c
}

/// A fresh, empty temporary directory `imp-PREFIX-PID-NAME`.
pub fn fresh_dir(prefix: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("imp-{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Runs the `imp` binary with `args` in the crate root, with the tests' search path: its exit
/// code, stdout and stderr.
pub fn run_imp(args: &[&str]) -> (i32, String, String) {
    let out = apply_env(&mut Command::new(env!("CARGO_BIN_EXE_imp")))
        .args(args)
        .current_dir(crate_dir())
        .output()
        .expect("run imp");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A path relative to the crate root, for display in messages.
pub fn rel(p: &Path) -> String {
    p.strip_prefix(crate_dir())
        .unwrap_or(p)
        .display()
        .to_string()
}

/// The name of a Baxter hand frame (`side` is `left` or `right`) in `urdf`: Rethink's file calls
/// it `left_hand`, hpp-baxter and example-robot-data `left_hand_link`.
pub fn baxter_hand(urdf: &Path, side: &str) -> String {
    let text = std::fs::read_to_string(urdf).unwrap_or_default();
    let plain = format!("{side}_hand");
    if text.contains(&format!("<link name=\"{plain}\"")) {
        plain
    } else {
        format!("{side}_hand_link")
    }
}

/// A ROS 1 package folder `NAME` holding `urdf/FILE`, a copy of `src`, under a fresh temporary
/// root: for tests of `ROS_PACKAGE_PATH` lookup itself. Returns the root.
pub fn temp_ros_package(name: &str, src: &Path) -> PathBuf {
    let root = std::env::temp_dir().join(format!(
        "imp-rospkg-{}-{}-{name}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0)
    ));
    let pkg = root.join(name);
    std::fs::create_dir_all(pkg.join("urdf")).expect("temporary package folder");
    std::fs::write(
        pkg.join("package.xml"),
        format!("<package format=\"2\"><name>{name}</name></package>\n"),
    )
    .expect("package.xml");
    let file = src.file_name().expect("a file name");
    std::fs::copy(src, pkg.join("urdf").join(file)).expect("copy the URDF");
    root
}

/// A short name for the Baxter the tests run on: `None` for the thesis's file, else the package
/// (`hpp-baxter`, `example-robot-data`), for per-model snapshot files.
pub fn baxter_variant() -> Option<&'static str> {
    if baxter_is_thesis() {
        return None;
    }
    let p = baxter_urdf().display().to_string();
    Some(if p.contains("hpp-baxter") {
        "hpp-baxter"
    } else {
        "example-robot-data"
    })
}

/// Where frame `to` sits in frame `from` at q = 0, from the URDF through `imp::model` (for
/// offsets that differ between Baxter files, such as hand to gripper: 2.5 cm in Rethink's file,
/// 15.8 cm to hpp-baxter's finger tips).
pub fn frame_offset(urdf: &Path, from: &str, to: &str) -> nalgebra::Isometry3<f64> {
    use imp::model::{Data, Model, calc_forward_kinematics};
    let model = Model::from_urdf_file(urdf).expect("URDF loads");
    let mut data = Data::new(&model);
    calc_forward_kinematics(&model, &mut data, &vec![0.0; model.num_dofs()]);
    let pose = |f: &str| {
        let m = data.frame_placement(model.find_frame(f).expect("frame"));
        nalgebra::Isometry3::from_parts(
            m.translation,
            nalgebra::UnitQuaternion::from_rotation_matrix(&m.rotation),
        )
    };
    pose(from).inverse() * pose(to)
}

/// How much further along the hand's axis this Baxter's gripper frame sits than in the thesis's
/// file (0 there; about 13 cm for hpp-baxter's finger tips), from the model.
pub fn gripper_extra_reach(urdf: &Path) -> f64 {
    let hand = baxter_hand(urdf, "left");
    frame_offset(urdf, &hand, "left_gripper")
        .translation
        .vector
        .z
        - 0.025
}

/// `layout` (placed for the thesis's grippers at the nominal pose, where the hand's axis points
/// along base x) moved along x to where this Baxter's grippers are; unchanged for the thesis's.
#[cfg(feature = "sim")]
pub fn layout_for(
    urdf: &Path,
    mut layout: imp::backends::sim::ShoeshineLayout,
) -> imp::backends::sim::ShoeshineLayout {
    let dx = gripper_extra_reach(urdf);
    if dx.abs() > 1e-9 {
        layout.table_centre[0] += dx;
        layout.shoe_xy[0] += dx;
        layout.cloth.pose.translation.vector.x += dx;
    }
    layout
}

/// The bar between the two hand frames of this Baxter.
#[cfg(feature = "sim")]
pub fn bar_for(urdf: &Path) -> imp::backends::sim::BarSpec {
    imp::backends::sim::BarSpec {
        frame_a: baxter_hand(urdf, "left"),
        frame_b: baxter_hand(urdf, "right"),
        ..imp::backends::sim::BarSpec::default()
    }
}

/// The reflected motor inertias of Baxter's arm joints (thesis Eqn 4.6), s0..w2, in kg·m². The
/// task scripts carry the same numbers as `armature ARM = ..`; the simulator has none of its own.
pub const BAXTER_ARMATURE: [(&str, f64); 7] = [
    ("s0", 0.60),
    ("s1", 0.60),
    ("e0", 0.60),
    ("e1", 0.60),
    ("w0", 0.044),
    ("w1", 0.044),
    ("w2", 0.044),
];

/// Baxter's armature for both arms, `left_s0`..`right_w2`.
pub fn baxter_armature() -> Vec<(String, f64)> {
    ["left", "right"]
        .iter()
        .flat_map(|side| {
            BAXTER_ARMATURE
                .iter()
                .map(move |(j, a)| (format!("{side}_{j}"), *a))
        })
        .collect()
}

/// The simulator's defaults with Baxter's armature, as the Baxter task scripts configure it.
#[cfg(feature = "sim")]
pub fn baxter_sim_config() -> imp::backends::sim::SimConfig {
    imp::backends::sim::SimConfig {
        armature: baxter_armature(),
        ..imp::backends::sim::SimConfig::default()
    }
}

/// Baxter's nominal joint angle (thesis Table 4.2) for an arm joint such as `left_e1`.
pub fn baxter_nominal_angle(joint: &str) -> Option<f64> {
    let mirror = if joint.starts_with("right_") {
        1.0
    } else if joint.starts_with("left_") {
        -1.0
    } else {
        return None;
    };
    let suffix = joint.rsplit('_').next()?;
    Some(match suffix {
        "s0" => 0.0820 * mirror,
        "s1" => 0.2963,
        "e0" => 1.3254 * mirror,
        "e1" => 1.7641,
        "w0" => -0.4177 * mirror,
        "w1" => -1.1360,
        "w2" => 1.7603 * mirror,
        _ => return None,
    })
}
