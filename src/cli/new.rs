//! `imp new --urdf U --tip LINK`: write a starter script for a robot (see [`crate::starter`]).

use crate::model::resolve::PackagePath;
use crate::starter::{StarterRequest, source_for, starter};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `imp new`.
#[derive(clap::Args, Debug)]
pub struct NewArgs {
    /// The robot description: a `.urdf` or `.urdf.xacro` path, or a `package://` URI.
    #[arg(long)]
    pub urdf: String,
    /// The link the arm ends at (`imp urdf` lists the chains).
    #[arg(long)]
    pub tip: String,
    /// The link the arm starts from (default: the root link).
    #[arg(long)]
    pub base: Option<String>,
    /// The control rate, Hz.
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// An argument for a `.xacro` description, `name:=value` (repeatable).
    #[arg(long = "xacro-arg", value_name = "NAME:=VALUE")]
    pub xacro_arg: Vec<String>,
    /// Write the script here instead of printing it (an existing file is not overwritten).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Overwrite the `-o` file if it exists.
    #[arg(long)]
    pub force: bool,
    /// Width of the error output in columns.
    #[arg(long, default_value_t = 100)]
    pub width: usize,
}

/// Runs `imp new`. Exit code 0: written; 1: the description or the chain has errors; 2: bad usage
/// (a description not found, an output that exists or cannot be written, a bad rate).
pub fn run(args: &NewArgs) -> ExitCode {
    if let Err(d) = crate::pipeline::check_rate(args.rate) {
        eprint!("{}", d.render(args.width));
        return ExitCode::from(2);
    }
    if let Some(out) = &args.output
        && out.exists()
        && !args.force
    {
        eprintln!(
            "error: `{}` exists; pass --force to overwrite it",
            out.display()
        );
        return ExitCode::from(2);
    }
    let packages = PackagePath::from_env();
    let (path, model) = match super::urdf::load_description(&args.urdf, &args.xacro_arg, &packages)
    {
        Ok(m) => m,
        Err(d) => return super::urdf::load_failed(&d, args.width),
    };
    let script_dir = args
        .output
        .as_ref()
        .and_then(|o| o.parent())
        .map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        })
        .unwrap_or(Path::new("."));
    let req = StarterRequest {
        urdf_source: source_for(&args.urdf, &path, script_dir),
        urdf_path: path,
        xacro_args: args.xacro_arg.clone(),
        base: args.base.clone(),
        tip: args.tip.clone(),
        rate_hz: args.rate,
        packages,
    };
    let s = match starter(&model, &req) {
        Ok(s) => s,
        Err(d) => {
            eprint!("{}", d.render(args.width));
            return ExitCode::from(1);
        }
    };
    for w in &s.warnings {
        eprint!("{}", w.render(args.width));
    }
    let p = s.start.tip_position;
    match &args.output {
        Some(out) => {
            if let Err(e) = std::fs::write(out, &s.text) {
                eprintln!("error: cannot write `{}`: {e}", out.display());
                return ExitCode::from(2);
            }
            eprintln!(
                "wrote {}: arm `{} -> {}`, start tip at [{:.3}, {:.3}, {:.3}] m, table top at z = {:.3} m\n\
                 next: imp check {0} && imp run {0} --report report/starter",
                out.display(),
                s.base,
                args.tip,
                p[0],
                p[1],
                p[2],
                s.table_top
            );
        }
        None => super::print_stdout(s.text.trim_end()),
    }
    ExitCode::SUCCESS
}
