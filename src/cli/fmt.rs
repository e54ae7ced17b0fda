//! `imp fmt FILE|DIR...`: rewrite scripts in the canonical layout, or with `--check` print a diff
//! and exit 1 when one would change.

use crate::diagnostics::{Diagnostic, SourceFile};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `imp fmt`.
#[derive(clap::Args, Debug)]
pub struct FmtArgs {
    /// Scripts, or folders whose `.imp` files (recursively) are formatted.
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Change no file: print a diff for each that would change and exit 1 if any would.
    #[arg(long)]
    pub check: bool,
}

/// Runs `imp fmt`. Exit code 0: nothing (else) to do; 1: a file would change (`--check`) or has
/// syntax errors; 2: a path could not be read or written.
pub fn run(args: &FmtArgs) -> ExitCode {
    let mut files = Vec::new();
    let mut unreadable = false;
    for p in &args.paths {
        if let Err(e) = collect(p, &mut files) {
            eprintln!(
                "error[imp::unreadable-input]: cannot read `{}`: {e}",
                p.display()
            );
            unreadable = true;
        }
    }
    let mut failed = false;
    for f in &files {
        match fmt_file(f, args.check) {
            Ok(changed) => failed |= changed && args.check,
            Err(Outcome::Broken) => failed = true,
            Err(Outcome::Io) => unreadable = true,
        }
    }
    if unreadable {
        ExitCode::from(2)
    } else if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}

enum Outcome {
    Broken,
    Io,
}

/// Formats one file; `Ok(true)` when it changed (or would, with `check`).
fn fmt_file(f: &Path, check: bool) -> Result<bool, Outcome> {
    let name = f.display().to_string();
    let text = std::fs::read_to_string(f).map_err(|e| {
        eprintln!("error[imp::unreadable-input]: cannot read `{name}`: {e}");
        Outcome::Io
    })?;
    let out = crate::fmt::format_source(&text).map_err(|diags| {
        let source = SourceFile::new(name.clone(), text.clone());
        eprintln!("--> {name}: not formatted");
        for d in diags {
            let d: Diagnostic = d.with_source(source.clone());
            eprint!("{}", d.render(100));
        }
        Outcome::Broken
    })?;
    if out == text {
        return Ok(false);
    }
    if check {
        super::print_stdout(&crate::fmt::unified_diff(&name, &text, &out));
    } else {
        std::fs::write(f, &out).map_err(|e| {
            eprintln!("error[imp::unreadable-input]: cannot write `{name}`: {e}");
            Outcome::Io
        })?;
        eprintln!("formatted {name}");
    }
    Ok(true)
}

/// Adds `p` if it is a file, or every `.imp` file under it (sorted) if it is a folder.
fn collect(p: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    if !p.is_dir() {
        std::fs::metadata(p)?;
        out.push(p.to_path_buf());
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(p)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for e in entries {
        if e.is_dir() {
            collect(&e, out)?;
        } else if e.extension().is_some_and(|x| x == "imp") {
            out.push(e);
        }
    }
    Ok(())
}
