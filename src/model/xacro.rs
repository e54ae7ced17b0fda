//! Expanding a `.xacro` robot description to URDF text with the PyPI `xacro` package, whose
//! `$(find PKG)` and `package://` includes resolve through imp's own package lookup.

use super::resolve::PackagePath;
use crate::diagnostics::Diagnostic;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Whether `path` names a xacro file (`robot.urdf.xacro`, `robot.xacro`).
pub fn is_xacro(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("xacro"))
}

/// The Python that runs xacro: `IMP_PYTHON`, else `python3`.
pub fn python() -> PathBuf {
    std::env::var_os("IMP_PYTHON")
        .filter(|p| !p.is_empty())
        .map_or_else(|| PathBuf::from("python3"), PathBuf::from)
}

/// Runs xacro inside Python with `$(find)` and `package://` given imp's resolver: the packages
/// on the search path arrive as a JSON map of name to folder (PyPI's xacro would ask
/// `ament_index_python`, which PyPI does not have).
const DRIVER: &str = r#"
import json, os, sys
try:
    import xacro
    from xacro import substitution_args as sa
except ImportError as e:
    sys.stderr.write("IMP-NO-XACRO: %s\n" % e)
    sys.exit(3)
packages = json.loads(os.environ["IMP_XACRO_PACKAGES"])
def find(pkg):
    if pkg in packages:
        return packages[pkg]
    raise sa.SubstitutionException(
        "package `%s` not found on ROS_PACKAGE_PATH or AMENT_PREFIX_PATH" % pkg)
sa._eval_find = find
plain = xacro.abs_filename_spec
def abs_filename_spec(spec):
    if spec.startswith("package://"):
        pkg, _, rest = spec[len("package://"):].partition("/")
        return os.path.join(find(pkg), rest)
    return plain(spec)
xacro.abs_filename_spec = abs_filename_spec
sys.argv = ["xacro"] + sys.argv[1:]
xacro.main()
"#;

/// Expands the xacro file at `path` with `args` (`name:=value` each) to URDF text.
///
/// Errors: `imp::xacro-missing` when the Python or its `xacro` package is missing, naming the
/// package to install; `imp::xacro-failed` with xacro's own message when the expansion fails.
pub fn expand(path: &Path, args: &[String], packages: &PackagePath) -> Result<String, Diagnostic> {
    let py = python();
    for a in args {
        if !a.contains(":=") {
            return Err(Diagnostic::error(
                "imp::xacro-failed",
                format!("xacro argument `{a}` is not of the form `name:=value`"),
            )
            .with_help("write each argument as `name:=value`, e.g. `xacro_args \"arm_id:=fr3 hand:=true\"`"));
        }
    }
    let map: serde_json::Map<String, serde_json::Value> = packages
        .all_packages()
        .into_iter()
        .map(|(name, dir)| (name, serde_json::Value::String(dir.display().to_string())))
        .collect();
    let out = Command::new(&py)
        .arg("-c")
        .arg(DRIVER)
        .arg(path)
        .args(args)
        .env(
            "IMP_XACRO_PACKAGES",
            serde_json::Value::Object(map).to_string(),
        )
        .output();
    let missing = |why: String| {
        Diagnostic::error(
            "imp::xacro-missing",
            format!("cannot expand `{}`: {why}", path.display()),
        )
        .with_help(format!(
            "install the PyPI package `xacro` for this Python (`{} -m pip install xacro`), or set IMP_PYTHON to a Python that has it, or expand the file yourself and pass the .urdf",
            py.display()
        ))
    };
    let out = out.map_err(|e| missing(format!("cannot start `{}`: {e}", py.display())))?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(3) && stderr.contains("IMP-NO-XACRO") {
        return Err(missing(format!(
            "the Python package `xacro` is not installed for `{}`",
            py.display()
        )));
    }
    if !out.status.success() {
        let msg = stderr.trim();
        return Err(Diagnostic::error(
            "imp::xacro-failed",
            format!("xacro could not expand `{}`: {}", path.display(), if msg.is_empty() { "no message" } else { msg }),
        )
        .with_help("the message is xacro's own; fix the file or its arguments (`xacro_args` in the robot block, or `--xacro-arg name:=value`)"));
    }
    String::from_utf8(out.stdout).map_err(|_| {
        Diagnostic::error(
            "imp::xacro-failed",
            format!("xacro's output for `{}` is not UTF-8", path.display()),
        )
        .with_help("check the file's encoding")
    })
}
