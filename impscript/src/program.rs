//! `impscript.load` and `Program`: a script that checked clean and compiled against its robot, run on imp's simulator as `imp run` runs it (`Run`: outcome, summary, trace), or made into a `Controller`.

use crate::controller::Controller;
use crate::script_error;
use imp_core::backends::sim_backend::{SimBackend, sim_config};
use imp_core::diagnostics::Diagnostic as ImpDiagnostic;
use imp_core::pipeline::{self, LoadOptions, Loaded};
use imp_core::runtime::run::{RunOptions, run};
use imp_core::runtime::summary::Summary;
use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt, PyList, PyString};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// A script that checked clean and compiled against its robot model.
#[pyclass(frozen, module = "impscript")]
pub struct Program {
    pub(crate) loaded: Arc<Loaded>,
}

/// A `params` value before the script's units are known: text in the script's units, or SI.
enum ParamValue {
    Text(String),
    Si(Vec<f64>, bool),
}

/// The `params` dict as (name, value) pairs.
fn read_params(params: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, ParamValue)>> {
    let mut out = Vec::new();
    let Some(params) = params else {
        return Ok(out);
    };
    for (k, v) in params.iter() {
        let name: String = k.extract()?;
        let value = if v.is_instance_of::<PyString>() {
            ParamValue::Text(v.extract()?)
        } else if v.is_instance_of::<PyFloat>() || v.is_instance_of::<PyInt>() {
            ParamValue::Si(vec![v.extract()?], false)
        } else if let Ok(xs) = v.extract::<Vec<f64>>() {
            ParamValue::Si(xs, true)
        } else {
            return Err(PyTypeError::new_err(format!(
                "params[{name:?}]: a string in the script's units (\"12 cm\"), a float in SI, or a list of floats in SI"
            )));
        };
        out.push((name, value));
    }
    Ok(out)
}

/// SI floats as text in the param's SI unit, which the script's evaluator reads back exactly.
fn si_text(xs: &[f64], vector: bool, unit: &str) -> String {
    let nums: Vec<String> = xs.iter().map(|x| format!("{x:?}")).collect();
    let body = if vector {
        format!("[{}]", nums.join(", "))
    } else {
        nums.join("")
    };
    format!("{body} {unit}").trim_end().to_string()
}

/// Loads with `params`: text as given; SI floats in the unit the script declares the param in,
/// which a first load with the text values alone tells.
fn load_with(
    path: &Path,
    urdf: Option<PathBuf>,
    params: Vec<(String, ParamValue)>,
) -> Result<Loaded, Vec<ImpDiagnostic>> {
    let text: Vec<(String, String)> = params
        .iter()
        .filter_map(|(n, v)| match v {
            ParamValue::Text(t) => Some((n.clone(), t.clone())),
            ParamValue::Si(..) => None,
        })
        .collect();
    let mut options = LoadOptions {
        urdf,
        params: text,
        ..LoadOptions::default()
    };
    let first = pipeline::load(path, &options)?;
    if params.iter().all(|(_, v)| matches!(v, ParamValue::Text(_))) {
        return Ok(first);
    }
    options.params = params
        .into_iter()
        .map(|(name, v)| {
            let text = match v {
                ParamValue::Text(t) => t,
                ParamValue::Si(xs, vector) => {
                    // A name the script does not declare goes through as a bare number, and
                    // the checker reports it as for `--set`.
                    let unit = first
                        .program
                        .params
                        .iter()
                        .find(|p| p.name.node == name)
                        .filter(|p| !p.dim.is_none())
                        .map(|p| p.dim.to_string())
                        .unwrap_or_default();
                    si_text(&xs, vector, &unit)
                }
            };
            (name, text)
        })
        .collect();
    drop(first);
    pipeline::load(path, &options)
}

/// Reads, checks and compiles the script at `path` against its robot (`urdf`: a URDF file
/// instead of the script's candidates). `params` sets the script's `param`s: strings in the
/// script's units (`{"table_z": "12 cm"}`) or floats in SI (`{"table_z": 0.12}`). Raises
/// ScriptError with the diagnostics when it does not check or its robot does not load.
#[pyfunction]
#[pyo3(signature = (path, urdf = None, params = None))]
pub fn load(
    py: Python<'_>,
    path: PathBuf,
    urdf: Option<PathBuf>,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<Program> {
    let params = read_params(params)?;
    match py.detach(|| load_with(&path, urdf, params)) {
        Ok(loaded) => Ok(Program {
            loaded: Arc::new(loaded),
        }),
        Err(diags) => Err(script_error(py, &diags)),
    }
}

/// A fresh folder for a run's report when the caller gives none.
fn scratch_dir() -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!("impscript-{}-{n}", std::process::id()))
}

/// The columns of `trace.csv`: its header and each column's cells.
fn read_trace(path: &Path) -> Result<(Vec<String>, Vec<Vec<String>>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols = vec![Vec::new(); header.len()];
    for line in lines {
        for (col, cell) in cols.iter_mut().zip(line.split(',')) {
            col.push(cell.to_string());
        }
    }
    Ok((header, cols))
}

