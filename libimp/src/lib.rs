//! libimp: imp's controller behind a C ABI, for hosts that own the real-time loop (ros2_control, libfranka, FRI, a simulator); `include/imp.h` is generated from this crate by cbindgen.
//!
//! Every function catches panics at the boundary, checks its pointers and lengths, and returns
//! an [`ImpStatus`]; the message of the last failed call on a thread is [`imp_last_error`].
//! docs/embedding.md is the user's guide.

mod controller;
mod error;
mod ring;
#[cfg(test)]
mod tests;

pub use controller::*;
pub use error::{imp_last_error, imp_last_error_json};

use error::{fail, fail_load, guard};
use imp_core::pipeline::{self, LoadOptions, Loaded};
use imp_core::runtime::run::RunOptions;
use std::ffi::{CStr, CString, c_char};
use std::path::PathBuf;
use std::sync::Arc;

/// The result of a call. A tick returns one of the four task statuses (`IMP_RUNNING` to
/// `IMP_STOPPED`); every other function returns `IMP_OK`; errors are negative.
pub type ImpStatus = i32;

/// Success (every function but the tick).
pub const IMP_OK: ImpStatus = 0;
/// The task is running: τ is the task's.
pub const IMP_RUNNING: ImpStatus = 0;
/// The task's last phase ended: τ is zero, and the host decides what comes next.
pub const IMP_SUCCEEDED: ImpStatus = 1;
/// The task failed (a `fail when` condition, or a phase's timeout): τ is zero.
pub const IMP_FAILED: ImpStatus = 2;
/// A safe stop is running: τ is its damping hold (blended from the last good torque).
pub const IMP_SAFE_STOP: ImpStatus = 3;
/// The safe stop's hold is over and the run has ended: τ is zero; brake the robot.
pub const IMP_STOPPED: ImpStatus = 4;
/// A pointer that must not be null was null.
pub const IMP_ERR_NULL: ImpStatus = -1;
/// An array length does not match the controller's joints or arms.
pub const IMP_ERR_LENGTH: ImpStatus = -2;
/// A NaN or infinite q, q̇ or wrench value.
pub const IMP_ERR_NON_FINITE: ImpStatus = -3;
/// The time went backwards or stood still.
pub const IMP_ERR_TIME: ImpStatus = -4;
/// A call out of order: a tick before `imp_controller_start`, a second start, a tick after the
/// run ended.
pub const IMP_ERR_ORDER: ImpStatus = -5;
/// Another thread is using the controller.
pub const IMP_ERR_BUSY: ImpStatus = -6;
/// The script did not load: it does not check, or its URDF does not load. The diagnostics are
/// in `imp_last_error` (text) and `imp_last_error_json`.
pub const IMP_ERR_LOAD: ImpStatus = -7;
/// The host's joint names do not fit the script's robot (`imp::host-joints`).
pub const IMP_ERR_JOINTS: ImpStatus = -8;
/// A string is not UTF-8.
pub const IMP_ERR_UTF8: ImpStatus = -9;
/// imp panicked (a bug): the call did nothing, and a controller is latched in a safe stop.
pub const IMP_ERR_PANIC: ImpStatus = -10;
/// Anything else (the message says what).
pub const IMP_ERR_OTHER: ImpStatus = -11;

/// How to load a script: made by `imp_options_new`, freed by `imp_options_free`.
pub struct ImpOptions {
    urdf: Option<PathBuf>,
    /// `--set NAME=VALUE` pairs, in the order given (a later one of the same name wins).
    params: Vec<(String, String)>,
}

/// A script that checked clean and compiled against its robot model.
pub struct ImpProgram {
    pub(crate) shared: Arc<Shared>,
}

/// What a program and the controllers made from it share.
pub(crate) struct Shared {
    pub(crate) loaded: Loaded,
    /// The phases' labels, as the trace's `phase` column has them.
    pub(crate) phase_names: Vec<CString>,
    /// How a controller runs: no report folder (the host drains the trace), no pacing.
    pub(crate) run_options: RunOptions,
}

/// New load options: the script's own URDF candidates, packages from `ROS_PACKAGE_PATH` and
/// `AMENT_PREFIX_PATH`. Never null.
#[unsafe(no_mangle)]
pub extern "C" fn imp_options_new() -> *mut ImpOptions {
    Box::into_raw(Box::new(ImpOptions {
        urdf: None,
        params: Vec::new(),
    }))
}

/// Sets the script's `param` `name` to `value`, written in the script's own units (`"12 cm"`,
/// `"[0.46, 0.0] m"`), as `imp run --set name=value` does. The value is checked when the program
/// loads: an unknown name, a `let`, a malformed value, a wrong unit or a value outside the
/// param's bounds is an `IMP_ERR_LOAD` with the diagnostic.
///
/// # Safety
/// `opts` comes from `imp_options_new`; `name` and `value` are NUL-terminated strings.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_options_set_param(
    opts: *mut ImpOptions,
    name: *const c_char,
    value: *const c_char,
) -> ImpStatus {
    guard(|| {
        // SAFETY: the caller passes a live ImpOptions or null.
        let Some(opts) = (unsafe { opts.as_mut() }) else {
            return fail(IMP_ERR_NULL, c"imp_options_set_param: opts is null");
        };
        let (name, value) = match unsafe { (str_arg(name), str_arg(value)) } {
            (Ok(Some(n)), Ok(Some(v))) => (n.to_string(), v.to_string()),
            (Err(status), _) | (_, Err(status)) => return status,
            _ => {
                return fail(
                    IMP_ERR_NULL,
                    c"imp_options_set_param: name or value is null",
                );
            }
        };
        opts.params.push((name, value));
        IMP_OK
    })
}

