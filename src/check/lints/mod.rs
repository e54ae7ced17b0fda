//! The lint registry: one file per rule, each with a stable `imp::<kebab-name>` code and docs.

use super::RobotModel;
use super::program::Program;
use super::resolve::SpanTable;
use crate::diagnostics::{Diagnostic, Severity};

pub mod asymmetric_stiffness;
pub mod bad_bridge;
pub mod bad_include;
pub mod bar_misfit;
pub mod capture_before_set;
pub mod duplicate_name;
pub mod early_arrival;
pub mod endless_phase;
pub mod force_condition_without_source;
pub mod force_loop;
pub mod force_unreachable;
pub mod gain_jump;
pub mod inactive_element;
pub mod indefinite_stiffness;
pub mod invalid_value;
pub mod missing_item;
pub mod missing_property;
pub mod model_not_found;
pub mod near_unstable;
pub mod negative_damping;
pub mod no_nullspace;
pub mod oscillation_cut;
pub mod oscillation_exceeds_saturation;
pub mod parallel_conflict;
pub mod reference_cycle;
pub mod reference_jump;
pub mod start_pose;
pub mod syntax_error;
pub mod transition_cycle;
pub mod unit_mismatch;
pub mod unknown_frame;
pub mod unknown_name;
pub mod unknown_property;
pub mod unreachable_phase;
pub mod unsupported_limit;
pub mod wrong_length;

/// A lint rule: its code, default severity and one-line summary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Lint {
    pub code: &'static str,
    pub severity: Severity,
    pub summary: &'static str,
}

impl Lint {
    /// A diagnostic of this lint with `message` (add labels and help to it).
    pub fn diag(&self, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(self.code, self.severity, message)
    }
}

/// Every lint, in the order of docs/lints.md.
pub const ALL: &[&Lint] = &[
    &syntax_error::LINT,
    &unknown_name::LINT,
    &duplicate_name::LINT,
    &missing_item::LINT,
    &missing_property::LINT,
    &unknown_property::LINT,
    &invalid_value::LINT,
    &unit_mismatch::LINT,
    &wrong_length::LINT,
    &unknown_frame::LINT,
    &model_not_found::LINT,
    &asymmetric_stiffness::LINT,
    &indefinite_stiffness::LINT,
    &negative_damping::LINT,
    &endless_phase::LINT,
    &early_arrival::LINT,
    &unreachable_phase::LINT,
    &force_condition_without_source::LINT,
    &oscillation_exceeds_saturation::LINT,
    &gain_jump::LINT,
    &reference_jump::LINT,
    &near_unstable::LINT,
    &inactive_element::LINT,
    &reference_cycle::LINT,
    &unsupported_limit::LINT,
    &no_nullspace::LINT,
    &transition_cycle::LINT,
    &bad_bridge::LINT,
    &bad_include::LINT,
    &oscillation_cut::LINT,
    &bar_misfit::LINT,
    &start_pose::LINT,
    &force_loop::LINT,
    &force_unreachable::LINT,
    &capture_before_set::LINT,
    &parallel_conflict::LINT,
];

/// What the program-level lints look at.
pub struct LintContext<'a> {
    pub program: &'a Program,
    pub model: Option<&'a RobotModel>,
    pub spans: &'a SpanTable,
}

/// Runs every lint that works on the whole resolved program.
pub fn run_program_lints(cx: &LintContext, out: &mut Vec<Diagnostic>) {
    endless_phase::run(cx, out);
    early_arrival::run(cx, out);
    unreachable_phase::run(cx, out);
    oscillation_exceeds_saturation::run(cx, out);
    gain_jump::run(cx, out);
    reference_jump::run(cx, out);
    near_unstable::run(cx, out);
    inactive_element::run(cx, out);
    reference_cycle::run(cx, out);
    unsupported_limit::run(cx, out);
    no_nullspace::run(cx, out);
    transition_cycle::run(cx, out);
    oscillation_cut::run(cx, out);
    bar_misfit::run(cx, out);
    start_pose::run(cx, out);
    force_loop::run(cx, out);
    force_unreachable::run(cx, out);
    capture_before_set::run(cx, out);
}

/// Which elements are active at the start of each phase (`result[phase][element]`).
pub fn active_at_phase_start(program: &Program) -> Vec<Vec<bool>> {
    use super::program::Action;
    let mut active = vec![false; program.elements.len()];
    let mut out = Vec::with_capacity(program.task.phases.len());
    for ph in &program.task.phases {
        out.push(active.clone());
        for a in &ph.actions {
            match &a.node {
                Action::Add(e) => {
                    if let Some(x) = active.get_mut(e.0) {
                        *x = true;
                    }
                }
                Action::Remove(e) => {
                    if let Some(x) = active.get_mut(e.0) {
                        *x = false;
                    }
                }
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_unique_kebab_and_documented() {
        let docs = include_str!("../../../docs/lints.md");
        let mut seen = std::collections::HashSet::new();
        for l in ALL {
            assert!(seen.insert(l.code), "duplicate code {}", l.code);
            let name = l
                .code
                .strip_prefix("imp::")
                .expect("codes start with imp::");
            assert!(
                name.chars().all(|c| c.is_ascii_lowercase() || c == '-'),
                "{} is not kebab-case",
                l.code
            );
            assert!(
                docs.contains(&format!("## `{}`", l.code)),
                "{} has no section in docs/lints.md",
                l.code
            );
        }
        assert_eq!(ALL.len(), 36);
    }

    #[test]
    fn every_lint_file_has_the_doc_sections() {
        for l in ALL {
            let stem = l.code.trim_start_matches("imp::").replace('-', "_");
            let path = format!("{}/src/check/lints/{stem}.rs", env!("CARGO_MANIFEST_DIR"));
            let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
            for section in [
                "/// # What it does",
                "/// # Why is this bad?",
                "/// # Example",
            ] {
                assert!(text.contains(section), "{path} lacks `{section}`");
            }
            assert!(
                text.contains(&format!("code: \"{}\"", l.code)),
                "{path} defines another code"
            );
        }
    }
}
