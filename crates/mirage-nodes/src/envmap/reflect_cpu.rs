use super::reflect::ReflectSettings;
use mirage_core::RgbaImage;
use mirage_core::envmap::{EnvImage, EnvMips};
use mirage_cpu::{CpuNode, CpuPass, par_rows};
use mirage_graph::{NodeError, Plan, Step};

/// The settings, and the map (with its mip chain when trilinear), the G-buffer, the colour and
/// the per-vertex coordinates widened to f32 RGBA, kept across runs.
struct EnvReflectCpu {
    settings: ReflectSettings,
    env: EnvMips,
    inputs: [RgbaImage; 5],
    texgen: RgbaImage,
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = ReflectSettings::new(step, plan)?;
    let env = EnvMips { levels: vec![EnvImage { layout: settings.camera.layout, image: RgbaImage::filled(0, 0, [0.0; 4]) }] };
    let empty = || RgbaImage::filled(0, 0, [0.0; 4]);
    Ok(Box::new(EnvReflectCpu { settings, env, inputs: std::array::from_fn(|_| empty()), texgen: empty() }))
}

impl CpuNode for EnvReflectCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        for (i, image) in self.inputs.iter_mut().enumerate() {
            pass.input(i)?.read_into(image);
        }
        pass.input(5)?.read_into(&mut self.env.levels[0].image);
        if self.settings.trilinear {
            self.env.rebuild();
        }
        if self.settings.texgen {
            pass.input(6)?.read_into(&mut self.texgen);
        }
        let (s, env, texgen, [depth, position, normal, uv, color]) = (&self.settings, &self.env, &self.texgen, &self.inputs);
        let (w, h) = depth.size();
        let n = env.levels[0].resolution();
        // The reflection at (x, y), if an object covers it.
        let r = |x: u32, y: u32| {
            let i = (y * w + x) as usize;
            s.reflection(depth.pixels()[i], position.pixels()[i], normal.pixels()[i])
        };
        // A neighbour's reflection: the next pixel's, else the one before's.
        let neighbour = |next: Option<(u32, u32)>, before: Option<(u32, u32)>| next.and_then(|(x, y)| r(x, y)).or_else(|| before.and_then(|(x, y)| r(x, y)));
        par_rows(&mut pass.outputs[0], |y, row| {
            let at = |image: &RgbaImage, x: usize| image.row(y)[x];
            for (x, px) in row.iter_mut().enumerate() {
                let st = if s.texgen { at(texgen, x) } else { [0.0; 4] };
                let xu = x as u32;
                let lod = match r(xu, y) {
                    Some(here) if s.trilinear => {
                        let rx = neighbour((xu + 1 < w).then_some((xu + 1, y)), (xu > 0).then(|| (xu - 1, y)));
                        let ry = neighbour((y + 1 < h).then_some((xu, y + 1)), (y > 0).then(|| (xu, y - 1)));
                        s.lod(here, rx, ry, n)
                    }
                    _ => 0.0,
                };
                *px = s.pixel(xu, y, at(depth, x), at(position, x), at(normal, x), at(uv, x), at(color, x), st, env, lod);
            }
        });
        Ok(())
    }
}
