//! The errors mirage reports, sorted by whose fault they are (that decides the exit code).

use mirage_graph::{Diagnostics, NodeError, NodeErrorKind, SourceMap, Style};
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum MirageError {
    /// Mistakes in the user's graph, scene or `--set` values, each located: exit code 1.
    #[error("{0}")]
    Graph(GraphError),
    /// The user's other input (a command-line value, a file that is not what it should be):
    /// exit code 1.
    #[error("{0}")]
    User(String),
    /// The machine: no adapter, a file that cannot be written: exit code 2.
    #[error("{0}")]
    Environment(String),
    /// A bug in mirage or a plugin: exit code 2.
    #[error("internal error: {0}")]
    Internal(String),
}

/// One mistake in a graph, scene or `--set` value, as data: where it is and what would be valid.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// The source's name: the file as it was named, or `--set NODE.PARAM`.
    pub source: Option<String>,
    /// The file, where the source is one.
    pub path: Option<PathBuf>,
    /// 1-based line and column (in characters), where the problem has a place.
    pub line: Option<usize>,
    pub column: Option<usize>,
    /// The node the problem is about, if any.
    pub node: Option<String>,
    pub message: String,
    /// What would be valid (a "did you mean", the allowed range).
    pub help: Option<String>,
}

/// Located problems (errors, or the warnings of [`crate::Loaded::warnings`]), with their
/// renderings: source excerpts and carets, plain and in colour.
#[derive(Clone, Debug, thiserror::Error)]
#[error("{plain}")]
pub struct GraphError {
    pub problems: Vec<Problem>,
    plain: String,
    ansi: String,
}

impl GraphError {
    pub fn new(d: &Diagnostics, sources: &SourceMap) -> Self {
        let problems = d
            .0
            .iter()
            .map(|d| {
                let at = d.span.map(|s| (s.source, sources.line_col(s.source, s.start)));
                Problem {
                    source: at.map(|(id, _)| sources.name(id).to_string()),
                    path: at.and_then(|(id, _)| sources.path(id).map(PathBuf::from)),
                    line: at.map(|(_, (l, _))| l),
                    column: at.map(|(_, (_, c))| c),
                    node: d.node.clone(),
                    message: d.message.clone(),
                    help: d.help.clone(),
                }
            })
            .collect();
        let render = |style| d.render_styled(sources, style).trim_end().to_string();
        GraphError { problems, plain: render(Style::Plain), ansi: render(Style::Ansi) }
    }

    /// The rendering with ANSI colours, for a terminal.
    pub fn ansi(&self) -> &str {
        &self.ansi
    }

    /// The rendering without colours.
    pub fn plain(&self) -> &str {
        &self.plain
    }
}

impl MirageError {
    pub fn exit_code(&self) -> i32 {
        match self {
            MirageError::Graph(_) | MirageError::User(_) => 1,
            MirageError::Environment(_) | MirageError::Internal(_) => 2,
        }
    }

    /// The located problems, where the error is about the user's files.
    pub fn problems(&self) -> &[Problem] {
        match self {
            MirageError::Graph(g) => &g.problems,
            _ => &[],
        }
    }

    /// The message as the command line prints it: `error: …` once (rendered diagnostics
    /// already begin with it).
    pub fn report(&self) -> String {
        let text = self.to_string();
        if text.starts_with("error") { text } else { format!("error: {text}") }
    }

    /// [`Self::report`] with colours where the error has them (located problems).
    pub fn report_ansi(&self) -> String {
        match self {
            MirageError::Graph(g) => g.ansi.clone(),
            _ => self.report(),
        }
    }

    pub fn from_diagnostics(d: &Diagnostics, sources: &SourceMap) -> Self {
        MirageError::Graph(GraphError::new(d, sources))
    }
}

impl From<NodeError> for MirageError {
    fn from(e: NodeError) -> Self {
        match e.kind {
            NodeErrorKind::User => MirageError::User(e.to_string()),
            NodeErrorKind::Environment => MirageError::Environment(e.to_string()),
            NodeErrorKind::Internal => MirageError::Internal(e.to_string()),
        }
    }
}
