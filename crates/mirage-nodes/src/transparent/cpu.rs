//! `TransparentPass` on the CPU: the rasteriser's draw, each band starting from the background's
//! colour and depth. In submission (or sorted) order each fragment is depth-tested without
//! writing depth, shaded, blended onto the band's texel and rounded to the target's format.
//! Depth peeling draws each layer into buffers of its own (the nearest fragment behind the last
//! layer) and blends the layers back to front; weighted blended OIT sums weighted colours and
//! multiplies revealage, then resolves.

use super::{Method, TransparentSettings};
use crate::raster::cpu::{DrawScratch, FragmentShader, Hit, Needs, SpanShading, combine_runs, draw};
use crate::raster::{FrameSetup, Varyings, texel};
use crate::shade::ShadeSettings;
use mirage_core::blend::{blend, blend_over, oit_resolve, oit_weight};
use mirage_core::{PixelFormat, Rgba, RgbaImage, StoredImage};
use mirage_cpu::raster::Fragment;
use mirage_cpu::{BAND_ROWS, CpuNode, CpuPass, par_rows, store_bands};
use mirage_graph::{NodeError, Plan, Step};
use std::sync::Mutex;

struct TransparentCpu {
    settings: TransparentSettings,
    scratch: DrawScratch,
    /// Whether the background is stored in the target's format (its values need no rounding).
    color_in_format: bool,
    /// The background's depth widened to f32 RGBA, kept across runs.
    depth: Option<RgbaImage>,
    /// Per layer (peeling) or the accumulation and revealage (weighted): f32 buffers of the
    /// node's own, kept across runs.
    buffers: Vec<[StoredImage; 2]>,
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = TransparentSettings::new(step, plan)?;
    let depth = step.inputs[1].map(|_| RgbaImage::filled(0, 0, [0.0; 4]));
    let (w, h) = plan.size;
    let pair = || [StoredImage::new(PixelFormat::Rgba32Float, w, h), StoredImage::new(PixelFormat::Rgba32Float, w, h)];
    let buffers = match settings.method {
        Method::Peeling { layers } => (0..layers).map(|_| pair()).collect(),
        Method::Weighted => vec![pair()],
        Method::Submission | Method::BackToFront | Method::Exact => Vec::new(),
    };
    let color_in_format = step.inputs[0].is_some_and(|r| plan.resources[r].format == settings.format);
    Ok(Box::new(TransparentCpu { settings, scratch: DrawScratch::default(), color_in_format, depth, buffers }))
}

/// The G-buffer outputs a model's shading reads (depth, position, normal, albedo, material):
/// unlit only depth and albedo, Lambert no material.
fn shaded_outputs(model: crate::shade::Model) -> [bool; 8] {
    let (lit, specular) = (model.lit(), model.specular());
    [true, lit, lit, false, false, false, true, specular]
}

/// An f32 buffer's texels.
fn texels(image: &StoredImage) -> &[Rgba] {
    image.as_rgba().unwrap_or(&[])
}

/// What every method's fragments share: the shading, the view, the background.
struct Fragments<'a> {
    settings: &'a TransparentSettings,
    /// Whether the blend state is premultiplied src-over (decided once: `blend_over`).
    over: bool,
    /// The G-buffer outputs the shading reads, and the depth channels (eye depth for weighted OIT).
    live: [bool; 8],
    depth_channels: u8,
    shade: &'a ShadeSettings,
    eye_from_world: glam::Mat4,
    /// The background, as its resource stores it (read a band at a time).
    color: &'a StoredImage,
    color_in_format: bool,
    depth: Option<&'a RgbaImage>,
}

