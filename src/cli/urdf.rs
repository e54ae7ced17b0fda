//! `imp urdf FILE|package://…`: what a robot description holds, for writing a script against it:
//! its tree, joints, links, chains and a start pose per chain (text or JSON).

use super::check::Format;
use crate::diagnostics::Diagnostic;
use crate::model::resolve::PackagePath;
use crate::model::survey::{ChainInfo, Survey, survey};
use crate::model::{Model, resolve_description};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `imp urdf`.
#[derive(clap::Args, Debug)]
pub struct UrdfArgs {
    /// The robot description: a `.urdf` or `.urdf.xacro` path, or a `package://` URI.
    pub model: String,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// An argument for a `.xacro` description, `name:=value` (repeatable).
    #[arg(long = "xacro-arg", value_name = "NAME:=VALUE")]
    pub xacro_arg: Vec<String>,
    /// Width of the error output in columns.
    #[arg(long, default_value_t = 100)]
    pub width: usize,
}

/// Resolves `uri` (a path from the working folder or a `package://` URI) and loads the model,
/// as `imp check` would.
pub fn load_description(
    uri: &str,
    xacro_args: &[String],
    packages: &PackagePath,
) -> Result<(PathBuf, Model), Diagnostic> {
    let path = resolve_description(uri, packages)?;
    let model = Model::from_description(&path, xacro_args, packages)?;
    Ok((path, model))
}

/// Prints why a description did not load; the exit code: 2 when it was not found or could not
/// be read, 1 when it has errors.
pub fn load_failed(d: &Diagnostic, width: usize) -> ExitCode {
    eprint!("{}", d.render(width));
    let missing = d.code == "imp::urdf-not-found" || d.code == "imp::urdf-unreadable";
    ExitCode::from(if missing { 2 } else { 1 })
}

/// Runs `imp urdf`. Exit code 0: printed; 1: the description has errors; 2: it was not found.
pub fn run(args: &UrdfArgs) -> ExitCode {
    let packages = PackagePath::from_env();
    let (path, model) = match load_description(&args.model, &args.xacro_arg, &packages) {
        Ok(m) => m,
        Err(d) => return load_failed(&d, args.width),
    };
    let s = survey(&model);
    match args.format {
        Format::Json => {
            let mut v = serde_json::to_value(&s).unwrap_or_default();
            v["file"] = serde_json::Value::String(path.display().to_string());
            super::print_stdout(&serde_json::to_string_pretty(&v).unwrap_or_default());
        }
        Format::Human => super::print_stdout(&human(&s, &path)),
    }
    ExitCode::SUCCESS
}

fn limit(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.3}"))
}

fn human(s: &Survey, path: &std::path::Path) -> String {
    let mut o = String::new();
    let movable = s.joints.iter().filter(|j| j.kind != "fixed").count();
    let _ = writeln!(
        o,
        "robot `{}` ({})\n  {} links, {} joints ({movable} movable), total mass {:.3} kg\n",
        s.name,
        path.display(),
        s.links.len(),
        s.joints.len(),
        s.total_mass
    );
    let _ = writeln!(o, "tree");
    tree(s, &s.root, "  ", &mut o);
    let _ = writeln!(
        o,
        "\nmovable joints (limits in rad or m; effort N·m or N; velocity rad/s or m/s)"
    );
    let _ = writeln!(
        o,
        "  {:<28} {:<11} {:>9} {:>9} {:>9} {:>9}",
        "name", "type", "lower", "upper", "effort", "velocity"
    );
    for j in s.joints.iter().filter(|j| j.kind != "fixed") {
        let mimic = j
            .mimic
            .as_ref()
            .map_or(String::new(), |m| format!("  (follows {m})"));
        let _ = writeln!(
            o,
            "  {:<28} {:<11} {:>9} {:>9} {:>9.3} {:>9.3}{mimic}",
            j.name,
            j.kind,
            limit(j.lower),
            limit(j.upper),
            j.effort,
            j.velocity
        );
    }
    let _ = writeln!(o, "\nlinks (mass, collision shapes)");
    for l in &s.links {
        let shapes = if l.collision.is_empty() {
            "no collision".to_string()
        } else {
            l.collision.join("; ")
        };
        let _ = writeln!(o, "  {:<28} {:>8.3} kg  {shapes}", l.name, l.mass);
    }
    let _ = writeln!(
        o,
        "\nchains from the root to each leaf, with a start pose inside the limits and away from\n\
         singularities (the tip pointing down where it can, for work on a table)"
    );
    for c in &s.chains {
        chain(c, &mut o);
    }
    o
}

fn tree(s: &Survey, link: &str, indent: &str, o: &mut String) {
    let _ = writeln!(o, "{indent}{link}");
    let children: Vec<_> = s.joints.iter().filter(|j| j.parent == link).collect();
    for j in children {
        let _ = writeln!(o, "{indent}  └ {} ({})", j.name, j.kind);
        tree(s, &j.child, &format!("{indent}    "), o);
    }
}

fn chain(c: &ChainInfo, o: &mut String) {
    let _ = writeln!(o, "  {} -> {}: {} DOF", c.base, c.tip, c.dofs);
    let Some(st) = &c.start else {
        return;
    };
    let q: Vec<String> = st.q.iter().map(|v| format!("{v:.3}")).collect();
    let p = st.tip_position;
    let r = st.tip_rpy;
    let _ = writeln!(
        o,
        "    arm a = chain({} -> {})\n    start a = [{}] rad\n    \
         # tip at [{:.3}, {:.3}, {:.3}] m, rpy [{:.3}, {:.3}, {:.3}] rad{}; condition number {:.1}; \
         {:.0}% of a range from the nearest limit",
        c.base,
        c.tip,
        q.join(", "),
        p[0],
        p[1],
        p[2],
        r[0],
        r[1],
        r[2],
        if st.tip_down { ", pointing down" } else { "" },
        st.condition,
        st.limit_margin * 100.0
    );
}
