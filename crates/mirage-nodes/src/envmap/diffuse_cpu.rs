use super::diffuse::DiffuseSettings;
use mirage_core::RgbaImage;
use mirage_core::envmap::EnvImage;
use mirage_cpu::{CpuNode, CpuPass, par_rows};
use mirage_graph::{NodeError, Plan, Step};

/// The settings, and the G-buffer, the colour and the map widened to f32 RGBA, kept across runs.
struct EnvDiffuseCpu {
    settings: DiffuseSettings,
    inputs: [RgbaImage; 4],
    irradiance: EnvImage,
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = DiffuseSettings::new(step, plan)?;
    let empty = || RgbaImage::filled(0, 0, [0.0; 4]);
    Ok(Box::new(EnvDiffuseCpu { settings, inputs: std::array::from_fn(|_| empty()), irradiance: EnvImage { layout: settings.layout, image: empty() } }))
}

impl CpuNode for EnvDiffuseCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        for (i, image) in self.inputs.iter_mut().take(3).enumerate() {
            pass.input(i)?.read_into(image);
        }
        pass.input(3)?.read_into(&mut self.irradiance.image);
        if self.settings.has_color {
            pass.input(4)?.read_into(&mut self.inputs[3]);
        }
        let (s, irradiance, [depth, normal, albedo, color]) = (&self.settings, &self.irradiance, &self.inputs);
        par_rows(&mut pass.outputs[0], |y, row| {
            for (x, px) in row.iter_mut().enumerate() {
                let c = if s.has_color { color.row(y)[x] } else { [0.0; 4] };
                *px = s.pixel(depth.row(y)[x], normal.row(y)[x], albedo.row(y)[x], c, irradiance);
            }
        });
        Ok(())
    }
}
