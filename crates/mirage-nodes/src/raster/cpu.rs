//! The CPU rasteriser: transform, clip and set up every triangle, bin them into bands of
//! rows, then scan the bands in parallel, each with its own slice of the depth buffer.

use super::{FrameSetup, RasterJob, Varyings, background, texel, transform_vertex};
use mirage_core::Rgba;
use mirage_cpu::raster::{Cull, Fragment, STANDARD_4X, SetupTriangle, setup};
use mirage_cpu::{CpuNode, CpuPass};
use mirage_graph::{NodeError, Plan, Step};
use rayon::prelude::*;

/// Rows per band: bands are the unit of parallel work and of binning.
const BAND_ROWS: u32 = 16;
/// Triangles per setup task.
const SETUP_CHUNK: usize = 2048;

struct RasterCpu {
    job: RasterJob,
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(RasterCpu { job: RasterJob::raster(step, plan)? }))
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
        let job = &self.job;
        let frame = FrameSetup::new(job, pass.subframe);
        let scene = &job.scene;
        let live: [bool; 8] = std::array::from_fn(|i| pass.step.is_live(i));
        draw(job, &frame, pass.outputs, &background(frame.far), |_| 0.0, |f, v, hit| {
            let object = &scene.objects[hit.object];
            let material = &scene.materials[object.material];
            texel(v, f.depth, f.front_facing, hit.handedness, material, object.material, hit.object, &frame.eye_from_world, &live)
        });
        Ok(())
    }
}

/// Which object a fragment belongs to.
pub(crate) struct Hit {
    /// Index into `Scene::objects`.
    pub object: usize,
    /// Tangent handedness of the triangle's first vertex (the provoking vertex on a GPU).
    pub handedness: f32,
}

