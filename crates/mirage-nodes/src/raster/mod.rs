//! `Raster`: draws scene objects with a camera into a G-buffer, the same on both backends.
//!
//! Everything both backends need per frame (the camera matrices for this subframe's jitter,
//! lens sample and time, each object's world and normal matrices and culling) comes from
//! [`FrameSetup::new`], and each G-buffer texel from [`texel`]: the CPU rasteriser calls them,
//! `shaders/raster.wgsl` mirrors `texel`.

pub(crate) mod cpu;
pub(crate) mod gpu;

#[cfg(test)]
pub(crate) use gpu::uniform_mirrors;

use crate::NodeKind;
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use mirage_core::{ContextDims, PixelFormat, SubframeContext};
use mirage_graph::types::{Alpha, Transfer};
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Params, Plan, PortType, Step};
use mirage_scene::{Material, Mesh, Mirror, Scene};
use std::sync::Arc;

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new(
        "Raster",
        "Draws scene objects with a camera into a G-buffer (Vulkan rasterisation rules on both backends: pixel centres at +0.5, top-left fill, perspective-correct interpolation, near-plane clipping, depth test LESS, back faces culled unless the material is double-sided). Reads the subframe context: pixel jitter, lens sample, time. A camera reflected in a mirror (the scene camera's `mirror`) draws every object but the mirror, clockwise triangles as front faces, and discards each fragment whose interpolated world position lies behind the mirror's plane (n·p + w < 0, the plane's normal towards the unreflected camera): the view the mirror shows, pixel for pixel at the same size (`PlanarMirror` lays it on the mirror). Pixels no object covers hold 0, except depth (1, far, far, 0). Only the outputs something reads are computed and stored (a pipeline per set of live outputs on the GPU); the others are culled. Each output is stored in its `<output>_format` (Rgba32Float unless the graph asks for less; a format must keep every channel its readers read, and `samples: 4` needs Rgba32Float).",
    )
    .numbers("reads only the scene (finite by validation; far / near at most 1e7); the CPU rasteriser also leaves out a triangle with a vertex that is not finite")
    .writes_rows()
    .output("depth", PortType::Depth, OutputFormat::Param("depth_format"), "r: NDC depth in [0, 1], g: eye-space depth −z, b: eye distance |p|, a: coverage")
    .output("position", PortType::GBuffer("position"), OutputFormat::Param("position_format"), "world position, a: coverage")
    .output("normal", PortType::GBuffer("normal"), OutputFormat::Param("normal_format"), "unit world normal, towards the viewer on double-sided back faces; a: coverage")
    .output("tangent", PortType::GBuffer("tangent"), OutputFormat::Param("tangent_format"), "world tangent along +u with the length of ∂P/∂u (the procedural shapes' tangents follow ∂P/∂u, so this is ∂P/∂u; an OBJ mesh's is its MikkTSpace tangent's direction), interpolated, not normalised; a: handedness ±1 (the bitangent along +v is a·(n × t))")
    .output("bitangent", PortType::GBuffer("bitangent"), OutputFormat::Param("bitangent_format"), "world ∂P/∂v, interpolated, not normalised; a: coverage")
    .output("uv", PortType::GBuffer("uv"), OutputFormat::Param("uv_format"), "u, v (origin top-left), material index, object index")
    .output(
        "albedo",
        PortType::Color { alpha: Alpha::Premultiplied, transfer: Transfer::Linear },
        OutputFormat::Param("albedo_format"),
        "base colour × texture, premultiplied by base alpha × opacity",
    )
    .output("material", PortType::GBuffer("material"), OutputFormat::Param("material_format"), "specular rgb, shininess")
    .param(ParamSpec::int("samples", 1, 1, 4, "1, or 4 for 4× multisampling at Vulkan's standard sample positions (attributes at the pixel centre, depth per sample, resolved by averaging; coverage becomes the covered fraction)"))
    .check(|p| match p.int("samples") {
        // Samples are resolved by averaging f32 values (a GPU resolve of an 8-bit or f16 target
        // would average samples already rounded, which the CPU does not do).
        Ok(4) => match FORMAT_PARAMS.iter().find(|(name, _)| p.pixel_format_named(name).is_ok_and(|f| f != PixelFormat::Rgba32Float)) {
            Some(&(name, _)) => Err((name, format!("`samples: 4` resolves its samples in f32: `{name}` must be Rgba32Float"))),
            None => Ok(()),
        },
        Ok(1) => Ok(()),
        Ok(n) => Err(("samples", format!("`samples` must be 1 or 4, not {n}"))),
        Err(e) => Err(("samples", e.to_string())),
    });
    let spec = FORMAT_PARAMS.iter().fold(spec, |spec, &(name, doc)| spec.param(ParamSpec::pixel_format_named(name, PixelFormat::Rgba32Float, &PixelFormat::ALL, doc)));
    let spec = scene_params(spec);
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

