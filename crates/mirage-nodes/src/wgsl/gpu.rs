//! A WGSL-only node on the GPU: the module as it was validated, one full-screen pass; a
//! per-pixel node also hands its file to fused passes as a pixel library.

use super::kind::WgslKind;
use crate::intern::intern;
use super::module::FRAGMENT_ENTRY;
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, PixelParams, PixelShader};
use mirage_graph::{NodeError, Plan, Step};
use std::sync::Arc;

struct WgslGpu {
    kind: Arc<WgslKind>,
    pass: FullscreenPass,
    uniforms: Vec<u8>,
}

pub fn create(kind: Arc<WgslKind>, step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let uniforms = kind.uniforms(step)?;
    let inputs = kind.manifest.inputs.len();
    let pass = FullscreenPass::new(gpu, &step.node, &kind.module.text, FRAGMENT_ENTRY, inputs, kind.module.uniform_size, plan.output_format(step, 0))?;
    Ok(Box::new(WgslGpu { kind, pass, uniforms }))
}

impl GpuNode for WgslGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let inputs = (0..self.kind.manifest.inputs.len()).map(|i| pass.input(i)).collect::<Result<Vec<_>, _>>()?;
        let target = pass.output(0)?;
        self.pass.draw(pass, &self.uniforms, &inputs, target)
    }

    fn pixel_shader(&self) -> Option<PixelShader> {
        let m = &self.kind.manifest;
        m.per_pixel.then(|| PixelShader {
            library: intern(&self.kind.module.library),
            function: intern(&m.entry),
            params: Some(PixelParams { name: "params", ty: "Params", bytes: self.uniforms.clone() }),
            overrides: Vec::new(),
        })
    }
}
