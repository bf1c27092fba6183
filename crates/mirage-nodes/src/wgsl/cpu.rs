//! A WGSL-only node on the CPU: its entry function run from naga's IR (mirage-wgsl), once per
//! pixel. A per-pixel node is a [`PixelKernel`] (it fuses); another reads its inputs as
//! textures.

use super::kind::WgslKind;
use mirage_core::{Rgba, StoredImage, SubframeContext};
use mirage_cpu::{CpuNode, CpuPass, PixelKernel, PixelNode, par_rows};
use mirage_graph::{NodeError, Plan, Step};
use mirage_wgsl::{Env, NoTextures, Textures, Value};
use std::sync::Arc;
use std::sync::Mutex;

pub fn create(kind: Arc<WgslKind>, step: &Step, _plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let uniforms = kind.uniforms(step)?;
    let node = WgslCpu { kind: kind.clone(), uniforms, node: step.node.clone() };
    Ok(if kind.manifest.per_pixel { Box::new(PixelNode(node)) } else { Box::new(node) })
}

struct WgslCpu {
    kind: Arc<WgslKind>,
    uniforms: Vec<u8>,
    node: String,
}

/// The value where a call fails (it ran past the loop limit): NaN, so that a failing pixel never
/// passes for a result.
const FAILED: Rgba = [f32::NAN; 4];

impl WgslCpu {
    /// The entry's value at a pixel; a failed call is [`FAILED`], and its error is kept in
    /// `failure` (the first one).
    fn pixel(&self, args: &[Value], textures: &dyn Textures, failure: &Mutex<Option<String>>) -> Rgba {
        let uniforms = [((0, 0), &self.uniforms[..])];
        let error = match self.kind.program.call(args, &Env { uniforms: &uniforms, textures }).map(|v| v.as_vec4()) {
            Ok(Some(v)) => return v,
            Ok(None) => "the entry's value is not a vec4<f32>".to_string(),
            Err(e) => e.to_string(),
        };
        failure.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(error);
        FAILED
    }
}

impl PixelKernel for WgslCpu {
    fn row(&self, y: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], _: &SubframeContext) {
        // A per-pixel kernel has no way to fail its pass: the pixel is NaN (see FAILED).
        let failure = Mutex::new(None);
        let mut args: Vec<Value> = vec![Value::vec2_i32(0, y as i32)];
        args.extend(inputs.iter().map(|_| Value::vec4(0.0, 0.0, 0.0, 0.0)));
        for (x, out) in outputs[0].iter_mut().enumerate() {
            args[0] = Value::vec2_i32(x as i32, y as i32);
            for (arg, input) in args[1..].iter_mut().zip(inputs) {
                let p = input.get(x).copied().unwrap_or_default();
                *arg = Value::vec4(p[0], p[1], p[2], p[3]);
            }
            *out = self.pixel(&args, &NoTextures, &failure);
        }
    }
}

/// The inputs of a node that is not per-pixel, as its module's textures: input i at binding
/// (0, 1 + i), 0 outside the image (as WGSL's robust loads may give).
struct InputTextures<'a>(Vec<Option<&'a StoredImage>>);

impl InputTextures<'_> {
    fn input(&self, (group, binding): (u32, u32)) -> Option<&StoredImage> {
        if group != 0 || binding == 0 { None } else { self.0.get(binding as usize - 1).copied().flatten() }
    }
}

impl Textures for InputTextures<'_> {
    fn dimensions(&self, binding: (u32, u32)) -> (u32, u32) {
        self.input(binding).map_or((0, 0), StoredImage::size)
    }
    fn load(&self, binding: (u32, u32), x: i32, y: i32) -> [f32; 4] {
        match self.input(binding) {
            Some(image) if x >= 0 && y >= 0 => image.get(x as u32, y as u32).unwrap_or_default(),
            _ => [0.0; 4],
        }
    }
    fn sample_level(&self, _: (u32, u32), _: (u32, u32), _: f32, _: f32, _: f32) -> [f32; 4] {
        // The module has no sampler (validation refuses the file's own bindings).
        [0.0; 4]
    }
}

impl CpuNode for WgslCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let textures = InputTextures(pass.inputs.clone());
        let failure = Mutex::new(None);
        par_rows(&mut pass.outputs[0], |y, row| {
            for (x, out) in row.iter_mut().enumerate() {
                *out = self.pixel(&[Value::vec2_i32(x as i32, y as i32)], &textures, &failure);
            }
        });
        if let Some(error) = failure.into_inner().unwrap_or_else(|e| e.into_inner()) {
            return Err(NodeError::user(&self.node, format!("`{}` ({}) failed at a pixel: {error}", self.kind.manifest.entry, self.kind.origin)));
        }
        Ok(())
    }
}
