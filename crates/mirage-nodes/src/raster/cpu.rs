//! The CPU rasteriser: transform, clip and set up every triangle, bin them into bands of
//! rows, then scan the bands in parallel, each into band buffers of its own, and hand each
//! finished band on (to be stored, or to the fused per-pixel chain that follows the raster).

use super::{FrameSetup, RasterJob, Varyings, background, depth_texel, tangent_vector, texel, transform_vertex};
use mirage_core::Rgba;
use mirage_cpu::raster::{Cull, Fragment, FrontFace, SPAN_BATCH, STANDARD_4X, SetupTriangle, SpanBatch, Stretch, setup};
use mirage_cpu::{BAND_ROWS, Bands, CpuNode, CpuPass, Held, fill_texels, store_bands, with_band_buffers};
use mirage_graph::{NodeError, Plan, Step};
use mirage_scene::Material;
use rayon::prelude::*;

/// Triangles per setup task.
const SETUP_CHUNK: usize = 2048;

struct RasterCpu {
    job: RasterJob,
    scratch: DrawScratch,
    /// The channels of the depth output something reads (its other channels are left 0).
    depth_channels: u8,
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let depth_channels = step.outputs[0].map_or(0, |r| plan.resources[r].channels);
    Ok(Box::new(RasterCpu { job: RasterJob::raster(step, plan)?, scratch: DrawScratch::default(), depth_channels }))
}

/// What a draw keeps from run to run, so that a repeated run allocates nothing for it: the
/// vertex stage's results per object, the setup chunks, their triangles and bins.
#[derive(Default)]
pub(crate) struct DrawScratch {
    varyings: Vec<(Vec<Varyings>, Vec<f32>)>,
    chunks: Vec<(usize, usize)>,
    triangles: Vec<SetupChunk>,
}

/// One chunk of set-up triangles, in submission order, binned by band.
#[derive(Default)]
struct SetupChunk {
    triangles: Vec<Triangle>,
    /// Per band, the triangles (indices into `triangles`) that touch it.
    bins: Vec<Vec<u32>>,
    /// What clipping one triangle gives, before it joins `triangles`.
    clipped: Vec<SetupTriangle>,
}

/// A set-up triangle and where its attributes come from.
struct Triangle {
    setup: SetupTriangle,
    /// Index into `FrameSetup::objects`.
    object: usize,
    vertices: [usize; 3],
}

impl CpuNode for RasterCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let outputs = std::mem::take(&mut pass.outputs);
        store_bands(outputs, BAND_ROWS, |bands| self.run_bands(pass, bands))
    }

    fn run_bands(&mut self, pass: &mut CpuPass<'_>, bands: &Bands<'_>) -> Result<(), NodeError> {
        let job = &self.job;
        let frame = FrameSetup::new(job, pass.subframe);
        let live: [bool; 8] = std::array::from_fn(|i| pass.step.is_live(i));
        let depth_channels = self.depth_channels;
        // Depth reads the position only for eye z or distance; albedo reads uv only to sample
        // a texture.
        let textured = job.scene.materials.iter().any(|m| m.texture.is_some());
        let needs = Needs {
            position: live[1] || (live[0] && depth_channels & 0b0110 != 0),
            normal: live[2],
            tangent: live[3],
            bitangent: live[4],
            uv: live[5] || (live[6] && textured),
            extra: false,
        };
        let shader = GBufferShader { eye_from_world: &frame.eye_from_world, live, depth_channels };
        draw(job, &frame, &live, needs, &background(frame.far), |_, _| glam::Vec4::ZERO, bands, &shader, &mut self.scratch);
        Ok(())
    }
}

