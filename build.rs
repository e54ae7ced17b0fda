//! Build script: tells the tests whether the thesis's Baxter URDF is on the model search path, so
//! that a test whose numbers belong to that exact file is reported as ignored where it is absent.
//!
//! It sets `cfg(imp_thesis_urdf)` and `IMP_THESIS_URDF` (the file, or empty) from
//! `ROS_PACKAGE_PATH`, `AMENT_PREFIX_PATH` and `IMP_NO_SHARED`, looked up the way `imp` looks
//! them up (the same `src/model/resolve.rs`). The library itself never reads either.

#[path = "src/model/resolve.rs"]
#[allow(dead_code)]
mod resolve;
#[path = "tests/support/thesis_urdf.rs"]
mod thesis_urdf;

fn main() {
    for var in ["ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH", "IMP_NO_SHARED"] {
        println!("cargo::rerun-if-env-changed={var}");
    }
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-changed=src/model/resolve.rs");
    println!("cargo::rerun-if-changed=tests/support/thesis_urdf.rs");
    println!("cargo::rustc-check-cfg=cfg(imp_thesis_urdf)");
    let found = if thesis_urdf::thesis_hidden() {
        None
    } else {
        resolve::PackagePath::from_env()
            .resolve(thesis_urdf::THESIS_URI, None)
            .ok()
            .filter(|p| thesis_urdf::is_thesis_urdf(p))
    };
    match found {
        Some(path) => {
            println!("cargo::rustc-cfg=imp_thesis_urdf");
            println!("cargo::rustc-env=IMP_THESIS_URDF={}", path.display());
        }
        None => println!("cargo::rustc-env=IMP_THESIS_URDF="),
    }
}
