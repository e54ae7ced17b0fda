//! A test hook, not a setting: `IMP_TEST_FAULT` injects a fault into a `--backend ros2` run so
//! that the tests can check the final stop of the exit paths they cannot cause from outside.
//!
//! - `IMP_TEST_FAULT=panic@1.5s` panics in the tick thread at 1.5 s of task time;
//! - `IMP_TEST_FAULT=write-error@1.5s` makes the first command publish at or after 1.5 s fail,
//!   and `write-error@1.5s+300ms` every publish for 300 ms from then (the run's own commands
//!   and the final stop's alike).
//!
//! The variable is read once, when the backend binds; an unknown value is an error.

use crate::diagnostics::Diagnostic;

/// The environment variable.
pub const ENV: &str = "IMP_TEST_FAULT";

/// A fault to inject, at task time `at` (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TestFault {
    /// Panic in the tick.
    Panic { at: f64 },
    /// Fail command publishes during `for_s` seconds from `at` (0: the first one only).
    WriteError { at: f64, for_s: f64 },
}

/// `1.5s`, `300ms` or a plain number of seconds.
fn seconds(s: &str) -> Option<f64> {
    let s = s.trim();
    let v = if let Some(ms) = s.strip_suffix("ms") {
        ms.trim().parse::<f64>().ok()? / 1e3
    } else {
        s.strip_suffix('s')
            .unwrap_or(s)
            .trim()
            .parse::<f64>()
            .ok()?
    };
    (v.is_finite() && v >= 0.0).then_some(v)
}

/// Parses `panic@T` or `write-error@T[+D]`.
pub fn parse(text: &str) -> Option<TestFault> {
    let (kind, when) = text.trim().split_once('@')?;
    match kind.trim() {
        "panic" => Some(TestFault::Panic { at: seconds(when)? }),
        "write-error" => {
            let (at, for_s) = match when.split_once('+') {
                Some((a, d)) => (seconds(a)?, seconds(d)?),
                None => (seconds(when)?, 0.0),
            };
            Some(TestFault::WriteError { at, for_s })
        }
        _ => None,
    }
}

/// The fault `IMP_TEST_FAULT` asks for, if set.
pub fn from_env() -> Result<Option<TestFault>, Diagnostic> {
    let Some(v) = std::env::var_os(ENV) else {
        return Ok(None);
    };
    let text = v.to_string_lossy();
    parse(&text).map(Some).ok_or_else(|| {
        Diagnostic::error(
            "imp::bad-option",
            format!("{ENV} is `{text}`, which is not a fault this test hook knows"),
        )
        .with_help(format!(
            "{ENV} is for tests only: `panic@1.5s`, `write-error@1.5s` or `write-error@1.5s+300ms`; unset it for a real run"
        ))
    })
}

/// Whether a publish at task time `t` fails, given how many injected failures there were.
pub fn write_fails(fault: Option<TestFault>, t: f64, num_failed: u64) -> bool {
    match fault {
        Some(TestFault::WriteError { at, for_s }) if t >= at => {
            if for_s > 0.0 {
                t <= at + for_s
            } else {
                num_failed == 0
            }
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_two_faults_and_refuses_others() {
        assert_eq!(parse("panic@1.5s"), Some(TestFault::Panic { at: 1.5 }));
        assert_eq!(
            parse("write-error@1500ms+300ms"),
            Some(TestFault::WriteError {
                at: 1.5,
                for_s: 0.3
            })
        );
        assert_eq!(
            parse("write-error@2"),
            Some(TestFault::WriteError {
                at: 2.0,
                for_s: 0.0
            })
        );
        assert_eq!(parse("crash@1s"), None);
        assert_eq!(parse("panic@soon"), None);
        assert_eq!(parse("panic"), None);
    }

    #[test]
    fn write_errors_fail_once_or_for_their_window() {
        let once = Some(TestFault::WriteError {
            at: 1.0,
            for_s: 0.0,
        });
        assert!(!write_fails(once, 0.9, 0));
        assert!(write_fails(once, 1.0, 0));
        assert!(!write_fails(once, 1.1, 1));
        let window = Some(TestFault::WriteError {
            at: 1.0,
            for_s: 0.3,
        });
        assert!(write_fails(window, 1.2, 5));
        assert!(!write_fails(window, 1.31, 5));
        assert!(!write_fails(Some(TestFault::Panic { at: 0.0 }), 1.0, 0));
    }
}