/// What a draw computes for each fragment that passes the depth test: the texels of its live
/// outputs, each handed to `store` (output index, texel) as it is computed. Implementations mark
/// `shade` `#[inline(always)]`, so that the texels go straight into the band buffers.
pub(crate) trait FragmentShader<const N: usize>: Sync {
    fn shade(&self, f: &Fragment, v: &Varyings, hit: &Hit<'_>, store: impl FnMut(usize, Rgba));

    /// How a shaded texel enters output `o`'s band buffer: replaces what is there, unless the
    /// shader blends (a transparent pass).
    #[inline(always)]
    fn combine(&self, _o: usize, value: Rgba, texel: &mut Rgba) {
        *texel = value;
    }

    /// `combine` of one `value` into each of a stretch of output `o`'s texels, in order (every
    /// fragment of the stretch passed). A shader whose `combine` costs more than a comparison
    /// reuses the result where a texel holds the bits of the one before ([`combine_runs`]).
    #[inline(always)]
    fn combine_constant(&self, o: usize, value: Rgba, texels: &mut [Rgba]) {
        for t in texels {
            self.combine(o, value, t);
        }
    }

    /// The object `hit` names shaded a stretch of fragments at a time, where every live output
    /// is a constant of the object (an unlit, untextured material) or depth (see
    /// [`SpanShading`]): no interpolation or shading per fragment. They must be the bits
    /// `shade` would store.
    fn span_shading(&self, _hit: &Hit<'_>) -> Option<SpanShading<N>> {
        None
    }

    /// Whether the fragment takes part at all, before the depth test (depth peeling keeps only
    /// those behind the layer peeled before).
    #[inline(always)]
    fn accepts(&self, _f: &Fragment) -> bool {
        true
    }

    /// A depth every fragment nearer than passes, in every band, whatever was drawn before
    /// (nothing nearer in the bands' depth buffers, no depth written, every fragment accepted):
    /// a stretch of such fragments needs no depths. `None` where that is not known.
    fn passes_nearer_than(&self) -> Option<f32> {
        None
    }

    /// Whether a fragment that passes the depth test writes its depth.
    fn writes_depth(&self) -> bool {
        true
    }

    /// Fills the band buffers of rows `y0..y0 + rows` (single-sampled) before its triangles are
    /// drawn: the outputs and the depth buffer (NDC depth per pixel). `false`: the draw's
    /// `clear` and the far plane.
    fn begin_band(&self, _y0: u32, _rows: u32, _outs: &mut [&mut [Rgba]], _depth: &mut [f32]) -> bool {
        false
    }
}

/// The raster's G-buffer texels.
struct GBufferShader<'a> {
    eye_from_world: &'a glam::Mat4,
    /// The outputs something reads, the only ones evaluated.
    live: [bool; 8],
    /// The channels of depth something reads.
    depth_channels: u8,
}

impl FragmentShader<8> for GBufferShader<'_> {
    #[inline(always)]
    fn shade(&self, f: &Fragment, v: &Varyings, hit: &Hit<'_>, store: impl FnMut(usize, Rgba)) {
        texel(v, f.depth, f.front_facing, hit.handedness, hit.material, hit.material_index, hit.object, self.eye_from_world, &self.live, self.depth_channels, store)
    }

    /// Where the live outputs are depth and constants of the object (an untextured albedo, the
    /// material): the constants computed by `texel` itself, so the bits are those of any of its
    /// fragments; depth in lanes by `texel`'s `depth_texel` where a depth channel is read, else
    /// a constant too (coverage alone: the unread channels hold 0, not the fragment's).
    fn span_shading(&self, hit: &Hit<'_>) -> Option<SpanShading<8>> {
        let varying = self.live[1..=5].iter().any(|&l| l) || (self.live[6] && hit.material.texture.is_some());
        if varying {
            return None;
        }
        let mut constants = [None; 8];
        let f = Fragment { x: 0, y: 0, depth: 0.0, bary: [1.0, 0.0, 0.0], front_facing: true };
        self.shade(&f, &Varyings::default(), hit, |o, t| constants[o] = Some(t));
        let depth = (self.live[0] && self.depth_channels & 0b0111 != 0).then(|| {
            constants[0] = None;
            DepthLanes { output: 0, eye_from_world: *self.eye_from_world, channels: self.depth_channels }
        });
        Some(SpanShading { constants, depth })
    }
}

/// How a draw shades an object a stretch of fragments at a time: outputs whose texel is a
/// constant of the object, and depth, computed in lanes (none: every texel a constant).
pub(crate) struct SpanShading<const N: usize> {
    /// The texel of each live output that is the same at every fragment (None: culled, or depth).
    pub constants: [Option<Rgba>; N],
    pub depth: Option<DepthLanes>,
}

