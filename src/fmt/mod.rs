//! `imp fmt`: one canonical layout for `.imp` scripts, generic over the grammar (tokens and the
//! pest parse tree, not one printer per construct), which keeps every comment and every line
//! break and is checked against the parse tree before it is returned.

mod diff;
mod layout;
pub(crate) mod tokens;

pub use diff::unified_diff;

use crate::diagnostics::Diagnostic;
use crate::span::Span;

/// Code of a script the formatter refuses to rewrite because its output would not mean the same.
pub const FMT_UNSTABLE: &str = "imp::fmt-unstable";

/// Formats a script. A script with syntax errors is not formatted: its diagnostics come back.
pub fn format_source(src: &str) -> Result<String, Vec<Diagnostic>> {
    let (_, diags) = crate::syntax::parse(src);
    let errors: Vec<Diagnostic> = diags.into_iter().filter(Diagnostic::is_error).collect();
    if !errors.is_empty() {
        return Err(errors);
    }
    let Some(tree) = tokens::tree(src) else {
        return Err(vec![unstable(
            src,
            "the script parses piece by piece but not as one file",
        )]);
    };
    let out = layout::layout(src, &tree);
    verify(src, &tree, &out)?;
    Ok(out)
}

/// Checks that `out` parses to the same tree as the input and keeps its comments in order.
fn verify(src: &str, tree: &tokens::Tree, out: &str) -> Result<(), Vec<Diagnostic>> {
    let Some(new_tree) = tokens::tree(out) else {
        return Err(vec![unstable(src, "the formatted script would not parse")]);
    };
    if new_tree.shape != tree.shape {
        return Err(vec![unstable(
            src,
            "the formatted script would parse differently",
        )]);
    }
    if tokens::comments(src, tree) != tokens::comments(out, &new_tree) {
        return Err(vec![unstable(
            src,
            "the formatted script would lose a comment",
        )]);
    }
    Ok(())
}

fn unstable(src: &str, why: &str) -> Diagnostic {
    Diagnostic::error(FMT_UNSTABLE, format!("cannot format this script: {why}"))
        .with_label(Span::from_range(0..src.len().min(1)), "this file")
        .with_help("the file is left as it is; please report it with the script attached")
}

/// The comments of `src` in order, or `None` when it does not parse as one file.
pub fn comments(src: &str) -> Option<Vec<String>> {
    let tree = tokens::tree(src)?;
    Some(tokens::comments(src, &tree))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fmt(s: &str) -> String {
        match format_source(s) {
            Ok(o) => o,
            Err(d) => panic!("{s}: {d:#?}"),
        }
    }

    #[test]
    fn spaces_tokens_and_keeps_units_whole() {
        assert_eq!(
            fmt("let  k=diag( 500N/m,5 Nm/rad )   # gains\n"),
            "let k = diag(500 N/m, 5 Nm/rad)  # gains\n"
        );
        assert_eq!(
            fmt("let a = [1,2 , -3]m\nlet b = a-[1, 1, 1] m\n"),
            "let a = [1, 2, -3] m\nlet b = a - [1, 1, 1] m\n"
        );
        assert_eq!(
            fmt("let a = 2 m*s\nlet b = 4 m * a\n"),
            "let a = 2 m*s\nlet b = 4 m * a\n"
        );
    }

    #[test]
    fn indents_by_open_lines_and_continuations() {
        let src = "task t {\nphase p for 1 s {\n\n\n  add e\n oscillate e.reference amplitude 1 cm at 1 Hz\nalong [0, 1, 0]\n}\n}\n";
        assert_eq!(
            fmt(src),
            "task t {\n    phase p for 1 s {\n\n        add e\n        oscillate e.reference amplitude 1 cm at 1 Hz\n            along [0, 1, 0]\n    }\n}\n"
        );
    }

    #[test]
    fn keeps_allow_comments_before_their_statement() {
        let src =
            "task t {\n phase p for 1 s {\n# allow(imp::near-unstable)\n   add e   # on\n }\n}\n";
        let out = fmt(src);
        assert!(
            out.contains("        # allow(imp::near-unstable)\n        add e  # on\n"),
            "{out}"
        );
    }

    #[test]
    fn issue_15_indents_a_comment_that_is_all_of_a_block() {
        // An empty block is one leaf of the parse tree whose text holds the comment: the
        // re-indented comment must still count as the same tree (mutation 341 of shoeshine).
        let src = "element a = cartesian(left) {\n#    stiffness 1 N/m\n}\n";
        assert_eq!(
            fmt(src),
            "element a = cartesian(left) {\n    #    stiffness 1 N/m\n}\n"
        );
    }

    #[test]
    fn leaves_broken_scripts_alone() {
        let err = format_source("let a = 5 N/\n").err().unwrap_or_default();
        assert!(
            err.iter().any(|d| d.code == "imp::syntax-error"),
            "{err:#?}"
        );
    }
}
