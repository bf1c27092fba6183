// envmap.wgsl: environment-map layouts, lookups and procedural environments
// (mirage_core::envmap, with its conventions), for the shaders compiled after it
// (env_bake.wgsl, env_reflect.wgsl). Functions only: no bindings, no entry points.

const ENV_LATLONG: u32 = 0u;
const ENV_CUBE: u32 = 1u;
const ENV_SPHERE: u32 = 2u;
const ENV_PI: f32 = 3.14159265358979;
const ENV_TAU: f32 = 6.28318530717959;

// layout::latlong_uv
fn env_latlong_uv(d: vec3<f32>) -> vec2<f32> {
    let len = length(d);
    return vec2<f32>(0.5 + atan2(d.x, -d.z) / ENV_TAU, acos(clamp(d.y / len, -1.0, 1.0)) / ENV_PI);
}

// layout::latlong_dir
fn env_latlong_dir(u: f32, v: f32) -> vec3<f32> {
    let phi = ENV_TAU * (u - 0.5);
    let theta = ENV_PI * v;
    return vec3<f32>(sin(theta) * sin(phi), cos(theta), -sin(theta) * cos(phi));
}

// layout::cube_face_st: (face, s, t).
struct EnvFace {
    face: u32,
    st: vec2<f32>,
}

fn env_cube_face_st(d: vec3<f32>) -> EnvFace {
    let a = abs(d);
    var face = 0u;
    var sc = 0.0;
    var tc = 0.0;
    var ma = 1.0;
    if a.x >= a.y && a.x >= a.z {
        ma = a.x;
        tc = -d.y;
        if d.x >= 0.0 { face = 0u; sc = -d.z; } else { face = 1u; sc = d.z; }
    } else if a.y >= a.z {
        ma = a.y;
        sc = d.x;
        if d.y >= 0.0 { face = 2u; tc = d.z; } else { face = 3u; tc = -d.z; }
    } else {
        ma = a.z;
        tc = -d.y;
        if d.z >= 0.0 { face = 4u; sc = d.x; } else { face = 5u; sc = -d.x; }
    }
    return EnvFace(face, vec2<f32>(0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0)));
}

// layout::cube_dir
fn env_cube_dir(face: u32, s: f32, t: f32) -> vec3<f32> {
    let sc = 2.0 * s - 1.0;
    let tc = 2.0 * t - 1.0;
    switch face {
        case 0u: { return vec3<f32>(1.0, -tc, -sc); }
        case 1u: { return vec3<f32>(-1.0, -tc, sc); }
        case 2u: { return vec3<f32>(sc, 1.0, tc); }
        case 3u: { return vec3<f32>(sc, -1.0, -tc); }
        case 4u: { return vec3<f32>(sc, -tc, 1.0); }
        default: { return vec3<f32>(-sc, -tc, -1.0); }
    }
}

// layout::sphere_st (GL_SPHERE_MAP; the rim's rightmost point where m = 0).
fn env_sphere_st(r: vec3<f32>) -> vec2<f32> {
    let m = 2.0 * sqrt(r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0));
    if m > 0.0 {
        return vec2<f32>(r.x / m + 0.5, r.y / m + 0.5);
    }
    return vec2<f32>(1.0, 0.5);
}

// layout::sphere_dir
fn env_sphere_dir(s: f32, t: f32) -> vec3<f32> {
    var x = 2.0 * s - 1.0;
    var y = 2.0 * t - 1.0;
    let rho2 = x * x + y * y;
    if rho2 > 1.0 {
        let rho = sqrt(rho2);
        x = x / rho;
        y = y / rho;
    }
    let nz = sqrt(max(1.0 - (x * x + y * y), 0.0));
    return vec3<f32>(2.0 * nz * x, 2.0 * nz * y, 2.0 * nz * nz - 1.0);
}

// layout::texel_dir: the unit direction through (x, y) (texel units) of a map of `size`.
fn env_texel_dir(map_layout: u32, size: vec2<f32>, x: f32, y: f32) -> vec3<f32> {
    switch map_layout {
        case ENV_LATLONG: { return env_latlong_dir(x / size.x, y / size.y); }
        case ENV_CUBE: {
            let n = size.x;
            let face = min(u32(floor(y / n)), 5u);
            return normalize(env_cube_dir(face, x / n, (y - f32(face) * n) / n));
        }
        default: { return env_sphere_dir(x / size.x, 1.0 - y / size.y); }
    }
}

