//! A script through the pipeline into the simulator, as `imp run` does it: load (check, model,
//! compile) with the tests' model lookup, then the simulator built from the loaded model.
#![allow(dead_code)]

use imp::backends::sim_backend::{SimBackend, sim_config};
use imp::pipeline::{LoadOptions, Loaded, load, load_source};
use std::path::{Path, PathBuf};

fn options() -> LoadOptions {
    LoadOptions {
        packages: super::robots::package_path(),
        ..LoadOptions::default()
    }
}

/// Loads the script at `path` (relative paths from the crate root), failing with its
/// diagnostics if it does not load.
pub fn load_script(path: &Path) -> Loaded {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    match load(&path, &options()) {
        Ok(l) => l,
        Err(d) => panic!("{} does not load: {d:?}", path.display()),
    }
}

/// [`load_script`] with `--set NAME=VALUE` params.
pub fn load_script_with(path: &Path, params: &[(&str, &str)]) -> Loaded {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    let opts = LoadOptions {
        params: params
            .iter()
            .map(|(n, v)| (n.to_string(), v.to_string()))
            .collect(),
        ..options()
    };
    match load(&path, &opts) {
        Ok(l) => l,
        Err(d) => panic!("{} does not load: {d:?}", path.display()),
    }
}

/// Loads the script text `text`, named `name` in diagnostics, with relative paths from `base`
/// (none: the current folder), failing with its diagnostics if it does not load.
pub fn load_text(name: &str, text: String, base: Option<PathBuf>) -> Loaded {
    match load_source(name, text, base, &options()) {
        Ok(l) => l,
        Err(d) => panic!("{name} does not load: {d:?}"),
    }
}

/// The simulator for `loaded`, its scene and start as the script gives them, with `seed`.
pub fn sim_backend(loaded: &Loaded, seed: u64) -> SimBackend {
    SimBackend::from_model(
        &loaded.model,
        &loaded.urdf_path,
        sim_config(&loaded.schedule, seed, false),
    )
    .expect("simulator")
}
