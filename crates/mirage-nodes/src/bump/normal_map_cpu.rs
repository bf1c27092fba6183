use super::normal_map::NormalMapSettings;
use mirage_core::RgbaImage;
use mirage_cpu::{CpuNode, CpuPass, par_rows};
use mirage_graph::{NodeError, Plan, Step};

/// The settings, and the G-buffer and the `map` input widened to f32 RGBA, kept across runs.
struct NormalMapCpu {
    settings: NormalMapSettings,
    inputs: [RgbaImage; 4],
    map: RgbaImage,
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let empty = || RgbaImage::filled(0, 0, [0.0; 4]);
    Ok(Box::new(NormalMapCpu { settings: NormalMapSettings::new(step, plan)?, inputs: std::array::from_fn(|_| empty()), map: empty() }))
}

impl CpuNode for NormalMapCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        for (i, image) in self.inputs.iter_mut().enumerate() {
            pass.input(i)?.read_into(image);
        }
        if self.settings.file.is_none() {
            pass.input(4)?.read_into(&mut self.map);
        }
        let (s, [depth, normal, tangent, uv]) = (&self.settings, &self.inputs);
        let map = s.file.as_ref().unwrap_or(&self.map);
        par_rows(&mut pass.outputs[0], |y, row| {
            for (x, px) in row.iter_mut().enumerate() {
                *px = s.pixel(depth.row(y)[x], normal.row(y)[x], tangent.row(y)[x], uv.row(y)[x], |u, v| map.bilinear_repeat(u, v));
            }
        });
        Ok(())
    }
}
