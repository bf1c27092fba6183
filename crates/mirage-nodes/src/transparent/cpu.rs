//! `TransparentPass` on the CPU: the rasteriser's draw in submission (or sorted) order, each
//! band starting from the background's colour and depth, each fragment depth-tested without
//! writing depth, shaded, blended onto the band's texel and rounded to the target's format.

use super::TransparentSettings;
use crate::raster::cpu::{DrawScratch, FragmentShader, Hit, Needs, draw};
use crate::raster::{FrameSetup, Varyings, texel};
use mirage_core::blend::blend;
use mirage_core::{Rgba, RgbaImage};
use mirage_cpu::raster::Fragment;
use mirage_cpu::{BAND_ROWS, Bands, CpuNode, CpuPass, store_bands};
use mirage_graph::{NodeError, Plan, Step};

struct TransparentCpu {
    settings: TransparentSettings,
    scratch: DrawScratch,
    /// The background's colour and depth widened to f32 RGBA, kept across runs.
    color: RgbaImage,
    depth: Option<RgbaImage>,
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let depth = step.inputs[1].map(|_| RgbaImage::filled(0, 0, [0.0; 4]));
    Ok(Box::new(TransparentCpu { settings: TransparentSettings::new(step, plan)?, scratch: DrawScratch::default(), color: RgbaImage::filled(0, 0, [0.0; 4]), depth }))
}

impl CpuNode for TransparentCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        pass.input(0)?.read_into(&mut self.color);
        if let Some(depth) = &mut self.depth {
            pass.input(1)?.read_into(depth);
        }
        let outputs = std::mem::take(&mut pass.outputs);
        store_bands(outputs, BAND_ROWS, |bands| self.run_bands(pass, bands))
    }

    fn run_bands(&mut self, pass: &mut CpuPass<'_>, bands: &Bands<'_>) -> Result<(), NodeError> {
        let s = &self.settings;
        let mut frame = FrameSetup::new(&s.job, pass.subframe);
        let order = s.order(&frame);
        frame.objects = order.iter().map(|&i| frame.objects[i]).collect();
        let moved;
        let shade = if s.shade.lights_move() {
            moved = s.shade.at(pass.subframe.time);
            &moved
        } else {
            &s.shade
        };
        let needs = Needs { position: true, normal: true, tangent: false, bitangent: false, uv: true, extra: false };
        let shader = BlendShader { settings: s, shade, eye_from_world: frame.eye_from_world, color: &self.color, depth: self.depth.as_ref() };
        draw(&s.job, &frame, &[true], needs, &[[0.0; 4]], |_, _| glam::Vec4::ZERO, bands, &shader, &mut self.scratch);
        Ok(())
    }
}

/// Shades a fragment as Shade would shade its G-buffer texels, and blends it onto the target.
struct BlendShader<'a> {
    settings: &'a TransparentSettings,
    shade: &'a crate::shade::ShadeSettings,
    eye_from_world: glam::Mat4,
    color: &'a RgbaImage,
    depth: Option<&'a RgbaImage>,
}

/// The G-buffer outputs a fragment's shading reads: depth, position, normal, albedo, material.
const SHADED: [bool; 8] = [true, true, true, false, false, false, true, true];

impl FragmentShader<1> for BlendShader<'_> {
    #[inline(always)]
    fn shade(&self, f: &Fragment, v: &Varyings, hit: &Hit<'_>, mut store: impl FnMut(usize, Rgba)) {
        let mut g = [[0.0; 4]; 8];
        texel(v, f.depth, f.front_facing, hit.handedness, hit.material, hit.material_index, hit.object, &self.eye_from_world, &SHADED, 0, |o, t| g[o] = t);
        store(0, self.shade.shade(g[0], g[1], g[2], g[6], g[7]));
    }

    #[inline(always)]
    fn combine(&self, _o: usize, value: Rgba, texel: &mut Rgba) {
        let b = &self.settings.blend;
        *texel = self.settings.format.quantize_pixel(blend(value, *texel, &b.state, b.unorm));
    }

    fn writes_depth(&self) -> bool {
        false
    }

    fn begin_band(&self, y0: u32, rows: u32, outs: &mut [&mut [Rgba]], depth: &mut [Rgba]) -> bool {
        let w = self.color.width() as usize;
        let range = y0 as usize * w..(y0 + rows) as usize * w;
        // The background as the target's format holds it.
        for (o, c) in outs[0].iter_mut().zip(&self.color.pixels()[range.clone()]) {
            *o = self.settings.format.quantize_pixel(*c);
        }
        // The opaque scene's NDC depth (1, the far plane, where it drew nothing).
        if let Some(d) = self.depth {
            for (o, t) in depth.iter_mut().zip(&d.pixels()[range]) {
                o[0] = t[0];
            }
        }
        true
    }
}
