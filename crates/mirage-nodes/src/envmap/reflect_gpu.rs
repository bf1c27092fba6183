//! `EnvReflect` on the GPU: one full-screen pass of env_reflect.wgsl over the G-buffer, the
//! colour and the map; the layout is a specialisation constant.

use super::reflect::{EnvCamera, MAX_MATERIALS, ReflectSettings};
use mirage_gpu::{FullscreenPass, GpuContext, GpuNode, GpuPass, Overrides, shader_source};
use mirage_graph::{NodeError, Plan, Step};

const SHADER: [&str; 2] = [include_str!("../../../../shaders/envmap.wgsl"), include_str!("../../../../shaders/env_reflect.wgsl")];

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
    _pad: [u32; 2],
    reflectivity: [[f32; 4]; MAX_MATERIALS / 4],
}

fn uniforms(s: &ReflectSettings) -> Uniforms {
    let mut reflectivity = [[0.0; 4]; MAX_MATERIALS / 4];
    for (i, r) in s.reflectivity.iter().take(MAX_MATERIALS).enumerate() {
        reflectivity[i / 4][i % 4] = *r;
    }
    Uniforms {
        camera: CameraUniform::new(&s.camera),
        background: u32::from(s.background),
        material_count: s.reflectivity.len().min(MAX_MATERIALS) as u32,
        _pad: [0; 2],
        reflectivity,
    }
}

struct EnvReflectGpu {
    pass: FullscreenPass,
    uniforms: Uniforms,
}

pub fn create(step: &Step, plan: &Plan, gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    let settings = ReflectSettings::new(step, plan)?;
    let format = plan.output_format(step, 0);
    let overrides = Overrides::new([("env_layout", f64::from(settings.camera.layout.code())), ("env_texgen", f64::from(u8::from(settings.texgen)))]);
    let source = shader_source(&SHADER.join("\n"));
    let pass = FullscreenPass::specialized(gpu, &step.node, &source, "fs_env_reflect", 7, std::mem::size_of::<Uniforms>() as u64, format, &overrides)?;
    Ok(Box::new(EnvReflectGpu { pass, uniforms: uniforms(&settings) }))
}

impl GpuNode for EnvReflectGpu {
    fn encode(&mut self, pass: &mut GpuPass<'_>) -> Result<(), NodeError> {
        let color = pass.input(4)?;
        // Without `texgen` the colour stands in for its texture (the shader reads none).
        let inputs = [pass.input(0)?, pass.input(1)?, pass.input(2)?, pass.input(3)?, color, pass.input(5)?, pass.inputs[6].unwrap_or(color)];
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
        Mirror { source: source.clone(), wgsl: "EnvReflectParams", rust: rust_layout!(Uniforms { camera, background, material_count, _pad, reflectivity }) },
        camera_mirror(source),
    ]
}

/// `CameraUniform` against `EnvCamera` in the module `source` (each shader that binds one).
#[cfg(test)]
pub(crate) fn camera_mirror(source: String) -> crate::uniform_layout::Mirror {
    use crate::uniform_layout::{Mirror, rust_layout};
    Mirror { source, wgsl: "EnvCamera", rust: rust_layout!(CameraUniform { eye, eye_from_world, forward, right, up, width, height, _pad }) }
}