/// The storage format of each output, in port order. All default to Rgba32Float, which every
/// channel of the G-buffer needs at full precision for the accuracy the tests hold it to; a
/// graph may ask for less (albedo in 8 bits, normals in f16), and validation refuses a format
/// that drops a channel a reader reads.
const FORMAT_PARAMS: [(&str, &str); 8] = [
    ("depth_format", "storage format of `depth`"),
    ("position_format", "storage format of `position`"),
    ("normal_format", "storage format of `normal`"),
    ("tangent_format", "storage format of `tangent`"),
    ("bitangent_format", "storage format of `bitangent`"),
    ("uv_format", "storage format of `uv`"),
    ("albedo_format", "storage format of `albedo`"),
    ("material_format", "storage format of `material`"),
];

pub(crate) fn check_scene(params: &Params, scene: Option<&Scene>) -> Result<(), (&'static str, String)> {
    check_camera(params, scene)?;
    let Some(scene) = scene else { return Ok(()) };
    for name in params.names("objects").map_err(|e| ("objects", e.to_string()))? {
        if scene.object(name).is_none() {
            let names: Vec<&str> = scene.objects.iter().map(|o| o.name.as_str()).collect();
            return Err(("objects", format!("the scene has no object `{name}`; {}", mirage_graph::diagnostic::suggest(name, names))));
        }
    }
    Ok(())
}

/// The graph has a scene, and the scene the `camera` parameter names.
pub(crate) fn check_camera(params: &Params, scene: Option<&Scene>) -> Result<(), (&'static str, String)> {
    let Some(scene) = scene else {
        return Err(("camera", "this node draws the scene, so the graph needs one: add `scene: \"file.ron\"` (or an inline `Scene(...)`) to the graph".into()));
    };
    let camera = params.str("camera").map_err(|e| ("camera", e.to_string()))?;
    if scene.camera(camera).is_none() {
        if scene.cameras.is_empty() {
            return Err(("camera", format!("the scene has no cameras: add `cameras: {{ \"{camera}\": (position: …, look_at: …) }}` to it")));
        }
        let names: Vec<&str> = scene.cameras.iter().map(|c| c.name.as_str()).collect();
        return Err(("camera", format!("the scene has no camera `{camera}`; {}", mirage_graph::diagnostic::suggest(camera, names))));
    }
    Ok(())
}

/// The `camera` and `objects` parameters of every node that draws the scene.
pub(crate) fn scene_params(spec: NodeSpec) -> NodeSpec {
    spec.param(ParamSpec::string("camera", Some("main"), "the scene camera to draw with"))
        .param(ParamSpec::names("objects", "objects to draw, in order; empty: every opaque object (opacity 1)"))
        .reads(ContextDims::JITTER.union(ContextDims::LENS).union(ContextDims::TIME))
        .scene_check(check_scene)
}

