//! The errors mirage reports, sorted by whose fault they are (that decides the exit code).

use mirage_graph::{Diagnostics, NodeError, NodeErrorKind, SourceMap};

#[derive(Debug, thiserror::Error)]
pub enum MirageError {
    /// The user's graph, parameters or files: exit code 1.
    #[error("{0}")]
    User(String),
    /// The machine: no adapter, a file that cannot be written: exit code 2.
    #[error("{0}")]
    Environment(String),
    /// A bug in mirage or a plugin: exit code 2.
    #[error("internal error: {0}")]
    Internal(String),
}

impl MirageError {
    pub fn exit_code(&self) -> i32 {
        match self {
            MirageError::User(_) => 1,
            MirageError::Environment(_) | MirageError::Internal(_) => 2,
        }
    }

    /// The message as the command line prints it: `error: …` once (rendered diagnostics
    /// already begin with it).
    pub fn report(&self) -> String {
        let text = self.to_string();
        if text.starts_with("error") { text } else { format!("error: {text}") }
    }

    pub fn from_diagnostics(d: &Diagnostics, sources: &SourceMap) -> Self {
        MirageError::User(d.render(sources).trim_end().to_string())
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
