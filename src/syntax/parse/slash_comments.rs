//! `//` and `/* */` comments, which imp does not have (its comments start with `#`): each is
//! reported once, and blanked before parsing so that the words inside it do not start items.

use super::SYNTAX_ERROR;
use crate::diagnostics::Diagnostic;
use crate::span::Span;
use std::borrow::Cow;

/// `src` with every C-style comment outside strings and `#` comments replaced by spaces (byte
/// offsets kept), and one error per comment.
pub(super) fn mask_slash_comments(src: &str) -> (Cow<'_, str>, Vec<Diagnostic>) {
    let bytes = src.as_bytes();
    let mut found: Vec<(usize, usize, bool)> = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
            }
            b'#' => i = line_end(bytes, i),
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                let end = line_end(bytes, i);
                found.push((i, end, false));
                i = end;
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                let end = src[i + 2..]
                    .find("*/")
                    .map_or(bytes.len(), |k| i + 2 + k + 2);
                found.push((i, end, true));
                i = end;
            }
            _ => i += 1,
        }
    }
    if found.is_empty() {
        return (Cow::Borrowed(src), Vec::new());
    }
    let mut masked = String::with_capacity(src.len());
    let mut last = 0;
    let mut diags = Vec::with_capacity(found.len());
    for &(start, end, block) in &found {
        masked.push_str(&src[last..start]);
        // Spaces for every byte, newlines kept: the spans after it stay where they were.
        masked.extend(
            src[start..end]
                .bytes()
                .map(|b| if b == b'\n' { '\n' } else { ' ' }),
        );
        last = end;
        let (what, help) = if block {
            (
                "`/* */`",
                "imp comments start with `#` and run to the end of the line: put `#` before each line",
            )
        } else {
            (
                "`//`",
                "imp comments start with `#`: write `#` instead of `//`",
            )
        };
        diags.push(
            Diagnostic::error(SYNTAX_ERROR, format!("{what} is not a comment in imp"))
                .with_label(Span::from_range(start..start + 2), "not a comment")
                .with_help(help),
        );
    }
    masked.push_str(&src[last..]);
    (Cow::Owned(masked), diags)
}

fn line_end(bytes: &[u8], from: usize) -> usize {
    bytes[from..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |k| from + k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strings_and_hash_comments_keep_their_slashes() {
        let src = "robot r = urdf(\"package://x/y.urdf\") # see http://example.com\n";
        let (masked, diags) = mask_slash_comments(src);
        assert!(diags.is_empty(), "{diags:?}");
        assert!(matches!(masked, Cow::Borrowed(_)));
    }

    #[test]
    fn each_comment_is_blanked_and_reported_once() {
        let src = "// the robot's arm\nlet k = 5 /* soft\n robot */ # ok\n";
        let (masked, diags) = mask_slash_comments(src);
        assert_eq!(diags.len(), 2, "{diags:?}");
        assert_eq!(masked.len(), src.len());
        assert_eq!(masked.lines().count(), src.lines().count());
        assert!(
            !masked.contains("robot") && masked.contains("let k = 5"),
            "{masked}"
        );
    }
}