#[pymethods]
impl Program {
    /// The script's params and the values this program was built with, in SI: a float, or a
    /// list of floats for a vector param.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for p in &self.loaded.program.params {
            if p.vector {
                d.set_item(&p.name.node, p.value.clone())?;
            } else {
                d.set_item(&p.name.node, p.value.first().copied().unwrap_or(0.0))?;
            }
        }
        Ok(d)
    }

    /// The phases' labels in order, as the trace's `phase` column has them.
    #[getter]
    fn phases(&self) -> Vec<String> {
        self.loaded
            .schedule
            .phases
            .iter()
            .map(|p| p.label.clone())
            .collect()
    }

    /// The joints of the script's arms, by URDF name, in model order: a joint order that
    /// `controller` accepts.
    #[getter]
    fn arm_joints(&self) -> Vec<String> {
        let names = self.loaded.model.dof_names();
        let mut dofs: Vec<usize> = self
            .loaded
            .schedule
            .arms
            .iter()
            .flat_map(|a| a.chain.dofs().to_vec())
            .collect();
        dofs.sort_unstable();
        dofs.dedup();
        dofs.into_iter().map(|d| names[d].clone()).collect()
    }

    /// Runs the task on imp's simulator as `imp run --seed SEED --max-time MAX_TIME --report
    /// REPORT` does (the same trace, bit for bit), with the GIL released. `report`: the folder
    /// for trace.csv, summary.json and the plots (None: a temporary one, removed afterwards).
    #[pyo3(signature = (backend = "sim", seed = 0, max_time = None, report = None))]
    fn run(
        &self,
        py: Python<'_>,
        backend: &str,
        seed: u64,
        max_time: Option<f64>,
        report: Option<PathBuf>,
    ) -> PyResult<Run> {
        if backend != "sim" {
            return Err(PyValueError::new_err(format!(
                "backend {backend:?}: impscript runs on \"sim\" (imp's simulator); drive a robot with Program.controller"
            )));
        }
        if max_time.is_some_and(|t| !(t.is_finite() && t > 0.0)) {
            return Err(PyValueError::new_err(
                "max_time must be a positive number of seconds",
            ));
        }
        let scratch = report.is_none();
        let dir = report.unwrap_or_else(scratch_dir);
        let loaded = Arc::clone(&self.loaded);
        let opts = RunOptions {
            report_dir: Some(dir.clone()),
            max_time,
            seed,
            ..RunOptions::default()
        };
        let result = py.detach(move || -> Result<_, ImpDiagnostic> {
            let config = sim_config(&loaded.schedule, opts.seed, false);
            let mut sim = SimBackend::from_model(&loaded.model, &loaded.urdf_path, config)?;
            let summary = run(&loaded.schedule, &loaded.model, &mut sim, &opts)?;
            let trace = read_trace(&dir.join("trace.csv"))
                .map_err(|e| ImpDiagnostic::error("imp::report-io", e))?;
            if scratch {
                let _ = std::fs::remove_dir_all(&dir);
            }
            Ok((summary, trace))
        });
        let (summary, (header, cols)) = result.map_err(|d| script_error(py, &[d]))?;
        Run::new(py, summary, header, cols)
    }

    /// A controller for one run of the task inside the caller's loop; `joint_names` is the
    /// order of every q, qd and τ array (every joint of the script's arms, by URDF name, once).
    fn controller(&self, joint_names: Vec<String>) -> PyResult<Controller> {
        Controller::new(Arc::clone(&self.loaded), joint_names)
    }

    fn __repr__(&self) -> String {
        format!(
            "Program({:?}, {} phases)",
            self.loaded.source.name,
            self.loaded.schedule.phases.len()
        )
    }
}

/// A finished run on the simulator.
#[pyclass(frozen, get_all, module = "impscript")]
pub struct Run {
    /// `("succeeded" | "failed", message)`.
    outcome: (String, String),
    /// summary.json, as a dict.
    summary: Py<PyDict>,
    /// trace.csv's columns: numpy float arrays, and `phase` as an array of str.
    trace: Py<PyDict>,
}

/// `("succeeded" | "failed", message)` of a summary: a run that stopped safely or at
/// `max_time` before its task ended failed.
fn outcome(s: &Summary) -> (String, String) {
    if let Some(o) = &s.outcome {
        return (o.status.to_string(), o.message.clone().unwrap_or_default());
    }
    let why = if s.safety.safe_stop {
        s.safety
            .reason
            .clone()
            .unwrap_or_else(|| "a safe stop".into())
    } else {
        format!(
            "the run stopped at {} s before the task ended",
            s.sim_time_s
        )
    };
    ("failed".into(), why)
}

/// A JSON value as a Python object (through the `json` module).
pub(crate) fn json_dict<'py>(py: Python<'py>, s: &Summary) -> PyResult<Bound<'py, PyDict>> {
    let text = serde_json::to_string(s).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(py
        .import("json")?
        .call_method1("loads", (text,))?
        .cast_into::<PyDict>()?)
}

impl Run {
    fn new(
        py: Python<'_>,
        summary: Summary,
        header: Vec<String>,
        cols: Vec<Vec<String>>,
    ) -> PyResult<Self> {
        let trace = PyDict::new(py);
        let np = py.import("numpy")?;
        for (name, col) in header.iter().zip(cols) {
            let nums: Result<Vec<f64>, _> = col.iter().map(|c| c.parse::<f64>()).collect();
            match nums {
                Ok(v) => trace.set_item(name, PyArray1::from_vec(py, v))?,
                Err(_) => {
                    trace.set_item(name, np.call_method1("array", (PyList::new(py, col)?,))?)?
                }
            }
        }
        Ok(Run {
            outcome: outcome(&summary),
            summary: json_dict(py, &summary)?.unbind(),
            trace: trace.unbind(),
        })
    }
}

#[pymethods]
impl Run {
    fn __repr__(&self) -> String {
        format!("Run(outcome={:?})", self.outcome)
    }
}
