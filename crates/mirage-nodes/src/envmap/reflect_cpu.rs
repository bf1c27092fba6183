use super::reflect::ReflectSettings;
use mirage_core::RgbaImage;
use mirage_core::envmap::EnvImage;
use mirage_cpu::{CpuNode, CpuPass, par_rows};
use mirage_graph::{NodeError, Plan, Step};

/// The settings, and the map, the G-buffer, the colour and the per-vertex coordinates widened
/// to f32 RGBA, kept across runs.
struct EnvReflectCpu {
    settings: ReflectSettings,
    env: EnvImage,
    inputs: [RgbaImage; 5],
    texgen: RgbaImage,
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = ReflectSettings::new(step, plan)?;
    let env = EnvImage { layout: settings.camera.layout, image: RgbaImage::filled(0, 0, [0.0; 4]) };
    let empty = || RgbaImage::filled(0, 0, [0.0; 4]);
    Ok(Box::new(EnvReflectCpu { settings, env, inputs: std::array::from_fn(|_| empty()), texgen: empty() }))
}

impl CpuNode for EnvReflectCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        for (i, image) in self.inputs.iter_mut().enumerate() {
            pass.input(i)?.read_into(image);
        }
        pass.input(5)?.read_into(&mut self.env.image);
        if self.settings.texgen {
            pass.input(6)?.read_into(&mut self.texgen);
        }
        let (s, env, texgen, [depth, position, normal, uv, color]) = (&self.settings, &self.env, &self.texgen, &self.inputs);
        par_rows(&mut pass.outputs[0], |y, row| {
            let at = |image: &RgbaImage, x: usize| image.row(y)[x];
            for (x, px) in row.iter_mut().enumerate() {
                let st = if s.texgen { at(texgen, x) } else { [0.0; 4] };
                *px = s.pixel(x as u32, y, at(depth, x), at(position, x), at(normal, x), at(uv, x), at(color, x), st, env);
            }
        });
        Ok(())
    }
}
