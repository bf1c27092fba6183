// shade.wgsl: `Shade` (crates/mirage-nodes/src/shade): ShadeSettings::shade and irradiance,
// over the G-buffer textures of a Raster (inputs: depth, position, normal, albedo). The pixel
// library above the end marker reads its parameters from `shade_params` (see fog.wgsl).

// @pixel-library shade
// One light as two vec4s. a.w is the kind: 0 directional, 1 point, 2 ambient.
//   directional: a.xyz the unit direction towards the light (−direction)
//   point:       a.xyz the light's position
// b.rgb is the radiance (colour × intensity, computed on the host as Light::radiance does).
struct ShadeLight {
    a: vec4<f32>,
    b: vec4<f32>,
}

struct ShadeParams {
    light_count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    // Premultiplied.
    background: vec4<f32>,
    lights: array<ShadeLight, 16>,
}

// Set per node when its pipeline is made (the branches on it compile away): 1 Lambert, 0 unlit.
override shade_lit: u32 = 1u;

fn shade_is_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

// mirage_core::shading::lambert: max(0, n · l), with glam's dot order.
fn shade_lambert(n: vec3<f32>, l: vec3<f32>) -> f32 {
    return max(n.x * l.x + n.y * l.y + n.z * l.z, 0.0);
}

// ShadeSettings::irradiance: the lights in order, with Light::incident's rules.
fn shade_irradiance(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < min(shade_params.light_count, 16u); i++) {
        let light = shade_params.lights[i];
        let radiance = light.b.xyz;
        switch u32(light.a.w) {
            case 0u: {
                sum = sum + radiance * (shade_lambert(n, light.a.xyz) * 1.0);
            }
            case 1u: {
                let d = light.a.xyz - p;
                let d2 = d.x * d.x + d.y * d.y + d.z * d.z;
                // At the light itself (or absurdly far) a point light adds nothing.
                if d2 > 0.0 && shade_is_finite(d2) {
                    let l = d / sqrt(d2);
                    sum = sum + radiance * (shade_lambert(n, l) * (1.0 / d2));
                }
            }
            default: {
                sum = sum + radiance;
            }
        }
    }
    return sum;
}

// glam's normalize_or_zero (as in raster.wgsl): a resolved (multisampled) normal is not unit.
fn shade_normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    let d = v.x * v.x + v.y * v.y + v.z * v.z;
    if d > 0.0 && shade_is_finite(d) {
        return v * (1.0 / sqrt(d));
    }
    return vec3<f32>(0.0);
}

// ShadeSettings::shade: coverage (depth.a) below 1, a multisampled edge, lets the background
// show through; the resolved position is divided by the coverage, the normal renormalised.
fn shade_pixel(px: vec2<i32>, depth: vec4<f32>, position: vec4<f32>, normal: vec4<f32>, albedo: vec4<f32>) -> vec4<f32> {
    let coverage = clamp(depth.w, 0.0, 1.0);
    if coverage <= 0.0 {
        return shade_params.background;
    }
    var lit = albedo;
    if shade_lit != 0u {
        let p = position.xyz / coverage;
        let n = shade_normalize_or_zero(normal.xyz);
        let e = shade_irradiance(p, n);
        lit = vec4<f32>(albedo.x * e.x, albedo.y * e.y, albedo.z * e.z, albedo.w);
    }
    let k = 1.0 - coverage;
    return lit + shade_params.background * k;
}

// @end-pixel-library

@group(0) @binding(0) var<uniform> shade_params: ShadeParams;
@group(0) @binding(1) var shade_depth: texture_2d<f32>;
@group(0) @binding(2) var shade_position: texture_2d<f32>;
@group(0) @binding(3) var shade_normal: texture_2d<f32>;
@group(0) @binding(4) var shade_albedo: texture_2d<f32>;

@fragment
fn fs_shade(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    let depth = textureLoad(shade_depth, px, 0);
    // Only lit shading reads positions and normals (unlit binds the depth in their place).
    var position_in = vec4<f32>(0.0);
    var normal_in = vec4<f32>(0.0);
    if shade_lit != 0u {
        position_in = textureLoad(shade_position, px, 0);
        normal_in = textureLoad(shade_normal, px, 0);
    }
    return round_to(TARGET_FORMAT_0, shade_pixel(px, depth, position_in, normal_in, textureLoad(shade_albedo, px, 0)));
}
