//! The error a node implementation returns while it is created or run, on any backend.

use crate::param::ParamError;

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NodeErrorKind {
    /// Something in the user's graph or files (a file that fails to decode, a size mismatch).
    User,
    /// The machine or driver (no adapter, out of memory, a device lost).
    Environment,
    /// A bug in mirage or a plugin.
    Internal,
}

#[derive(Debug, Clone, thiserror::Error)]
#[error("node `{node}`: {message}")]
pub struct NodeError {
    pub node: String,
    pub message: String,
    pub kind: NodeErrorKind,
}

impl NodeError {
    pub fn user(node: &str, message: impl Into<String>) -> Self {
        Self { node: node.into(), message: message.into(), kind: NodeErrorKind::User }
    }
    pub fn environment(node: &str, message: impl Into<String>) -> Self {
        Self { node: node.into(), message: message.into(), kind: NodeErrorKind::Environment }
    }
    pub fn internal(node: &str, message: impl Into<String>) -> Self {
        Self { node: node.into(), message: message.into(), kind: NodeErrorKind::Internal }
    }
    /// Wraps a parameter lookup that failed: the node and its spec disagree.
    pub fn param(node: &str, e: ParamError) -> Self {
        Self::internal(node, e.to_string())
    }
}