/// Depth's output computed in lanes by [`depth_texel`] from the interpolated world position.
pub(crate) struct DepthLanes {
    pub output: usize,
    pub eye_from_world: glam::Mat4,
    pub channels: u8,
}

/// Which object a fragment belongs to.
pub(crate) struct Hit<'a> {
    /// Index into `Scene::objects`.
    pub object: usize,
    /// Tangent handedness of the triangle's first vertex (the provoking vertex on a GPU).
    pub handedness: f32,
    /// The object's material and its index in `Scene::materials`.
    pub material: &'a Material,
    pub material_index: usize,
}

/// Which vertex attributes a draw's shader reads: only those are interpolated (the rest are 0).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Needs {
    pub position: bool,
    pub normal: bool,
    pub tangent: bool,
    pub bitangent: bool,
    pub uv: bool,
    pub extra: bool,
}

impl Needs {
    /// Whether any attribute is read (else a fragment is its depth).
    fn any(&self) -> bool {
        self.position || self.normal || self.tangent || self.bitangent || self.uv || self.extra
    }
}

/// Rasterises the job's objects into N outputs (those `live` says, cleared to `clear`), band by
/// band, handing each band to `bands`: `extra` gives each vertex (of the scene object it is
/// given the index of) four more values to interpolate,
/// `shader` turns a fragment into N texels.
pub(crate) fn draw<const N: usize>(
    job: &RasterJob,
    frame: &FrameSetup,
    live: &[bool; N],
    needs: Needs,
    clear: &[Rgba; N],
    extra: impl Fn(usize, &Varyings) -> glam::Vec4 + Sync,
    bands: &Bands<'_>,
    shader: &impl FragmentShader<N>,
    scratch: &mut DrawScratch,
) {
    let band_rows = bands.rows();
    let (w, h) = job.size;
    // Through a mirror: positions decide which fragments are clipped, and the winding is reversed.
    let needs = Needs { position: needs.position || frame.mirror.is_some(), ..needs };
    let front = if frame.mirror.is_some() { FrontFace::Cw } else { FrontFace::Ccw };
        // Vertex stage, per object; then triangle setup in chunks, in parallel, kept in
        // submission order (the depth test breaks ties by order, as on a GPU). The lists are the
        // last run's, refilled: a repeated run allocates nothing for them.
        scratch.varyings.resize_with(frame.objects.len(), Default::default);
        scratch.varyings.par_iter_mut().zip(frame.objects.par_iter()).for_each(|((vs, hand), o)| {
            let mesh = &job.scene.objects[o.object].mesh;
            vs.clear();
            vs.extend((0..mesh.positions.len()).map(|i| {
                let mut v = transform_vertex(frame, o, mesh.positions[i], mesh.normals[i], tangent_vector(mesh, i), mesh.dpdv.get(i).copied().unwrap_or_default(), mesh.uvs[i]).1;
                v.extra = extra(o.object, &v);
                v
            }));
            hand.clear();
            hand.extend(mesh.tangents.iter().map(|t| if t.w < 0.0 { -1.0 } else { 1.0 }));
        });
        scratch.chunks.clear();
        scratch.chunks.extend(frame.objects.iter().enumerate().flat_map(|(oi, o)| {
            let n = job.scene.objects[o.object].mesh.triangle_count();
            (0..n).step_by(SETUP_CHUNK).map(move |start| (oi, start))
        }));
        let varyings = &scratch.varyings;
        // Kept per setup chunk, each binned as it is set up (in parallel): each band keeps the
        // triangles that touch it, and chunks in order keep submission order. Flattening would
        // copy every set-up triangle once more, serially.
        let band_count = h.div_ceil(band_rows) as usize;
        scratch.triangles.resize_with(scratch.chunks.len(), Default::default);
        scratch.triangles.par_iter_mut().zip(scratch.chunks.par_iter()).for_each(|(chunk, &(oi, start))| {
            let SetupChunk { triangles: out, bins, clipped } = chunk;
            let o = &frame.objects[oi];
            let mesh = &job.scene.objects[o.object].mesh;
            let cull = if o.cull_back { Cull::Back } else { Cull::None };
            out.clear();
            let end = (start + SETUP_CHUNK).min(mesh.triangle_count());
            for t in mesh.indices[start * 3..end * 3].chunks_exact(3) {
                let tri = [t[0] as usize, t[1] as usize, t[2] as usize];
                let clip = tri.map(|i| frame.clip_from_world * varyings[oi].0[i].position.extend(1.0));
                setup(clip, (w, h), front, cull, clipped);
                out.extend(clipped.drain(..).map(|setup| Triangle { setup, object: oi, vertices: tri }));
            }
            bins.resize_with(band_count, Vec::new);
            bins.iter_mut().for_each(Vec::clear);
            for (i, t) in out.iter().enumerate() {
                let (y0, y1) = (t.setup.bounds[1] / band_rows, (t.setup.bounds[3] - 1) / band_rows);
                for bin in &mut bins[y0 as usize..=y1 as usize] {
                    bin.push(i as u32);
                }
            }
        });
        let triangles = &scratch.triangles;

        // One band per task, into band buffers of its own (the live outputs; culled ones empty).
        (0..band_count).into_par_iter().for_each(|band| {
            let bin = triangles.iter().flat_map(|c| c.bins[band].iter().map(move |&i| &c.triangles[i as usize]));
            let y0 = band as u32 * band_rows;
            let rows = band_rows.min(h - y0);
            let pixels = (rows * w) as usize;
            let rect = [0, y0, w, y0 + rows];
            // Band buffers: N outputs, then the depth buffer: one f32 per sample, packed four to
            // a band pixel (a quarter of the bytes the depth test reads and writes).
            let samples = job.samples as usize;
            let lens = Held::collect(live.iter().map(|&l| if l { pixels } else { 0 }).chain([(pixels * samples).div_ceil(4)]));
            with_band_buffers(&lens, |buffers| {
                let (outs, depth) = buffers.split_at_mut(N);
                let depth = &mut depth[0].as_flattened_mut()[..pixels * samples];
                depth.fill(1.0);
                // Per row of a band cleared to `clear`: the columns its triangles' boxes touch
                // (outside them the row holds `clear`), for the fused chain behind the draw.
                let drawn = if samples == 4 {
                    // Four samples a pixel: depth and texels per sample, averaged at the end.
                    let mut texels: Vec<[Rgba; N]> = vec![*clear; pixels * 4];
                    for t in bin {
                        let (vs, hand) = &varyings[t.object];
                        let hit = hit_of(job, frame, t.object, hand[t.vertices[0]]);
                        let vs = t.vertices.map(|i| &vs[i]);
                        t.setup.scan_multisample(rect, &STANDARD_4X, |m| {
                            let i = ((m.y - y0) * w + m.x) as usize;
                            // Attributes at the pixel centre, so the clip is per pixel, as a discard is.
                            if frame.mirror.is_some() && frame.clipped(interpolate(vs, m.bary, needs).position) {
                                return;
                            }
                            let mut value = None;
                            for s in 0..4 {
                                if m.mask & (1 << s) != 0 && m.depth[s] < depth[i * 4 + s] {
                                    depth[i * 4 + s] = m.depth[s];
                                    let f = Fragment { x: m.x, y: m.y, depth: m.depth[s], bary: m.bary, front_facing: m.front_facing };
                                    // Shaded once per pixel and triangle, as MSAA does (depth aside).
                                    let v = *value.get_or_insert_with(|| (interpolate(vs, m.bary, needs), f));
                                    let texel = &mut texels[i * 4 + s];
                                    shader.shade(&Fragment { depth: m.depth[s], ..v.1 }, &v.0, &hit, |o, value| texel[o] = value);
                                }
                            }
                        });
                    }
                    for (i, px) in texels.chunks_exact(4).enumerate() {
                        for (o, out) in outs.iter_mut().enumerate() {
                            if !out.is_empty() {
                                out[i] = std::array::from_fn(|c| (px[0][o][c] + px[1][o][c] + px[2][o][c] + px[3][o][c]) * 0.25);
                            }
                        }
                    }
                    None
                } else {
                    let cleared = !shader.begin_band(y0, rows, outs, depth);
                    if cleared {
                        for (out, value) in outs.iter_mut().zip(clear) {
                            fill_texels(out, *value);
                        }
                    }
                    let mut drawn = [[w, 0]; BAND_ROWS as usize];
                    let track = cleared && rows <= BAND_ROWS;
                    // The last object's span shading: an object's triangles come one after
                    // another, and it is the same for all of them.
                    let (mut last_object, mut lanes) = (None, None);
                    for t in bin {
                        let [x0, ty0, x1, ty1] = t.setup.bounds;
                        if track {
                            // The bin holds the triangles whose boxes meet the band's rows.
                            for d in &mut drawn[(ty0.max(y0) - y0) as usize..(ty1.min(y0 + rows) - y0) as usize] {
                                *d = [d[0].min(x0), d[1].max(x1)];
                            }
                        }
                        let (vs, hand) = &varyings[t.object];
                        let hit = hit_of(job, frame, t.object, hand[t.vertices[0]]);
                        // Texels the same for every fragment (no shading per fragment), depth and
                        // constants (shaded in lanes), or a shader that reads no attribute: depth
                        // alone, no barycentrics (through a mirror every fragment's position
                        // decides its clip, so neither of the first two).
                        let in_band = InBand { setup: &t.setup, rect, y0, w };
                        if last_object != Some(t.object) {
                            last_object = Some(t.object);
                            lanes = frame.mirror.is_none().then(|| shader.span_shading(&hit)).flatten();
                        }
                        // Separate calls, so that each closure stays small enough to inline.
                        match &lanes {
                            Some(SpanShading { constants, depth: None }) => {
                                scan_uniform(in_band, depth, outs, shader, constants);
                                continue;
                            }
                            Some(shading) => {
                                scan_lanes(in_band, depth, outs, shader, shading, t.vertices.map(|i| vs[i].position));
                                continue;
                            }
                            None => {}
                        }
                        if !needs.any() {
                            scan_depth_only(in_band, depth, outs, shader, |f, outs, i| {
                                shader.shade(f, &Varyings::default(), &hit, |o, v| combine_at(shader, outs, o, i, v));
                            });
                            continue;
                        }
                        // The triangle's vertices, looked up once for all its fragments.
                        let vs = t.vertices.map(|i| &vs[i]);
                        t.setup.scan(rect, |f| {
                            let i = ((f.y - y0) * w + f.x) as usize;
                            if !(f.depth < depth[i]) || !shader.accepts(&f) {
                                return;
                            }
                            let v = interpolate(vs, f.bary, needs);
                            // A discarded fragment writes nothing, depth included.
                            if frame.clipped(v.position) {
                                return;
                            }
                            if shader.writes_depth() {
                                depth[i] = f.depth;
                            }
                            shader.shade(&f, &v, &hit, |o, value| combine_at(shader, outs, o, i, value));
                        });
                    }
                    track.then_some(drawn)
                };
                match &drawn {
                    Some(drawn) => bands.done_drawn(band, outs, drawn),
                    None => bands.done(band, outs),
                }
            });
        });
}

