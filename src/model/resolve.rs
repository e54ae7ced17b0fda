//! Resolving robot model URIs the ROS way: `package://` through `ROS_PACKAGE_PATH` and `AMENT_PREFIX_PATH`, `file://` and plain paths.

use std::path::{Path, PathBuf};

/// Where `package://` URIs are looked up.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PackagePath {
    /// Folders from `ROS_PACKAGE_PATH`: a package is a folder below one of them (searched recursively, as ROS 1 does).
    pub ros_package_path: Vec<PathBuf>,
    /// Prefixes from `AMENT_PREFIX_PATH`: a package `p` lives at `PREFIX/share/p`.
    pub ament_prefix_path: Vec<PathBuf>,
}

/// Why a URI did not resolve.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ResolveError {
    #[error("package `{package}` was not found on ROS_PACKAGE_PATH or AMENT_PREFIX_PATH")]
    PackageNotFound {
        package: String,
        searched: Vec<PathBuf>,
    },
    #[error("`{uri}` is not a valid package URI; expected `package://NAME/PATH`")]
    BadUri { uri: String },
    #[error("file `{}` does not exist", path.display())]
    FileNotFound { path: PathBuf },
}

impl ResolveError {
    /// A help line saying how to make the URI resolve.
    pub fn help(&self) -> String {
        match self {
            ResolveError::PackageNotFound { searched, .. } if searched.is_empty() => {
                "set ROS_PACKAGE_PATH or AMENT_PREFIX_PATH, or pass the file with --urdf"
                    .to_string()
            }
            ResolveError::PackageNotFound { searched, .. } => format!(
                "searched {}; add the package's parent folder to ROS_PACKAGE_PATH, or pass the file with --urdf",
                searched
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            ResolveError::BadUri { .. } => {
                "write `package://NAME/PATH`, `file:///ABS/PATH` or a plain path".into()
            }
            ResolveError::FileNotFound { .. } => {
                "check the path, or pass the file with --urdf".into()
            }
        }
    }
}

impl PackagePath {
    /// Reads `ROS_PACKAGE_PATH` and `AMENT_PREFIX_PATH` from the environment.
    pub fn from_env() -> Self {
        let split = |name: &str| -> Vec<PathBuf> {
            std::env::var_os(name)
                .map(|v| {
                    std::env::split_paths(&v)
                        .filter(|p| !p.as_os_str().is_empty())
                        .collect()
                })
                .unwrap_or_default()
        };
        PackagePath {
            ros_package_path: split("ROS_PACKAGE_PATH"),
            ament_prefix_path: split("AMENT_PREFIX_PATH"),
        }
    }

    /// The folder of package `name`, if any search root holds it.
    pub fn find_package(&self, name: &str) -> Option<PathBuf> {
        for prefix in &self.ament_prefix_path {
            let share = prefix.join("share").join(name);
            if share.is_dir() {
                return Some(share);
            }
        }
        for root in &self.ros_package_path {
            if let Some(p) = find_ros_package(root, name) {
                return Some(p);
            }
        }
        None
    }

    /// Every package on the search path, by name, with the folder [`PackagePath::find_package`]
    /// would return for it (for xacro's `$(find PKG)`).
    pub fn all_packages(&self) -> Vec<(String, PathBuf)> {
        let mut out: Vec<(String, PathBuf)> = Vec::new();
        let mut add = |name: String, dir: PathBuf| {
            if !out.iter().any(|(n, _)| *n == name) {
                out.push((name, dir));
            }
        };
        for prefix in &self.ament_prefix_path {
            for d in subdirs(&prefix.join("share")) {
                if let Some(n) = d.file_name().and_then(|n| n.to_str()) {
                    add(n.to_string(), d.clone());
                }
            }
        }
        for root in &self.ros_package_path {
            walk_ros_packages(root, 0, &mut |dir| {
                if let Some(n) = dir.file_name().and_then(|n| n.to_str()) {
                    add(n.to_string(), dir.to_path_buf());
                }
                if let Some(declared) = declared_name(dir) {
                    add(declared, dir.to_path_buf());
                }
                false
            });
        }
        out
    }

    /// Resolves `package://`, `file://` or a plain path (relative to `base_dir`) to an existing file.
    pub fn resolve(&self, uri: &str, base_dir: Option<&Path>) -> Result<PathBuf, ResolveError> {
        let path = if let Some(rest) = uri.strip_prefix("package://") {
            let (package, rel) = rest
                .split_once('/')
                .ok_or_else(|| ResolveError::BadUri { uri: uri.into() })?;
            if package.is_empty() || rel.is_empty() {
                return Err(ResolveError::BadUri { uri: uri.into() });
            }
            let dir = self
                .find_package(package)
                .ok_or_else(|| ResolveError::PackageNotFound {
                    package: package.into(),
                    searched: self.roots(),
                })?;
            dir.join(rel)
        } else if let Some(rest) = uri.strip_prefix("file://") {
            PathBuf::from(rest)
        } else {
            let p = PathBuf::from(uri);
            match base_dir {
                Some(b) if p.is_relative() => b.join(p),
                _ => p,
            }
        };
        if path.is_file() {
            Ok(path)
        } else {
            Err(ResolveError::FileNotFound { path })
        }
    }

