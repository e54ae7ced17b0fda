//! Shared by `imp compile`, `imp run` and `imp sim-serve`: load a script through
//! [`crate::pipeline`], print its diagnostics and pick the exit code.

use crate::diagnostics::Diagnostic;
pub use crate::pipeline::Loaded;
use crate::pipeline::{self, LoadOptions};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Prints diagnostics to stderr at `width` columns.
pub fn print_diagnostics(diags: &[Diagnostic], width: usize) {
    for d in diags {
        eprint!("{}", d.render(width));
    }
}

/// Loads `path`, printing its warnings, or its diagnostics and the exit code on failure: 2 for
/// unreadable input or a bad `--rate`, 1 for errors in the script or its model.
pub fn load(
    path: &Path,
    urdf: Option<PathBuf>,
    xacro_args: &[String],
    rate_hz: Option<f64>,
    width: usize,
) -> Result<Loaded, ExitCode> {
    let options = LoadOptions {
        urdf,
        rate_hz,
        xacro_args: xacro_args.to_vec(),
        ..LoadOptions::default()
    };
    match pipeline::load(path, &options) {
        Ok(loaded) => {
            print_diagnostics(&loaded.warnings, width);
            Ok(loaded)
        }
        Err(diags) => {
            print_diagnostics(&diags, width);
            let usage = diags
                .iter()
                .any(|d| d.code == "imp::unreadable-input" || d.code == "imp::bad-rate");
            Err(ExitCode::from(if usage { 2 } else { 1 }))
        }
    }
}
