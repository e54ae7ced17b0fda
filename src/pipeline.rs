//! The library pipeline: read a script, check it, load its robot model and compile its schedule,
//! returning every diagnostic instead of printing it (the CLI prints them and picks the exit code).

use crate::check::{CheckOptions, Program, RobotModel, check_with};
use crate::compile::schedule::Schedule;
use crate::diagnostics::{Diagnostic, SourceFile};
use crate::model::Model;
use crate::model::resolve::PackagePath;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// How to load a script.
#[derive(Clone, Debug)]
pub struct LoadOptions {
    /// Use this URDF instead of the script's candidates (`--urdf`).
    pub urdf: Option<PathBuf>,
    /// Replace the script's control rate (`--rate`), Hz.
    pub rate_hz: Option<f64>,
    /// Where `package://` URIs are looked up.
    pub packages: PackagePath,
    /// Arguments for a `.xacro` description (`--xacro-arg name:=value`).
    pub xacro_args: Vec<String>,
    /// `--set NAME=VALUE`: the script's params to set, as (name, value text); the text is
    /// read as an expression in the script's units (`12cm`, `1200 N/m`, `[0.46, 0.0] m`).
    pub params: Vec<(String, String)>,
    /// Models already loaded, shared between loads (a sweep's runs read a URDF once).
    pub models: Option<crate::check::model_cache::ModelCache>,
}

impl Default for LoadOptions {
    /// No overrides; packages from `ROS_PACKAGE_PATH` and `AMENT_PREFIX_PATH`.
    fn default() -> Self {
        LoadOptions {
            urdf: None,
            rate_hz: None,
            packages: PackagePath::from_env(),
            xacro_args: Vec::new(),
            params: Vec::new(),
            models: None,
        }
    }
}

/// A script that checked clean and compiled, with the model it compiled against.
pub struct Loaded {
    pub source: Arc<SourceFile>,
    pub program: Program,
    pub model: Model,
    pub urdf_path: PathBuf,
    pub schedule: Schedule,
    /// Warnings the checker found (the script still compiled).
    pub warnings: Vec<Diagnostic>,
}

/// A `--rate` the controller accepts: 1 Hz to 100 kHz, else `imp::bad-rate`.
pub fn check_rate(rate: f64) -> Result<(), Diagnostic> {
    if rate.is_finite() && (1.0..=100_000.0).contains(&rate) {
        Ok(())
    } else {
        Err(Diagnostic::error(
            "imp::bad-rate",
            format!("--rate must be between 1 and 100000 Hz, got {rate}"),
        ))
    }
}

/// Reads, checks and compiles the script in `path`. On failure every diagnostic found so far is
/// returned (warnings included), in the order found.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Loaded, Vec<Diagnostic>> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        vec![
            Diagnostic::error(
                "imp::unreadable-input",
                format!("cannot read `{}`: {e}", path.display()),
            )
            .with_source(SourceFile::new(path.display().to_string(), "")),
        ]
    })?;
    load_source(
        &path.display().to_string(),
        text,
        path.parent().map(Path::to_path_buf),
        options,
    )
}

/// Checks and compiles script `text`, shown in diagnostics as `name`; relative URDF paths are
/// taken from `base_dir`.
pub fn load_source(
    name: &str,
    text: String,
    base_dir: Option<PathBuf>,
    options: &LoadOptions,
) -> Result<Loaded, Vec<Diagnostic>> {
    let checked = check_with(
        &text,
        &CheckOptions {
            file_name: name.to_string(),
            urdf_override: options.urdf.clone(),
            packages: options.packages.clone(),
            base_dir,
            models: options.models.clone(),
            xacro_args: options.xacro_args.clone(),
            params: options.params.clone(),
        },
    );
    let mut diags = checked.diagnostics;
    let Some(mut program) = checked
        .program
        .filter(|_| !diags.iter().any(Diagnostic::is_error))
    else {
        return Err(diags);
    };
    if let Some(rate) = options.rate_hz {
        if let Err(d) = check_rate(rate) {
            diags.push(d);
            return Err(diags);
        }
        program.robot.rate_hz = rate;
    }
    // With includes, the program's spans point into the joined text of every file.
    let source = checked
        .joined
        .clone()
        .unwrap_or_else(|| SourceFile::new(name, text));
    // The model the checker loaded: the URDF is read once.
    let Some(RobotModel {
        model,
        path: urdf_path,
        ..
    }) = checked.model
    else {
        diags.push(Diagnostic::error("imp::model-not-found", "none of the robot's URDF candidates could be found")
            .with_label(program.robot.span, "")
            .with_source(source)
            .with_help("set ROS_PACKAGE_PATH / AMENT_PREFIX_PATH (see scripts/env.sh), run `bash scripts/setup.sh`, or pass --urdf FILE"));
        return Err(diags);
    };
    match Schedule::compile(&program, &model, Arc::clone(&source)) {
        Ok(mut schedule) => {
            schedule.files = checked.files;
            Ok(Loaded {
                source,
                program,
                model,
                urdf_path,
                schedule,
                warnings: diags,
            })
        }
        Err(mut errors) => {
            diags.append(&mut errors);
            Err(diags)
        }
    }
}

/// The first error of a failed [`load`] (its cause), for callers that report one diagnostic.
pub fn first_error(diags: Vec<Diagnostic>) -> Diagnostic {
    let n = diags.iter().filter(|d| d.is_error()).count();
    match diags.into_iter().find(Diagnostic::is_error) {
        Some(d) if n > 1 => {
            let more = format!(
                "{} more error(s) follow it: run `imp check` on the script",
                n - 1
            );
            let help = match &d.help {
                Some(h) => format!("{h}; {more}"),
                None => more,
            };
            d.with_help(help)
        }
        Some(d) => d,
        None => Diagnostic::error("imp::load-failed", "the script did not load"),
    }
}
