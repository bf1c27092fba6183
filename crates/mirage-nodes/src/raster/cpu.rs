//! The CPU rasteriser: transform, clip and set up every triangle, bin them into bands of
//! rows, then scan the bands in parallel, each with its own slice of the depth buffer.

use super::{FrameSetup, RasterJob, Varyings, background, texel, transform_vertex};
use mirage_core::Rgba;
use mirage_cpu::raster::{Cull, Fragment, SetupTriangle, setup};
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
    Ok(Box::new(RasterCpu { job: RasterJob::new(step, plan)? }))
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
        draw(job, &frame, pass.outputs, &background(frame.far), |_| 0.0, |f, v, hit| {
            let object = &scene.objects[hit.object];
            let material = &scene.materials[object.material];
            texel(v, f.depth, f.front_facing, hit.handedness, material, object.material, hit.object, &frame.eye_from_world)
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

/// Rasterises the job's objects into `outputs` (N images, cleared to `clear`): `extra` gives
/// each vertex one more value to interpolate, `shade` turns a fragment into N texels.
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
        let triangles: Vec<Triangle> = chunks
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
                out
            })
            .flatten()
            .collect();

        // Binning: each band keeps the triangles that touch it, in submission order.
        let bands = h.div_ceil(BAND_ROWS) as usize;
        let mut bins: Vec<Vec<u32>> = vec![Vec::new(); bands];
        for (i, t) in triangles.iter().enumerate() {
            let (y0, y1) = (t.setup.bounds[1] / BAND_ROWS, (t.setup.bounds[3] - 1) / BAND_ROWS);
            for bin in &mut bins[y0 as usize..=y1 as usize] {
                bin.push(i as u32);
            }
        }

        // One band of every output image per task.
        let band_len = (w * BAND_ROWS) as usize;
        let mut per_band: Vec<Vec<&mut [Rgba]>> = (0..bands).map(|_| Vec::with_capacity(8)).collect();
        for out in outputs.iter_mut() {
            for (b, chunk) in out.pixels_mut().chunks_mut(band_len).enumerate() {
                per_band[b].push(chunk);
            }
        }
        per_band.into_par_iter().zip(bins.par_iter()).enumerate().for_each(|(band, (mut outs, bin))| {
            let y0 = band as u32 * BAND_ROWS;
            let rows = (outs[0].len() / w as usize) as u32;
            for (out, value) in outs.iter_mut().zip(clear) {
                out.fill(*value);
            }
            let mut depth = vec![1.0f32; outs[0].len()];
            for &ti in bin {
                let t = &triangles[ti as usize];
                let o = &frame.objects[t.object];
                let (vs, hand) = &varyings[t.object];
                let hit = Hit { object: o.object, handedness: hand[t.vertices[0]] };
                let [a, b, c] = t.vertices.map(|i| &vs[i]);
                t.setup.scan([0, y0, w, y0 + rows], |f| {
                    let i = ((f.y - y0) * w + f.x) as usize;
                    if !(f.depth < depth[i]) {
                        return;
                    }
                    depth[i] = f.depth;
                    let [l0, l1, l2] = f.bary;
                    let mix3 = |p: glam::Vec3, q: glam::Vec3, r: glam::Vec3| p * l0 + q * l1 + r * l2;
                    let v = Varyings {
                        position: mix3(a.position, b.position, c.position),
                        normal: mix3(a.normal, b.normal, c.normal),
                        tangent: mix3(a.tangent, b.tangent, c.tangent),
                        bitangent: mix3(a.bitangent, b.bitangent, c.bitangent),
                        uv: a.uv * l0 + b.uv * l1 + c.uv * l2,
                        extra: a.extra * l0 + b.extra * l1 + c.extra * l2,
                    };
                    for (out, value) in outs.iter_mut().zip(shade(&f, &v, &hit)) {
                        out[i] = value;
                    }
                });
            }
        });
}
