//! `EnvMap` on the GPU: env_bake.wgsl bakes the map once per execution, in a full-screen pass
//! over a texture of the node's own, each texel the mean of its samples' lookups of the source
//! (a texture in its layout, or the formula), rounded in the shader to the output's format; each
//! frame copies it into the output (as the CPU bakes at creation and stores the result per run).

use super::{Source, layout_of};
use mirage_core::envmap::{Layout, Procedural};
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: [&str; 2] = [include_str!("../../../../shaders/envmap.wgsl"), include_str!("../../../../shaders/env_bake.wgsl")];
/// The copy into the output (ImageFile's).
const COPY: &str = include_str!("../../../../shaders/image_file.wgsl");

/// At most this many lights reach the shader (mirage_core's `Procedural::Lights`).
const MAX_LIGHTS: usize = 8;

/// Mirrors `EnvProcedural` in envmap.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ProceduralUniform {
    kind: u32,
    cells: u32,
    light_count: u32,
    _pad0: u32,
    c0: [f32; 4],
    c1: [f32; 4],
    c2: [f32; 4],
    sun: [f32; 4],
    sun_color: [f32; 4],
    light_dir: [[f32; 4]; MAX_LIGHTS],
    light_color: [[f32; 4]; MAX_LIGHTS],
}

impl ProceduralUniform {
    pub(crate) fn new(p: &Procedural) -> Self {
        let v = |c: [f64; 3]| [c[0] as f32, c[1] as f32, c[2] as f32, 0.0];
        // A disk: its unit centre and the cosine of its radius, as procedural.rs tests it.
        let disk = |d: [f64; 3], radius: f64| {
            let d = glam::DVec3::from(d).normalize();
            [d.x as f32, d.y as f32, d.z as f32, radius.cos() as f32]
        };
        let mut u = ProceduralUniform {
            kind: 0,
            cells: 0,
            light_count: 0,
            _pad0: 0,
            c0: [0.0; 4],
            c1: [0.0; 4],
            c2: [0.0; 4],
            sun: [0.0; 4],
            sun_color: [0.0; 4],
            light_dir: [[0.0; 4]; MAX_LIGHTS],
            light_color: [[0.0; 4]; MAX_LIGHTS],
        };
        match p {
            Procedural::Sky { zenith, horizon, ground, sun, sun_radius, sun_color } => {
                (u.c0, u.c1, u.c2, u.sun, u.sun_color) = (v(*zenith), v(*horizon), v(*ground), disk(*sun, *sun_radius), v(*sun_color));
            }
            Procedural::Checker { cells, a, b } => (u.kind, u.cells, u.c0, u.c1) = (1, *cells, v(*a), v(*b)),
            Procedural::Lights { background, lights } => {
                (u.kind, u.c0, u.light_count) = (2, v(*background), lights.len().min(MAX_LIGHTS) as u32);
                for (k, (dir, radius, color)) in lights.iter().take(MAX_LIGHTS).enumerate() {
                    (u.light_dir[k], u.light_color[k]) = (disk(*dir, *radius), v(*color));
                }
            }
        }
        u
    }
}

/// Mirrors `EnvBakeParams` in env_bake.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Uniforms {
    map_layout: u32,
    samples: u32,
    source_layout: u32,
    procedural: u32,
    width: f32,
    height: f32,
    _pad: [u32; 2],
    env: ProceduralUniform,
}

impl Uniforms {
    /// A bake of a map in `source_layout` (the texture bound at 1) into `layout` at `n`.
    pub(crate) fn from_map(layout: Layout, n: u32, samples: u32, source_layout: Layout) -> Self {
        let (width, height) = layout.size(n);
        let blank = Procedural::Lights { background: [0.0; 3], lights: Vec::new() };
        let env = ProceduralUniform::new(&blank);
        Uniforms { map_layout: layout.code(), samples, source_layout: source_layout.code(), procedural: 0, width: width as f32, height: height as f32, _pad: [0; 2], env }
    }
}

/// The bake's pass, into targets of `format`.
pub(crate) fn bake_pass(gpu: &GpuContext, node: &str, format: mirage_core::PixelFormat) -> Result<FullscreenPass, NodeError> {
    FullscreenPass::new(gpu, node, &shader_source(&SHADER.join("\n")), "fs_env_bake", 1, std::mem::size_of::<Uniforms>() as u64, format)
}

struct EnvMapGpu {
    bake: FullscreenPass,
    uniforms: Uniforms,
    /// The source map, or a 1×1 stand-in for a procedural source.
    source: wgpu::TextureView,
    /// The baked map, in the output's format; baked by the first frame.
    baked: wgpu::TextureView,
    is_baked: bool,
    copy: FullscreenPass,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let (layout, n) = layout_of(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    let samples = step.params.int("samples").map_err(|e| NodeError::param(&step.node, e))?.clamp(1, 16) as u32;
    let (width, height) = layout.size(n);
    let blank = Procedural::Lights { background: [0.0; 3], lights: Vec::new() };
    let (source, source_layout, env, procedural) = match Source::new(step, plan)? {
        Source::Map(map) => (gpu.upload_image(&step.node, &map.image), map.layout, ProceduralUniform::new(&blank), 0),
        Source::Procedural(p) => (gpu.upload_image(&step.node, &mirage_core::RgbaImage::filled(1, 1, [0.0; 4])), Layout::LatLong, ProceduralUniform::new(&p), 1),
    };
    let uniforms = Uniforms { map_layout: layout.code(), samples, source_layout: source_layout.code(), procedural, width: width as f32, height: height as f32, _pad: [0; 2], env };
    let format = plan.output_format(step, 0);
    let bake = bake_pass(gpu, &step.node, format)?;
    let baked = gpu.render_texture(&format!("{} baked map", step.node), (width, height), format);
    let copy = FullscreenPass::new(gpu, &step.node, &shader_source(COPY), "fs_copy", 1, 0, format)?;
    Ok(Box::new(EnvMapGpu { bake, uniforms, source, baked, is_baked: false, copy }))
}

impl GpuNode for EnvMapGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let (source, baked) = (self.source.clone(), self.baked.clone());
        if !self.is_baked {
            self.bake.draw(pass, bytemuck::bytes_of(&self.uniforms), &[&source], &baked)?;
            self.is_baked = true;
        }
        let target = pass.output(0)?;
        self.copy.draw(pass, &[], &[&baked], target)
    }
}

#[cfg(test)]
impl crate::uniform_layout::Words for ProceduralUniform {
    fn words() -> Vec<crate::uniform_layout::Word> {
        crate::uniform_layout::rust_layout!(ProceduralUniform { kind, cells, light_count, _pad0, c0, c1, c2, sun, sun_color, light_dir, light_color }).words()
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    let source = shader_source(&SHADER.join("\n"));
    let mut mirrors = vec![
        Mirror { source: source.clone(), wgsl: "EnvBakeParams", rust: rust_layout!(Uniforms { map_layout, samples, source_layout, procedural, width, height, _pad, env }) },
        Mirror { source, wgsl: "EnvProcedural", rust: rust_layout!(ProceduralUniform { kind, cells, light_count, _pad0, c0, c1, c2, sun, sun_color, light_dir, light_color }) },
    ];
    mirrors.extend(super::reflect_gpu::uniform_mirrors());
    mirrors.extend(super::background_gpu::uniform_mirrors());
    mirrors.extend(super::irradiance_gpu::uniform_mirrors());
    mirrors
}