impl Fragments<'_> {
    /// The fragment shaded as Shade would shade its G-buffer texels, and its eye depth.
    #[inline(always)]
    fn shaded(&self, f: &Fragment, v: &Varyings, hit: &Hit<'_>) -> (Rgba, f32) {
        let mut g = [[0.0; 4]; 8];
        texel(v, f.depth, f.front_facing, hit.handedness, hit.material, hit.material_index, hit.object, &self.eye_from_world, &self.live, self.depth_channels, |o, t| g[o] = t);
        (self.shade.shade(g[0], g[1], g[2], g[6], g[7]), g[0][1])
    }

    /// What every fragment of `hit`'s object shades to, where that does not depend on the
    /// fragment: unlit, untextured, and no eye depth wanted (weighted OIT's weight). Computed by
    /// `shaded` itself, so the bits are those of any of its fragments.
    fn uniform(&self, hit: &Hit<'_>) -> Option<Rgba> {
        let constant = !self.shade.model.lit() && hit.material.texture.is_none() && self.depth_channels == 0;
        constant.then(|| self.shaded(&Fragment { x: 0, y: 0, depth: 0.5, bary: [1.0, 0.0, 0.0], front_facing: true }, &Varyings::default(), hit).0)
    }

    /// The background's NDC depth at pixel index `i` (1, the far plane, without a depth input).
    #[inline(always)]
    fn background_depth(&self, i: usize) -> f32 {
        self.depth.map_or(1.0, |d| d.pixels()[i][0])
    }

    /// Copies the background's depth of rows `y0..y0 + rows` into a band's depth buffer (which
    /// the draw has set to the far plane, all there is without a depth input).
    fn band_depth(&self, y0: u32, rows: u32, depth: &mut [f32]) {
        let Some(background) = self.depth else { return };
        let w = self.color.width() as usize;
        let start = y0 as usize * w;
        for (o, d) in depth.iter_mut().zip(&background.pixels()[start..start + rows as usize * w]) {
            *o = d[0];
        }
    }
}