/// A triangle drawn into a band: the band's rectangle, first row and width.
#[derive(Clone, Copy)]
struct InBand<'t> {
    setup: &'t SetupTriangle,
    rect: [u32; 4],
    y0: u32,
    w: u32,
}

impl InBand<'_> {
    /// The band texel of pixel (x, y).
    fn index(&self, x: u32, y: u32) -> usize {
        ((y - self.y0) * self.w + x) as usize
    }
}

/// The covered pixels of the triangle by depth alone (no barycentrics): each that passes the depth
/// test (and the shader's `accepts`) writes its depth if the shader does, then `fill(fragment,
/// outs, index)` puts its texels into the band.
#[inline(always)]
fn scan_depth_only<const N: usize, S: FragmentShader<N>>(
    tri: InBand<'_>,
    depth: &mut [f32],
    outs: &mut [&mut [Rgba]],
    shader: &S,
    mut fill: impl FnMut(&Fragment, &mut [&mut [Rgba]], usize),
) {
    tri.setup.scan_depth(tri.rect, |x, y, depths| {
        let start = tri.index(x, y);
        // The stretch's depth texels bounds-checked once, not per fragment.
        let Some(stored) = depth.get_mut(start..start + depths.len()) else {
            return;
        };
        let (passed, _) = depth_test(shader, tri.setup.front_facing, x, y, depths, stored);
        for (j, &d) in depths.iter().enumerate().filter(|&(j, _)| passed[j]) {
            fill(&Fragment { x: x + j as u32, y, depth: d, bary: [0.0; 3], front_facing: tri.setup.front_facing }, outs, start + j);
        }
    });
}

