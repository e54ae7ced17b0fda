//! The unified diff `imp fmt --check` prints for a file that would change.

use similar::TextDiff;

/// A unified diff from `old` to `new`, with `name` in its header.
pub fn unified_diff(name: &str, old: &str, new: &str) -> String {
    TextDiff::from_lines(old, new)
        .unified_diff()
        .context_radius(2)
        .header(name, &format!("{name} (formatted)"))
        .to_string()
}