impl CpuNode for TransparentCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let color = pass.input(0)?;
        if let Some(depth) = &mut self.depth {
            pass.input(1)?.read_into(depth);
        }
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
        let live = shaded_outputs(s.shade.model);
        let depth_channels = if s.method == Method::Weighted { 0b0010 } else { 0 };
        let fragments = Fragments { settings: s, over: s.blend.state.is_over(), live, depth_channels, shade, eye_from_world: frame.eye_from_world, color, color_in_format: self.color_in_format, depth: self.depth.as_ref() };
        // Positions for lighting (and the eye depth); uv for the albedo's texture.
        let lit = s.shade.model.lit() || depth_channels != 0;
        let needs = Needs { position: lit, normal: s.shade.model.lit(), tangent: false, bitangent: false, uv: true, extra: false };
        let none = |_: usize, _: &Varyings| glam::Vec4::ZERO;
        let (job, scratch) = (&s.job, &mut self.scratch);
        match s.method {
            Method::Submission | Method::BackToFront => {
                let outputs = std::mem::take(&mut pass.outputs);
                store_bands(outputs, BAND_ROWS, |bands| draw(job, &frame, &[true], needs, &[[0.0; 4]], none, bands, &BlendShader(&fragments), scratch));
            }
            Method::Peeling { .. } => {
                // Layer k: the nearest fragment behind layer k − 1's (its depth in buffer 1).
                for k in 0..self.buffers.len() {
                    let (done, rest) = self.buffers.split_at_mut(k);
                    let shader = PeelShader { fragments: &fragments, previous: done.last().map(|[_, d]| texels(d)) };
                    store_bands(&mut rest[0], BAND_ROWS, |bands| draw(job, &frame, &[true, true], needs, &[[0.0; 4], [1.0, 0.0, 0.0, 0.0]], none, bands, &shader, scratch));
                }
                let (format, blend_settings) = (s.format, &s.blend);
                let layers: Vec<[&[Rgba]; 2]> = self.buffers.iter().map(|[c, d]| [texels(c), texels(d)]).collect();
                par_rows(&mut pass.outputs[0], |y, row| {
                    let w = row.len();
                    for (x, px) in row.iter_mut().enumerate() {
                        let i = y as usize * w + x;
                        let mut c = format.quantize_pixel(background_at(fragments.color, x, y));
                        for [colour, depth] in layers.iter().rev() {
                            if depth[i][0] < 1.0 {
                                c = format.quantize_pixel(blend(colour[i], c, &blend_settings.state, blend_settings.unorm));
                            }
                        }
                        *px = c;
                    }
                });
            }
            Method::Exact => {
                let (w, h) = (color.width() as usize, color.height() as usize);
                let shader = ListShader { fragments: &fragments, lists: (0..w * h).map(|_| Mutex::new(Vec::new())).collect() };
                let mut unused = [StoredImage::new(PixelFormat::Rgba32Float, w as u32, h as u32)];
                store_bands(&mut unused, BAND_ROWS, |bands| draw(job, &frame, &[true], needs, &[[0.0; 4]], none, bands, &shader, scratch));
                let (format, b) = (s.format, &s.blend);
                let lists = &shader.lists;
                par_rows(&mut pass.outputs[0], |y, row| {
                    for (x, px) in row.iter_mut().enumerate() {
                        let i = y as usize * w + x;
                        let mut list = lists[i].lock().unwrap_or_else(|e| e.into_inner());
                        // Farthest first; a stable sort keeps submission order among equal depths.
                        list.sort_by(|a, b| b.0.total_cmp(&a.0));
                        let mut c = format.quantize_pixel(background_at(fragments.color, x, y));
                        for &(_, fragment) in list.iter() {
                            c = format.quantize_pixel(blend(fragment, c, &b.state, b.unorm));
                        }
                        *px = c;
                    }
                });
            }
            Method::Weighted => {
                store_bands(&mut self.buffers[0], BAND_ROWS, |bands| draw(job, &frame, &[true, true], needs, &[[0.0; 4], [1.0; 4]], none, bands, &WeightedShader(&fragments), scratch));
                let ([accum, reveal], format) = (&self.buffers[0], s.format);
                let (accum, reveal) = (texels(accum), texels(reveal));
                par_rows(&mut pass.outputs[0], |y, row| {
                    let w = row.len();
                    for (x, px) in row.iter_mut().enumerate() {
                        let i = y as usize * w + x;
                        *px = format.quantize_pixel(oit_resolve(accum[i], reveal[i][0], background_at(fragments.color, x, y)));
                    }
                });
            }
        }
        Ok(())
    }
}

/// The background's pixel (x, y) as the passes that resolve per pixel start from.
fn background_at(color: &StoredImage, x: usize, y: u32) -> Rgba {
    color.get(x as u32, y).unwrap_or_default()
}

/// Submission order: each fragment blended onto the texel and rounded to the target's format.
struct BlendShader<'a>(&'a Fragments<'a>);

impl FragmentShader<1> for BlendShader<'_> {
    #[inline(always)]
    fn shade(&self, f: &Fragment, v: &Varyings, hit: &Hit<'_>, mut store: impl FnMut(usize, Rgba)) {
        store(0, self.0.shaded(f, v, hit).0);
    }

    fn span_shading(&self, hit: &Hit<'_>) -> Option<SpanShading<1>> {
        self.0.uniform(hit).map(|c| SpanShading { constants: [Some(c)], depth: None })
    }

    #[inline(always)]
    fn combine(&self, _o: usize, value: Rgba, texel: &mut Rgba) {
        let (s, b) = (self.0.settings, &self.0.settings.blend);
        *texel = s.format.quantize_pixel(if self.0.over { blend_over(value, *texel, b.unorm) } else { blend(value, *texel, &b.state, b.unorm) });
    }

    /// A pane over what is flat (the background, or flat panes over it) blends each run once.
    #[inline(always)]
    fn combine_constant(&self, o: usize, value: Rgba, texels: &mut [Rgba]) {
        combine_runs(|t| self.combine(o, value, t), texels);
    }

    fn writes_depth(&self) -> bool {
        false
    }

    /// With no background depth, the bands' depth is the far plane's.
    fn passes_nearer_than(&self) -> Option<f32> {
        self.0.depth.is_none().then_some(1.0)
    }

    fn begin_band(&self, y0: u32, rows: u32, outs: &mut [&mut [Rgba]], depth: &mut [f32]) -> bool {
        let w = self.0.color.width() as usize;
        // The background as the target's format holds it, decoded straight into the band.
        let band = &mut outs[0][..rows as usize * w];
        self.0.color.read(y0 as usize * w, band);
        if !self.0.color_in_format {
            self.0.settings.format.quantize(band);
        }
        self.0.band_depth(y0, rows, depth);
        true
    }
}

