use super::reflect::ReflectSettings;
use mirage_core::RgbaImage;
use mirage_core::envmap::EnvImage;
use mirage_cpu::{CpuNode, CpuPass, par_rows};
use mirage_graph::{NodeError, Plan, Step};

/// The settings, and the map and G-buffer widened to f32 RGBA, kept across runs.
struct EnvReflectCpu {
    settings: ReflectSettings,
    env: EnvImage,
    inputs: [RgbaImage; 5],
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = ReflectSettings::new(step, plan)?;
    let env = EnvImage { layout: settings.camera.layout, image: RgbaImage::filled(0, 0, [0.0; 4]) };
    Ok(Box::new(EnvReflectCpu { settings, env, inputs: std::array::from_fn(|_| RgbaImage::filled(0, 0, [0.0; 4])) }))
}

impl CpuNode for EnvReflectCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        for (i, image) in self.inputs.iter_mut().enumerate() {
            pass.input(i)?.read_into(image);
        }
        pass.input(5)?.read_into(&mut self.env.image);
        let (s, env, [depth, position, normal, uv, color]) = (&self.settings, &self.env, &self.inputs);
        par_rows(&mut pass.outputs[0], |y, row| {
            let at = |image: &RgbaImage, x: usize| image.row(y)[x];
            for (x, px) in row.iter_mut().enumerate() {
                *px = s.pixel(x as u32, y, at(depth, x), at(position, x), at(normal, x), at(uv, x), at(color, x), env);
            }
        });
        Ok(())
    }
}
