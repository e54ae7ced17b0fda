//! impscript: imp's scripts from Python (check, load, run on the simulator, or tick the controller inside the caller's own loop), built on the library's pipeline, `runtime::run::Session` and `runtime::host::HostBackend`.
//!
//! docs/embedding.md is the user's guide; `impscript/tests/test_impscript.py` are its tests.

mod controller;
mod program;

use imp_core::check::{CheckOptions, check_with};
use imp_core::diagnostics::{Diagnostic as ImpDiagnostic, SourceFile};
use imp_core::model::resolve::PackagePath;
use imp_core::span::line_col;
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;

create_exception!(
    impscript,
    ScriptError,
    PyException,
    "A script that does not check or compile, or whose robot does not load; `.diagnostics` holds the list of Diagnostic."
);

/// One finding of the checker, as `imp check --format json` prints it.
#[pyclass(frozen, get_all, module = "impscript")]
#[derive(Clone)]
pub struct Diagnostic {
    /// The stable code, e.g. `imp::unknown-name`.
    code: String,
    /// `"error"` or `"warning"`.
    severity: String,
    message: String,
    /// The script's name, or None.
    file: Option<String>,
    /// 1-based line and column of the primary span, or None.
    line: Option<usize>,
    column: Option<usize>,
    help: Option<String>,
    /// The diagnostic as `imp check` prints it.
    rendered: String,
}

#[pymethods]
impl Diagnostic {
    fn __repr__(&self) -> String {
        format!(
            "Diagnostic({}, {}, {:?}, {}:{}:{})",
            self.severity,
            self.code,
            self.message,
            self.file.as_deref().unwrap_or("?"),
            self.line.unwrap_or(0),
            self.column.unwrap_or(0)
        )
    }

    fn __str__(&self) -> String {
        self.rendered.clone()
    }
}

impl Diagnostic {
    fn of(d: &ImpDiagnostic) -> Self {
        let (line, column) = match (d.primary_span(), &d.source) {
            (Some(sp), Some(src)) => {
                let (l, c) = line_col(&src.text, sp.start as usize);
                (Some(l), Some(c))
            }
            _ => (None, None),
        };
        Diagnostic {
            code: d.code.to_string(),
            severity: d.severity.as_str().to_string(),
            message: d.message.clone(),
            file: d.source.as_ref().map(|s| s.name.clone()),
            line,
            column,
            help: d.help.clone(),
            rendered: d.render(100),
        }
    }
}

/// The diagnostics of `imp check` for script `text` named `name`, read from folder `base`.
fn check_diagnostics(
    text: &str,
    name: String,
    base: Option<std::path::PathBuf>,
) -> Vec<Diagnostic> {
    let r = check_with(
        text,
        &CheckOptions {
            file_name: name,
            urdf_override: None,
            packages: PackagePath::from_env(),
            base_dir: base,
            models: None,
            xacro_args: Vec::new(),
            params: Vec::new(),
        },
    );
    r.diagnostics.iter().map(Diagnostic::of).collect()
}

/// Checks the script at `path`, as `imp check` does: the list of Diagnostic (empty when clean).
/// A file that cannot be read is one diagnostic, `imp::unreadable-input`.
#[pyfunction]
fn check(py: Python<'_>, path: std::path::PathBuf) -> Vec<Diagnostic> {
    py.detach(|| match std::fs::read_to_string(&path) {
        Ok(text) => check_diagnostics(
            &text,
            path.display().to_string(),
            path.parent().map(std::path::Path::to_path_buf),
        ),
        Err(e) => vec![Diagnostic::of(
            &ImpDiagnostic::error(
                "imp::unreadable-input",
                format!("cannot read `{}`: {e}", path.display()),
            )
            .with_source(SourceFile::new(path.display().to_string(), "")),
        )],
    })
}

/// Checks script `text` (shown in diagnostics as `name`; relative paths from the working folder).
#[pyfunction]
#[pyo3(signature = (text, name = "<text>".to_string()))]
fn check_text(py: Python<'_>, text: String, name: String) -> Vec<Diagnostic> {
    py.detach(|| check_diagnostics(&text, name, None))
}

/// `ScriptError` carrying `diags` (its message is the errors, as `imp check` prints them).
pub(crate) fn script_error(py: Python<'_>, diags: &[ImpDiagnostic]) -> PyErr {
    let list: Vec<Diagnostic> = diags.iter().map(Diagnostic::of).collect();
    let text: Vec<&str> = list
        .iter()
        .filter(|d| d.severity == "error")
        .map(|d| d.rendered.as_str())
        .collect();
    let err = ScriptError::new_err(text.join("\n"));
    if let Ok(l) = PyList::new(py, list) {
        let _ = err.value(py).setattr("diagnostics", l);
    }
    err
}

/// `ValueError` with a diagnostic's code, message and help.
pub(crate) fn value_error(d: &ImpDiagnostic) -> PyErr {
    let help = d
        .help
        .as_deref()
        .map(|h| format!("\nhelp: {h}"))
        .unwrap_or_default();
    PyValueError::new_err(format!("[{}] {}{help}", d.code, d.message))
}

#[pymodule]
fn impscript(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScriptError", m.py().get_type::<ScriptError>())?;
    m.add_class::<Diagnostic>()?;
    m.add_class::<program::Program>()?;
    m.add_class::<program::Run>()?;
    m.add_class::<controller::Controller>()?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(check_text, m)?)?;
    m.add_function(wrap_pyfunction!(program::load, m)?)?;
    Ok(())
}
