//! Document text and LSP positions: UTF-16 line/character positions to byte offsets and back,
//! and applying `didChange` edits (whole text or ranges), rejecting ranges outside the text.

use lsp_types::{Position, Range, TextDocumentContentChangeEvent};

/// Byte offset of every line start of a text.
pub struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    pub fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex { starts }
    }

    /// The byte offset of `pos`, or `None` when the line or the character lies outside the text.
    /// A character past the end of its line is outside; the position just after the last
    /// character of a line (or of the text) is inside.
    pub fn offset(&self, text: &str, pos: Position) -> Option<usize> {
        let line = pos.line as usize;
        let start = *self.starts.get(line)?;
        let end = self
            .starts
            .get(line + 1)
            .map_or(text.len(), |&next| next - 1);
        let mut units = 0u32;
        for (i, c) in text[start..end].char_indices() {
            if units == pos.character {
                return Some(start + i);
            }
            units += c.len_utf16() as u32;
            if units > pos.character {
                return None;
            }
        }
        (units == pos.character).then_some(end)
    }

    /// The position of byte offset `at` (clamped into the text, rounded down to a character).
    pub fn position(&self, text: &str, at: usize) -> Position {
        let mut at = at.min(text.len());
        while !text.is_char_boundary(at) {
            at -= 1;
        }
        let line = self.starts.partition_point(|&s| s <= at).saturating_sub(1);
        let start = self.starts[line];
        let character: usize = text[start..at].chars().map(char::len_utf16).sum();
        Position::new(line as u32, character as u32)
    }

    /// The range of bytes `start..end`.
    pub fn range(&self, text: &str, start: usize, end: usize) -> Range {
        Range::new(self.position(text, start), self.position(text, end))
    }
}

/// Applies `changes` in order to `text`; an error (and `text` unchanged) when a range lies
/// outside the text it applies to or ends before it starts.
pub fn apply_changes(
    text: &str,
    changes: &[TextDocumentContentChangeEvent],
) -> Result<String, String> {
    let mut out = text.to_string();
    for (k, c) in changes.iter().enumerate() {
        match c.range {
            None => out = c.text.clone(),
            Some(r) => {
                let index = LineIndex::new(&out);
                let (Some(s), Some(e)) = (index.offset(&out, r.start), index.offset(&out, r.end))
                else {
                    return Err(format!(
                        "change {k}: range {}:{}-{}:{} lies outside the document ({} lines)",
                        r.start.line,
                        r.start.character,
                        r.end.line,
                        r.end.character,
                        index.starts.len()
                    ));
                };
                if e < s {
                    return Err(format!("change {k}: the range ends before it starts"));
                }
                out.replace_range(s..e, &c.text);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utf16_positions_round_trip() {
        let text = "a é😀b\nxy\n";
        let ix = LineIndex::new(text);
        // 😀 is two UTF-16 units.
        let b = text.find('b').unwrap_or(0);
        assert_eq!(ix.position(text, b), Position::new(0, 5));
        assert_eq!(ix.offset(text, Position::new(0, 5)), Some(b));
        assert_eq!(
            ix.offset(text, Position::new(0, 4)),
            None,
            "inside the emoji"
        );
        assert_eq!(ix.offset(text, Position::new(1, 2)), Some(text.len() - 1));
        assert_eq!(ix.offset(text, Position::new(1, 3)), None);
        assert_eq!(ix.offset(text, Position::new(2, 0)), Some(text.len()));
        assert_eq!(ix.offset(text, Position::new(3, 0)), None);
    }

    #[test]
    fn edits_apply_and_out_of_range_is_refused() {
        let ch = |l0, c0, l1, c1, t: &str| TextDocumentContentChangeEvent {
            range: Some(Range::new(Position::new(l0, c0), Position::new(l1, c1))),
            range_length: None,
            text: t.into(),
        };
        assert_eq!(
            apply_changes("let a = 1\n", &[ch(0, 8, 0, 9, "2 m")]).as_deref(),
            Ok("let a = 2 m\n")
        );
        assert!(apply_changes("x\n", &[ch(5, 0, 5, 1, "y")]).is_err());
        assert!(apply_changes("x\n", &[ch(0, 1, 0, 0, "y")]).is_err());
    }
}
