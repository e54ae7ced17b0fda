//! The embedded controller: a [`Session`] of imp's tick loop on a [`HostBackend`], ticked by the host one call at a time, with the real-time checks of every tick and the trace ring.

use super::error::{fail, fail_owned, guard, warm_up};
use super::ring::TraceRing;
use super::*;
use imp_core::runtime::host::{BAD_HOST_JOINTS, HostBackend};
use imp_core::runtime::run::{RunOptions, Session};
use imp_core::runtime::safety::StopCause;
use imp_core::runtime::sequencer::TaskOutcome;
use std::cell::UnsafeCell;
use std::fmt::Write;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};

/// Rows the trace ring holds: at the default decimation, 40 s of a 1 kHz run between drains.
const TRACE_ROWS: usize = 4096;
/// Every n-th tick is a trace row, as `imp run`'s default `--decimate`.
const TRACE_DECIMATE: u64 = 10;

/// A controller: one run of a program's task, driven by the host's ticks.
pub struct ImpController {
    /// Set while a call uses `inner`; a second thread gets `IMP_ERR_BUSY`.
    pub(crate) busy: AtomicBool,
    /// Borrows from `shared`, so it is declared (and dropped) first.
    inner: UnsafeCell<Inner>,
    ring: TraceRing,
    shared: Arc<Shared>,
}

// SAFETY: `inner` is only reached by the thread that set `busy` (see `with_inner`); the ring is
// built for one producer (under `busy`) and one consumer (under its own flag); `shared` is
// immutable.
unsafe impl Sync for ImpController {}

#[derive(Clone, Copy, PartialEq)]
enum State {
    Created,
    Running,
    Ended(ImpStatus),
}

struct Inner {
    session: Session<'static>,
    backend: HostBackend,
    state: State,
    /// The host's time at `imp_controller_start`; the task's time is the host's minus it.
    t0: f64,
    /// The task time of the last tick.
    last_t: Option<f64>,
    ticks: u64,
    /// The message of the fault that latches the safe stop, written into preallocated space.
    fault: String,
}

/// Makes a controller for `program` in `*out`. `joint_names` (`n` NUL-terminated URDF joint
/// names) is the host's order of every q, q̇ and τ array: it must hold every joint of the
/// script's arms, and may hold other joints of the robot. `IMP_ERR_JOINTS` when it does not fit
/// the model (`imp_last_error` lists the model's joints).
///
/// # Safety
/// `program` is from `imp_program_load`; `joint_names` points to `n` strings; `out` is writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_controller_new(
    program: *const ImpProgram,
    joint_names: *const *const c_char,
    n: usize,
    out: *mut *mut ImpController,
) -> ImpStatus {
    guard(|| {
        if out.is_null() {
            return fail(IMP_ERR_NULL, c"imp_controller_new: out is null");
        }
        // SAFETY: checked non-null.
        unsafe { *out = std::ptr::null_mut() };
        // SAFETY: the caller passes null or a live program.
        let Some(program) = (unsafe { program.as_ref() }) else {
            return fail(IMP_ERR_NULL, c"imp_controller_new: program is null");
        };
        if joint_names.is_null() {
            return fail(IMP_ERR_NULL, c"imp_controller_new: joint_names is null");
        }
        let mut names = Vec::with_capacity(n);
        for i in 0..n {
            // SAFETY: the caller gives `n` pointers.
            match unsafe { str_arg(*joint_names.add(i)) } {
                Ok(Some(s)) => names.push(s.to_string()),
                Ok(None) => return fail(IMP_ERR_NULL, c"imp_controller_new: a joint name is null"),
                Err(status) => return status,
            }
        }
        match ImpController::new(Arc::clone(&program.shared), names) {
            Ok(c) => {
                // SAFETY: as above.
                unsafe { *out = Box::into_raw(Box::new(c)) };
                IMP_OK
            }
            Err(status) => status,
        }
    })
}

