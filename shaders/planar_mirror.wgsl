// planar_mirror.wgsl: `PlanarMirror` (crates/mirage-nodes/src/mirror), mirroring
// mirage_core::composite::planar_mirror. The pixel library reads its parameters from
// `planar_mirror_params` (see fog.wgsl).

// @pixel-library planar_mirror
struct PlanarMirrorParams {
    // The mirror's object index, and its reflectivity.
    object: f32,
    reflectivity: f32,
    _pad0: f32,
    _pad1: f32,
}

// Rust's f32::round: half away from zero.
fn planar_mirror_round(x: f32) -> f32 {
    return sign(x) * floor(abs(x) + 0.5);
}

fn planar_mirror_pixel(px: vec2<i32>, depth: vec4<f32>, uv: vec4<f32>, color: vec4<f32>, reflection: vec4<f32>) -> vec4<f32> {
    let coverage = clamp(depth.a, 0.0, 1.0);
    if !(coverage > 0.0) || planar_mirror_round(uv.a / coverage) != planar_mirror_params.object {
        return color;
    }
    let w = planar_mirror_params.reflectivity * coverage;
    if w == 0.0 {
        return color;
    }
    // mirage_core::composite::mix.
    return color * (1.0 - w) + reflection * w;
}

// @end-pixel-library

@group(0) @binding(0) var<uniform> planar_mirror_params: PlanarMirrorParams;
@group(0) @binding(1) var planar_mirror_depth: texture_2d<f32>;
@group(0) @binding(2) var planar_mirror_uv: texture_2d<f32>;
@group(0) @binding(3) var planar_mirror_color: texture_2d<f32>;
@group(0) @binding(4) var planar_mirror_reflection: texture_2d<f32>;

@fragment
fn fs_planar_mirror(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    let out = planar_mirror_pixel(
        px,
        textureLoad(planar_mirror_depth, px, 0),
        textureLoad(planar_mirror_uv, px, 0),
        textureLoad(planar_mirror_color, px, 0),
        textureLoad(planar_mirror_reflection, px, 0),
    );
    return round_to(TARGET_FORMAT_0, out);
}