/// `scene_params` of a node that computes its output per vertex (VertexFog, SphereTexgen): its
/// fragments carry no world position to clip at a mirror's plane, so a reflected camera is refused.
pub(crate) fn per_vertex_scene_params(spec: NodeSpec) -> NodeSpec {
    scene_params(spec).scene_check(check_per_vertex_scene)
}

/// The scene check of `per_vertex_scene_params`.
pub(crate) fn check_per_vertex_scene(params: &Params, scene: Option<&Scene>) -> Result<(), (&'static str, String)> {
    check_scene(params, scene)?;
    let camera = params.str("camera").ok().and_then(|c| scene?.camera(c));
    match camera.and_then(|c| c.mirror) {
        Some(_) => Err(("camera", "this camera is reflected in a mirror, and a per-vertex node does not clip at the mirror's plane: draw the mirror's view with `Raster`".into())),
        None => Ok(()),
    }
}

/// What a Raster step draws: resolved once per execution.
#[derive(Clone)]
pub(crate) struct RasterJob {
    pub scene: Arc<Scene>,
    pub camera: usize,
    pub objects: Vec<usize>,
    pub size: (u32, u32),
    /// 1, or 4 for multisampling.
    pub samples: u32,
}

impl RasterJob {
    /// The job of a `Raster` step, at its `samples`.
    pub fn raster(step: &Step, plan: &Plan) -> Result<Self, NodeError> {
        let samples = step.params.int("samples").map_err(|e| NodeError::param(&step.node, e))?;
        Self::new(step, plan, samples as u32)
    }

    /// The job of any node that draws the scene (`scene_params`), at `samples` per pixel.
    pub fn new(step: &Step, plan: &Plan, samples: u32) -> Result<Self, NodeError> {
        let scene = plan.scene.clone().ok_or_else(|| NodeError::internal(&step.node, "no scene (validation should have caught this)"))?;
        let camera_name = step.params.str("camera").map_err(|e| NodeError::param(&step.node, e))?;
        let camera = scene.camera_index(camera_name).ok_or_else(|| NodeError::internal(&step.node, format!("no camera `{camera_name}`")))?;
        let names = step.params.names("objects").map_err(|e| NodeError::param(&step.node, e))?;
        let mut objects: Vec<usize> = if names.is_empty() {
            (0..scene.objects.len()).filter(|&i| scene.material_of(&scene.objects[i]).is_none_or(|m| m.opacity >= 1.0)).collect()
        } else {
            names.iter().filter_map(|n| scene.object_index(n)).collect()
        };
        // A mirror does not see itself (it lies in the plane its view is clipped at).
        if let Some(m) = scene.cameras[camera].mirror {
            objects.retain(|&i| i != m.object);
        }
        Ok(Self { scene, camera, objects, size: plan.size, samples })
    }

    /// The job of a node that draws the translucent objects: as [`RasterJob::new`], single
    /// sampled, but by default every object whose material's opacity is below 1, in scene order.
    pub fn translucent(step: &Step, plan: &Plan) -> Result<Self, NodeError> {
        let mut job = Self::new(step, plan, 1)?;
        if step.params.names("objects").map_err(|e| NodeError::param(&step.node, e))?.is_empty() {
            let scene = &job.scene;
            let mirror = scene.cameras[job.camera].mirror.map(|m| m.object);
            job.objects = (0..scene.objects.len()).filter(|&i| Some(i) != mirror && scene.material_of(&scene.objects[i]).is_some_and(|m| m.opacity < 1.0)).collect();
        }
        Ok(job)
    }

    /// Whether the camera is reflected in a mirror (its front faces wind clockwise).
    pub fn mirrored(&self) -> bool {
        self.scene.cameras[self.camera].mirror.is_some()
    }
}

/// One object's transforms for one subframe.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ObjectFrame {
    pub object: usize,
    pub world: Mat4,
    pub normal: Mat3,
    pub cull_back: bool,
}

