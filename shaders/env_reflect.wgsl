// env_reflect.wgsl, compiled after envmap.wgsl, is EnvReflect (mirage_nodes' envmap::reflect,
// ReflectSettings::pixel): r = e − 2(n·e)n looked up in the map, mixed with the colour by
// coverage × reflectivity; the map along the camera's ray where nothing is drawn.

struct EnvReflectParams {
    camera: EnvCamera,
    background: u32,
    material_count: u32,
    // 1: `filter: Trilinear`, over the map's `levels` mip levels packed in an atlas
    // (env_atlas_region) whose level 0 is base_width × base_height (texel_angle: level 0's).
    trilinear: u32,
    levels: u32,
    texel_angle: f32,
    base_width: u32,
    base_height: u32,
    _pad0: u32,
    // Per material index, four to a vec4.
    reflectivity: array<vec4<f32>, 16>,
}

// The map's layout code (ENV_LATLONG …); TARGET_FORMAT_0 (common.wgsl) rounds the result.
override env_layout: u32 = 0u;
// 1: a sphere map looked up at the per-vertex coordinates at binding 7 (SphereTexgen).
override env_texgen: u32 = 0u;
// 1: `reflectivity: Fixed(…)`, every surface's reflectivity[0] (no material index is read).
override env_fixed_reflectivity: u32 = 0u;

@group(0) @binding(0) var<uniform> refl: EnvReflectParams;
@group(0) @binding(1) var refl_depth: texture_2d<f32>;
@group(0) @binding(2) var refl_position: texture_2d<f32>;
@group(0) @binding(3) var refl_normal: texture_2d<f32>;
@group(0) @binding(4) var refl_uv: texture_2d<f32>;
@group(0) @binding(5) var refl_color: texture_2d<f32>;
@group(0) @binding(6) var refl_env: texture_2d<f32>;
@group(0) @binding(7) var refl_texgen: texture_2d<f32>;



// mirage_core::envmap::reflect
fn refl_reflect(e: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let d = n.x * e.x + n.y * e.y + n.z * e.z;
    return e - n * (2.0 * d);
}

// The map itself: all of refl_env, or level 0 of the atlas with `filter: Trilinear`.
fn refl_base() -> EnvRegion {
    if refl.trilinear == 1u {
        return env_atlas_region(vec2<u32>(refl.base_width, refl.base_height), 0u);
    }
    return env_whole(refl_env);
}

fn refl_lookup(r: vec3<f32>) -> vec4<f32> {
    return env_lookup_in(env_layout, refl_env, env_camera_dir(refl.camera, env_layout, r), refl_base());
}

// ReflectSettings::reflection: the unit reflection at pixel px (w = 1), or w = 0 uncovered.
fn refl_reflection(px: vec2<i32>) -> vec4<f32> {
    let k = clamp(textureLoad(refl_depth, px, 0).w, 0.0, 1.0);
    if !(k > 0.0) {
        return vec4<f32>(0.0);
    }
    let p = textureLoad(refl_position, px, 0).xyz / k;
    let e = normalize_or_zero(p - refl.camera.eye.xyz);
    let n = normalize_or_zero(textureLoad(refl_normal, px, 0).xyz);
    return vec4<f32>(refl_reflect(e, n), 1.0);
}

// A neighbour's reflection: the next pixel's, else the one before's (reflect_cpu.rs).
fn refl_neighbour(px: vec2<i32>, step: vec2<i32>) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(refl_depth));
    let next = px + step;
    if all(next < size) {
        let r = refl_reflection(next);
        if r.w > 0.0 {
            return r;
        }
    }
    let before = px - step;
    if all(before >= vec2<i32>(0)) {
        return refl_reflection(before);
    }
    return vec4<f32>(0.0);
}

// ReflectSettings::lod: log2(footprint / texel angle), the footprint the larger chord to the
// neighbours' unit reflections (mirage_core::envmap::mips).
fn refl_lod(r: vec3<f32>, px: vec2<i32>) -> f32 {
    let u = normalize_or_zero(r);
    let rx = refl_neighbour(px, vec2<i32>(1, 0));
    let ry = refl_neighbour(px, vec2<i32>(0, 1));
    var f = 0.0;
    if rx.w > 0.0 {
        f = length(normalize_or_zero(rx.xyz) - u);
    }
    if ry.w > 0.0 {
        f = max(f, length(normalize_or_zero(ry.xyz) - u));
    }
    return log2(f / refl.texel_angle);
}

// EnvMips::lookup: the two levels around lod (clamped to the chain; NaN: level 0), blended;
// refl_env is the atlas of the levels.
fn refl_lookup_lod(r: vec3<f32>, lod_in: f32) -> vec4<f32> {
    let d = env_camera_dir(refl.camera, env_layout, r);
    var lod = clamp(lod_in, 0.0, f32(refl.levels - 1u));
    if lod != lod {
        lod = 0.0;
    }
    let l0 = floor(lod);
    let t = lod - l0;
    let base = vec2<u32>(refl.base_width, refl.base_height);
    let a = env_lookup_in(env_layout, refl_env, d, env_atlas_region(base, u32(l0)));
    if t == 0.0 {
        return a;
    }
    return lerp_texel(a, env_lookup_in(env_layout, refl_env, d, env_atlas_region(base, u32(l0) + 1u)), t);
}

@fragment
fn fs_env_reflect(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    let color = textureLoad(refl_color, px, 0);
    let k = clamp(textureLoad(refl_depth, px, 0).w, 0.0, 1.0);
    if !(k > 0.0) {
        if refl.background == 0u {
            return round_to(TARGET_FORMAT_0, color);
        }
        let c = refl_lookup(env_camera_ray(refl.camera, px));
        return round_to(TARGET_FORMAT_0, vec4<f32>(c.xyz, 1.0));
    }
    var c: vec4<f32>;
    if env_texgen == 1u {
        let st = textureLoad(refl_texgen, px, 0);
        c = env_bilinear_in(refl_env, st.x, 1.0 - st.y, refl_base());
    } else {
        let r = refl_reflection(px).xyz;
        if refl.trilinear == 1u {
            c = refl_lookup_lod(r, refl_lod(r, px));
        } else {
            c = refl_lookup(r);
        }
    }
    var rho = refl.reflectivity[0].x;
    if env_fixed_reflectivity == 0u {
        let material = u32(max(round(textureLoad(refl_uv, px, 0).z / k), 0.0));
        rho = 0.0;
        if material < min(refl.material_count, 64u) {
            rho = refl.reflectivity[material / 4u][material % 4u];
        }
    }
    let w = k * rho;
    let keep = 1.0 - w;
    return round_to(TARGET_FORMAT_0, vec4<f32>(color.xyz * keep + c.xyz * w, color.w * keep + w));
}
