//! `imp check FILE...`: lint scripts and print diagnostics (miette graphical or JSON).

use crate::check::check_file;
use crate::diagnostics::{Diagnostic, SourceFile, diagnostics_json};
use std::path::PathBuf;
use std::process::ExitCode;

/// Output format of `imp check`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Human,
    Json,
}

/// Arguments of `imp check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Scripts to check.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// Use this URDF file instead of the script's `urdf(...)` candidates.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// An argument for a `.xacro` robot description, `name:=value` (repeatable; after the robot
    /// block's `xacro_args`).
    #[arg(long = "xacro-arg", value_name = "NAME:=VALUE")]
    pub xacro_arg: Vec<String>,
    /// Width of the human output in columns.
    #[arg(long, default_value_t = 100)]
    pub width: usize,
}

/// Runs `imp check`. Exit code 0: no errors; 1: errors found; 2: a file could not be read.
pub fn run(args: &CheckArgs) -> ExitCode {
    let mut all: Vec<Diagnostic> = Vec::new();
    let mut unreadable = false;
    if let Some(u) = args.urdf.as_ref().filter(|u| !u.is_file()) {
        eprintln!("error: --urdf `{}` is not a readable file", u.display());
        return ExitCode::from(2);
    }
    for f in &args.files {
        match std::fs::read_to_string(f) {
            Ok(text) => {
                let r = check_file(f, &text, args.urdf.clone(), args.xacro_arg.clone());
                all.extend(r.diagnostics);
            }
            Err(e) => {
                unreadable = true;
                all.push(
                    Diagnostic::error(
                        "imp::unreadable-input",
                        format!("cannot read `{}`: {e}", f.display()),
                    )
                    .with_source(SourceFile::new(f.display().to_string(), "")),
                );
            }
        }
    }
    match args.format {
        Format::Json => super::print_stdout(&diagnostics_json(&all).to_string()),
        Format::Human => {
            let mut last_file: Option<&str> = None;
            for d in &all {
                // miette's report shows line and column only: name the file when it changes.
                let file = d.source.as_ref().map(|s| s.name.as_str());
                if args.files.len() > 1 && file != last_file {
                    eprintln!("--> {}", file.unwrap_or("<input>"));
                    last_file = file;
                }
                eprint!("{}", d.render(args.width));
            }
            let errors = all.iter().filter(|d| d.is_error()).count();
            let warnings = all.len() - errors;
            if !all.is_empty() {
                eprintln!("{errors} error(s), {warnings} warning(s)");
            }
        }
    }
    if unreadable {
        ExitCode::from(2)
    } else if all.iter().any(Diagnostic::is_error) {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