// lookup::cube_texel: the texel (column, row of the whole N × 6N image) tap (i, j) of `face` reads.
fn env_cube_texel(n: u32, face: u32, i: f32, j: f32) -> vec2<i32> {
    let last = f32(n) - 1.0;
    if i >= 0.0 && i <= last && j >= 0.0 && j <= last {
        return vec2<i32>(i32(i), i32(face * n) + i32(j));
    }
    let f = env_cube_face_st(env_cube_dir(face, (i + 0.5) / f32(n), (j + 0.5) / f32(n)));
    let c = clamp(floor(f.st * f32(n)), vec2<f32>(0.0), vec2<f32>(last));
    return vec2<i32>(i32(c.x), i32(f.face * n) + i32(c.y));
}

fn env_blend(a: vec4<f32>, b: vec4<f32>, c: vec4<f32>, d: vec4<f32>, fx: f32, fy: f32) -> vec4<f32> {
    return lerp_texel(lerp_texel(a, b, fx), lerp_texel(c, d, fx), fy);
}

// A map's place in a texture: all of it, or one mip level of an atlas (env_atlas_region).
struct EnvRegion {
    origin: vec2<i32>,
    size: vec2<u32>,
}

fn env_whole(map: texture_2d<f32>) -> EnvRegion {
    return EnvRegion(vec2<i32>(0), textureDimensions(map));
}

// Mip `level` of a map of `base` texels packed in an atlas (base.x + base.x/2 wide, base.y
// high): level 0 at the origin, each further level right of it, below the level before. One
// texture read at level 0, since lavapipe's textureLoad reads the wrong level where the
// invocations of a quad ask for different ones.
fn env_atlas_region(base: vec2<u32>, level: u32) -> EnvRegion {
    if level == 0u {
        return EnvRegion(vec2<i32>(0), base);
    }
    var y = 0u;
    for (var k = 1u; k < level; k++) {
        y += base.y >> k;
    }
    return EnvRegion(vec2<i32>(i32(base.x), i32(y)), max(base >> vec2<u32>(level), vec2<u32>(1u)));
}

// RgbaImage::bilinear at (u, v): texel centres at +0.5, clamped to the edges.
fn env_bilinear(map: texture_2d<f32>, u: f32, v: f32) -> vec4<f32> {
    return env_bilinear_in(map, u, v, env_whole(map));
}

// env_bilinear of the map in `region`.
fn env_bilinear_in(map: texture_2d<f32>, u: f32, v: f32, region: EnvRegion) -> vec4<f32> {
    let size = region.size;
    let w = i32(size.x);
    let h = i32(size.y);
    let x = u * f32(size.x) - 0.5;
    let y = v * f32(size.y) - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let xa = min(i32(max(x0, 0.0)), w - 1);
    let xb = min(i32(max(x0 + 1.0, 0.0)), w - 1);
    let ya = min(i32(max(y0, 0.0)), h - 1);
    let yb = min(i32(max(y0 + 1.0, 0.0)), h - 1);
    return env_blend(textureLoad(map, region.origin + vec2<i32>(xa, ya), 0), textureLoad(map, region.origin + vec2<i32>(xb, ya), 0), textureLoad(map, region.origin + vec2<i32>(xa, yb), 0), textureLoad(map, region.origin + vec2<i32>(xb, yb), 0), x - x0, y - y0);
}

// EnvImage::lookup: bilinear by direction, seams handled as the CPU handles them.
fn env_lookup(map_layout: u32, map: texture_2d<f32>, d: vec3<f32>) -> vec4<f32> {
    return env_lookup_in(map_layout, map, d, env_whole(map));
}

// env_lookup of the map in `region` (EnvMips' levels are maps of their own on the CPU).
fn env_lookup_in(map_layout: u32, map: texture_2d<f32>, d: vec3<f32>, region: EnvRegion) -> vec4<f32> {
    if !(all(abs(d) <= vec3<f32>(3.40282347e38))) || all(d == vec3<f32>(0.0)) {
        return vec4<f32>(0.0);
    }
    let size = region.size;
    let w = i32(size.x);
    let h = i32(size.y);
    switch map_layout {
        case ENV_LATLONG: {
            let uv = env_latlong_uv(d);
            let x = uv.x * f32(size.x) - 0.5;
            let y = uv.y * f32(size.y) - 0.5;
            let x0 = floor(x);
            let y0 = floor(y);
            let xa = ((i32(x0) % w) + w) % w;
            let xb = ((i32(x0) + 1) % w + w) % w;
            let ya = min(i32(max(y0, 0.0)), h - 1);
            let yb = min(i32(max(y0 + 1.0, 0.0)), h - 1);
            return env_blend(textureLoad(map, region.origin + vec2<i32>(xa, ya), 0), textureLoad(map, region.origin + vec2<i32>(xb, ya), 0), textureLoad(map, region.origin + vec2<i32>(xa, yb), 0), textureLoad(map, region.origin + vec2<i32>(xb, yb), 0), x - x0, y - y0);
        }
        case ENV_CUBE: {
            let n = size.x;
            let f = env_cube_face_st(d);
            let x = f.st.x * f32(n) - 0.5;
            let y = f.st.y * f32(n) - 0.5;
            let x0 = floor(x);
            let y0 = floor(y);
            let a = textureLoad(map, region.origin + env_cube_texel(n, f.face, x0, y0), 0);
            let b = textureLoad(map, region.origin + env_cube_texel(n, f.face, x0 + 1.0, y0), 0);
            let c = textureLoad(map, region.origin + env_cube_texel(n, f.face, x0, y0 + 1.0), 0);
            let e = textureLoad(map, region.origin + env_cube_texel(n, f.face, x0 + 1.0, y0 + 1.0), 0);
            return env_blend(a, b, c, e, x - x0, y - y0);
        }
        default: {
            let st = env_sphere_st(normalize(d));
            return env_bilinear_in(map, st.x, 1.0 - st.y, region);
        }
    }
}