impl ImpController {
    fn new(shared: Arc<Shared>, names: Vec<String>) -> Result<Self, ImpStatus> {
        let mut backend = HostBackend::new(names);
        // SAFETY: the references point into `shared`'s heap allocation, which the controller
        // keeps alive (its `shared` field) and which outlives `inner`, declared before it.
        let (schedule, model, opts): (&'static _, &'static _, &'static RunOptions) = unsafe {
            let s = Arc::as_ptr(&shared);
            (&(*s).loaded.schedule, &(*s).loaded.model, &(*s).run_options)
        };
        let session = Session::new(schedule, model, &mut backend, opts).map_err(|d| {
            let status = if d.code == BAD_HOST_JOINTS {
                IMP_ERR_JOINTS
            } else {
                IMP_ERR_OTHER
            };
            fail_owned(
                status,
                format!("{}\nhelp: {}", d.message, d.help.unwrap_or_default()),
            )
        })?;
        let labels = schedule.phases.iter().map(|p| p.label.clone()).collect();
        let ring = TraceRing::new(TRACE_ROWS, session.trace_columns(), labels);
        Ok(ImpController {
            busy: AtomicBool::new(false),
            inner: UnsafeCell::new(Inner {
                session,
                backend,
                state: State::Created,
                t0: 0.0,
                last_t: None,
                ticks: 0,
                fault: String::with_capacity(256),
            }),
            ring,
            shared,
        })
    }

    /// Runs `f` on the inner state if no other thread is in a call; else `IMP_ERR_BUSY`.
    fn with_inner(&self, f: impl FnOnce(&mut Inner, &TraceRing) -> ImpStatus) -> ImpStatus {
        if self.busy.swap(true, Ordering::Acquire) {
            return fail(IMP_ERR_BUSY, c"another thread is using this controller");
        }
        // SAFETY: `busy` was false and is now ours: no other reference to `inner` exists.
        let inner = unsafe { &mut *self.inner.get() };
        let status = guard(|| f(inner, &self.ring));
        if status == IMP_ERR_PANIC {
            inner.state = State::Ended(IMP_STOPPED);
        }
        self.busy.store(false, Ordering::Release);
        status
    }
}

/// Runs `f` on the controller behind `ctrl`, or `IMP_ERR_NULL`.
///
/// # Safety
/// `ctrl` is null or a live controller.
unsafe fn with_controller(
    ctrl: *const ImpController,
    f: impl FnOnce(&mut Inner, &TraceRing) -> ImpStatus,
) -> ImpStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        match unsafe { ctrl.as_ref() } {
            Some(c) => c.with_inner(f),
            None => fail(IMP_ERR_NULL, c"the controller is null"),
        }
    })
}

/// A slice from a pointer and a length; `None` for null.
///
/// # Safety
/// `p` is null or points to `n` readable values.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    // SAFETY: the caller's contract.
    (!p.is_null()).then(|| unsafe { std::slice::from_raw_parts(p, n) })
}

/// Starts the run at host time `t` (the task's time 0) from the measured configuration `q`
/// (`n` values in the host's joint order). Call it once, off or on the real-time thread,
/// before the first tick.
///
/// # Safety
/// `ctrl` is from `imp_controller_new`; `q` points to `n` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_controller_start(
    ctrl: *mut ImpController,
    t: f64,
    q: *const f64,
    n: usize,
) -> ImpStatus {
    // SAFETY: the caller's contract, for `ctrl` and `q`.
    unsafe {
        with_controller(ctrl, |c, _| {
            if c.state != State::Created {
                return fail(
                    IMP_ERR_ORDER,
                    c"imp_controller_start: the run has already started",
                );
            }
            let Some(q) = slice(q, n) else {
                return fail(IMP_ERR_NULL, c"imp_controller_start: q is null");
            };
            if n != c.backend.num_joints() {
                return fail(
                    IMP_ERR_LENGTH,
                    c"imp_controller_start: n is not the number of joint names",
                );
            }
            if !t.is_finite() {
                return fail(IMP_ERR_TIME, c"imp_controller_start: t is not finite");
            }
            if q.iter().any(|v| !v.is_finite()) {
                return fail(IMP_ERR_NON_FINITE, c"imp_controller_start: q is not finite");
            }
            warm_up();
            c.backend.set_state(0.0, q, &vec![0.0; n]);
            c.t0 = t;
            c.state = State::Running;
            IMP_OK
        })
    }
}

