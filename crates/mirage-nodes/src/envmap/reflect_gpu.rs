//! `EnvReflect` on the GPU: one full-screen pass of env_reflect.wgsl over the G-buffer, the
//! colour and the map; the layout is a specialisation constant. With `filter: Trilinear` each
//! run first copies the map into level 0 of an Rgba32Float texture of the node's own and makes
//! each further level from the one before with env_mip.wgsl, as the CPU makes its EnvMips.

use super::reflect::{EnvCamera, MAX_MATERIALS, ReflectSettings};
use mirage_core::PixelFormat;
use mirage_core::envmap::mips::texel_angle;
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, Overrides, shader_source, wgpu};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: [&str; 2] = [include_str!("../../../../shaders/envmap.wgsl"), include_str!("../../../../shaders/env_reflect.wgsl")];
const MIP: &str = include_str!("../../../../shaders/env_mip.wgsl");
/// The copy into level 0 (ImageFile's).
const COPY: &str = include_str!("../../../../shaders/image_file.wgsl");

/// Mirrors `EnvCamera` in envmap.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct CameraUniform {
    eye: [f32; 4],
    eye_from_world: [[f32; 4]; 3],
    forward: [f32; 4],
    right: [f32; 4],
    up: [f32; 4],
    width: f32,
    height: f32,
    _pad: [u32; 2],
}

impl CameraUniform {
    pub(crate) fn new(c: &EnvCamera) -> Self {
        let v = |v: glam::Vec3| [v.x, v.y, v.z, 0.0];
        let m = c.eye_from_world;
        CameraUniform {
            eye: v(c.eye),
            eye_from_world: [v(m.x_axis), v(m.y_axis), v(m.z_axis)],
            forward: v(c.forward),
            right: v(c.right),
            up: v(c.up),
            width: c.size.0 as f32,
            height: c.size.1 as f32,
            _pad: [0; 2],
        }
    }
}

/// Mirrors `EnvReflectParams` in env_reflect.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    camera: CameraUniform,
    background: u32,
    material_count: u32,
    trilinear: u32,
    levels: u32,
    texel_angle: f32,
    base_width: u32,
    base_height: u32,
    _pad: u32,
    reflectivity: [[f32; 4]; MAX_MATERIALS / 4],
}

fn uniforms(s: &ReflectSettings, levels: u32, texel_angle: f32, base: (u32, u32)) -> Uniforms {
    let mut reflectivity = [[0.0; 4]; MAX_MATERIALS / 4];
    for (i, r) in s.reflectivity.iter().take(MAX_MATERIALS).enumerate() {
        reflectivity[i / 4][i % 4] = *r;
    }
    Uniforms {
        camera: CameraUniform::new(&s.camera),
        background: u32::from(s.background),
        material_count: s.reflectivity.len().min(MAX_MATERIALS) as u32,
        trilinear: u32::from(s.trilinear),
        levels,
        texel_angle,
        base_width: base.0,
        base_height: base.1,
        _pad: 0,
        reflectivity,
    }
}

/// The map's mip chain, remade each run: the levels rendered into a mipmapped texture (a copy
/// into level 0, then one pass per level), then copied into an atlas of one level
/// (env_atlas_region), which the reflection reads: lavapipe's textureLoad reads the wrong level
/// where the invocations of a quad ask for different ones.
struct MipChain {
    mips: wgpu::Texture,
    levels: Vec<wgpu::TextureView>,
    copy: FullscreenPass,
    halves: Vec<FullscreenPass>,
    atlas: wgpu::Texture,
    atlas_view: wgpu::TextureView,
}

