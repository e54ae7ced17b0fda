//! Checking a script: parse, resolve names, evaluate quantities to SI, load the URDF and run
//! every lint, returning a typed [`Program`] when there are no errors.

pub mod elements;
pub mod include;
pub mod lints;
pub mod model_cache;
pub mod program;
pub mod resolve;
pub mod units;
pub mod value;

pub use program::Program;

use crate::diagnostics::{Diagnostic, Severity, SourceFile};
use crate::model::Model;
use crate::model::resolve::PackagePath;
use crate::span::{Span, line_col};
use lints::model_not_found::ModelNotFound;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The outcome of checking one script.
#[derive(Debug)]
pub struct CheckResult {
    /// The resolved program; `None` when any error was found.
    pub program: Option<Program>,
    /// Every problem found, sorted by position, each carrying the source file.
    pub diagnostics: Vec<Diagnostic>,
    /// The robot model the script was checked against; `None` when no URDF candidate loaded.
    pub model: Option<RobotModel>,
    /// The text the program's spans point into: the script followed by the files it includes
    /// (`None`: the script has no include, and the spans point into its own text).
    pub joined: Option<Arc<SourceFile>>,
    /// With includes: where each file starts in `joined`, and the file (the script first).
    pub files: Vec<(usize, Arc<SourceFile>)>,
    /// The script's params with the values it was checked with (also when it has errors).
    pub params: Vec<program::Param>,
}

/// The robot model a script is checked against, and where it was found. It dereferences to the
/// [`Model`], so the checker asks the model itself for frames, joints and chains.
#[derive(Clone, Debug)]
pub struct RobotModel {
    pub model: Model,
    /// The URDF file read.
    pub path: PathBuf,
    /// How the script named it: the URI that resolved, or the `--urdf` path as given.
    pub source: String,
}

impl std::ops::Deref for RobotModel {
    type Target = Model;

    fn deref(&self) -> &Model {
        &self.model
    }
}

impl CheckResult {
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }
}

/// How to find the robot model while checking.
#[derive(Clone, Debug, Default)]
pub struct CheckOptions {
    /// Name shown in diagnostics (a file path).
    pub file_name: String,
    /// Use this URDF instead of the script's candidates (`--urdf`).
    pub urdf_override: Option<PathBuf>,
    /// Where `package://` URIs are looked up.
    pub packages: PackagePath,
    /// Folder that relative URDF paths are taken from (the script's folder).
    pub base_dir: Option<PathBuf>,
    /// Models already loaded (by a long-lived client such as `imp lsp`); `None` reads the URDF.
    pub models: Option<model_cache::ModelCache>,
    /// Arguments for a `.xacro` description (`--xacro-arg name:=value`), after the robot
    /// block's own `xacro_args` (a later value of a name wins, as in xacro).
    pub xacro_args: Vec<String>,
    /// `--set NAME=VALUE`: (name, value text) for the script's params; the value is read as
    /// an expression in the script's units (a later pair for a name wins).
    pub params: Vec<(String, String)>,
}

/// Checks `source` with the URDF search path from the environment.
pub fn check(source: &str) -> CheckResult {
    check_with(
        source,
        &CheckOptions {
            file_name: "<input>".into(),
            packages: PackagePath::from_env(),
            ..CheckOptions::default()
        },
    )
}

/// Checks the script in `path` (which must already be read into `source`).
pub fn check_file(
    path: &Path,
    source: &str,
    urdf_override: Option<PathBuf>,
    xacro_args: Vec<String>,
) -> CheckResult {
    check_with(
        source,
        &CheckOptions {
            file_name: path.display().to_string(),
            urdf_override,
            packages: PackagePath::from_env(),
            base_dir: path.parent().map(Path::to_path_buf),
            models: None,
            xacro_args,
            params: Vec::new(),
        },
    )
}

/// Stack for the checking thread: parsing and evaluation recurse once per nesting level and per
/// operator, and debug builds use large frames. The limits in `syntax::parse` bound the depth;
/// this makes sure the bound fits. (Only reserved address space; pages are used as touched.)
const CHECK_STACK_BYTES: usize = 256 << 20;

/// Checks `source` with explicit options.
pub fn check_with(source: &str, opts: &CheckOptions) -> CheckResult {
    std::thread::scope(|s| {
        match std::thread::Builder::new()
            .name("imp-check".into())
            .stack_size(CHECK_STACK_BYTES)
            .spawn_scoped(s, || check_here(source, opts))
        {
            Ok(h) => match h.join() {
                Ok(r) => r,
                Err(panic) => std::panic::resume_unwind(panic),
            },
            Err(_) => check_here(source, opts),
        }
    })
}