/// One control tick at host time `t`: the measured `q` and `qd` (`n` values each, the host's
/// joint order), the tip wrenches (`6 × n_arms` values, `[fx, fy, fz, tx, ty, tz]` per arm in the
/// script's arm order, in the arm's base frame: the force and torque the world exerts on the
/// tip, what `tip_force` and `tip_torque` read), or null when the robot has no force/torque
/// sensor; writes the torques to `tau_out` (`n` values) and, when `phase_out` is not null, the
/// phase index.
///
/// Returns the task's status (`IMP_RUNNING`, `IMP_SUCCEEDED`, `IMP_FAILED`, `IMP_SAFE_STOP`,
/// `IMP_STOPPED`) or an error. Allocates nothing, takes no lock, does no I/O. An error (a null
/// pointer, a wrong length, a non-finite value, time that goes backwards or stands still)
/// writes zero torques where `tau_out` can take them and latches the safe stop: the next good
/// tick returns `IMP_SAFE_STOP` with its damping hold.
///
/// # Safety
/// `ctrl` is from `imp_controller_new`; the arrays hold the lengths given.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn imp_controller_tick(
    ctrl: *mut ImpController,
    t: f64,
    q: *const f64,
    qd: *const f64,
    n: usize,
    wrenches: *const f64,
    n_arms: usize,
    tau_out: *mut f64,
    phase_out: *mut i32,
) -> ImpStatus {
    // SAFETY: the caller's contract, for every pointer.
    unsafe {
        with_controller(ctrl, |c, ring| {
            let status = c.tick(
                ring,
                t,
                slice(q, n),
                slice(qd, n),
                n,
                wrenches,
                n_arms,
                tau_out,
            );
            if let Some(p) = phase_out.as_mut() {
                *p = c.session.phase() as i32;
            }
            status
        })
    }
}

impl Inner {
    #[allow(clippy::too_many_arguments)]
    fn tick(
        &mut self,
        ring: &TraceRing,
        t: f64,
        q: Option<&[f64]>,
        qd: Option<&[f64]>,
        n: usize,
        wrenches: *const f64,
        n_arms: usize,
        tau_out: *mut f64,
    ) -> ImpStatus {
        let right_n = n == self.backend.num_joints();
        // SAFETY: the caller gives `n` writable values; only the right number is written.
        let mut tau = (!tau_out.is_null() && right_n)
            .then(|| unsafe { std::slice::from_raw_parts_mut(tau_out, n) });
        if let Some(tau) = tau.as_deref_mut() {
            tau.fill(0.0);
        }
        match self.state {
            State::Created => return fail(IMP_ERR_ORDER, c"a tick before imp_controller_start"),
            State::Ended(_) => return fail(IMP_ERR_ORDER, c"a tick after the run ended"),
            State::Running => {}
        }
        if q.is_none() || qd.is_none() || tau_out.is_null() {
            return self.refuse(IMP_ERR_NULL, c"a null q, qd or tau_out");
        }
        let (Some(q), Some(qd), Some(tau)) = (q, qd, tau) else {
            return self.refuse(IMP_ERR_LENGTH, c"n is not the number of joint names");
        };
        let wrenches = if wrenches.is_null() {
            None
        } else if n_arms != self.backend.num_arms() {
            return self.refuse(
                IMP_ERR_LENGTH,
                c"n_arms is not the number of the script's arms",
            );
        } else {
            // SAFETY: the caller gives 6 × n_arms values.
            Some(unsafe { std::slice::from_raw_parts(wrenches, 6 * n_arms) })
        };
        let task_t = t - self.t0;
        if !task_t.is_finite() || task_t < 0.0 || self.last_t.is_some_and(|l| task_t <= l) {
            return self.refuse(IMP_ERR_TIME, c"the time went backwards or stood still");
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(q) || !finite(qd) || !wrenches.is_none_or(finite) {
            return self.refuse(IMP_ERR_NON_FINITE, c"a NaN or infinite q, qd or wrench");
        }
        self.last_t = Some(task_t);
        self.backend.set_state(task_t, q, qd);
        self.backend.set_wrenches(wrenches);
        match self.session.tick(&mut self.backend, task_t) {
            Ok(ControlFlow::Continue(())) => {
                self.backend.torques(tau);
                self.record(ring, task_t);
                if self.session.safe_stop() {
                    IMP_SAFE_STOP
                } else {
                    IMP_RUNNING
                }
            }
            Ok(ControlFlow::Break(())) => {
                let status = match self.session.outcome() {
                    Some(TaskOutcome::Succeeded) => IMP_SUCCEEDED,
                    Some(TaskOutcome::Failed { .. }) => IMP_FAILED,
                    None => IMP_STOPPED,
                };
                self.state = State::Ended(status);
                status
            }
            Err(_) => self.refuse(IMP_ERR_OTHER, c"the tick loop failed"),
        }
    }

    /// A trace row into the ring every `TRACE_DECIMATE`-th tick.
    fn record(&mut self, ring: &TraceRing, t: f64) {
        if self.ticks.is_multiple_of(TRACE_DECIMATE) {
            let safe = self.session.safe_stop();
            let phase = self.session.phase();
            let (_, row) = self.session.trace_row();
            ring.push(t, (!safe).then_some(phase), row);
        }
        self.ticks += 1;
    }

    /// Refuses a tick: latches the safe stop (its cause is `message`) at the last good tick's
    /// time and returns `status`. Allocates nothing: the cause is written into preallocated
    /// space, and only the first fault is kept.
    fn refuse(&mut self, status: ImpStatus, message: &'static CStr) -> ImpStatus {
        if !self.session.safe_stop() {
            self.fault.clear();
            let _ = write!(self.fault, "the host's tick: {}", message.to_string_lossy());
            let message = std::mem::take(&mut self.fault);
            let t = self.last_t.unwrap_or(0.0);
            self.session
                .trigger_safe_stop(StopCause::Backend { message }, t);
        }
        fail(status, message)
    }
}

/// Copies the waiting trace rows into `buf` as CSV text (`t,phase,<trace.csv's columns>`: the
/// header line in the first call, then one line per row, every 10th tick), whole lines only,
/// NUL-terminated, and their length (without the NUL) into `*written`. Call it off the
/// real-time thread, as often as the ring of 4096 rows needs; `IMP_ERR_BUSY` while another
/// drain runs.
///
/// # Safety
/// `ctrl` is from `imp_controller_new`; `buf` holds `cap` bytes; `written` is writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_controller_drain_trace(
    ctrl: *const ImpController,
    buf: *mut c_char,
    cap: usize,
    written: *mut usize,
) -> ImpStatus {
    guard(|| {
        // SAFETY: the caller's contract.
        let (Some(c), false, false) = (unsafe { ctrl.as_ref() }, buf.is_null(), written.is_null())
        else {
            return fail(IMP_ERR_NULL, c"imp_controller_drain_trace: a null argument");
        };
        if cap == 0 {
            return fail(IMP_ERR_LENGTH, c"imp_controller_drain_trace: cap is 0");
        }
        let mut out = Vec::with_capacity(cap.min(1 << 20));
        if c.ring.drain(&mut out, cap - 1).is_none() {
            return fail(
                IMP_ERR_BUSY,
                c"another thread is draining this controller's trace",
            );
        }
        // SAFETY: `out.len() < cap`, and `buf` holds `cap` bytes.
        unsafe {
            std::ptr::copy_nonoverlapping(out.as_ptr(), buf.cast::<u8>(), out.len());
            *buf.add(out.len()) = 0;
            *written = out.len();
        }
        IMP_OK
    })
}