    fn roots(&self) -> Vec<PathBuf> {
        self.ros_package_path
            .iter()
            .cloned()
            .chain(self.ament_prefix_path.iter().map(|p| p.join("share")))
            .collect()
    }
}

/// The sub-folders of `dir`, sorted (none when it cannot be read).
fn subdirs(dir: &Path) -> Vec<PathBuf> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    entries.sort();
    entries
}

/// Visits each ROS 1 package under `dir` (a folder holding `package.xml`; packages do not nest),
/// in sorted order, at most 6 folders down, until `visit` returns `true`; returns whether it did.
fn walk_ros_packages(dir: &Path, depth: usize, visit: &mut dyn FnMut(&Path) -> bool) -> bool {
    if depth > 6 {
        return false;
    }
    if dir.join("package.xml").is_file() {
        return visit(dir);
    }
    subdirs(dir)
        .iter()
        .any(|d| walk_ros_packages(d, depth + 1, visit))
}

/// The `<name>` that `dir/package.xml` declares.
fn declared_name(dir: &Path) -> Option<String> {
    let x = std::fs::read_to_string(dir.join("package.xml")).ok()?;
    let s = x.find("<name>")? + 6;
    let e = x[s..].find("</name>")? + s;
    Some(x[s..e].trim().to_string())
}

/// The ROS 1 package `name` under `dir`: a folder holding `package.xml`, named `name` or
/// declaring it as its `<name>`.
fn find_ros_package(dir: &Path, name: &str) -> Option<PathBuf> {
    let mut found = None;
    walk_ros_packages(dir, 0, &mut |pkg| {
        let hit = pkg.file_name().is_some_and(|f| f == name)
            || declared_name(pkg).as_deref() == Some(name);
        if hit {
            found = Some(pkg.to_path_buf());
        }
        hit
    });
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ROS 1 package `baxter_description` (nested one folder down, as in a catkin workspace)
    /// under a fresh temporary root.
    fn ros_root(tag: &str) -> PathBuf {
        let root = std::env::temp_dir().join(format!("imp-rospath-{}-{tag}", std::process::id()));
        let pkg = root.join("src/baxter_description");
        std::fs::create_dir_all(pkg.join("urdf")).unwrap();
        std::fs::write(
            pkg.join("package.xml"),
            "<package><name>baxter_description</name></package>",
        )
        .unwrap();
        std::fs::write(pkg.join("urdf/baxter.urdf"), "<robot name='baxter'/>").unwrap();
        root
    }

    #[test]
    fn package_uri_resolves_through_ros_package_path() {
        let root = ros_root("found");
        let pp = PackagePath {
            ros_package_path: vec![root.clone()],
            ament_prefix_path: vec![],
        };
        let p = pp
            .resolve("package://baxter_description/urdf/baxter.urdf", None)
            .unwrap();
        assert_eq!(p, root.join("src/baxter_description/urdf/baxter.urdf"));
        std::fs::remove_dir_all(&root).ok();
    }

    #[test]
    fn missing_package_names_the_package_and_roots() {
        let root = ros_root("missing");
        let pp = PackagePath {
            ros_package_path: vec![root.clone()],
            ament_prefix_path: vec![],
        };
        let e = pp
            .resolve("package://no_such_pkg/x.urdf", None)
            .unwrap_err();
        assert!(
            matches!(&e, ResolveError::PackageNotFound { package, .. } if package == "no_such_pkg")
        );
        assert!(
            e.help().contains(&root.display().to_string()),
            "{}",
            e.help()
        );
        std::fs::remove_dir_all(&root).ok();
    }

    #[test]
    fn bad_uri_and_missing_file_are_errors() {
        let pp = PackagePath::default();
        assert!(matches!(
            pp.resolve("package://nopath", None),
            Err(ResolveError::BadUri { .. })
        ));
        assert!(matches!(
            pp.resolve("/no/such/file.urdf", None),
            Err(ResolveError::FileNotFound { .. })
        ));
    }

    #[test]
    fn ament_prefix_share_layout() {
        let tmp = std::env::temp_dir().join(format!("imp-ament-{}", std::process::id()));
        std::fs::create_dir_all(tmp.join("share/mypkg/urdf")).unwrap();
        std::fs::write(tmp.join("share/mypkg/urdf/r.urdf"), "<robot name='r'/>").unwrap();
        let pp = PackagePath {
            ros_package_path: vec![],
            ament_prefix_path: vec![tmp.clone()],
        };
        assert_eq!(
            pp.resolve("package://mypkg/urdf/r.urdf", None).unwrap(),
            tmp.join("share/mypkg/urdf/r.urdf")
        );
        std::fs::remove_dir_all(&tmp).ok();
    }
}
