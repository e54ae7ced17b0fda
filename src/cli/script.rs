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

/// The value parser of `--set NAME=VALUE`: the name, and the value's text, which the checker
/// reads as an expression in the script's units (so every unit spelling works).
pub fn parse_set(arg: &str) -> Result<(String, String), String> {
    let Some((name, value)) = arg.split_once('=') else {
        return Err(format!(
            "expected NAME=VALUE, as in `--set table_z=12cm`, found `{arg}`"
        ));
    };
    let name = name.trim();
    let ident = name.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ident {
        return Err(format!(
            "`{name}` is not a param name (letters, digits and `_`), in `{arg}`"
        ));
    }
    Ok((name.to_string(), value.to_string()))
}

/// Loads `path` with the script's params set by `params` (`--set`), printing its warnings, or
/// its diagnostics and the exit code on failure: 2 for unreadable input or a bad `--rate`, 1
/// for errors in the script, its `--set` values or its model.
pub fn load(
    path: &Path,
    urdf: Option<PathBuf>,
    xacro_args: &[String],
    rate_hz: Option<f64>,
    params: &[(String, String)],
    width: usize,
) -> Result<Loaded, ExitCode> {
    let options = LoadOptions {
        urdf,
        rate_hz,
        xacro_args: xacro_args.to_vec(),
        params: params.to_vec(),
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
