//! What a node kind implements to run on the GPU backend.

use crate::GpuContext;
use mirage_core::SubframeContext;
use mirage_graph::{NodeError, Plan, Step};
use std::collections::HashMap;
use std::sync::Arc;

/// Everything a GPU node sees while it records its commands.
pub struct GpuPass<'a> {
    pub step: &'a Step,
    pub gpu: &'a GpuContext,
    /// The command encoder of the current submission: record into it, never submit. The
    /// executor submits it at the end of the frame and around each subframe (see
    /// [`GpuNode::subframes`]).
    pub encoder: &'a mut wgpu::CommandEncoder,
    /// One per declared input; `None` for an unconnected optional input.
    pub inputs: Vec<Option<&'a wgpu::TextureView>>,
    /// One per declared output, in its declared format, the plan's size; `None` for a culled
    /// output (nothing reads it): record nothing for it.
    pub outputs: Vec<Option<&'a wgpu::TextureView>>,
    pub subframe: &'a SubframeContext,
}

impl<'a> GpuPass<'a> {
    /// A required input (the graph layer guarantees it is connected).
    pub fn input(&self, i: usize) -> Result<&'a wgpu::TextureView, NodeError> {
        self.inputs
            .get(i)
            .copied()
            .flatten()
            .ok_or_else(|| NodeError::internal(&self.step.node, format!("input {i} is not connected")))
    }
    /// A live output (a node's only output always is: a node nothing reads is culled).
    pub fn output(&self, i: usize) -> Result<&'a wgpu::TextureView, NodeError> {
        self.outputs.get(i).copied().flatten().ok_or_else(|| NodeError::internal(&self.step.node, format!("output {i} is culled")))
    }
}

/// A node instance: created once per execution (pipelines come from the cache), then asked
/// to record its work once per frame or subframe.
///
/// A node records at most once into each submission, so it may keep one uniform buffer and
/// write it with `queue.write_buffer` from `encode` (the write lands before that submission).
///
/// A node that drives subframes (its spec says what it drives) also gives their contexts, as
/// on the CPU (mirage-cpu's `CpuNode` has the same three methods): the executor submits what
/// the frame has recorded so far, then for each subframe records the region's steps with that
/// subframe's context and then this node's `accumulate`, and submits them — one submission per
/// subframe, so every node's uniforms hold that subframe's values. Finally it records `encode`
/// with the outer context, which writes the result, into the rest of the frame.
pub trait GpuNode: Send {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError>;

    /// The contexts of this driver's subframes, inside the context it runs in.
    fn subframes(&mut self, _outer: &SubframeContext) -> Result<Vec<SubframeContext>, NodeError> {
        Ok(Vec::new())
    }

    /// Records the taking-in of subframe `index` (its region has just been recorded with that
    /// subframe's context, into the same submission). `pass.outputs` are the node's outputs,
    /// which it should not write before `encode`.
    fn accumulate(&mut self, _pass: &mut GpuPass<'_>, _index: usize) -> Result<(), NodeError> {
        Ok(())
    }

    /// A driver that can take its subframes in inside the fused pass that computes them (the
    /// pass writes the buffer's next state instead of the subframe); `None` takes each in with
    /// `accumulate`, from the pass's result as a texture.
    fn pass_accumulation(&self) -> Option<PassAccumulation> {
        None
    }

    /// In place of `accumulate`, when [`pass_accumulation`](Self::pass_accumulation) is used:
    /// subframe `index` is about to be recorded by the fused pass that takes it in. Writes its
    /// operation into the uniform buffer and returns the state the pass writes (it reads the
    /// other one).
    fn take_in_pass(&mut self, _queue: &wgpu::Queue, _index: usize) -> Result<usize, NodeError> {
        Err(NodeError::internal("-", "this node does not accumulate in a fused pass"))
    }

    /// A per-pixel node's function for fused passes; `None` runs its passes unfused.
    fn pixel_shader(&self) -> Option<PixelShader> {
        None
    }

    /// A node that writes rows and can shade forward; `None` runs its passes unfused.
    fn forward_head(&self) -> Option<ForwardHead> {
        None
    }

    /// The pixels this head's objects can cover in `subframe` (a rectangle holding every pixel
    /// a fragment of theirs can land on); `None`: any pixel.
    fn forward_bounds(&self, _subframe: &SubframeContext) -> Option<crate::PixelRect> {
        None
    }

    /// Draws this head's objects with a fused pass's pipelines into its targets (the frame's
    /// uniforms for `pass.subframe` written first), then the background.
    fn draw_forward(&mut self, pass: &mut GpuPass<'_>, _draw: &ForwardDraw<'_>) -> Result<(), NodeError> {
        Err(NodeError::internal(&pass.step.node, "this node does not shade forward"))
    }
}