/// Loads the robot from `urdf` (a path) instead of the script's candidates, as `--urdf` does.
/// A null `urdf` goes back to the script's.
///
/// # Safety
/// `opts` comes from `imp_options_new`; `urdf` is null or a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_options_set_urdf(
    opts: *mut ImpOptions,
    urdf: *const c_char,
) -> ImpStatus {
    guard(|| {
        // SAFETY: the caller passes a live ImpOptions or null.
        let Some(opts) = (unsafe { opts.as_mut() }) else {
            return fail(IMP_ERR_NULL, c"imp_options_set_urdf: opts is null");
        };
        opts.urdf = match unsafe { str_arg(urdf) } {
            Ok(None) => None,
            Ok(Some(s)) => Some(PathBuf::from(s)),
            Err(status) => return status,
        };
        IMP_OK
    })
}

/// Frees options (null is allowed).
///
/// # Safety
/// `opts` comes from `imp_options_new` and is not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_options_free(opts: *mut ImpOptions) {
    if !opts.is_null() {
        // SAFETY: made by Box::into_raw in imp_options_new, freed once.
        drop(unsafe { Box::from_raw(opts) });
    }
}

/// Reads, checks and compiles the script at `path` (as `imp check` and `imp run` do) and
/// stores the program in `*out`. `opts` may be null (the defaults). On `IMP_ERR_LOAD`, `*out`
/// is null and the diagnostics are in `imp_last_error` (as `imp check` prints them) and
/// `imp_last_error_json` (as `imp check --format json` prints them).
///
/// # Safety
/// `path` is a NUL-terminated string; `opts` is null or from `imp_options_new`; `out` points to
/// writable storage for a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_program_load(
    path: *const c_char,
    opts: *const ImpOptions,
    out: *mut *mut ImpProgram,
) -> ImpStatus {
    guard(|| {
        if out.is_null() {
            return fail(IMP_ERR_NULL, c"imp_program_load: out is null");
        }
        // SAFETY: checked non-null; the caller gives writable storage.
        unsafe { *out = std::ptr::null_mut() };
        let path = match unsafe { str_arg(path) } {
            Ok(Some(p)) => PathBuf::from(p),
            Ok(None) => return fail(IMP_ERR_NULL, c"imp_program_load: path is null"),
            Err(status) => return status,
        };
        // SAFETY: the caller passes null or a live ImpOptions.
        let o = unsafe { opts.as_ref() };
        let options = LoadOptions {
            urdf: o.and_then(|o| o.urdf.clone()),
            params: o.map(|o| o.params.clone()).unwrap_or_default(),
            ..LoadOptions::default()
        };
        match pipeline::load(&path, &options) {
            Ok(loaded) => {
                let phase_names = loaded
                    .schedule
                    .phases
                    .iter()
                    .map(|p| CString::new(p.label.as_str()).unwrap_or_default())
                    .collect();
                let program = ImpProgram {
                    shared: Arc::new(Shared {
                        loaded,
                        phase_names,
                        run_options: RunOptions::default(),
                    }),
                };
                // SAFETY: as above.
                unsafe { *out = Box::into_raw(Box::new(program)) };
                IMP_OK
            }
            Err(diags) => fail_load(&diags),
        }
    })
}

/// The number of phases of the program's task.
///
/// # Safety
/// `program` is null or from `imp_program_load`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_program_num_phases(program: *const ImpProgram) -> usize {
    // SAFETY: the caller passes null or a live program.
    unsafe { program.as_ref() }.map_or(0, |p| p.shared.phase_names.len())
}

/// The number of arms of the program's robot (the wrenches a tick takes).
///
/// # Safety
/// `program` is null or from `imp_program_load`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_program_num_arms(program: *const ImpProgram) -> usize {
    // SAFETY: the caller passes null or a live program.
    unsafe { program.as_ref() }.map_or(0, |p| p.shared.loaded.schedule.arms.len())
}

/// Frees a program (null is allowed). Controllers made from it keep what they need and stay
/// valid.
///
/// # Safety
/// `program` comes from `imp_program_load` and is not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_program_free(program: *mut ImpProgram) {
    if !program.is_null() {
        // SAFETY: made by Box::into_raw in imp_program_load, freed once.
        drop(unsafe { Box::from_raw(program) });
    }
}

/// Frees a string that imp returned to the caller (null is allowed).
///
/// # Safety
/// `s` comes from an imp function documented as returning an owned string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn imp_string_free(s: *mut c_char) {
    if !s.is_null() {
        // SAFETY: made by CString::into_raw, freed once.
        drop(unsafe { CString::from_raw(s) });
    }
}

/// A string argument: `Ok(None)` for null, an error status (and message) when not UTF-8.
///
/// # Safety
/// `s` is null or NUL-terminated.
unsafe fn str_arg<'a>(s: *const c_char) -> Result<Option<&'a str>, ImpStatus> {
    if s.is_null() {
        return Ok(None);
    }
    // SAFETY: the caller's contract.
    match unsafe { CStr::from_ptr(s) }.to_str() {
        Ok(s) => Ok(Some(s)),
        Err(_) => Err(fail(IMP_ERR_UTF8, c"a string argument is not UTF-8")),
    }
}