impl MipChain {
    fn new(gpu: &GpuContext, node: &str, size: (u32, u32), count: u32) -> Result<Self, NodeError> {
        let texture = |label: &str, size: (u32, u32), mip_level_count: u32, usage: wgpu::TextureUsages| {
            gpu.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(&format!("{node} {label}")),
                size: wgpu::Extent3d { width: size.0.max(1), height: size.1.max(1), depth_or_array_layers: 1 },
                mip_level_count,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba32Float,
                usage,
                view_formats: &[],
            })
        };
        let mips = texture("mips", size, count, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC);
        let atlas_size = if count > 1 { (size.0 + size.0 / 2, size.1) } else { size };
        let atlas = texture("mip atlas", atlas_size, 1, wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::TEXTURE_BINDING);
        let atlas_view = atlas.create_view(&wgpu::TextureViewDescriptor::default());
        let texture = &mips;
        let levels = (0..count)
            .map(|k| texture.create_view(&wgpu::TextureViewDescriptor { base_mip_level: k, mip_level_count: Some(1), ..Default::default() }))
            .collect();
        let copy = FullscreenPass::new(gpu, node, &shader_source(COPY), "fs_copy", 1, 0, PixelFormat::Rgba32Float)?;
        let halves = (1..count).map(|_| FullscreenPass::new(gpu, node, &shader_source(MIP), "fs_env_mip", 1, 0, PixelFormat::Rgba32Float)).collect::<Result<_, _>>()?;
        Ok(MipChain { mips, levels, copy, halves, atlas, atlas_view })
    }

    fn encode(&mut self, pass: &mut GpuPass<'_>, env: &wgpu::TextureView) -> Result<(), NodeError> {
        self.copy.draw(pass, &[], &[env], &self.levels[0])?;
        for (k, half) in self.halves.iter_mut().enumerate() {
            half.draw(pass, &[], &[&self.levels[k]], &self.levels[k + 1])?;
        }
        // Level k at env_atlas_region's origin.
        let base = (self.mips.width(), self.mips.height());
        let mut y = 0;
        for k in 0..self.mips.mip_level_count() {
            let (w, h) = ((base.0 >> k).max(1), (base.1 >> k).max(1));
            let origin = if k == 0 { wgpu::Origin3d::ZERO } else { wgpu::Origin3d { x: base.0, y, z: 0 } };
            if k > 0 {
                y += h;
            }
            pass.encoder.copy_texture_to_texture(
                wgpu::TexelCopyTextureInfo { texture: &self.mips, mip_level: k, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
                wgpu::TexelCopyTextureInfo { texture: &self.atlas, mip_level: 0, origin, aspect: wgpu::TextureAspect::All },
                wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            );
        }
        Ok(())
    }
}

struct EnvReflectGpu {
    pass: FullscreenPass,
    uniforms: Uniforms,
    mips: Option<MipChain>,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let settings = ReflectSettings::new(step, plan)?;
    let format = plan.output_format(step, 0);
    let overrides = Overrides::new([
        ("env_layout", f64::from(settings.camera.layout.code())),
        ("env_texgen", f64::from(u8::from(settings.texgen))),
        ("env_fixed_reflectivity", f64::from(u8::from(settings.fixed.is_some()))),
    ]);
    let source = shader_source(&SHADER.join("\n"));
    let pass = FullscreenPass::specialized(gpu, &step.node, &source, "fs_env_reflect", 7, std::mem::size_of::<Uniforms>() as u64, format, &overrides)?;
    // As many levels as EnvMips makes: while the resolution halves.
    let size = step.inputs[5].map(|r| plan.resources[r].size).ok_or_else(|| NodeError::internal(&step.node, "`env` is not connected"))?;
    let n = size.0.min(size.1);
    let count = if settings.trilinear { 1 + n.max(1).trailing_zeros() } else { 1 };
    let mips = if settings.trilinear { Some(MipChain::new(gpu, &step.node, size, count)?) } else { None };
    let uniforms = uniforms(&settings, count, texel_angle(settings.camera.layout, n), size);
    Ok(Box::new(EnvReflectGpu { pass, uniforms, mips }))
}

impl GpuNode for EnvReflectGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let color = pass.input(4)?;
        let env = pass.input(5)?;
        let env = match &mut self.mips {
            Some(mips) => {
                mips.encode(pass, env)?;
                &mips.atlas_view
            }
            None => env,
        };
        // The colour stands in for the inputs the shader does not read: texgen's without it, the
        // positions and normals with it, the material index with a fixed reflectivity.
        let or_color = |i: usize| pass.inputs[i].unwrap_or(color);
        let inputs = [pass.input(0)?, or_color(1), or_color(2), or_color(3), color, env, or_color(6)];
        let target = pass.output(0)?;
        self.pass.draw(pass, bytemuck::bytes_of(&self.uniforms), &inputs, target)
    }
}

#[cfg(test)]
impl crate::uniform_layout::Words for CameraUniform {
    fn words() -> Vec<crate::uniform_layout::Word> {
        crate::uniform_layout::rust_layout!(CameraUniform { eye, eye_from_world, forward, right, up, width, height, _pad }).words()
    }
}

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    use crate::uniform_layout::{Mirror, rust_layout};
    let source = shader_source(&SHADER.join("\n"));
    vec![
        Mirror { source: source.clone(), wgsl: "EnvReflectParams", rust: rust_layout!(Uniforms { camera, background, material_count, trilinear, levels, texel_angle, base_width, base_height, _pad, reflectivity }) },
        camera_mirror(source),
    ]
}

/// `CameraUniform` against `EnvCamera` in the module `source` (each shader that binds one).
#[cfg(test)]
pub(crate) fn camera_mirror(source: String) -> crate::uniform_layout::Mirror {
    use crate::uniform_layout::{Mirror, rust_layout};
    Mirror { source, wgsl: "EnvCamera", rust: rust_layout!(CameraUniform { eye, eye_from_world, forward, right, up, width, height, _pad }) }
}