/// Trace rows lost because the ring was full (drain more often).
///
/// # Safety
/// `ctrl` is null or from `imp_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_controller_trace_dropped(ctrl: *const ImpController) -> u64 {
    // SAFETY: the caller's contract.
    unsafe { ctrl.as_ref() }.map_or(0, |c| c.ring.dropped())
}

/// The label of phase `index` (as the trace's `phase` column has it), or null when there is
/// no such phase. Valid as long as the controller.
///
/// # Safety
/// `ctrl` is null or from `imp_controller_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_controller_phase_name(
    ctrl: *const ImpController,
    index: i32,
) -> *const c_char {
    // SAFETY: the caller's contract.
    let Some(c) = (unsafe { ctrl.as_ref() }) else {
        return std::ptr::null();
    };
    usize::try_from(index)
        .ok()
        .and_then(|i| c.shared.phase_names.get(i))
        .map_or(std::ptr::null(), |s| s.as_ptr())
}

/// The run's summary so far, as `imp run` writes `summary.json` (phases, probe statistics,
/// outcome, safety), into `*out`: a string to free with `imp_string_free`. Call it from the
/// thread that ticks, or once ticking has stopped (a tick at the same time would get
/// `IMP_ERR_BUSY`).
///
/// # Safety
/// `ctrl` is from `imp_controller_new`; `out` is writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_controller_summary_json(
    ctrl: *mut ImpController,
    out: *mut *mut c_char,
) -> ImpStatus {
    if out.is_null() {
        return fail(IMP_ERR_NULL, c"imp_controller_summary_json: out is null");
    }
    // SAFETY: the caller's contract.
    unsafe {
        *out = std::ptr::null_mut();
        with_controller(ctrl, |c, _| {
            let summary = c.session.summary(&c.backend);
            match serde_json::to_string_pretty(&summary) {
                Ok(json) => {
                    *out = CString::new(json).unwrap_or_default().into_raw();
                    IMP_OK
                }
                Err(e) => fail_owned(IMP_ERR_OTHER, e.to_string()),
            }
        })
    }
}

/// Frees a controller (null is allowed). No other thread may be using it.
///
/// # Safety
/// `ctrl` is from `imp_controller_new` and is not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_controller_free(ctrl: *mut ImpController) {
    if !ctrl.is_null() {
        // SAFETY: made by Box::into_raw in imp_controller_new, freed once.
        drop(unsafe { Box::from_raw(ctrl) });
    }
}