/// Points whose convex hull holds `mesh`, for [`FrameSetup::pixel_bounds`]: its vertices, as
/// tight as a hull can be, up to [`HULL_VERTICES`] of them; beyond, the corners of its bounding
/// box (projecting every vertex of a large mesh each subframe would cost the CPU what the
/// bounds save the GPU).
pub(crate) fn hull_points(mesh: &Mesh) -> Vec<Vec3> {
    if mesh.positions.len() <= HULL_VERTICES {
        return mesh.positions.clone();
    }
    let Some((a, b)) = mesh.bounds() else { return Vec::new() };
    (0..8).map(|c| Vec3::new(if c & 1 == 0 { a.x } else { b.x }, if c & 2 == 0 { a.y } else { b.y }, if c & 4 == 0 { a.z } else { b.z })).collect()
}

pub(crate) const HULL_VERTICES: usize = 1 << 16;

/// Whether scene object `object` is drawn with its back faces culled: unless its material is
/// double-sided (the one rule for both backends and every pipeline variant).
pub(crate) fn culls_back(scene: &Scene, object: usize) -> bool {
    !scene.material_of(&scene.objects[object]).is_some_and(|m| m.double_sided)
}

/// The matrices of one subframe.
#[derive(Clone, Debug)]
pub(crate) struct FrameSetup {
    pub clip_from_world: Mat4,
    /// World → eye of the pinhole camera (no lens shift or shear), for eye depth and distance.
    pub eye_from_world: Mat4,
    pub far: f32,
    pub objects: Vec<ObjectFrame>,
    /// The mirror the camera is reflected in: fragments behind its plane are discarded, and
    /// front faces wind clockwise.
    pub mirror: Option<Mirror>,
}

impl FrameSetup {
    pub fn new(job: &RasterJob, ctx: &SubframeContext) -> Self {
        let camera = &job.scene.cameras[job.camera];
        let (w, h) = (job.size.0 as f32, job.size.1 as f32);
        // Jitter is where in the pixel to sample (pixels from its centre, y down the image):
        // sampling at centre + j is drawing the image moved by −j. NDC y is up.
        let jitter_ndc = Vec2::new(-2.0 * ctx.jitter.x / w, 2.0 * ctx.jitter.y / h);
        let objects = job
            .objects
            .iter()
            .map(|&i| {
                let o = &job.scene.objects[i];
                ObjectFrame { object: i, world: o.world_matrix(ctx.time), normal: o.normal_matrix(ctx.time), cull_back: culls_back(&job.scene, i) }
            })
            .collect();
        FrameSetup {
            clip_from_world: camera.clip_from_world(w / h, jitter_ndc, ctx.lens),
            eye_from_world: camera.view_matrix(),
            far: camera.far,
            objects,
            mirror: camera.mirror,
        }
    }

    /// The pixels of a `size` image a fragment of the objects can land on, as `[x0, y0, x1, y1)`
    /// (y down), from points whose hull holds each object (`hulls`, in `objects`' order; see
    /// [`hull_points`]): the hull of their projections, a pixel wider on every side than the
    /// pixel centres it holds (points in front of the eye project into the hull of their images;
    /// clipping only takes away). `None` where that cannot be said: a point at or behind the eye
    /// plane, or not a finite number.
    pub fn pixel_bounds(&self, hulls: &[Vec<Vec3>], (w, h): (u32, u32)) -> Option<[u32; 4]> {
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for (o, points) in self.objects.iter().zip(hulls) {
            let clip_from_local = self.clip_from_world * o.world;
            for p in points {
                let c = clip_from_local * p.extend(1.0);
                if !(c.w > 0.0) || !c.is_finite() {
                    return None;
                }
                // NDC y is up, pixel rows go down.
                let pixel = Vec2::new((c.x / c.w + 1.0) * 0.5 * w as f32, (1.0 - c.y / c.w) * 0.5 * h as f32);
                (lo, hi) = (lo.min(pixel), hi.max(pixel));
            }
        }
        if lo.x > hi.x {
            return Some([0; 4]);
        }
        let size = Vec2::new(w as f32, h as f32);
        let (lo, hi) = ((lo.floor() - 1.0).clamp(Vec2::ZERO, size), (hi.ceil() + 1.0).clamp(Vec2::ZERO, size));
        Some([lo.x as u32, lo.y as u32, hi.x as u32, hi.y as u32])
    }