/// A per-pixel node's WGSL for a pass the GPU backend fuses (see `fused.rs`): its pixel
/// function, called with values instead of textures, and its parameters.
pub struct PixelShader {
    /// Declarations (structs, functions, consts): a section of its shader file
    /// ([`pixel_library`]). A fused pass includes it once per step, every name it declares and
    /// its uniform renamed for that step.
    pub library: &'static str,
    /// `fn(px: vec2<i32>, input0: vec4<f32>, …) -> vec4<f32>`: the value of its one output at
    /// pixel `px` from the values of its declared inputs (0 where unconnected).
    pub function: &'static str,
    /// Its parameters: the module-scope uniform the library reads (which the fused pass
    /// declares in its bind group), the WGSL type, and the bytes (fixed per execution).
    pub params: Option<PixelParams>,
    /// Values of the library's `override` declarations (see [`Overrides`](crate::Overrides)):
    /// the parameters it branches on. A fused pass renames them per step, as it renames the
    /// library's other declarations.
    pub overrides: Vec<(&'static str, f64)>,
}

pub struct PixelParams {
    pub name: &'static str,
    pub ty: &'static str,
    pub bytes: Vec<u8>,
}

/// How a driver takes a subframe in inside a fused pass (see [`GpuNode::pass_accumulation`]):
/// one more step at the end of the chain, whose value is the buffer's next state. The buffer is a
/// pair of textures: the pass reads one state at the pixel and writes the other, so a fragment
/// drawn over an earlier one in the same pass recomputes the pixel from the same state, and the
/// pixel ends with its nearest fragment's sum, as the unfused pass computes it.
pub struct PassAccumulation {
    /// Declarations (a [`pixel_library`] section), renamed in the pass as a step's are.
    pub library: &'static str,
    /// `fn(c: vec4<f32>, texel: vec4<f32>) -> vec4<f32>`: the next state's value from the
    /// subframe's value `c` and the current state's texel at the pixel.
    pub function: &'static str,
    /// The module-scope uniform the library reads: its name and WGSL type, and the buffer that
    /// holds it ([`GpuNode::take_in_pass`] writes it per subframe).
    pub params: (&'static str, &'static str),
    pub uniforms: wgpu::Buffer,
    /// Values of the library's `override` declarations.
    pub overrides: Vec<(&'static str, f64)>,
    /// The buffer's two states and their format.
    pub states: [wgpu::TextureView; 2],
    pub format: mirage_core::PixelFormat,
}

/// The part of a shader file a fused pass can include: the lines from `// @pixel-library NAME`
/// to the next `// @end-pixel-library` (the bindings and entry points of the standalone pass
/// are outside it). Empty when the file has no such section, which fails the pass's shader.
pub fn pixel_library(shader: &'static str, name: &str) -> &'static str {
    let start = format!("// @pixel-library {name}\n");
    let Some(at) = shader.find(&start) else { return "" };
    let rest = &shader[at + start.len()..];
    &rest[..rest.find("// @end-pixel-library").unwrap_or(rest.len())]
}

/// A node that writes rows (the raster) and can run a fused pass's per-pixel chain in its
/// fragment stage: forward shading. What the fused pass needs to build its pipelines.
pub struct ForwardHead {
    /// The module text the fragment stage needs after common.wgsl (types, bindings of group 0,
    /// the vertex entry point).
    pub module: &'static str,
    pub vertex_entry: &'static str,
    /// `fn(in: VARYINGS, front_facing: bool) -> STRUCT`, the struct with one vec4 field per
    /// output port, named as `fields` says.
    pub varyings: &'static str,
    /// The field of the varyings that is `@builtin(position)`.
    pub position: &'static str,
    pub values: &'static str,
    pub fields: Vec<&'static str>,
    /// Per output port, its value where nothing is drawn (a WGSL expression).
    pub empty: Vec<String>,
    pub vertex_buffers: Vec<crate::VertexBufferDesc>,
    pub group0: Vec<wgpu::BindGroupLayoutEntry>,
    /// The pipelines the head draws with (one per culling mode and set of the module's
    /// `override` values it needs), in the order [`ForwardDraw::pipelines`] hands them back.
    pub variants: Vec<HeadVariant>,
    pub depth_stencil: wgpu::DepthStencilState,
}

/// One pipeline of a [`ForwardHead`]: its primitive state and its `override` values.
#[derive(Clone, Debug)]
pub struct HeadVariant {
    pub primitive: wgpu::PrimitiveState,
    pub overrides: crate::Overrides,
}

/// What a fused pass hands its head to draw with (see [`GpuNode::draw_forward`]).
pub struct ForwardDraw<'a> {
    /// One per [`ForwardHead::variants`], in its order, with `groups` (the chain's, then an
    /// accumulation's) from group 1 on.
    pub pipelines: &'a [wgpu::RenderPipeline],
    pub groups: Vec<&'a wgpu::BindGroup>,
    /// After the objects: draws the chain's value where nothing was drawn (depth still at the
    /// far plane), with `background_groups` from group 0 on. None: that value is the same at
    /// every pixel, and the targets are cleared to it (`clear`) before the objects are drawn.
    pub background: Option<&'a wgpu::RenderPipeline>,
    pub background_groups: Vec<&'a wgpu::BindGroup>,
    /// Where the background is drawn: every pixel, or only those of a rectangle (where the
    /// targets outside it are left as they are).
    pub background_within: Option<crate::PixelRect>,
    /// The targets' clear values, in their order (transparent where this is empty).
    pub clear: &'a [wgpu::Color],
    /// The pass's targets, in its fragment outputs' order.
    pub targets: Vec<&'a wgpu::TextureView>,
}

pub type GpuFactory = Arc<dyn Fn(&Step, &Plan, &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> + Send + Sync>;

/// The GPU implementations by node kind.
#[derive(Clone, Default)]
pub struct GpuNodes {
    factories: HashMap<&'static str, GpuFactory>,
}

impl GpuNodes {
    pub fn insert(&mut self, kind: &'static str, factory: GpuFactory) {
        self.factories.insert(kind, factory);
    }
    pub fn get(&self, kind: &str) -> Option<&GpuFactory> {
        self.factories.get(kind)
    }
}