// envmap::reflect's EnvCamera: a camera's rays through the image, and the direction a world
// direction is looked up along in a map's layout.
struct EnvCamera {
    eye: vec4<f32>,
    // World → eye rotation (columns), for sphere maps.
    eye_from_world0: vec4<f32>,
    eye_from_world1: vec4<f32>,
    eye_from_world2: vec4<f32>,
    // The ray through NDC (x, y) is forward + x·right + y·up.
    forward: vec4<f32>,
    right: vec4<f32>,
    up: vec4<f32>,
    width: f32,
    height: f32,
    _pad0: u32,
    _pad1: u32,
}

// EnvCamera::ray: through the centre of pixel `px`.
fn env_camera_ray(cam: EnvCamera, px: vec2<i32>) -> vec3<f32> {
    let ndc_x = 2.0 * (f32(px.x) + 0.5) / cam.width - 1.0;
    let ndc_y = 1.0 - 2.0 * (f32(px.y) + 0.5) / cam.height;
    return cam.forward.xyz + cam.right.xyz * ndc_x + cam.up.xyz * ndc_y;
}

// EnvCamera::lookup_dir: a sphere map is looked up in eye space.
fn env_camera_dir(cam: EnvCamera, map_layout: u32, r: vec3<f32>) -> vec3<f32> {
    if map_layout == ENV_SPHERE {
        return cam.eye_from_world0.xyz * r.x + cam.eye_from_world1.xyz * r.y + cam.eye_from_world2.xyz * r.z;
    }
    return r;
}

// procedural::Procedural, in f32: kind 0 Sky, 1 Checker, 2 Lights (up to 8).
struct EnvProcedural {
    kind: u32,
    cells: u32,
    light_count: u32,
    _pad0: u32,
    // Sky: zenith, horizon, ground; sun (xyz unit, w cos of its radius), sun colour.
    // Checker: a = c0, b = c1. Lights: background = c0.
    c0: vec4<f32>,
    c1: vec4<f32>,
    c2: vec4<f32>,
    sun: vec4<f32>,
    sun_color: vec4<f32>,
    // Lights: direction (xyz unit, w cos of radius), colour.
    light_dir: array<vec4<f32>, 8>,
    light_color: array<vec4<f32>, 8>,
}

fn env_disk(d: vec3<f32>, centre: vec4<f32>) -> f32 {
    return select(0.0, 1.0, dot(d, centre.xyz) >= centre.w);
}

fn env_procedural(p: EnvProcedural, dir: vec3<f32>) -> vec3<f32> {
    let d = normalize(dir);
    switch p.kind {
        case 0u: {
            var sky = p.c2.xyz;
            if d.y >= 0.0 {
                sky = p.c1.xyz + (p.c0.xyz - p.c1.xyz) * d.y;
            }
            return sky + env_disk(d, p.sun) * p.sun_color.xyz;
        }
        case 1u: {
            let n = f32(p.cells);
            let theta = acos(clamp(d.y, -1.0, 1.0)) / ENV_PI;
            let phi = 0.5 + atan2(d.x, -d.z) / ENV_TAU;
            let i = min(i32(floor(theta * n)), i32(p.cells) - 1);
            let j = min(i32(floor(phi * 2.0 * n)), 2 * i32(p.cells) - 1);
            return select(p.c1.xyz, p.c0.xyz, (i + j) % 2 == 0);
        }
        default: {
            var sum = p.c0.xyz;
            for (var k = 0u; k < min(p.light_count, 8u); k++) {
                sum = sum + env_disk(d, p.light_dir[k]) * p.light_color[k].xyz;
            }
            return sum;
        }
    }
}