/// The covered pixels of the triangle for texels that are the same at every fragment (`values`,
/// one per live output), a stretch of a row at a time: the depth test of the stretch's fragments
/// first, then each live output's texels combined where it passed (the fragments in the same
/// order per output, so the same texels as one fragment at a time).
fn scan_uniform<const N: usize, S: FragmentShader<N>>(
    tri: InBand<'_>,
    depth: &mut [f32],
    outs: &mut [&mut [Rgba]],
    shader: &S,
    values: &[Option<Rgba>; N],
) {
    let constants = Constants::live(outs, values);
    // A stretch of fragments depth-tested, the constants combined where they passed.
    let mut tested = |x: u32, y: u32, depths: &[f32], outs: &mut [&mut [Rgba]]| {
        let start = tri.index(x, y);
        let Some(stored) = depth.get_mut(start..start + depths.len()) else {
            return;
        };
        let (passed, all) = depth_test(shader, tri.setup.front_facing, x, y, depths, stored);
        for &(o, value) in constants.iter() {
            combine_constant_where(shader, outs, o, start, depths.len(), &passed, all, value);
        }
    };
    match shader.passes_nearer_than() {
        Some(bound) => tri.setup.scan_nearer(tri.rect, bound, |x, y, stretch| match stretch {
            // Every fragment passes: no depths, no test.
            Stretch::Nearer(n) => {
                let start = tri.index(x, y);
                for &(o, value) in constants.iter() {
                    if let Some(texels) = outs[o].get_mut(start..start + n) {
                        shader.combine_constant(o, value, texels);
                    }
                }
            }
            Stretch::Depths(depths) => tested(x, y, depths, outs),
        }),
        None => tri.setup.scan_depth(tri.rect, |x, y, depths| tested(x, y, depths, outs)),
    }
}