fn check_here(main: &str, opts: &CheckOptions) -> CheckResult {
    let sources = include::Sources::gather(&opts.file_name, main, opts.base_dir.as_deref());
    let source = sources.text.as_str();
    let (ast, mut diags) = crate::syntax::parse(source);
    let model = load_model(&ast, opts, &mut diags);
    let mut r = resolve::Resolver::new(model.as_ref());
    r.set_params(&opts.params);
    let program = r.program(&ast, source.chars().next().map_or(0, char::len_utf8));
    diags.append(&mut r.diags);
    let cx = lints::LintContext {
        program: &program,
        model: model.as_ref(),
        spans: &r.spans,
    };
    lints::run_program_lints(&cx, &mut diags);
    // A phase of a `repeat` block runs once per pass: report each problem once.
    let mut seen: Vec<(String, String, Option<crate::span::Span>)> = Vec::new();
    diags.retain(|d| {
        let key = (d.code.to_string(), d.message.clone(), d.primary_span());
        let new = !seen.contains(&key);
        if new {
            seen.push(key);
        }
        new
    });
    let src = SourceFile::new(opts.file_name.clone(), source);
    let mut diags: Vec<Diagnostic> = finish_unplaced(diags, &ast.allows, &src)
        .into_iter()
        .map(|d| sources.place(d))
        .collect();
    diags.extend(sources.diags.iter().cloned());
    // In file order: the script's own first, then each included file's.
    diags.sort_by_key(|d| {
        let part = sources.part_index(d);
        (
            part,
            d.primary_span().map_or(0, |s| s.start),
            d.code.clone(),
        )
    });
    let ok = !diags.iter().any(Diagnostic::is_error);
    let params = r.params().to_vec();
    CheckResult {
        params,
        program: ok.then_some(program),
        diagnostics: diags,
        model,
        joined: sources.has_includes().then_some(src),
        files: if sources.has_includes() {
            sources.files()
        } else {
            Vec::new()
        },
    }
}

/// Loads the first URDF candidate that resolves, or warns that none did.
fn load_model(
    ast: &crate::syntax::Ast,
    opts: &CheckOptions,
    diags: &mut Vec<Diagnostic>,
) -> Option<RobotModel> {
    let robot = ast.items.iter().find_map(|i| match &i.node {
        crate::syntax::ast::Item::Robot(r) => Some(r),
        _ => None,
    })?;
    let span = robot
        .sources
        .iter()
        .map(|s| s.span)
        .reduce(Span::join)
        .unwrap_or(robot.name.span);
    let mut tried = Vec::new();
    let candidates: Vec<(PathBuf, String)> = match &opts.urdf_override {
        Some(p) => vec![(p.clone(), p.display().to_string())],
        None => robot
            .sources
            .iter()
            .filter_map(
                |s| match opts.packages.resolve(&s.node, opts.base_dir.as_deref()) {
                    Ok(p) => Some((p, s.node.clone())),
                    Err(e) => {
                        tried.push(format!("`{}`: {e}", s.node));
                        None
                    }
                },
            )
            .collect(),
    };
    let xacro_args: Vec<String> = robot
        .xacro_args
        .iter()
        .flat_map(|a| a.node.split_whitespace().map(str::to_string))
        .chain(opts.xacro_args.iter().cloned())
        .collect();
    for (path, source) in candidates {
        let read = |path: &Path| {
            if crate::model::xacro::is_xacro(path) {
                return Model::from_description(path, &xacro_args, &opts.packages);
            }
            match std::fs::read_to_string(path) {
                Ok(text) => Model::from_urdf_str(&text, &path.display().to_string()),
                Err(_) => Model::from_urdf_file(path),
            }
        };
        // A path that is no file is a candidate not found.
        if !path.is_file() {
            let why = std::fs::read_to_string(&path)
                .err()
                .map_or_else(|| "not a file".to_string(), |e| e.to_string());
            tried.push(format!("`{}`: {why}", path.display()));
            continue;
        }
        let loaded = match &opts.models {
            Some(cache) => cache.get_or_load(&path, || read(&path)),
            None => read(&path),
        };
        match loaded {
            Ok(model) => {
                return Some(RobotModel {
                    model,
                    path,
                    source,
                });
            }
            // A file that exists but does not load is broken, not missing: report the URDF
            // loader's own diagnostic (code, line and help in that file) as an error.
            Err(mut d) => {
                d.severity = Severity::Error;
                diags.push(d);
                return None;
            }
        }
    }
    diags.push(
        ModelNotFound {
            tried: &tried,
            from_flag: opts.urdf_override.is_some(),
        }
        .diag(span),
    );
    None
}

/// Attaches the source and drops warnings silenced by `# allow(code)`. Spans are left as
/// produced (tests check that they lie inside the file).
/// The diagnostics that no `# allow(...)` comment silences; those without a source are left
/// for [`include::Sources::place`] to place.
fn finish_unplaced(
    diags: Vec<Diagnostic>,
    allows: &[crate::syntax::ast::Allow],
    src: &Arc<SourceFile>,
) -> Vec<Diagnostic> {
    diags
        .into_iter()
        .filter(|d| {
            if d.severity == Severity::Error {
                return true;
            }
            let line = d
                .primary_span()
                .map(|s| line_col(&src.text, s.start as usize).0);
            !allows.iter().any(|a| {
                a.code == d.code
                    && (a.file_wide || line.is_some_and(|l| a.line + 1 == l || a.line == l))
            })
        })
        .collect()
}
