//! The CPU backend: runs a [`Plan`](mirage_graph::Plan) on all cores in f32, rounding each
//! resource to its declared format so that precision is a property of the graph.
//!
//! It knows nothing of techniques: node kinds bring [`CpuNode`] implementations through a
//! [`CpuNodes`] table, built-ins and plugins alike.

mod execution;
mod fused;
mod pass_layout;
mod kernel;
mod node;
mod runs;
pub mod raster;

pub use execution::{CpuBackend, CpuExecution};
pub use kernel::{fill_texels, par_rows};
pub use fused::{BAND_ROWS, Bands, Held, PixelKernel, run_per_pixel, store_bands, with_band_buffers};
pub use node::{BandAdder, CpuFactory, CpuNode, CpuNodes, CpuPass, PixelNode};
