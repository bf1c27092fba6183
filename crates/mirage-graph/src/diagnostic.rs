//! Located user errors: every problem with a graph names the file, line and column.

use std::fmt;
use std::path::{Path, PathBuf};

/// Index of a source text in a [`SourceMap`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SourceId(pub usize);

/// A byte range in one source text.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Span {
    pub source: SourceId,
    pub start: usize,
    pub end: usize,
}

impl Span {
    /// The span of `slice` if it points into `text` (ron hands out borrowed slices of the input).
    pub fn of_slice(source: SourceId, text: &str, slice: &str) -> Option<Span> {
        let base = text.as_ptr() as usize;
        let p = slice.as_ptr() as usize;
        (p >= base && p + slice.len() <= base + text.len()).then(|| Span { source, start: p - base, end: p - base + slice.len() })
    }
}

/// The texts that spans point into: graph files, scene files, `--set` arguments.
#[derive(Default, Debug)]
pub struct SourceMap {
    files: Vec<(String, String, Option<PathBuf>)>,
}

impl SourceMap {
    pub fn add(&mut self, name: impl Into<String>, text: impl Into<String>, path: Option<&Path>) -> SourceId {
        self.files.push((name.into(), text.into(), path.map(Path::to_path_buf)));
        SourceId(self.files.len() - 1)
    }
    pub fn name(&self, id: SourceId) -> &str {
        &self.files[id.0].0
    }
    /// Every text, in the order they were added.
    pub fn texts(&self) -> impl Iterator<Item = &str> {
        self.files.iter().map(|f| f.1.as_str())
    }
    pub fn text(&self, id: SourceId) -> &str {
        &self.files[id.0].1
    }
    /// The files the sources came from (graph, scene and plugin files; `--set` values have none).
    pub fn paths(&self) -> impl Iterator<Item = &Path> {
        self.files.iter().filter_map(|f| f.2.as_deref())
    }
    /// The file a source came from, if any (`--set` values have none).
    pub fn path(&self, id: SourceId) -> Option<&Path> {
        self.files[id.0].2.as_deref()
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, id: SourceId, offset: usize) -> (usize, usize) {
        let text = self.text(id);
        let before = &text[..offset.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        (line, col)
    }

    /// Byte offset of a 1-based line and column, as ron reports positions.
    pub fn offset(&self, id: SourceId, line: usize, col: usize) -> usize {
        offset_of_line_col(self.text(id), line, col)
    }
}

/// Byte offset of a 1-based line and column (in characters) of `text`.
pub fn offset_of_line_col(text: &str, line: usize, col: usize) -> usize {
    let mut offset = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return offset + l.char_indices().nth(col.saturating_sub(1)).map_or(l.len(), |(b, _)| b);
        }
        offset += l.len();
    }
    text.len()
}

/// The most bytes a graph or scene file may have.
pub const MAX_SOURCE_BYTES: u64 = 64 << 20;

/// The text of a source file: a regular file (a FIFO or `/dev/zero` would never end) of at most
/// [`MAX_SOURCE_BYTES`]. A file that is not UTF-8 is an error located at its first bad byte
/// (`path:line:col`), as a parse error would be.
pub fn read_source(path: &std::path::Path) -> Result<String, String> {
    if let Some(why) = mirage_core::io::not_a_regular_file(path) {
        return Err(format!("`{}` {why}", path.display()));
    }
    let len = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    if len > MAX_SOURCE_BYTES {
        return Err(format!("`{}` has {len} bytes, more than the {MAX_SOURCE_BYTES} a graph or scene file may have", path.display()));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    String::from_utf8(bytes).map_err(|e| {
        let valid = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        // The prefix up to the bad byte is valid UTF-8 by definition.
        let before = std::str::from_utf8(&bytes[..valid]).unwrap_or_default();
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        format!("{}:{line}:{col}: not valid UTF-8 (byte 0x{:02x}); graph and scene files are UTF-8 text", path.display(), bytes[valid])
    })
}

/// Whether a diagnostic stops the graph (an error) or only says something may not be meant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Severity {
    #[default]
    Error,
    Warning,
}

/// One user-facing error or warning.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    pub severity: Severity,
    pub message: String,
    pub span: Option<Span>,
    /// The node the error is about, if any.
    pub node: Option<String>,
    /// What would be valid.
    pub help: Option<String>,
}

impl Diagnostic {
    pub fn new(message: impl Into<String>) -> Self {
        Self { severity: Severity::Error, message: message.into(), span: None, node: None, help: None }
    }
    /// A valid graph that may not do what was meant.
    pub fn warning(message: impl Into<String>) -> Self {
        Self { severity: Severity::Warning, ..Self::new(message) }
    }
    pub fn at(mut self, span: Option<Span>) -> Self {
        self.span = span;
        self
    }
    pub fn node(mut self, id: impl Into<String>) -> Self {
        self.node = Some(id.into());
        self
    }
    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// `file:line:col: message` (one line, for tests and logs).
    pub fn headline(&self, sources: &SourceMap) -> String {
        let node = self.node.as_ref().map(|n| format!("node `{n}`: ")).unwrap_or_default();
        let help = self.help.as_ref().map(|h| format!(" ({h})")).unwrap_or_default();
        match self.span {
            Some(s) => {
                let (l, c) = sources.line_col(s.source, s.start);
                format!("{}:{l}:{c}: {node}{}{help}", sources.name(s.source), self.message)
            }
            None => format!("{node}{}{help}", self.message),
        }
    }

