//! The last error of each thread, and the panic guard every entry point runs in.

use super::{IMP_ERR_LOAD, IMP_ERR_PANIC, ImpStatus};
use imp_core::diagnostics::{Diagnostic, diagnostics_json};
use std::borrow::Cow;
use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// A failed call's message as text and, once asked for or when given, as JSON.
struct LastError {
    text: Cow<'static, CStr>,
    json: Option<CString>,
}

thread_local! {
    static LAST: RefCell<LastError> = const {
        RefCell::new(LastError { text: Cow::Borrowed(c""), json: None })
    };
}

/// Records `message` as this thread's last error and returns `status`. Allocates nothing, so
/// a tick may fail with it.
pub(crate) fn fail(status: ImpStatus, message: &'static CStr) -> ImpStatus {
    LAST.with(|l| {
        if let Ok(mut l) = l.try_borrow_mut() {
            l.text = Cow::Borrowed(message);
            l.json = None;
        }
    });
    status
}

/// Records an owned message (a diagnostic) and returns `status`.
pub(crate) fn fail_owned(status: ImpStatus, message: String) -> ImpStatus {
    set(message, None);
    status
}

/// Records a failed load's diagnostics, rendered as `imp check` prints them and as its JSON.
pub(crate) fn fail_load(diags: &[Diagnostic]) -> ImpStatus {
    let text: String = diags.iter().map(|d| d.render(100)).collect();
    set(text, Some(diagnostics_json(diags).to_string()));
    IMP_ERR_LOAD
}

fn set(text: String, json: Option<String>) {
    let c = |s: String| CString::new(s.replace('\0', " ")).unwrap_or_default();
    LAST.with(|l| {
        if let Ok(mut l) = l.try_borrow_mut() {
            l.text = Cow::Owned(c(text));
            l.json = json.map(c);
        }
    });
}

/// Touches this thread's error slot, so that its first use on a real-time thread does not
/// allocate (the thread-local's destructor is registered here).
pub(crate) fn warm_up() {
    LAST.with(|l| drop(l.try_borrow()));
}

/// Runs an entry point's body, turning a panic into `IMP_ERR_PANIC` (nothing unwinds into C).
pub(crate) fn guard(f: impl FnOnce() -> ImpStatus) -> ImpStatus {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|_| {
        fail(
            IMP_ERR_PANIC,
            c"imp panicked (a bug in imp); the call did nothing",
        )
    })
}

/// The message of the last failed call on this thread, or "" if none failed. After a failed
/// `imp_program_load`, the diagnostics as `imp check` prints them. Valid until the next imp
/// call on this thread; never null.
#[unsafe(no_mangle)]
pub extern "C" fn imp_last_error() -> *const c_char {
    LAST.with(|l| l.try_borrow().map_or(c"".as_ptr(), |l| l.text.as_ptr()))
}

/// The last error as JSON: `{"diagnostics":[...]}` as `imp check --format json` prints them
/// after a failed load, else `{"diagnostics":[{"code":null,"message":...}]}`. Valid until the
/// next imp call on this thread; never null.
#[unsafe(no_mangle)]
pub extern "C" fn imp_last_error_json() -> *const c_char {
    LAST.with(|l| {
        let Ok(mut l) = l.try_borrow_mut() else {
            return c"{}".as_ptr();
        };
        if l.json.is_none() {
            let message = l.text.to_string_lossy().into_owned();
            let json = serde_json::json!({"diagnostics": [{"code": null, "message": message}]});
            l.json = CString::new(json.to_string()).ok();
        }
        l.json.as_ref().map_or(c"{}".as_ptr(), |j| j.as_ptr())
    })
}
