// fog.wgsl: mirage_core::fog::{fog_factor, apply_fog} and FogSettings::pixel.
//
// The pixel library (everything above the end marker) reads its parameters from the uniform
// `fog`, which a fused pass (mirage-gpu's fused.rs) declares in its own bind group and the
// standalone pass below in group 0; both call the same functions. (A uniform passed by value
// would be copied per pixel: for Shade's sixteen lights that doubled the pass's time.)

// @pixel-library fog
struct FogParams {
    // rgb: fog colour; a unused.
    color: vec4<f32>,
    // Linear: (start, end); Exp, Exp2: (density, 0).
    p0: f32,
    p1: f32,
    _pad0: f32,
    _pad1: f32,
}

// Set per node when its pipeline is made (branches on them compile away):
// 0 Linear, 1 Exp, 2 Exp2 (FogMode::index).
override fog_mode: u32 = 2u;
// bit 0: radial distance; bit 1: empty pixels become the fog colour.
override fog_flags: u32 = 0u;

fn fog_factor(d: f32) -> f32 {
    var f: f32;
    if fog_mode == 0u {
        f = (fog.p1 - d) / (fog.p1 - fog.p0);
    } else if fog_mode == 1u {
        f = exp(-fog.p0 * d);
    } else {
        let x = fog.p0 * d;
        f = exp(-x * x);
    }
    // NaN means no usable distance: no fog (as the CPU does).
    if f != f {
        return 1.0;
    }
    return clamp(f, 0.0, 1.0);
}

fn fog_apply(c: vec4<f32>, depth: vec4<f32>, f: f32) -> vec4<f32> {
    if depth.a <= 0.0 {
        if (fog_flags & 2u) != 0u {
            return vec4<f32>(fog.color.rgb, 1.0);
        }
        return c;
    }
    let k = (1.0 - f) * c.a;
    return vec4<f32>(c.rgb * f + fog.color.rgb * k, c.a);
}

fn fog_distance(depth: vec4<f32>) -> f32 {
    if (fog_flags & 1u) != 0u {
        return depth.b;
    }
    return depth.g;
}

// FogSettings::pixel without a per-vertex factor: the node's pixel function (its inputs as
// declared; `factor` is unconnected where it is used).
fn fog_pixel(px: vec2<i32>, color: vec4<f32>, depth: vec4<f32>, factor: vec4<f32>) -> vec4<f32> {
    return fog_apply(color, depth, fog_factor(fog_distance(depth)));
}

// @end-pixel-library

@group(0) @binding(0) var<uniform> fog: FogParams;
@group(0) @binding(1) var color_in: texture_2d<f32>;
@group(0) @binding(2) var depth_in: texture_2d<f32>;
@group(0) @binding(3) var factor_in: texture_2d<f32>;

@fragment
fn fs_fog(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = pixel_of(position);
    return round_to(TARGET_FORMAT_0, fog_pixel(p, textureLoad(color_in, p, 0), textureLoad(depth_in, p, 0), vec4<f32>(0.0)));
}

// With per-vertex factors from a VertexFog (r channel).
@fragment
fn fs_fog_factor(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = pixel_of(position);
    return round_to(TARGET_FORMAT_0, fog_apply(textureLoad(color_in, p, 0), textureLoad(depth_in, p, 0), textureLoad(factor_in, p, 0).r));
}