    /// 1-based line and column, if located.
    pub fn line_col(&self, sources: &SourceMap) -> Option<(usize, usize)> {
        self.span.map(|s| sources.line_col(s.source, s.start))
    }
}

/// How [`Diagnostics::render_styled`] draws: plain text, or ANSI colours for a terminal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    Plain,
    Ansi,
}

/// A non-empty list of diagnostics: what a failed phase returns.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl From<Diagnostic> for Diagnostics {
    fn from(d: Diagnostic) -> Self {
        Diagnostics(vec![d])
    }
}

impl Diagnostics {
    pub fn first(&self) -> &Diagnostic {
        &self.0[0]
    }

    /// Renders with source excerpts and carets (codespan-reporting), no colour: the first
    /// [`Self::SHOWN`] errors, then how many more there are (a file with thousands of mistakes
    /// on one line must not print that line thousands of times).
    pub fn render(&self, sources: &SourceMap) -> String {
        self.render_styled(sources, Style::Plain)
    }

    /// [`Self::render`] in `style`: plain text, or with ANSI colours for a terminal.
    pub fn render_styled(&self, sources: &SourceMap, style: Style) -> String {
        use codespan_reporting::diagnostic::{Diagnostic as CsDiagnostic, Label};
        use codespan_reporting::files::SimpleFiles;
        use codespan_reporting::term::{self, Config, termcolor::Ansi};
        let mut files = SimpleFiles::new();
        for i in 0..sources.files.len() {
            files.add(sources.name(SourceId(i)).to_string(), sources.text(SourceId(i)).to_string());
        }
        let mut out = String::new();
        for d in self.0.iter().take(Self::SHOWN) {
            let cs = match d.severity {
                Severity::Error => CsDiagnostic::error(),
                Severity::Warning => CsDiagnostic::warning(),
            };
            let mut cs = cs.with_message(match &d.node {
                Some(n) => format!("node `{n}`: {}", d.message),
                None => d.message.clone(),
            });
            if let Some(s) = d.span {
                let (l, c) = sources.line_col(s.source, s.start);
                cs.message = format!("{}:{l}:{c}: {}", sources.name(s.source), cs.message);
                cs = cs.with_labels(vec![Label::primary(s.source.0, s.start..s.end.max(s.start))]);
            }
            if let Some(h) = &d.help {
                cs = cs.with_notes(vec![format!("help: {h}")]);
            }
            let rendered = match style {
                Style::Plain => term::emit_into_string(&Config::default(), &files, &cs),
                Style::Ansi => {
                    let mut ansi = Ansi::new(Vec::new());
                    term::emit_to_write_style(&mut ansi, &Config::default(), &files, &cs).map(|()| String::from_utf8_lossy(&ansi.into_inner()).into_owned())
                }
            };
            match rendered {
                Ok(text) => out.push_str(&text),
                Err(_) => {
                    out.push_str(&d.headline(sources));
                    out.push('\n');
                }
            }
        }
        if self.0.len() > Self::SHOWN {
            out.push_str(&format!("error: {} more errors not shown\n", self.0.len() - Self::SHOWN));
        }
        out
    }

    /// How many errors [`Self::render`] shows in full.
    pub const SHOWN: usize = 20;
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// Up to three registered names closest to `wrong`, for "did you mean" help.
pub fn nearest<'a>(wrong: &str, names: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let mut scored: Vec<(f64, &str)> = names
        .into_iter()
        .map(|n| (strsim::jaro_winkler(&wrong.to_lowercase(), &n.to_lowercase()), n))
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(b.1)));
    scored.into_iter().filter(|(s, _)| *s > 0.6).take(3).map(|(_, n)| n).collect()
}

/// "did you mean `a`, `b`?" or the full list when nothing is close.
pub fn suggest<'a>(wrong: &str, names: impl IntoIterator<Item = &'a str> + Clone) -> String {
    let near = nearest(wrong, names.clone());
    if near.is_empty() {
        let all: Vec<String> = names.into_iter().map(|n| format!("`{n}`")).collect();
        format!("expected one of {}", all.join(", "))
    } else {
        let near: Vec<String> = near.iter().map(|n| format!("`{n}`")).collect();
        format!("did you mean {}?", near.join(" or "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_and_offset_invert() {
        let mut m = SourceMap::default();
        let id = m.add("a.ron", "ab\ncdé\nfg", None);
        assert_eq!(m.line_col(id, 0), (1, 1));
        assert_eq!(m.line_col(id, 4), (2, 2));
        assert_eq!(m.offset(id, 2, 2), 4);
        assert_eq!(m.offset(id, 3, 1), "ab\ncdé\n".len());
    }

    #[test]
    fn nearest_names() {
        assert_eq!(nearest("Frog", ["Fog", "Mix", "Over"]), vec!["Fog"]);
        assert!(suggest("zzzz", ["Mix", "Over"]).starts_with("expected one of"));
    }
}