/// The covered pixels of the triangle shaded as `shading` says, a stretch of a row at a time: the
/// depth test first, then depth's texels from the world position interpolated in lanes
/// (`positions`: the triangle's vertices'), then the constants.
fn scan_lanes<const N: usize, S: FragmentShader<N>>(
    tri: InBand<'_>,
    depth: &mut [f32],
    outs: &mut [&mut [Rgba]],
    shader: &S,
    shading: &SpanShading<N>,
    positions: [glam::Vec3; 3],
) {
    let constants = Constants::live(outs, &shading.constants);
    tri.setup.scan_spans(tri.rect, |x, y, batch, n| {
        let start = tri.index(x, y);
        let Some(stored) = depth.get_mut(start..start + n) else {
            return;
        };
        let (passed, all) = depth_test(shader, tri.setup.front_facing, x, y, &batch.depth[..n], stored);
        if let Some(d) = &shading.depth {
            // One loop per set of eye-space channels, each with its set known (no branch per lane).
            let texels = match d.channels & 0b0110 {
                0 => depth_lanes::<0>(batch, n, positions, &d.eye_from_world),
                0b0010 => depth_lanes::<0b0010>(batch, n, positions, &d.eye_from_world),
                _ => depth_lanes::<0b0110>(batch, n, positions, &d.eye_from_world),
            };
            combine_where(shader, outs, d.output, start, n, &passed, all, |j| texels[j]);
        }
        for &(o, value) in constants.iter() {
            combine_constant_where(shader, outs, o, start, n, &passed, all, value);
        }
    });
}