/// One layer of depth peeling: the nearest fragment behind the previous layer and in front of
/// the background (outputs: its colour, and its NDC depth in x; 1 where none).
struct PeelShader<'a> {
    fragments: &'a Fragments<'a>,
    previous: Option<&'a [Rgba]>,
}

impl FragmentShader<2> for PeelShader<'_> {
    #[inline(always)]
    fn accepts(&self, f: &Fragment) -> bool {
        let i = (f.y * self.fragments.color.width() + f.x) as usize;
        f.depth < self.fragments.background_depth(i) && self.previous.is_none_or(|p| f.depth > p[i][0])
    }

    #[inline(always)]
    fn shade(&self, f: &Fragment, v: &Varyings, hit: &Hit<'_>, mut store: impl FnMut(usize, Rgba)) {
        store(0, self.fragments.shaded(f, v, hit).0);
        store(1, [f.depth, 0.0, 0.0, 1.0]);
    }
}

/// The exact reference: every fragment in front of the background, into its pixel's list (the
/// draw's own output is not used).
struct ListShader<'a> {
    fragments: &'a Fragments<'a>,
    lists: Vec<Mutex<Vec<(f32, Rgba)>>>,
}

impl FragmentShader<1> for ListShader<'_> {
    #[inline(always)]
    fn shade(&self, f: &Fragment, v: &Varyings, hit: &Hit<'_>, _store: impl FnMut(usize, Rgba)) {
        let i = (f.y * self.fragments.color.width() + f.x) as usize;
        let colour = self.fragments.shaded(f, v, hit).0;
        // Each band's pixels are its own: the lock is never contended.
        self.lists[i].lock().unwrap_or_else(|e| e.into_inner()).push((f.depth, colour));
    }

    fn writes_depth(&self) -> bool {
        false
    }

    fn begin_band(&self, y0: u32, rows: u32, _outs: &mut [&mut [Rgba]], depth: &mut [f32]) -> bool {
        self.fragments.band_depth(y0, rows, depth);
        true
    }
}

/// Weighted blended OIT: Σ (c·w, α·w) into output 0 and Π (1 − α) into output 1.
struct WeightedShader<'a>(&'a Fragments<'a>);

impl FragmentShader<2> for WeightedShader<'_> {
    #[inline(always)]
    fn shade(&self, f: &Fragment, v: &Varyings, hit: &Hit<'_>, mut store: impl FnMut(usize, Rgba)) {
        let (c, z) = self.0.shaded(f, v, hit);
        let w = oit_weight(z, c[3]);
        store(0, [c[0] * w, c[1] * w, c[2] * w, c[3] * w]);
        store(1, [c[3]; 4]);
    }

    #[inline(always)]
    fn combine(&self, o: usize, value: Rgba, texel: &mut Rgba) {
        for (t, v) in texel.iter_mut().zip(value) {
            // As the GPU's blends: One + One for the sums, Zero + OneMinusSrc for revealage.
            *t = if o == 0 { *t + v } else { *t * (1.0 - v) };
        }
    }

    fn writes_depth(&self) -> bool {
        false
    }

    fn begin_band(&self, y0: u32, rows: u32, outs: &mut [&mut [Rgba]], depth: &mut [f32]) -> bool {
        outs[0].fill([0.0; 4]);
        outs[1].fill([1.0; 4]);
        self.0.band_depth(y0, rows, depth);
        true
    }
}
