//! Where every value of a fused pass lives while a band runs: worked out once per execution
//! from the plan, so that running a pass only follows it.

use crate::node::CpuNode;
use mirage_core::PixelFormat;
use mirage_graph::{FusedPass, NodeError, Plan, ResourceId};
use std::collections::HashMap;

/// Where one input of a chain step (or the accumulated band) comes from within a band.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Source {
    Unconnected,
    /// Output `port` of the pass's first step, which writes rows.
    Head(usize),
    /// A band buffer of an earlier chain step.
    Buffer(usize),
    /// A whole image computed before the pass, stored in Rgba32Float: read in place.
    Image(ResourceId),
    /// One computed before the pass in another format: widened into decoding buffer `i` of the
    /// band first (the resource is `PassLayout::decoded[i]`).
    Decoded(usize),
}

pub(crate) struct PassLayout {
    /// The step that writes rows, if the pass starts with one.
    pub head: Option<usize>,
    /// The steps run by their pixel kernels, in order.
    pub chain: Vec<usize>,
    /// Band buffers: one per live output of each chain step, in chain order, with its format.
    pub buffer_formats: Vec<PixelFormat>,
    /// Per band buffer: whether a later step of the pass reads it (so it is rounded to its
    /// format in place; one that only leaves the pass is rounded by being stored).
    pub buffer_read: Vec<bool>,
    /// Per chain step, its first band buffer (one more entry: the end of the last step's).
    pub first_buffer: Vec<usize>,
    /// Per chain step, where each declared input comes from.
    pub sources: Vec<Vec<Source>>,
    /// What leaves the pass as whole images: every live output that is not internal.
    pub exported: Vec<ResourceId>,
    /// Per head port, and per band buffer, its index in `exported` if it leaves the pass.
    pub head_export: Vec<Option<usize>>,
    pub buffer_export: Vec<Option<usize>>,
    /// The driver the pass accumulates into, and where its band comes from.
    pub accumulated: Option<(usize, Source)>,
    /// Images read by the pass that are not stored in Rgba32Float, widened band by band.
    pub decoded: Vec<ResourceId>,
}

impl PassLayout {
    /// The layout of `pass`, checking that each chain step's node has a pixel kernel.
    pub fn new(plan: &Plan, pass: &FusedPass, nodes: &[Box<dyn CpuNode>]) -> Result<Self, NodeError> {
        let head = pass.rows_head.then(|| pass.steps[0]);
        let chain: Vec<usize> = pass.steps[usize::from(pass.rows_head)..].to_vec();
        for &s in &chain {
            kernel(plan, s, &*nodes[s])?;
        }
        let internal: std::collections::HashSet<ResourceId> = pass.internal.iter().copied().collect();
        let leaves = |r: ResourceId| !internal.contains(&r);
        let mut exported = Vec::new();
        let mut export = |r: ResourceId| {
            leaves(r).then(|| {
                exported.push(r);
                exported.len() - 1
            })
        };
        let head_export: Vec<Option<usize>> = head.map_or(Vec::new(), |h| plan.steps[h].outputs.iter().map(|r| r.and_then(&mut export)).collect());
        let (mut buffer_formats, mut first_buffer, mut buffer_export) = (Vec::new(), Vec::new(), Vec::new());
        let mut buffer_of = HashMap::new();
        for &s in &chain {
            first_buffer.push(buffer_formats.len());
            for (port, r) in plan.steps[s].outputs.iter().enumerate() {
                if let Some(r) = *r {
                    buffer_of.insert(r, buffer_formats.len());
                    buffer_formats.push(plan.steps[s].formats[port]);
                    buffer_export.push(export(r));
                }
            }
        }
        first_buffer.push(buffer_formats.len());
        let mut decoded = Vec::new();
        let mut source = |r: Option<ResourceId>| match r {
            None => Source::Unconnected,
            Some(r) => match (buffer_of.get(&r), head.and_then(|h| plan.steps[h].outputs.iter().position(|o| *o == Some(r)))) {
                (Some(&b), _) => Source::Buffer(b),
                (None, Some(port)) => Source::Head(port),
                (None, None) if plan.resources[r].format == PixelFormat::Rgba32Float => Source::Image(r),
                (None, None) => Source::Decoded(decoded.iter().position(|&d| d == r).unwrap_or_else(|| {
                    decoded.push(r);
                    decoded.len() - 1
                })),
            },
        };
        let sources: Vec<Vec<Source>> = chain.iter().map(|&s| plan.steps[s].inputs.iter().map(|&r| source(r)).collect()).collect();
        let accumulated = pass.accumulates.map(|d| (d, source(plan.steps[d].inputs[0])));
        let mut buffer_read = vec![false; buffer_formats.len()];
        for src in sources.iter().flatten().chain(accumulated.iter().map(|(_, src)| src)) {
            if let Source::Buffer(b) = *src {
                buffer_read[b] = true;
            }
        }
        Ok(Self { head, chain, buffer_formats, buffer_read, first_buffer, sources, exported, head_export, buffer_export, accumulated, decoded })
    }
}

/// The pixel kernel of chain step `s`.
pub(crate) fn kernel<'n>(plan: &Plan, s: usize, node: &'n dyn CpuNode) -> Result<&'n dyn crate::PixelKernel, NodeError> {
    node.pixel_kernel()
        .ok_or_else(|| NodeError::internal(&plan.steps[s].node, format!("node kind `{}` is per-pixel but its CPU node has no pixel kernel", plan.steps[s].kind)))
}
