//! `Controller`: one run of a program's task inside the caller's loop, a `runtime::run::Session` on a `runtime::host::HostBackend` ticked from Python, with the checks of every tick (lengths, finite values, time) that latch a safe stop.

use crate::program::json_dict;
use crate::value_error;
use imp_core::diagnostics::Diagnostic as ImpDiagnostic;
use imp_core::pipeline::Loaded;
use imp_core::runtime::host::HostBackend;
use imp_core::runtime::run::{RunOptions, Session};
use imp_core::runtime::safety::StopCause;
use imp_core::runtime::sequencer::TaskOutcome;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::ops::ControlFlow;
use std::sync::Arc;

/// Where a controller's run is.
#[derive(Clone, Copy, PartialEq)]
enum State {
    /// No tick yet: the first one starts the run.
    Ready,
    Running,
    /// The run ended: `succeeded`, `failed` or `stopped`.
    Ended(&'static str),
}

/// A controller: the task run tick by tick by the caller's loop, in the caller's joint order.
/// It stays on the thread that made it: another thread's call raises RuntimeError.
#[pyclass(module = "impscript")]
pub struct Controller {
    /// The thread that made it, the only one that may call it.
    owner: std::thread::ThreadId,
    /// Borrows from `loaded` and `opts`, so it is declared (and dropped) first.
    session: Session<'static>,
    backend: HostBackend,
    state: State,
    /// The caller's time of the first tick: the task's time is the caller's minus it.
    t0: f64,
    last_t: Option<f64>,
    n_arms: usize,
    /// The caller's arrays, copied here (no allocation per tick).
    q: Vec<f64>,
    qd: Vec<f64>,
    wrench: Vec<f64>,
    tau: Vec<f64>,
    _opts: Box<RunOptions>,
    loaded: Arc<Loaded>,
}

// SAFETY: every method first checks that it runs on `owner`'s thread (`on_owner`) and raises
// RuntimeError elsewhere, so no two threads ever reach the session (whose recorder channel is
// Send but not Sync) at once; moving the controller between threads (Send) is what Session is.
unsafe impl Sync for Controller {}

impl Controller {
    /// RuntimeError unless the caller is the thread that made the controller.
    fn on_owner(&self) -> PyResult<()> {
        if std::thread::current().id() == self.owner {
            Ok(())
        } else {
            Err(PyRuntimeError::new_err(
                "a Controller is ticked by the thread that made it; make one per thread",
            ))
        }
    }

    pub(crate) fn new(loaded: Arc<Loaded>, names: Vec<String>) -> PyResult<Self> {
        let n = names.len();
        let opts = Box::new(RunOptions::default());
        let mut backend = HostBackend::new(names);
        // SAFETY: the references point into `loaded`'s and `opts`'s heap allocations, which the
        // controller keeps (its last fields) and which outlive `session`, declared first.
        let (schedule, model, o): (&'static _, &'static _, &'static RunOptions) = unsafe {
            let l = Arc::as_ptr(&loaded);
            (&(*l).schedule, &(*l).model, &*(&*opts as *const RunOptions))
        };
        let session =
            Session::new(schedule, model, &mut backend, o).map_err(|d| value_error(&d))?;
        let n_arms = backend.num_arms();
        Ok(Controller {
            owner: std::thread::current().id(),
            session,
            backend,
            state: State::Ready,
            t0: 0.0,
            last_t: None,
            n_arms,
            q: Vec::with_capacity(n),
            qd: Vec::with_capacity(n),
            wrench: Vec::with_capacity(6 * n_arms),
            tau: vec![0.0; n],
            _opts: opts,
            loaded,
        })
    }

    /// Refuses a tick: latches the safe stop (a running controller's) and returns the error.
    fn refuse(&mut self, message: String) -> PyErr {
        if self.state == State::Running && !self.session.safe_stop() {
            let cause = StopCause::Backend {
                message: format!("the host's tick: {message}"),
            };
            self.session
                .trigger_safe_stop(cause, self.last_t.unwrap_or(0.0));
        }
        value_error(&ImpDiagnostic::error("imp::host-tick", message).with_help(
            "pass q and qd with one value per joint name, finite, at a time later than the last tick's",
        ))
    }

    /// Checks and copies the tick's arrays into the controller's buffers.
    fn take_inputs(
        &mut self,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        wrench: Option<&Bound<'_, PyAny>>,
    ) -> Result<(), String> {
        let n = self.tau.len();
        copy_floats(q, &mut self.q).map_err(|e| format!("q: {e}"))?;
        copy_floats(qd, &mut self.qd).map_err(|e| format!("qd: {e}"))?;
        for (what, v) in [("q", &self.q), ("qd", &self.qd)] {
            if v.len() != n {
                return Err(format!(
                    "{what} has {} values, but the controller has {n} joint names",
                    v.len()
                ));
            }
        }
        self.wrench.clear();
        if let Some(w) = wrench {
            copy_floats(w, &mut self.wrench).map_err(|e| format!("wrench: {e}"))?;
            if self.wrench.len() != 6 * self.n_arms {
                return Err(format!(
                    "wrench has {} values, but the script's {} arm(s) take 6 each ([fx, fy, fz, tx, ty, tz] per arm)",
                    self.wrench.len(),
                    self.n_arms
                ));
            }
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&self.q) || !finite(&self.qd) || !finite(&self.wrench) {
            return Err("a NaN or infinite value in q, qd or wrench".into());
        }
        Ok(())
    }

