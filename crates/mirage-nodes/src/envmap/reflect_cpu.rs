use super::reflect::ReflectSettings;
use mirage_core::envmap::{EnvImage, EnvMips};
use mirage_core::{Rgba, RgbaImage, StoredImage};
use mirage_cpu::{CpuNode, CpuPass, par_rows, with_band_buffers};
use mirage_graph::{NodeError, Plan, Step};

/// The settings, and the map (with its mip chain when trilinear) widened to f32 RGBA, kept
/// across runs. The G-buffer, colour and coordinates are read a row at a time in their formats.
struct EnvReflectCpu {
    settings: ReflectSettings,
    env: EnvMips,
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = ReflectSettings::new(step, plan)?;
    let env = EnvMips { levels: vec![EnvImage { layout: settings.camera.layout, image: RgbaImage::filled(0, 0, [0.0; 4]) }] };
    Ok(Box::new(EnvReflectCpu { settings, env }))
}

/// The inputs read per pixel, in the spec's order: depth, position, normal, uv, color; then
/// texgen (6). The map (5) is read whole.
const ROW_INPUTS: [usize; 6] = [0, 1, 2, 3, 4, 6];

impl CpuNode for EnvReflectCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        pass.input(5)?.read_into(&mut self.env.levels[0].image);
        if self.settings.trilinear {
            self.env.rebuild();
        }
        let (s, env) = (&self.settings, &self.env);
        // Unconnected inputs (texgen's, and those the parameters leave unread) read as zero.
        let inputs: Vec<Option<&StoredImage>> = ROW_INPUTS.iter().map(|&i| pass.inputs[i]).collect();
        let depth = pass.input(0)?;
        let (w, h) = depth.size();
        let n = env.levels[0].resolution();
        // The reflection at (x, y), if an object covers it (trilinear's neighbours).
        let texel = |i: usize, x: u32, y: u32| inputs[i].and_then(|image| image.get(x, y)).unwrap_or_default();
        let r = |x: u32, y: u32| s.reflection(texel(0, x, y), texel(1, x, y), texel(2, x, y));
        // A neighbour's reflection: the next pixel's, else the one before's.
        let neighbour = |next: Option<(u32, u32)>, before: Option<(u32, u32)>| next.and_then(|(x, y)| r(x, y)).or_else(|| before.and_then(|(x, y)| r(x, y)));
        par_rows(&mut pass.outputs[0], |y, row| {
            let width = row.len();
            let start = y as usize * width;
            with_band_buffers(&[width; ROW_INPUTS.len()], |scratch| {
                let rows: Vec<&[Rgba]> = inputs.iter().zip(scratch.iter_mut()).map(|(i, b)| i.map_or(&[][..], |i| i.pixels_from(start, width, b))).collect();
                let at = |i: usize, x: usize| rows[i].get(x).copied().unwrap_or_default();
                for (x, px) in row.iter_mut().enumerate() {
                    let xu = x as u32;
                    let lod = if s.trilinear && !s.texgen {
                        match r(xu, y) {
                            Some(here) => {
                                let rx = neighbour((xu + 1 < w).then_some((xu + 1, y)), (xu > 0).then(|| (xu - 1, y)));
                                let ry = neighbour((y + 1 < h).then_some((xu, y + 1)), (y > 0).then(|| (xu, y - 1)));
                                s.lod(here, rx, ry, n)
                            }
                            None => 0.0,
                        }
                    } else {
                        0.0
                    };
                    *px = s.pixel(xu, y, at(0, x), at(1, x), at(2, x), at(3, x), at(4, x), at(5, x), env, lod);
                }
            })
        });
        Ok(())
    }
}
