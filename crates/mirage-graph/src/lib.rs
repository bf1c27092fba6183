//! The render graph from file to plan: document → graph → plan, with no backend in sight.
//!
//! * [`document`] parses a RON graph file against the node [`Registry`], keeping source spans.
//! * [`resolve()`] validates the document into a [`Graph`] (a petgraph DAG of typed nodes).
//! * [`compile()`] turns the graph into a [`Plan`]: order, culling, resource lifetimes and
//!   aliasing, subframe regions.
//! * [`verify()`] replays the executors' run order over a plan and proves every read sees the
//!   value it should; every plan of a debug build is verified.
//!
//! Every user error is a [`Diagnostic`] that names the file, line and column.

pub mod compile;
pub mod diagnostic;
pub mod document;
pub mod dot;
pub mod graph;
pub mod node_error;
pub mod node_params;
pub mod param;
pub mod plan;
pub mod profile;
pub mod registry;
pub mod resolve;
pub mod spec;
pub mod types;
pub mod verify;
pub mod work;

pub use compile::compile;
pub use diagnostic::{Diagnostic, Diagnostics, Severity, SourceId, SourceMap, Span, Style, read_source};
pub use document::{Document, SizeDecl, parse_document};
pub use graph::{Graph, GraphNode};
pub use node_error::{NodeError, NodeErrorKind};
pub use param::{ParamSpec, ParamType, ParamValue, Params, VariantSpec};
pub use profile::StepTime;
pub use plan::{FusedPass, MemoryReport, Plan, PlanOutput, Resource, ResourceId, Slot, Step, SubframeRegion};
pub use registry::Registry;
pub use resolve::{Limits, resolve};
pub use spec::{Fusion, InputSpec, NodeSpec, OutputFormat, OutputSpec};
pub use types::{PortPattern, PortType};
pub use verify::verify;

/// Parses, validates and compiles a graph file in one call.
pub fn load_plan(path: &std::path::Path, registry: &Registry, limits: &Limits, sources: &mut SourceMap) -> Result<Plan, Diagnostics> {
    let doc = document::parse_file(path, registry, &limits.inputs, sources)?;
    let graph = resolve(&doc, registry, limits, sources)?;
    compile(&graph)
}

/// Parses, validates and compiles a graph text named `name` (paths relative to `dir`); the
/// error is the rendered diagnostics. For headless tests and tools that hold graphs as text.
pub fn compile_text(name: &str, text: &str, dir: &std::path::Path, registry: &Registry, limits: &Limits) -> Result<Plan, String> {
    let mut sources = SourceMap::default();
    let id = sources.add(name, text, None);
    let plan = parse_document(id, dir, registry, &limits.inputs, &sources).and_then(|doc| resolve(&doc, registry, limits, &mut sources)).and_then(|g| compile(&g));
    plan.map_err(|d| d.render(&sources))
}
