// shade.wgsl: `Shade` (crates/mirage-nodes/src/shade): ShadeSettings::shade and irradiance,
// over the G-buffer textures of a Raster (inputs: depth, position, normal, albedo, material). The pixel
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
    // The camera's position: the eye of the specular models.
    eye: vec4<f32>,
    lights: array<ShadeLight, 16>,
}

// Set per node when its pipeline is made (the branches on it compile away): the model, 0 unlit,
// 1 Lambert, 2 Phong, 3 Blinn-Phong.
override shade_model: u32 = 1u;

// mirage_core::shading::lambert: max(0, n · l), with glam's dot order.
fn shade_lambert(n: vec3<f32>, l: vec3<f32>) -> f32 {
    return max(n.x * l.x + n.y * l.y + n.z * l.z, 0.0);
}

// mirage_core::shading::specular_power: 0^0 = 1, x ≤ 0 gives 0 (WGSL's pow is undefined there).
fn shade_power(x: f32, s: f32) -> f32 {
    if s == 0.0 {
        return 1.0;
    }
    if !(x > 0.0) {
        return 0.0;
    }
    return pow(x, s);
}

// mirage_core::shading::phong and blinn_phong (shade_model 2 and 3), 0 where n·l ≤ 0.
fn shade_specular(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, shininess: f32) -> f32 {
    let nl = n.x * l.x + n.y * l.y + n.z * l.z;
    if !(nl > 0.0) {
        return 0.0;
    }
    if shade_model == 2u {
        let r = n * (2.0 * nl) - l;
        return shade_power(r.x * v.x + r.y * v.y + r.z * v.z, shininess);
    }
    let h = normalize_or_zero(l + v);
    return shade_power(n.x * h.x + n.y * h.y + n.z * h.z, shininess);
}

// ShadeSettings::irradiance: the lights in order, with Light::incident's rules; the diffuse sum
// and (specular models) the specular sum.
struct ShadeSums {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
}

fn shade_irradiance(p: vec3<f32>, n: vec3<f32>, v: vec3<f32>, shininess: f32) -> ShadeSums {
    var sums = ShadeSums(vec3<f32>(0.0), vec3<f32>(0.0));
    for (var i = 0u; i < min(shade_params.light_count, 16u); i++) {
        let light = shade_params.lights[i];
        let radiance = light.b.xyz;
        var l = vec3<f32>(0.0);
        var falloff = 0.0;
        switch u32(light.a.w) {
            case 0u: {
                l = light.a.xyz;
                falloff = 1.0;
            }
            case 1u: {
                let d = light.a.xyz - p;
                let d2 = d.x * d.x + d.y * d.y + d.z * d.z;
                // At the light itself (or absurdly far) a point light adds nothing.
                if d2 > 0.0 && is_finite(d2) {
                    l = d / sqrt(d2);
                    falloff = 1.0 / d2;
                }
            }
            default: {
                sums.diffuse = sums.diffuse + radiance;
                continue;
            }
        }
        if falloff == 0.0 {
            continue;
        }
        sums.diffuse = sums.diffuse + radiance * (shade_lambert(n, l) * falloff);
        if shade_model >= 2u {
            sums.specular = sums.specular + radiance * (shade_specular(n, l, v, shininess) * falloff);
        }
    }
    return sums;
}

// ShadeSettings::shade: coverage (depth.a) below 1, a multisampled edge, lets the background
// show through; the resolved position is divided by the coverage, the normal renormalised.
fn shade_pixel(px: vec2<i32>, depth: vec4<f32>, position: vec4<f32>, normal: vec4<f32>, albedo: vec4<f32>, material: vec4<f32>) -> vec4<f32> {
    let coverage = clamp(depth.w, 0.0, 1.0);
    if coverage <= 0.0 {
        return shade_params.background;
    }
    var lit = albedo;
    if shade_model != 0u {
        let p = position.xyz / coverage;
        let n = normalize_or_zero(normal.xyz);
        let v = normalize_or_zero(shade_params.eye.xyz - p);
        let sums = shade_irradiance(p, n, v, material.w / coverage);
        let e = sums.diffuse;
        var k = vec3<f32>(0.0);
        if shade_model >= 2u {
            k = material.xyz;
        }
        let s = sums.specular;
        lit = vec4<f32>(albedo.x * e.x + k.x * s.x, albedo.y * e.y + k.y * s.y, albedo.z * e.z + k.z * s.z, albedo.w);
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
@group(0) @binding(5) var shade_material: texture_2d<f32>;

@fragment
fn fs_shade(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    let depth = textureLoad(shade_depth, px, 0);
    // Only lit shading reads positions and normals, only the specular models the material
    // (the depth is bound in place of what is not read).
    var position_in = vec4<f32>(0.0);
    var normal_in = vec4<f32>(0.0);
    var material_in = vec4<f32>(0.0);
    if shade_model != 0u {
        position_in = textureLoad(shade_position, px, 0);
        normal_in = textureLoad(shade_normal, px, 0);
    }
    if shade_model >= 2u {
        material_in = textureLoad(shade_material, px, 0);
    }
    return round_to(TARGET_FORMAT_0, shade_pixel(px, depth, position_in, normal_in, textureLoad(shade_albedo, px, 0), material_in));
}
