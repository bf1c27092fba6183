//! What a node kind implements to run on the CPU backend.

use crate::fused::{Bands, PixelKernel, run_per_pixel};
use mirage_core::{StoredImage, SubframeContext};
use mirage_graph::{NodeError, Plan, Step};
use std::collections::HashMap;
use std::sync::Arc;

/// Everything a CPU node sees while it runs.
pub struct CpuPass<'a> {
    pub step: &'a Step,
    /// One per declared input, in its resource's format; `None` for an unconnected optional input.
    pub inputs: Vec<Option<&'a StoredImage>>,
    /// One per declared output, already sized and in its resource's format (writing rounds to
    /// it). A culled output (nothing reads it, [`Step::is_live`] is false) is an empty 0×0
    /// image: compute nothing for it.
    pub outputs: &'a mut [StoredImage],
    pub subframe: &'a SubframeContext,
}

impl<'a> CpuPass<'a> {
    /// A required input (the graph layer guarantees it is connected).
    pub fn input(&self, i: usize) -> Result<&'a StoredImage, NodeError> {
        self.inputs
            .get(i)
            .copied()
            .flatten()
            .ok_or_else(|| NodeError::internal(&self.step.node, format!("input {i} is not connected")))
    }
}

/// A node instance, created once per execution and run once per frame (or subframe).
///
/// A node that drives subframes (its spec says what it drives) also gives their contexts;
/// the executor then runs its region once per subframe, calls `accumulate` after each, and
/// finally `run`, which writes the result.
pub trait CpuNode: Send {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError>;

    /// The contexts of this driver's subframes, inside the context it runs in.
    fn subframes(&mut self, _outer: &SubframeContext) -> Result<Vec<SubframeContext>, NodeError> {
        Ok(Vec::new())
    }

    /// Takes in the inputs of subframe `index` (its region has just run with that context).
    fn accumulate(&mut self, _pass: &mut CpuPass<'_>, _index: usize) -> Result<(), NodeError> {
        Ok(())
    }

    /// A driver that accumulates per pixel ([`Fusion::Accumulates`](mirage_graph::Fusion)): what
    /// `accumulate` does for subframe `index`, as one adder per band of `band_len` pixels (the
    /// last may be shorter), each called once with that band of the input. The fused pass that
    /// computes the input calls them in place of `accumulate`.
    fn accumulate_bands(&mut self, _index: usize, _band_len: usize) -> Option<Vec<BandAdder<'_>>> {
        None
    }

    /// The kernel of a per-pixel node ([`Fusion::PerPixel`](mirage_graph::Fusion)), which lets
    /// the executor run it inside a fused pass. [`PixelNode`] provides it.
    fn pixel_kernel(&self) -> Option<&dyn PixelKernel> {
        None
    }

    /// A node that writes rows ([`Fusion::Rows`](mirage_graph::Fusion)) computes its live
    /// outputs band by band and hands each finished band to `bands` (the fused chain after it
    /// runs there); `pass.outputs` is empty. `run` is then this with [`store_bands`](crate::store_bands).
    fn run_bands(&mut self, pass: &mut CpuPass<'_>, _bands: &Bands<'_>) -> Result<(), NodeError> {
        Err(NodeError::internal(&pass.step.node, format!("node kind `{}` does not write rows", pass.step.kind)))
    }
}

/// Adds one band of a subframe into an accumulation buffer (see [`CpuNode::accumulate_bands`]).
pub type BandAdder<'a> = Box<dyn FnMut(&[mirage_core::Rgba]) + Send + 'a>;

/// A per-pixel node: its kernel over whole images when it runs alone, or inside a fused pass.
pub struct PixelNode<K>(pub K);

impl<K: PixelKernel + 'static> CpuNode for PixelNode<K> {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        run_per_pixel(&self.0, pass);
        Ok(())
    }
    fn pixel_kernel(&self) -> Option<&dyn PixelKernel> {
        Some(&self.0)
    }
}

/// Creates a node instance for one step of a plan (decode files, precompute tables here).
pub type CpuFactory = Arc<dyn Fn(&Step, &Plan) -> Result<Box<dyn CpuNode>, NodeError> + Send + Sync>;

/// The CPU implementations by node kind.
#[derive(Clone, Default)]
pub struct CpuNodes {
    factories: HashMap<&'static str, CpuFactory>,
}

impl CpuNodes {
    pub fn insert(&mut self, kind: &'static str, factory: CpuFactory) {
        self.factories.insert(kind, factory);
    }
    pub fn get(&self, kind: &str) -> Option<&CpuFactory> {
        self.factories.get(kind)
    }
}
