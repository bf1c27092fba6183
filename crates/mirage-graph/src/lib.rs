//! The render graph from file to plan: document → graph → plan, with no backend in sight.
//!
//! * [`document`] parses a RON graph file against the node [`Registry`], keeping source spans.
//! * [`resolve`] validates the document into a [`Graph`] (a petgraph DAG of typed nodes).
//! * [`compile`] turns the graph into a [`Plan`]: order, culling, resource lifetimes and
//!   aliasing, subframe regions.
//!
//! Every user error is a [`Diagnostic`] that names the file, line and column.

pub mod compile;
pub mod diagnostic;
pub mod document;
pub mod dot;
pub mod graph;
pub mod node_error;
pub mod param;
pub mod plan;
pub mod registry;
pub mod resolve;
pub mod spec;
pub mod types;

pub use compile::compile;
pub use diagnostic::{Diagnostic, Diagnostics, SourceId, SourceMap, Span};
pub use document::{Document, parse_document};
pub use graph::{Graph, GraphNode};
pub use node_error::{NodeError, NodeErrorKind};
pub use param::{ParamSpec, ParamType, ParamValue, Params, VariantSpec};
pub use plan::{MemoryReport, Plan, PlanOutput, Resource, ResourceId, Slot, Step, SubframeRegion};
pub use registry::Registry;
pub use resolve::{Limits, resolve};
pub use spec::{InputSpec, NodeSpec, OutputFormat, OutputSpec};
pub use types::{PortPattern, PortType};

/// Parses, validates and compiles a graph file in one call.
pub fn load_plan(path: &std::path::Path, registry: &Registry, limits: &Limits, sources: &mut SourceMap) -> Result<Plan, Diagnostics> {
    let doc = document::parse_file(path, registry, sources)?;
    let graph = resolve(&doc, registry, limits, sources)?;
    Ok(compile(&graph))
}
