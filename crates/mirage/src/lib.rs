//! mirage: render-graph compositing on wgpu and on the CPU.
//!
//! The library facade: load a graph file into a [`Plan`], run it on a backend, write its
//! outputs, and run headless graph tests. Plugin crates depend on this crate alone and add
//! node kinds with [`Registry::register`], as the built-ins do.
//!
//! `examples/render.rs`, run as this doc test:
//!
#![doc = concat!("```\n", include_str!("../examples/render.rs"), "\n```")]

pub mod aa_truth;
pub mod backend;
pub mod bump_truth;
#[cfg(feature = "charts")]
pub mod chart;
#[cfg(feature = "charts")]
pub mod chart_notes;
#[cfg(feature = "cli")]
pub mod cli;
pub mod error;
#[cfg(feature = "flip")]
pub mod flip;
pub mod frames;
pub mod glass;
pub mod load;
pub mod plugins;
#[cfg(feature = "cli")]
pub mod progress;
#[cfg(feature = "charts")]
pub mod plan_picture;
pub mod mirror_ball;
pub mod output;
pub mod partial;
pub mod reference;
pub mod rendered;
#[cfg(feature = "cli")]
pub mod report;
pub mod steps;
pub mod testing;
pub mod trace;
#[cfg(feature = "cli")]
pub mod watch;

pub use backend::{Backend, BackendChoice, Backends, Execution};
pub use error::{GraphError, MirageError, Problem};
pub use load::{Loaded, Override, load_graph, load_source, load_text};
pub use output::write_outputs;
pub use rendered::{Output, OutputImage};
pub use mirage_core::SubframeContext;
pub use mirage_graph::Limits;
pub use plugins::registry_for;
pub use mirage_core as core;
pub use mirage_cpu as cpu;
pub use mirage_gpu as gpu;
pub use mirage_cpu::{CpuNode, CpuPass, PixelKernel, PixelNode, par_rows};
pub use mirage_gpu::{GpuContext, GpuNode, GpuPass};
pub use mirage_graph as graph;
pub use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Plan, PortPattern, PortType, Step, VariantSpec};
pub use mirage_nodes as nodes;
pub use mirage_graph::node_params;
pub use mirage_nodes::{NodeKind, PixelWgsl, Registry, pixel_node};
