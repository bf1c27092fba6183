// raster.wgsl: the G-buffer pass of `Raster` (crates/mirage-nodes/src/raster). `vs_raster`
// mirrors `transform_vertex` and `fs_raster` mirrors `texel`, in the same operation order
// (matrix products are written out column by column, as glam evaluates them).
//
// Bindings, all in group 0 (one bind group per drawn object):
//   0  the frame: clip_from_world for this subframe, eye_from_world of the pinhole camera, the
//      plane fragments behind which are discarded (a mirror's; (0, 0, 0, 1) clips nothing)
//   1  the object's slot: world and normal matrices, material parameters, indices
//   2  the material's colour texture (linear, premultiplied), read with textureLoad
// Outputs, in the order of Raster's ports: depth, position, normal, tangent, bitangent, uv,
// albedo, material.

struct RasterFrame {
    clip_from_world: mat4x4<f32>,
    eye_from_world: mat4x4<f32>,
    clip_plane: vec4<f32>,
}

struct RasterObject {
    world: mat4x4<f32>,
    // The columns of the 3×3 normal matrix (padded to vec4).
    normal0: vec4<f32>,
    normal1: vec4<f32>,
    normal2: vec4<f32>,
    // Straight-alpha base colour.
    base_color: vec4<f32>,
    // Specular rgb, shininess.
    material: vec4<f32>,
    // base_color.a × opacity, computed on the host as the CPU computes it.
    k: f32,
    material_index: f32,
    object_index: f32,
    _pad: f32,
}

// Set per pipeline (an object is drawn with the pipeline of its material's mode, so the
// branches compile away): 0 no texture (white), 1 sample `raster_texture`, 2 an empty texture
// (zeros).
override raster_texture_mode: u32 = 0u;

@group(0) @binding(0) var<uniform> raster_frame: RasterFrame;
@group(0) @binding(1) var<uniform> raster_object: RasterObject;
@group(0) @binding(2) var raster_texture: texture_2d<f32>;

struct RasterVertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    // xyz: the unit tangent times |∂P/∂u| (tangent_vector), w: handedness.
    @location(3) tangent: vec4<f32>,
    @location(4) dpdv: vec3<f32>,
}

struct RasterVaryings {
    // Invariant: the two pipelines (back faces culled or not) compute the same depth for the
    // same vertex, so coplanar objects of different materials tie as on the CPU.
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec3<f32>,
    @location(3) bitangent: vec3<f32>,
    @location(4) uv: vec2<f32>,
    // From the provoking vertex, which is a triangle's first vertex in wgpu (Vulkan's default
    // provoking-vertex mode, and WGSL's `flat, first`): the CPU takes vertex 0 of each triangle.
    @location(5) @interpolate(flat, first) handedness: f32,
}

struct GBuffer {
    @location(0) depth: vec4<f32>,
    @location(1) position: vec4<f32>,
    @location(2) normal: vec4<f32>,
    @location(3) tangent: vec4<f32>,
    @location(4) bitangent: vec4<f32>,
    @location(5) uv: vec4<f32>,
    @location(6) albedo: vec4<f32>,
    @location(7) material: vec4<f32>,
}

// glam's Mat4::transform_point3: ((c0·x + c1·y) + c2·z) + c3.
fn raster_point(m: mat4x4<f32>, p: vec3<f32>) -> vec3<f32> {
    return (m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3]).xyz;
}

// clip = C · (world, 1): Mat4 · Vec4 as glam evaluates it (every scene-drawing vertex stage).
fn raster_clip(world: vec3<f32>) -> vec4<f32> {
    let c = raster_frame.clip_from_world;
    return c[0] * world.x + c[1] * world.y + c[2] * world.z + c[3] * 1.0;
}

// The object's unit world normal: Mat3 · normal, normalised (transform_vertex).
fn raster_world_normal(normal: vec3<f32>) -> vec3<f32> {
    let o = raster_object;
    return normalize_or_zero(o.normal0.xyz * normal.x + o.normal1.xyz * normal.y + o.normal2.xyz * normal.z);
}

