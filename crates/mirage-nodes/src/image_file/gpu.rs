use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: &str = include_str!("../../../../shaders/image_file.wgsl");

/// The decoded image, uploaded once at creation; each frame copies it into the output format.
struct ImageFileGpu {
    pass: FullscreenPass,
    source: wgpu::TextureView,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let source = gpu.upload_image(&step.node, &super::decode(step, plan)?);
    let pass = FullscreenPass::new(gpu, &step.node, &shader_source(SHADER), "fs_copy", 1, 0, plan.output_format(step, 0))?;
    Ok(Box::new(ImageFileGpu { pass, source }))
}

impl GpuNode for ImageFileGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let target = pass.output(0)?;
        self.pass.draw(pass, &[], &[&self.source], target)
    }
}