    /// One tick at the caller's time `t` on the inputs taken: the torques are in `self.tau`.
    fn step(&mut self, t: f64) -> Result<(), String> {
        if self.state == State::Ready {
            if !t.is_finite() {
                return Err("t is not finite".into());
            }
            self.t0 = t;
            self.backend
                .set_state(0.0, &self.q, &vec![0.0; self.q.len()]);
            self.state = State::Running;
        }
        let task_t = t - self.t0;
        if !task_t.is_finite() || task_t < 0.0 || self.last_t.is_some_and(|l| task_t <= l) {
            return Err(format!("the time went backwards or stood still (t = {t})"));
        }
        self.last_t = Some(task_t);
        self.backend.set_state(task_t, &self.q, &self.qd);
        let wrench = (!self.wrench.is_empty()).then_some(self.wrench.as_slice());
        self.backend.set_wrenches(wrench);
        self.tau.fill(0.0);
        match self.session.tick(&mut self.backend, task_t) {
            Ok(ControlFlow::Continue(())) => self.backend.torques(&mut self.tau),
            Ok(ControlFlow::Break(())) => {
                self.state = State::Ended(match self.session.outcome() {
                    Some(TaskOutcome::Succeeded) => "succeeded",
                    Some(TaskOutcome::Failed { .. }) => "failed",
                    None => "stopped",
                });
            }
            Err(d) => {
                self.state = State::Ended("stopped");
                return Err(format!("[{}] {}", d.code, d.message));
            }
        }
        Ok(())
    }
}

/// Copies a 1-D float sequence (a numpy array or any sequence of numbers) into `out`.
fn copy_floats(ob: &Bound<'_, PyAny>, out: &mut Vec<f64>) -> PyResult<()> {
    out.clear();
    if let Ok(a) = ob.cast::<PyArray1<f64>>() {
        let ro = a.readonly();
        if let Ok(s) = ro.as_slice() {
            out.extend_from_slice(s);
            return Ok(());
        }
    }
    let v: Vec<f64> = ob
        .extract()
        .map_err(|_| PyValueError::new_err("expected a 1-D sequence of numbers"))?;
    out.extend_from_slice(&v);
    Ok(())
}

#[pymethods]
impl Controller {
    /// One control tick at time `t` (seconds, strictly increasing; the first tick starts the
    /// task at its time 0) with the measured `q` and `qd` (one value per joint name) and the
    /// tip wrenches (`[fx, fy, fz, tx, ty, tz]` per arm, base frame, the world's wrench on the
    /// tip; None: no sensor). Returns τ (numpy, the joint names' order): the task's, a safe
    /// stop's hold, or zero once the run has ended. Bad input raises ValueError and latches a
    /// safe stop.
    #[pyo3(signature = (t, q, qd, wrench = None))]
    fn tick<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        wrench: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.on_owner()?;
        if let State::Ended(_) = self.state {
            return Ok(PyArray1::zeros(py, self.tau.len(), false));
        }
        let result = self.take_inputs(q, qd, wrench).and_then(|()| self.step(t));
        if let Err(message) = result {
            self.tau.fill(0.0);
            return Err(self.refuse(message));
        }
        Ok(PyArray1::from_slice(py, &self.tau))
    }

    /// `"ready"` (no tick yet), `"running"`, `"safe-stop"` (a safe stop's hold runs),
    /// `"succeeded"`, `"failed"` or `"stopped"` (the safe stop's hold is over).
    #[getter]
    fn status(&self) -> PyResult<&'static str> {
        self.on_owner()?;
        Ok(match self.state {
            State::Ready => "ready",
            State::Running if self.session.safe_stop() => "safe-stop",
            State::Running => "running",
            State::Ended(s) => s,
        })
    }

    /// The label of the phase being run, as the trace's `phase` column has it.
    #[getter]
    fn phase(&self) -> PyResult<String> {
        self.on_owner()?;
        Ok(self
            .loaded
            .schedule
            .phases
            .get(self.session.phase())
            .map(|p| p.label.clone())
            .unwrap_or_default())
    }

    /// The run's summary so far, as `imp run` writes summary.json.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.on_owner()?;
        json_dict(py, &self.session.summary(&self.backend))
    }
}