@vertex
fn vs_raster(v: RasterVertex) -> RasterVaryings {
    let o = raster_object;
    let world = raster_point(o.world, v.position);
    // Mat3 · normal, then Mat4::transform_vector3 of the tangent and ∂P/∂v: ((c0·x + c1·y) + c2·z),
    // lengths kept.
    let n = raster_world_normal(v.normal);
    let t = o.world[0].xyz * v.tangent.x + o.world[1].xyz * v.tangent.y + o.world[2].xyz * v.tangent.z;
    let b = o.world[0].xyz * v.dpdv.x + o.world[1].xyz * v.dpdv.y + o.world[2].xyz * v.dpdv.z;
    var out: RasterVaryings;
    out.clip = raster_clip(world);
    out.position = world;
    out.normal = n;
    out.tangent = t;
    out.bitangent = b;
    out.uv = v.uv;
    out.handedness = select(1.0, -1.0, v.tangent.w < 0.0);
    return out;
}

fn raster_texel(uv: vec2<f32>) -> vec4<f32> {
    switch raster_texture_mode {
        case 1u: {
            return bilinear_repeat(raster_texture, uv);
        }
        case 2u: {
            return vec4<f32>(0.0);
        }
        default: {
            return vec4<f32>(1.0);
        }
    }
}

// FrameSetup::clipped: whether world position p lies behind the clip plane, n·p + w < 0
// (glam's dot order).
fn raster_clipped(p: vec3<f32>) -> bool {
    let c = raster_frame.clip_plane;
    return c.x * p.x + c.y * p.y + c.z * p.z + c.w < 0.0;
}

// The G-buffer values of a fragment: `fs_raster` stores them, a fused pass shades them forward.
// A fragment behind the clip plane is discarded here, so a fused pass clips as the raster does.
fn raster_gbuffer(in: RasterVaryings, front_facing: bool) -> GBuffer {
    if raster_clipped(in.position) {
        discard;
    }
    let o = raster_object;
    let eye = raster_point(raster_frame.eye_from_world, in.position);
    // Back faces of double-sided materials are shaded from the side the viewer sees.
    let facing = select(-1.0, 1.0, front_facing);
    let n = normalize_or_zero(in.normal) * facing;
    let tex = raster_texel(in.uv);
    let k = o.k;
    let c = o.base_color;
    var g: GBuffer;
    // The fragment's depth is the interpolated NDC z the depth test used.
    g.depth = vec4<f32>(in.clip.z, -eye.z, sqrt(eye.x * eye.x + eye.y * eye.y + eye.z * eye.z), 1.0);
    g.position = vec4<f32>(in.position, 1.0);
    g.normal = vec4<f32>(n, 1.0);
    g.tangent = vec4<f32>(in.tangent, in.handedness);
    g.bitangent = vec4<f32>(in.bitangent, 1.0);
    g.uv = vec4<f32>(in.uv, o.material_index, o.object_index);
    g.albedo = vec4<f32>(c.x * tex.x * k, c.y * tex.y * k, c.z * tex.z * k, k * tex.w);
    g.material = o.material;
    return g;
}

// Each output rounded to its target's format as the CPU stores it (common.wgsl's `round_to`).
@fragment
fn fs_raster(in: RasterVaryings, @builtin(front_facing) front_facing: bool) -> GBuffer {
    let g = raster_gbuffer(in, front_facing);
    return GBuffer(
        round_to(TARGET_FORMAT_0, g.depth),
        round_to(TARGET_FORMAT_1, g.position),
        round_to(TARGET_FORMAT_2, g.normal),
        round_to(TARGET_FORMAT_3, g.tangent),
        round_to(TARGET_FORMAT_4, g.bitangent),
        round_to(TARGET_FORMAT_5, g.uv),
        round_to(TARGET_FORMAT_6, g.albedo),
        round_to(TARGET_FORMAT_7, g.material),
    );
}
