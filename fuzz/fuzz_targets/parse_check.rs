//! Fuzz target: parse and check arbitrary text; must not panic, and spans stay inside the input.
//! Run with `cargo +nightly fuzz run parse_check` from the crate root (seed corpus: `tasks/`).
#![no_main]

use imp::check::{CheckOptions, check_with};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let r = check_with(text, &CheckOptions::default());
    for d in &r.diagnostics {
        for l in &d.labels {
            assert!(l.span.start <= l.span.end && l.span.end as usize <= text.len());
            assert!(text.is_char_boundary(l.span.start as usize));
            assert!(text.is_char_boundary(l.span.end as usize));
        }
        let _ = d.render(100);
    }
});
