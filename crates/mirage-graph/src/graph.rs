//! The validated graph: a petgraph DAG of node instances with typed, resolved ports.

use crate::diagnostic::{SourceId, Span};
use crate::param::Params;
use crate::spec::NodeSpec;
use crate::types::PortType;
use mirage_core::PixelFormat;
use mirage_core::io::FileFormat;
use petgraph::graph::{DiGraph, NodeIndex};
use std::sync::Arc;

/// One output port of one node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PortRef {
    pub node: NodeIndex,
    pub port: usize,
}

#[derive(Clone, Debug)]
pub struct GraphNode {
    pub id: String,
    pub spec: Arc<NodeSpec>,
    /// Every declared parameter, defaults filled in.
    pub params: Params,
    /// One entry per declared input, `None` for an optional input left unconnected.
    pub inputs: Vec<Option<PortRef>>,
    /// Where the file names each connected input.
    pub input_spans: Vec<Option<Span>>,
    /// Storage format of each declared output.
    pub output_formats: Vec<PixelFormat>,
    pub span: Option<Span>,
}

impl GraphNode {
    pub fn output_type(&self, port: usize) -> PortType {
        self.spec.outputs[port].ty
    }
}

/// An edge from a producer's output port to a consumer's input.
#[derive(Clone, Copy, Debug)]
pub struct Edge {
    pub from_port: usize,
    pub to_input: usize,
}

#[derive(Clone, Debug)]
pub struct GraphOutput {
    pub name: String,
    pub from: PortRef,
    pub ty: PortType,
    pub format: FileFormat,
    pub file: String,
    /// Where the file names what the output takes.
    pub span: Option<Span>,
}

#[derive(Clone, Debug)]
pub struct Graph {
    pub source: SourceId,
    pub size: (u32, u32),
    pub scene: Option<Arc<mirage_scene::Scene>>,
    /// The limits it was validated against, which what its nodes read later stays within.
    pub inputs: mirage_core::InputLimits,
    pub dag: DiGraph<GraphNode, Edge>,
    pub outputs: Vec<GraphOutput>,
    /// What validation found valid but perhaps not meant (see [`crate::NodeSpec::size_warning`]).
    pub warnings: Vec<crate::Diagnostic>,
}

impl Graph {
    pub fn find(&self, id: &str) -> Option<NodeIndex> {
        self.dag.node_indices().find(|&n| self.dag[n].id == id)
    }
}