/// Depth's texels of a batch's first `n` fragments (`depth_texel` with eye-space channels
/// `CHANNELS`), computed in whole groups of eight lanes so that the loop vectorises (lanes past
/// `n` are computed and never read).
#[inline(always)]
fn depth_lanes<const CHANNELS: u8>(batch: &SpanBatch, n: usize, positions: [glam::Vec3; 3], eye_from_world: &glam::Mat4) -> [Rgba; SPAN_BATCH] {
    const GROUP: usize = 8;
    let mut texels = [[0.0; 4]; SPAN_BATCH];
    for group in (0..n.div_ceil(GROUP) * GROUP).step_by(GROUP) {
        for j in group..group + GROUP {
            let bary = [batch.bary[0][j], batch.bary[1][j], batch.bary[2][j]];
            texels[j] = depth_texel(batch.depth[j], blend3(positions, bary), eye_from_world, CHANNELS);
        }
    }
    texels
}

/// The outputs of `values` that have a band (the live ones) and their texels, listed once per
/// triangle (the first `count` of the array).
struct Constants<const N: usize> {
    list: [(usize, Rgba); N],
    count: usize,
}

impl<const N: usize> Constants<N> {
    fn live(outs: &[&mut [Rgba]], values: &[Option<Rgba>; N]) -> Self {
        let mut c = Constants { list: [(0, [0.0; 4]); N], count: 0 };
        for (o, value) in values.iter().enumerate() {
            if let Some(value) = value.filter(|_| !outs[o].is_empty()) {
                c.list[c.count] = (o, value);
                c.count += 1;
            }
        }
        c
    }

    fn iter(&self) -> impl Iterator<Item = &(usize, Rgba)> {
        self.list[..self.count].iter()
    }
}

/// The depth test of a stretch of fragments from `(x, y)` on against the depth buffer's texels
/// `stored`, writing the depths that pass where the shader writes depth: which passed, and
/// whether all did. Branch-free (a select, not a conditional store), so that it vectorises.
#[inline(always)]
fn depth_test<const N: usize>(shader: &impl FragmentShader<N>, front_facing: bool, x: u32, y: u32, depths: &[f32], stored: &mut [f32]) -> ([bool; SPAN_BATCH], bool) {
    let mut passed = [false; SPAN_BATCH];
    let mut all = true;
    for (j, ((&d, stored), passed)) in depths.iter().zip(stored).zip(&mut passed).enumerate() {
        let f = Fragment { x: x + j as u32, y, depth: d, bary: [0.0; 3], front_facing };
        let pass = d < *stored && shader.accepts(&f);
        *stored = if pass && shader.writes_depth() { d } else { *stored };
        *passed = pass;
        all &= pass;
    }
    (passed, all)
}

/// `combine` of `value` into each texel of `texels`, reusing the last result where a texel holds
/// the same bits as the one before: the same texels, since `combine` is a function of the value
/// and the texel's bits. A blend onto a flat background, or onto what flat panes made of it, is
/// then a comparison per pixel.
#[inline(always)]
pub(crate) fn combine_runs(combine: impl Fn(&mut Rgba), texels: &mut [Rgba]) {
    let bits = |t: &Rgba| t.map(f32::to_bits);
    let mut i = 0;
    while i < texels.len() {
        let input = bits(&texels[i]);
        combine(&mut texels[i]);
        let result = texels[i];
        // Where the run of texels equal to the input ends: four at a time, then one by one.
        let mut end = i + 1;
        while texels.get(end..end + 4).is_some_and(|four| four.iter().all(|t| bits(t) == input)) {
            end += 4;
        }
        while texels.get(end).is_some_and(|t| bits(t) == input) {
            end += 1;
        }
        fill_texels(&mut texels[i + 1..end], result);
        i = end;
    }
}

/// `value` combined into output `o`'s texels `start..start + n` where fragment `j` passed (in
/// order, as one fragment at a time would).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn combine_constant_where<const N: usize>(shader: &impl FragmentShader<N>, outs: &mut [&mut [Rgba]], o: usize, start: usize, n: usize, passed: &[bool; SPAN_BATCH], all: bool, value: Rgba) {
    match outs[o].get_mut(start..start + n) {
        Some(texels) if all => shader.combine_constant(o, value, texels),
        _ => combine_where(shader, outs, o, start, n, passed, all, |_| value),
    }
}

