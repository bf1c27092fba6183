//! An example plugin crate: adds the `Invert` node kind to mirage without touching mirage's
//! own crates. A program that wants it registers it next to the built-ins:
//!
//! ```
//! let mut registry = mirage::Registry::with_builtins();
//! registry.register(mirage_plugin_example::invert()).unwrap();
//! assert!(registry.specs.get("Invert").is_some());
//! ```

use mirage::core::composite::mix;
use mirage::gpu::{FullscreenPass, PixelParams, PixelShader, pixel_library, shader_source};
use mirage::core::{Rgba, SubframeContext};
use mirage::{CpuNode, GpuContext, GpuNode, GpuPass, NodeError, NodeKind, NodeSpec, OutputFormat, ParamSpec, PixelKernel, PixelNode, Plan, PortPattern, PortType, Step};
use std::sync::Arc;

/// `Invert(input, amount)`: blends premultiplied colour towards its inverse under the same
/// alpha, `(a − r, a − g, a − b, a)`.
pub fn invert() -> NodeKind {
    let spec = NodeSpec::new("Invert", "Inverts colour under its alpha, blended by `amount` (an example plugin node).")
        .input("input", PortPattern::COLOR, "linear premultiplied colour")
        .output("out", PortType::COLOR, OutputFormat::Fixed(mirage::core::PixelFormat::Rgba32Float), "the inverted colour")
        .param(ParamSpec::float("amount", 1.0, 0.0, 1.0, "0 keeps the input, 1 inverts fully"))
        // Each output pixel depends only on the same input pixel: it fuses with its neighbours.
        .per_pixel();
    NodeKind { spec, cpu: Arc::new(create_cpu), gpu: Arc::new(create_gpu) }
}

/// The formula, once: the CPU calls it, `invert.wgsl` mirrors it.
pub fn inverted(c: [f32; 4], amount: f32) -> [f32; 4] {
    mix(c, [c[3] - c[0], c[3] - c[1], c[3] - c[2], c[3]], amount)
}

/// The CPU kernel, a row at a time: alone, or inside a fused pass with the nodes around it.
struct InvertKernel(f32);

fn create_cpu(step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(PixelNode(InvertKernel(step.params.float("amount").map_err(|e| NodeError::param(&step.node, e))?))))
}

impl PixelKernel for InvertKernel {
    fn row(&self, _y: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], _: &SubframeContext) {
        for (o, s) in outputs[0].iter_mut().zip(inputs[0]) {
            *o = inverted(*s, self.0);
        }
    }
}

struct InvertGpu {
    pass: FullscreenPass,
    uniforms: [f32; 4],
}

const SHADER: &str = include_str!("invert.wgsl");

fn create_gpu(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let amount = step.params.float("amount").map_err(|e| NodeError::param(&step.node, e))?;
    let source = shader_source(SHADER);
    let pass = FullscreenPass::new(gpu, &step.node, &source, "fs_invert", 1, 16, plan.output_format(step, 0))?;
    Ok(Box::new(InvertGpu { pass, uniforms: [amount, 0.0, 0.0, 0.0] }))
}

impl GpuNode for InvertGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let (input, target) = (pass.input(0)?, pass.output(0)?);
        self.pass.draw(pass, bytemuck::bytes_of(&self.uniforms), &[input], target)
    }

    /// Its WGSL function, so that the GPU runs it inside fused passes too.
    fn pixel_shader(&self) -> Option<PixelShader> {
        let params = PixelParams { name: "invert_params", ty: "InvertParams", bytes: bytemuck::bytes_of(&self.uniforms).to_vec() };
        Some(PixelShader { library: pixel_library(SHADER, "invert"), function: "invert_pixel", params: Some(params) , overrides: Vec::new() })
    }
}