    /// Whether a fragment at world position `p` is discarded: it lies behind the mirror
    /// (mirrored by `raster_clipped` in WGSL, in the same order of operations).
    #[inline(always)]
    pub fn clipped(&self, p: Vec3) -> bool {
        self.mirror.is_some_and(|m| m.distance(p) < 0.0)
    }

    /// The clip plane as `RasterFrame` holds it: one no point is behind without a mirror.
    pub fn clip_plane(&self) -> Vec4 {
        self.mirror.map_or(Vec4::W, |m| m.plane)
    }
}

/// The interpolated vertex attributes at one fragment (world space).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Varyings {
    pub position: Vec3,
    pub normal: Vec3,
    pub tangent: Vec3,
    pub bitangent: Vec3,
    pub uv: Vec2,
    /// Values computed per vertex and interpolated (per-vertex fog's factor in x; per-vertex
    /// sphere mapping's s, t; Gouraud shading's colour).
    pub extra: Vec4,
}

/// The live G-buffer texels of one covered fragment (mirrored by `fs_raster` in WGSL), each
/// handed to `store` as it is computed: inlined into the rasteriser's span loop, they go
/// straight to the band buffers (returned as an array of all eight, they were zeroed, built
/// and copied on every fragment).
#[inline(always)]
pub(crate) fn texel(
    v: &Varyings,
    ndc_depth: f32,
    front_facing: bool,
    handedness: f32,
    material: &Material,
    material_index: usize,
    object_index: usize,
    eye_from_world: &Mat4,
    live: &[bool; 8],
    depth_channels: u8,
    mut store: impl FnMut(usize, [f32; 4]),
) {
    // Only the live outputs are evaluated and handed to `store` (output index, texel): an unlit,
    // fogged scene pays for depth and albedo, not for normals, frames and texture coordinates.
    // Of depth, the eye-space point only when something reads eye z or distance (the rest 0).
    if live[0] {
        store(0, depth_texel(ndc_depth, v.position, eye_from_world, depth_channels));
    }
    if live[1] {
        store(1, [v.position.x, v.position.y, v.position.z, 1.0]);
    }
    if live[2] {
        // Back faces of double-sided materials are shaded from the side the viewer sees.
        let facing = if front_facing { 1.0 } else { -1.0 };
        let n = v.normal.normalize_or_zero() * facing;
        store(2, [n.x, n.y, n.z, 1.0]);
    }
    if live[3] {
        let t = v.tangent;
        store(3, [t.x, t.y, t.z, handedness]);
    }
    if live[4] {
        let b = v.bitangent;
        store(4, [b.x, b.y, b.z, 1.0]);
    }
    if live[5] {
        store(5, [v.uv.x, v.uv.y, material_index as f32, object_index as f32]);
    }
    if live[6] {
        let tex = material.texture.as_ref().map_or([1.0; 4], |t| t.bilinear_repeat(v.uv.x, v.uv.y));
        let k = material.base_color.w * material.opacity;
        let c = material.base_color;
        store(6, [c.x * tex[0] * k, c.y * tex[1] * k, c.z * tex[2] * k, k * tex[3]]);
    }
    if live[7] {
        store(7, [material.specular.x, material.specular.y, material.specular.z, material.shininess]);
    }
}

