//! Located scene errors: every problem names the file, line and column it comes from.

use std::fmt;
use std::path::PathBuf;

/// One scene error. `line` and `col` are 1-based (`col` counts characters); both are 0
/// when the error has no position in the text (the scene file could not be read at all).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    pub message: String,
    /// The file (or display name) of the text the position points into.
    pub path: Option<PathBuf>,
    pub line: usize,
    pub col: usize,
}

impl fmt::Display for SceneError {
    /// `path:line:col: message`, leaving out what is unknown.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(p) = &self.path {
            write!(f, "{}:", p.display())?;
        }
        if self.line > 0 {
            write!(f, "{}:{}:", self.line, self.col)?;
        }
        if self.path.is_some() || self.line > 0 {
            f.write_str(" ")?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for SceneError {}

/// Turns byte offsets into the source text into located errors.
#[derive(Clone, Copy)]
pub(crate) struct Locator<'s> {
    pub text: &'s str,
    pub name: &'s str,
}

impl<'s> Locator<'s> {
    /// Byte offset of `slice` if it is a borrowed slice of the source text (ron hands those
    /// out for strings without escapes and for identifiers).
    pub fn offset_of(&self, slice: &str) -> Option<usize> {
        let base = self.text.as_ptr() as usize;
        let p = slice.as_ptr() as usize;
        (p >= base && p + slice.len() <= base + self.text.len()).then(|| p - base)
    }

    /// An error at byte `offset` (unlocated if `None`).
    pub fn error(&self, offset: Option<usize>, message: impl Into<String>) -> SceneError {
        let (line, col) = offset.map_or((0, 0), |o| line_col(self.text, o));
        SceneError { message: message.into(), path: self.path(), line, col }
    }

    pub fn path(&self) -> Option<PathBuf> {
        (!self.name.is_empty()).then(|| PathBuf::from(self.name))
    }
}

/// 1-based line and column (in characters) of a byte offset.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The known name closest to `name` (edit distance), for "did you mean" hints.
pub(crate) fn nearest<'n>(name: &str, known: impl IntoIterator<Item = &'n str>) -> Vec<&'n str> {
    let mut scored: Vec<(usize, &str)> = known.into_iter().map(|k| (levenshtein(name, k), k)).collect();
    scored.sort();
    let best = scored.first().map_or(0, |s| s.0);
    scored.into_iter().take_while(|s| s.0 == best).map(|s| s.1).collect()
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1).min(row[j] + 1).min(diag + usize::from(ca != *cb));
            diag = above;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_and_positions() {
        let e = SceneError { message: "bad".into(), path: Some("a/s.ron".into()), line: 3, col: 7 };
        assert_eq!(e.to_string(), "a/s.ron:3:7: bad");
        let e = SceneError { message: "bad".into(), path: None, line: 0, col: 0 };
        assert_eq!(e.to_string(), "bad");
        assert_eq!(line_col("ab\ncdé\nx", 8), (3, 1));
        assert_eq!(line_col("ab\ncdé\nx", 5), (2, 3));
        // Offsets inside a multi-byte character or past the end do not panic.
        assert_eq!(line_col("é", 1), (1, 1));
        assert_eq!(line_col("ab", 99), (1, 3));
    }

    #[test]
    fn nearest_names() {
        assert_eq!(nearest("rde", ["red", "floor", "green"]), vec!["red"]);
        assert_eq!(levenshtein("kitten", "sitting"), 3);
        assert!(nearest("x", []).is_empty());
    }
}
