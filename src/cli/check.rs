//! `imp check FILE...`: lint scripts and print diagnostics (miette graphical or JSON).

use crate::check::{CheckOptions, CheckResult, check_with};
use crate::diagnostics::{Diagnostic, SourceFile, diagnostics_json};
use crate::model::resolve::PackagePath;
use crate::span::line_col;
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
    /// Set a script's `param`, in the script's units: `--set table_z=12cm`,
    /// `--set hole=[0.46,0.0]m` (repeatable; a later value of a name wins).
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = super::script::parse_set)]
    pub set: Vec<(String, String)>,
    /// Width of the human output in columns.
    #[arg(long, default_value_t = 100)]
    pub width: usize,
}

/// Runs `imp check`. Exit code 0: no errors; 1: errors found; 2: a file could not be read.
pub fn run(args: &CheckArgs) -> ExitCode {
    let mut all: Vec<Diagnostic> = Vec::new();
    let mut unreadable = false;
    let mut params: Vec<serde_json::Value> = Vec::new();
    if let Some(u) = args.urdf.as_ref().filter(|u| !u.is_file()) {
        eprintln!("error: --urdf `{}` is not a readable file", u.display());
        return ExitCode::from(2);
    }
    for f in &args.files {
        match std::fs::read_to_string(f) {
            Ok(text) => {
                let r = check_with(
                    &text,
                    &CheckOptions {
                        file_name: f.display().to_string(),
                        urdf_override: args.urdf.clone(),
                        packages: PackagePath::from_env(),
                        base_dir: f.parent().map(std::path::Path::to_path_buf),
                        models: None,
                        xacro_args: args.xacro_arg.clone(),
                        params: args.set.clone(),
                    },
                );
                params.extend(params_json(f, &text, &r));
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
        Format::Json => {
            let mut out = diagnostics_json(&all);
            // Only scripts with params add the list (other output is unchanged).
            if !params.is_empty() {
                out["params"] = serde_json::Value::Array(params);
            }
            super::print_stdout(&out.to_string());
        }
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

/// The params of a checked script for `--format json`: each with the file and line it is
/// declared on (an included file's own), and the value it was checked with.
fn params_json(file: &std::path::Path, text: &str, r: &CheckResult) -> Vec<serde_json::Value> {
    r.params
        .iter()
        .map(|p| {
            let at = p.span.start as usize;
            let part = r.files.iter().rev().find(|(start, _)| *start <= at);
            let (name, line) = match part {
                Some((start, f)) => (f.name.clone(), line_col(&f.text, at - start).0),
                None => (file.display().to_string(), line_col(text, at).0),
            };
            let mut v = p.to_json();
            v["file"] = serde_json::json!(name);
            v["line"] = serde_json::json!(line);
            v
        })
        .collect()
}
