use super::irradiance::IrradianceSettings;
use mirage_core::RgbaImage;
use mirage_core::envmap::bake::bake;
use mirage_core::envmap::irradiance::diffuse_map;
use mirage_core::envmap::{EnvImage, Layout};
use mirage_cpu::{CpuNode, CpuPass};
use mirage_graph::{NodeError, Plan, Step};

/// The settings and the input map widened to f32 RGBA, kept across runs.
struct EnvIrradianceCpu {
    settings: IrradianceSettings,
    env: EnvImage,
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = IrradianceSettings::new(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    let size = step.inputs[0].map(|r| plan.resources[r].size).ok_or_else(|| NodeError::internal(&step.node, "`env` is not connected"))?;
    let layout = Layout::of_size(size.0, size.1).ok_or_else(|| NodeError::user(&step.node, format!("`env` is {}×{}, which is no environment map's shape", size.0, size.1)))?;
    Ok(Box::new(EnvIrradianceCpu { settings, env: EnvImage { layout, image: RgbaImage::filled(0, 0, [0.0; 4]) } }))
}

impl CpuNode for EnvIrradianceCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        pass.input(0)?.read_into(&mut self.env.image);
        let s = self.settings;
        let grid = bake(|d| self.env.lookup(d), Layout::LatLong, s.grid, s.samples);
        pass.outputs[0].write(0, diffuse_map(&grid, s.layout, s.n).pixels());
        Ok(())
    }
}