/// `texel(j)` combined into output `o`'s texels `start..start + n` where fragment `j` passed
/// (in order, as one fragment at a time would).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn combine_where<const N: usize>(shader: &impl FragmentShader<N>, outs: &mut [&mut [Rgba]], o: usize, start: usize, n: usize, passed: &[bool; SPAN_BATCH], all: bool, texel: impl Fn(usize) -> Rgba) {
    let Some(texels) = outs[o].get_mut(start..start + n) else {
        return;
    };
    // Mostly every fragment passes (nothing drawn there yet): one plain loop.
    if all {
        texels.iter_mut().enumerate().for_each(|(j, t)| shader.combine(o, texel(j), t));
    } else {
        for (j, (t, _)) in texels.iter_mut().zip(passed).enumerate().filter(|(_, (_, p))| **p) {
            shader.combine(o, texel(j), t);
        }
    }
}

/// A shaded texel of output `o` combined into the band at pixel index `i` (a culled output has
/// no band).
#[inline(always)]
fn combine_at<const N: usize>(shader: &impl FragmentShader<N>, outs: &mut [&mut [Rgba]], o: usize, i: usize, value: Rgba) {
    if let Some(texel) = outs[o].get_mut(i) {
        shader.combine(o, value, texel);
    }
}

/// What a fragment of a triangle of `frame.objects[object]` knows of its object.
fn hit_of<'a>(job: &'a RasterJob, frame: &FrameSetup, object: usize, handedness: f32) -> Hit<'a> {
    let object = frame.objects[object].object;
    let material_index = job.scene.objects[object].material;
    Hit { object, handedness, material: &job.scene.materials[material_index], material_index }
}

/// Three vertices' values blended by barycentric weights.
#[inline(always)]
fn blend3([p, q, r]: [glam::Vec3; 3], [l0, l1, l2]: [f32; 3]) -> glam::Vec3 {
    p * l0 + q * l1 + r * l2
}

/// A triangle's vertex attributes (of its vertices `[a, b, c]`) that `needs` names, blended by
/// barycentric weights.
#[inline(always)]
fn interpolate([a, b, c]: [&Varyings; 3], bary: [f32; 3], needs: Needs) -> Varyings {
    let [l0, l1, l2] = bary;
    let mix3 = |on: bool, p: glam::Vec3, q: glam::Vec3, r: glam::Vec3| if on { blend3([p, q, r], bary) } else { glam::Vec3::ZERO };
    Varyings {
        position: mix3(needs.position, a.position, b.position, c.position),
        normal: mix3(needs.normal, a.normal, b.normal, c.normal),
        tangent: mix3(needs.tangent, a.tangent, b.tangent, c.tangent),
        bitangent: mix3(needs.bitangent, a.bitangent, b.bitangent, c.bitangent),
        uv: if needs.uv { a.uv * l0 + b.uv * l1 + c.uv * l2 } else { glam::Vec2::ZERO },
        extra: if needs.extra { a.extra * l0 + b.extra * l1 + c.extra * l2 } else { glam::Vec4::ZERO },
    }
}

#[cfg(test)]
mod tests {
    use super::combine_runs;
    use mirage_core::Rgba;

    #[test]
    fn combining_runs_gives_the_texels_of_one_combine_at_a_time() {
        // A combine that tells every input's bits apart (so -0 and NaN payloads count).
        let combine = |t: &mut Rgba| *t = t.map(|c| f32::from_bits(c.to_bits().rotate_left(7) ^ 0x5a5a_5a5a));
        let a = [0.25, 0.5, 0.75, 1.0];
        let texels: Vec<Rgba> = [a, a, a, [0.0; 4], [-0.0, 0.0, 0.0, 0.0], [-0.0, 0.0, 0.0, 0.0], [f32::NAN; 4], [f32::from_bits(0x7fc0_0001); 4], a, a]
            .into_iter()
            .cycle()
            .take(47)
            .collect();
        let mut one_at_a_time = texels.clone();
        one_at_a_time.iter_mut().for_each(combine);
        let mut runs = texels;
        combine_runs(combine, &mut runs);
        let bits = |v: &[Rgba]| v.iter().map(|t| t.map(f32::to_bits)).collect::<Vec<_>>();
        assert_eq!(bits(&runs), bits(&one_at_a_time));
    }
}
