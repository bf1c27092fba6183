// bump.wgsl, compiled after height.wgsl, is mirage_core::bump (bump_normal) and
// mirage_core::normal_map (decode, to_world, from_height, encode) in their operation order
// (glam's dot and cross written out), and the height file sampling of
// mirage_core::height::sample_image; the shaders of BumpMap, NormalMap and BakeNormalMap follow it.

fn bump_dot(a: vec3<f32>, b: vec3<f32>) -> f32 {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

fn bump_cross(a: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(a.y * b.z - b.y * a.z, a.z * b.x - b.z * a.x, a.x * b.y - b.x * a.y);
}

// glam's try_normalize, with `fallback` for None.
fn bump_normalize_or(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let u = normalize_or_zero(v);
    if u.x == 0.0 && u.y == 0.0 && u.z == 0.0 {
        return fallback;
    }
    return u;
}

// mirage_core::bump::bump_normal.
fn bump_normal(n: vec3<f32>, p_u: vec3<f32>, p_v: vec3<f32>, b_u: f32, b_v: f32) -> vec3<f32> {
    let c = bump_cross(p_u, p_v);
    let area = sqrt(bump_dot(c, c));
    if !(area > 0.0) {
        return n;
    }
    let sigma = select(1.0, -1.0, bump_dot(n, c) < 0.0);
    let m = n * area + (bump_cross(n, p_v) * b_u + bump_cross(p_u, n) * b_v) * sigma;
    return bump_normalize_or(m, n);
}

// mirage_core::height::sample_image: the red channel bilinear with repeat, derivatives by central
// differences one texel apart.
fn height_image(t: texture_2d<f32>, uv: vec2<f32>) -> HeightSample {
    let size = vec2<f32>(textureDimensions(t));
    let du = 1.0 / size.x;
    let dv = 1.0 / size.y;
    let h = bilinear_repeat(t, uv).x;
    let hu = (bilinear_repeat(t, vec2<f32>(uv.x + du, uv.y)).x - bilinear_repeat(t, vec2<f32>(uv.x - du, uv.y)).x) * (size.x * 0.5);
    let hv = (bilinear_repeat(t, vec2<f32>(uv.x, uv.y + dv)).x - bilinear_repeat(t, vec2<f32>(uv.x, uv.y - dv)).x) * (size.y * 0.5);
    return HeightSample(h, hu, hv);
}

// A height: the procedural one of `p`, or (kind 3) the file bound as `map`.
fn height_at(p: HeightParams, map: texture_2d<f32>, uv: vec2<f32>) -> HeightSample {
    if p.kind == 3u {
        return height_image(map, uv);
    }
    return height_sample(p, uv.x, uv.y);
}

// mirage_core::normal_map::decode; the zero vector for None.
fn normal_map_decode(texel: vec4<f32>, strength: f32) -> vec3<f32> {
    let t = vec3<f32>((texel.x * 2.0 - 1.0) * strength, (texel.y * 2.0 - 1.0) * strength, texel.z * 2.0 - 1.0);
    return normalize_or_zero(t);
}

// mirage_core::normal_map::to_world; green_up 1 for Green::Up.
fn normal_map_to_world(n: vec3<f32>, tangent: vec3<f32>, w: f32, t: vec3<f32>, green_up: u32) -> vec3<f32> {
    let tu = normalize_or_zero(tangent - n * bump_dot(n, tangent));
    if tu.x == 0.0 && tu.y == 0.0 && tu.z == 0.0 {
        return n;
    }
    let down = bump_cross(n, tu) * select(1.0, -1.0, w < 0.0);
    let y = select(down, -down, green_up == 1u);
    return bump_normalize_or(tu * t.x + y * t.y + n * t.z, n);
}

// mirage_core::normal_map::from_height.
fn normal_map_from_height(b: f32, b_u: f32, b_v: f32, size: vec2<f32>, curvature: f32, green_up: u32) -> vec3<f32> {
    let s = 1.0 + curvature * b;
    let y = b_v / (s * size.y);
    return bump_normalize_or(vec3<f32>(-b_u / (s * size.x), select(-y, y, green_up == 1u), 1.0), vec3<f32>(0.0, 0.0, 1.0));
}

// mirage_core::normal_map::encode.
fn normal_map_encode(t: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(t.x * 0.5 + 0.5, t.y * 0.5 + 0.5, t.z * 0.5 + 0.5, 1.0);
}

// MaterialMask::selects: whether material index m (a uv texel's third channel) is one of the
// mask's (bit i of mask.x for i < 32, of mask.y for i < 64).
fn material_selected(mask: vec2<u32>, m: f32) -> bool {
    if !(m >= 0.0 && m < 64.0) {
        return false;
    }
    let i = u32(m);
    if i < 32u {
        return ((mask.x >> i) & 1u) == 1u;
    }
    return ((mask.y >> (i - 32u)) & 1u) == 1u;
}