/// Depth's texel at a fragment of world position `position`: NDC depth, eye z and the distance
/// to the eye where `channels` reads them (else 0), coverage 1. The eye-space point on scalars,
/// in the order of glam's `Mat4::transform_point3` and `Vec3::length` (the bits they give), so
/// that a loop over a span's fragments vectorises.
#[inline(always)]
pub(crate) fn depth_texel(ndc_depth: f32, position: Vec3, eye_from_world: &Mat4, channels: u8) -> [f32; 4] {
    if channels & 0b0110 == 0 {
        return [ndc_depth, 0.0, 0.0, 1.0];
    }
    let m = eye_from_world;
    let eye = |r: usize| m.w_axis[r] + (m.z_axis[r] * position.z + (m.y_axis[r] * position.y + m.x_axis[r] * position.x));
    let z = eye(2);
    let distance = if channels & 0b0100 != 0 {
        let (x, y) = (eye(0), eye(1));
        (x * x + y * y + z * z).sqrt()
    } else {
        0.0
    };
    [ndc_depth, -z, distance, 1.0]
}

/// What uncovered pixels hold.
pub(crate) fn background(far: f32) -> [[f32; 4]; 8] {
    let mut t = [[0.0; 4]; 8];
    t[0] = [1.0, far, far, 0.0];
    t
}

/// Vertex `i`'s tangent as both backends' vertex stages read it: the unit tangent times
/// |∂P/∂u| (so the bump formula gets the surface's own scale), w the handedness.
pub(crate) fn tangent_vector(mesh: &Mesh, i: usize) -> Vec4 {
    let t = mesh.tangents.get(i).copied().unwrap_or_default();
    let scale = mesh.dpdu.get(i).map_or(0.0, |d| d.length());
    (t.truncate() * scale).extend(t.w)
}

