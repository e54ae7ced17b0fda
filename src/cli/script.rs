//! Shared by `imp compile` and `imp run`: read a script, check it, load its robot model and compile the schedule, printing diagnostics on the way.

use crate::check::check_file;
use crate::compile::schedule::Schedule;
use crate::diagnostics::{Diagnostic, SourceFile};
use crate::model::Model;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

/// A script that checked clean and compiled, with the model it compiled against.
pub struct Loaded {
    pub schedule: Schedule,
    pub model: Model,
    pub urdf_path: PathBuf,
}

/// Prints diagnostics to stderr at `width` columns.
pub fn print_diagnostics(diags: &[Diagnostic], width: usize) {
    for d in diags {
        eprint!("{}", d.render(width));
    }
}

/// Reads, checks and compiles `path`. On failure the diagnostics are printed and the exit code
/// returned: 2 for unreadable input, 1 for errors in the script or its model.
pub fn load(
    path: &Path,
    urdf: Option<PathBuf>,
    rate_hz: Option<f64>,
    width: usize,
) -> Result<Loaded, ExitCode> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            let d = Diagnostic::error(
                "imp::unreadable-input",
                format!("cannot read `{}`: {e}", path.display()),
            )
            .with_source(SourceFile::new(path.display().to_string(), ""));
            print_diagnostics(&[d], width);
            return Err(ExitCode::from(2));
        }
    };
    let checked = check_file(path, &text, urdf);
    print_diagnostics(&checked.diagnostics, width);
    let Some(mut program) = checked
        .program
        .filter(|_| !checked.diagnostics.iter().any(Diagnostic::is_error))
    else {
        return Err(ExitCode::from(1));
    };
    if let Some(rate) = rate_hz {
        if !(rate.is_finite() && (1.0..=100_000.0).contains(&rate)) {
            eprintln!("error[imp::bad-rate]: --rate must be between 1 and 100000 Hz, got {rate}");
            return Err(ExitCode::from(2));
        }
        program.robot.rate_hz = rate;
    }
    let source = SourceFile::new(path.display().to_string(), text);
    let Some(urdf_path) = program.robot.urdf_path.clone() else {
        let d = Diagnostic::error("imp::model-not-found", "none of the robot's URDF candidates could be found")
            .with_label(program.robot.span, "")
            .with_source(source)
            .with_help("set ROS_PACKAGE_PATH / AMENT_PREFIX_PATH (see scripts/env.sh), run `bash scripts/setup.sh`, or pass --urdf FILE");
        print_diagnostics(&[d], width);
        return Err(ExitCode::from(1));
    };
    let model = match Model::from_urdf_file(&urdf_path) {
        Ok(m) => m,
        Err(d) => {
            print_diagnostics(&[d], width);
            return Err(ExitCode::from(1));
        }
    };
    match Schedule::compile(&program, &model, Arc::clone(&source)) {
        Ok(schedule) => Ok(Loaded {
            schedule,
            model,
            urdf_path,
        }),
        Err(diags) => {
            print_diagnostics(&diags, width);
            Err(ExitCode::from(1))
        }
    }
}