/// Rasterises the job's objects into `outputs` (N images, cleared to `clear`; an empty image is
/// a culled output and is skipped): `extra` gives each vertex one more value to interpolate,
/// `shade` turns a fragment into N texels.
pub(crate) fn draw<const N: usize>(
    job: &RasterJob,
    frame: &FrameSetup,
    outputs: &mut [mirage_core::RgbaImage],
    clear: &[Rgba; N],
    extra: impl Fn(&Varyings) -> f32 + Sync,
    shade: impl Fn(&Fragment, &Varyings, &Hit) -> [Rgba; N] + Sync,
) {
    let (w, h) = job.size;
        // Vertex stage, per object; then triangle setup in chunks, in parallel, kept in
        // submission order (the depth test breaks ties by order, as on a GPU).
        let varyings: Vec<(Vec<Varyings>, Vec<f32>)> = frame
            .objects
            .par_iter()
            .map(|o| {
                let mesh = &job.scene.objects[o.object].mesh;
                let vs = (0..mesh.positions.len())
                    .map(|i| {
                        let mut v = transform_vertex(frame, o, mesh.positions[i], mesh.normals[i], mesh.tangents[i], mesh.uvs[i]).1;
                        v.extra = extra(&v);
                        v
                    })
                    .collect();
                let hand = mesh.tangents.iter().map(|t| if t.w < 0.0 { -1.0 } else { 1.0 }).collect();
                (vs, hand)
            })
            .collect();
        let chunks: Vec<(usize, usize)> = frame
            .objects
            .iter()
            .enumerate()
            .flat_map(|(oi, o)| {
                let n = job.scene.objects[o.object].mesh.triangle_count();
                (0..n).step_by(SETUP_CHUNK).map(move |start| (oi, start))
            })
            .collect();
        // Kept per setup chunk, each binned as it is set up (in parallel): each band keeps the
        // triangles that touch it, and chunks in order keep submission order. Flattening would
        // copy every set-up triangle once more, serially.
        let bands = h.div_ceil(BAND_ROWS) as usize;
        let triangles: Vec<(Vec<Triangle>, Vec<Vec<u32>>)> = chunks
            .par_iter()
            .map(|&(oi, start)| {
                let o = &frame.objects[oi];
                let mesh = &job.scene.objects[o.object].mesh;
                let cull = if o.cull_back { Cull::Back } else { Cull::None };
                let mut out = Vec::new();
                let mut scratch = Vec::new();
                let end = (start + SETUP_CHUNK).min(mesh.triangle_count());
                for t in mesh.indices[start * 3..end * 3].chunks_exact(3) {
                    let tri = [t[0] as usize, t[1] as usize, t[2] as usize];
                    let clip = tri.map(|i| frame.clip_from_world * varyings[oi].0[i].position.extend(1.0));
                    setup(clip, (w, h), cull, &mut scratch);
                    out.extend(scratch.drain(..).map(|setup| Triangle { setup, object: oi, vertices: tri }));
                }
                let mut bins: Vec<Vec<u32>> = vec![Vec::new(); bands];
                for (i, t) in out.iter().enumerate() {
                    let (y0, y1) = (t.setup.bounds[1] / BAND_ROWS, (t.setup.bounds[3] - 1) / BAND_ROWS);
                    for bin in &mut bins[y0 as usize..=y1 as usize] {
                        bin.push(i as u32);
                    }
                }
                (out, bins)
            })
            .collect();

        // One band of every output image per task.
        let band_len = (w * BAND_ROWS) as usize;
        let mut per_band: Vec<Vec<Option<&mut [Rgba]>>> = (0..bands).map(|_| Vec::with_capacity(8)).collect();
        for out in outputs.iter_mut() {
            if out.pixels().is_empty() {
                per_band.iter_mut().for_each(|b| b.push(None));
                continue;
            }
            for (b, chunk) in out.pixels_mut().chunks_mut(band_len).enumerate() {
                per_band[b].push(Some(chunk));
            }
        }
        per_band.into_par_iter().enumerate().for_each(|(band, mut outs)| {
            let bin = triangles.iter().flat_map(|(chunk, bins)| bins[band].iter().map(move |&i| &chunk[i as usize]));
            let y0 = band as u32 * BAND_ROWS;
            let rows = BAND_ROWS.min(h - y0);
            let pixels = (rows * w) as usize;
            let rect = [0, y0, w, y0 + rows];
            if job.samples == 4 {
                // Four samples a pixel: depth and texels per sample, averaged at the end.
                let mut depth = vec![1.0f32; pixels * 4];
                let mut texels: Vec<[Rgba; N]> = vec![*clear; pixels * 4];
                for t in bin {
                    let (vs, hand) = &varyings[t.object];
                    let hit = Hit { object: frame.objects[t.object].object, handedness: hand[t.vertices[0]] };
                    t.setup.scan_multisample(rect, &STANDARD_4X, |m| {
                        let i = ((m.y - y0) * w + m.x) as usize;
                        let mut value = None;
                        for s in 0..4 {
                            if m.mask & (1 << s) != 0 && m.depth[s] < depth[i * 4 + s] {
                                depth[i * 4 + s] = m.depth[s];
                                let f = Fragment { x: m.x, y: m.y, depth: m.depth[s], bary: m.bary, front_facing: m.front_facing };
                                // Shaded once per pixel and triangle, as MSAA does (depth aside).
                                let v = *value.get_or_insert_with(|| (interpolate(vs, t.vertices, m.bary), f));
                                texels[i * 4 + s] = shade(&Fragment { depth: m.depth[s], ..v.1 }, &v.0, &hit);
                            }
                        }
                    });
                }
                for (i, px) in texels.chunks_exact(4).enumerate() {
                    for (o, out) in outs.iter_mut().enumerate() {
                        if let Some(out) = out {
                            out[i] = std::array::from_fn(|c| (px[0][o][c] + px[1][o][c] + px[2][o][c] + px[3][o][c]) * 0.25);
                        }
                    }
                }
                return;
            }
            for (out, value) in outs.iter_mut().zip(clear) {
                if let Some(out) = out {
                    out.fill(*value);
                }
            }
            let mut depth = vec![1.0f32; pixels];
            for t in bin {
                let (vs, hand) = &varyings[t.object];
                let hit = Hit { object: frame.objects[t.object].object, handedness: hand[t.vertices[0]] };
                t.setup.scan(rect, |f| {
                    let i = ((f.y - y0) * w + f.x) as usize;
                    if !(f.depth < depth[i]) {
                        return;
                    }
                    depth[i] = f.depth;
                    let v = interpolate(vs, t.vertices, f.bary);
                    for (out, value) in outs.iter_mut().zip(shade(&f, &v, &hit)) {
                        if let Some(out) = out {
                            out[i] = value;
                        }
                    }
                });
            }
        });
}

/// A triangle's vertex attributes blended by barycentric weights.
fn interpolate(vs: &[Varyings], vertices: [usize; 3], bary: [f32; 3]) -> Varyings {
    let [a, b, c] = vertices.map(|i| &vs[i]);
    let [l0, l1, l2] = bary;
    let mix3 = |p: glam::Vec3, q: glam::Vec3, r: glam::Vec3| p * l0 + q * l1 + r * l2;
    Varyings {
        position: mix3(a.position, b.position, c.position),
        normal: mix3(a.normal, b.normal, c.normal),
        tangent: mix3(a.tangent, b.tangent, c.tangent),
        bitangent: mix3(a.bitangent, b.bitangent, c.bitangent),
        uv: a.uv * l0 + b.uv * l1 + c.uv * l2,
        extra: a.extra * l0 + b.extra * l1 + c.extra * l2,
    }
}