/// World-space vertex attributes of one object for one subframe (shared by both backends'
/// vertex stages: the CPU runs it, `vs_raster` mirrors it). The tangent (from
/// [`tangent_vector`]) and ∂P/∂v are transformed as vectors and keep their lengths.
pub(crate) fn transform_vertex(frame: &FrameSetup, o: &ObjectFrame, position: Vec3, normal: Vec3, tangent: Vec4, dpdv: Vec3, uv: Vec2) -> (Vec4, Varyings) {
    let world = o.world.transform_point3(position);
    let n = (o.normal * normal).normalize_or_zero();
    let t = o.world.transform_vector3(tangent.truncate());
    let b = o.world.transform_vector3(dpdv);
    let clip = frame.clip_from_world * world.extend(1.0);
    (clip, Varyings { position: world, normal: n, tangent: t, bitangent: b, uv, extra: Vec4::ZERO })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_texel_is_glams_eye_point_bit_for_bit() {
        let eye_from_world = Mat4::look_at_rh(Vec3::new(0.3, 1.7, 2.9), Vec3::new(-0.4, -1.0, -3.0), Vec3::Y) * Mat4::from_scale(Vec3::splat(1.25));
        let mut p = Vec3::new(0.1, -1.0, -0.5);
        for i in 0..1000 {
            // Points spread over a few units, with every bit of the mantissa in play.
            p = Vec3::new((p.x * 1.618 + 0.37).fract() * 9.0 - 4.5, (p.y * 2.414 + 0.11).fract() * 3.0 - 1.0, (p.z * 1.732 + 0.53).fract() * -50.0);
            let eye = eye_from_world.transform_point3(p);
            let d = i as f32 / 1000.0;
            assert_eq!(depth_texel(d, p, &eye_from_world, 0b0111).map(f32::to_bits), [d, -eye.z, eye.length(), 1.0].map(f32::to_bits), "{p}");
            assert_eq!(depth_texel(d, p, &eye_from_world, 0b0011).map(f32::to_bits), [d, -eye.z, 0.0, 1.0].map(f32::to_bits), "{p}");
            assert_eq!(depth_texel(d, p, &eye_from_world, 0b0001), [d, 0.0, 0.0, 1.0]);
        }
    }

    use glam::UVec2;

    /// A frame of one object `world` seen by a 60° camera at the origin looking down −z.
    fn frame_of(world: Mat4, size: (u32, u32), jitter: Vec2) -> FrameSetup {
        let projection = Mat4::perspective_rh(60f32.to_radians(), size.0 as f32 / size.1 as f32, 0.1, 50.0);
        let shift = Mat4::from_translation(Vec3::new(-2.0 * jitter.x / size.0 as f32, 2.0 * jitter.y / size.1 as f32, 0.0));
        FrameSetup {
            clip_from_world: shift * projection,
            eye_from_world: Mat4::IDENTITY,
            far: 50.0,
            objects: vec![ObjectFrame { object: 0, world, normal: Mat3::IDENTITY, cull_back: true }],
            mirror: None,
        }
    }

    #[test]
    fn pixel_bounds_hold_every_pixel_centre_a_triangle_covers_and_little_more() {
        let size = (96, 64);
        let meshes = [Mesh::sphere(1.0, 24, 12), Mesh::cube(1.5), Mesh::torus(1.0, 0.3, 20, 10)];
        let places = [Vec3::new(0.0, 0.0, -4.0), Vec3::new(1.9, -0.7, -3.0), Vec3::new(-2.5, 1.2, -5.0), Vec3::new(0.3, 0.2, -1.6)];
        for mesh in &meshes {
            let hull = vec![hull_points(mesh)];
            for (k, &at) in places.iter().enumerate() {
                let world = Mat4::from_translation(at) * Mat4::from_rotation_y(0.7 * k as f32) * Mat4::from_rotation_x(0.4);
                let frame = frame_of(world, size, Vec2::new(0.37, -0.41));
                let [x0, y0, x1, y1] = frame.pixel_bounds(&hull, size).expect("in front of the eye");
                // Independently: pixel centres inside a projected triangle, by edge functions.
                let project = |p: Vec3| {
                    let c = frame.clip_from_world * world * p.extend(1.0);
                    Vec2::new((c.x / c.w + 1.0) * 0.5 * size.0 as f32, (1.0 - c.y / c.w) * 0.5 * size.1 as f32)
                };
                let (mut lo, mut hi) = (UVec2::MAX, UVec2::ZERO);
                for t in mesh.triangles() {
                    let [a, b, c] = t.map(|i| project(mesh.positions[i]));
                    let edge = |p: Vec2, q: Vec2, x: Vec2| (q - p).perp_dot(x - p);
                    for y in 0..size.1 {
                        for x in 0..size.0 {
                            let centre = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                            let e = [edge(a, b, centre), edge(b, c, centre), edge(c, a, centre)];
                            if e.iter().all(|&v| v >= 0.0) || e.iter().all(|&v| v <= 0.0) {
                                assert!(x >= x0 && x < x1 && y >= y0 && y < y1, "pixel ({x}, {y}) outside [{x0}, {x1}) × [{y0}, {y1})");
                                (lo, hi) = (lo.min(UVec2::new(x, y)), hi.max(UVec2::new(x, y)));
                            }
                        }
                    }
                }
                // Tight: at most two pixels past the covered ones on each side (or the image's edge).
                assert!(lo.x <= x0 + 2 && lo.y <= y0 + 2 && hi.x + 3 >= x1 && hi.y + 3 >= y1, "[{x0}, {x1}) × [{y0}, {y1}) around {lo}..={hi}");
            }
        }
    }

    #[test]
    fn pixel_bounds_are_unknown_for_an_object_reaching_behind_the_eye() {
        let frame = frame_of(Mat4::from_translation(Vec3::new(0.0, 0.0, -0.5)), (32, 32), Vec2::ZERO);
        assert_eq!(frame.pixel_bounds(&[hull_points(&Mesh::sphere(1.0, 8, 4))], (32, 32)), None);
        // Nothing to draw: no pixel.
        assert_eq!(frame.pixel_bounds(&[Vec::new()], (32, 32)), Some([0; 4]));
    }
}
