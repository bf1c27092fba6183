// height.wgsl: mirage_core::height (procedural heights and their derivatives), included before a
// shader that samples them. A function library: no bindings, no entry points.
//
// Every function mirrors its namesake in height.rs in the same order of operations; change both
// together. The parameters are those of a Height that passed Height::check (Height::gpu_words
// fills HeightParams); others give unspecified values.

// kind 0 bumps (a, b = repeat u, v), 1 bricks (a, b = count u, v; mortar, bevel), 2 noise
// (a = repeat, b = octaves, c = seed).
struct HeightParams {
    kind: u32,
    a: u32,
    b: u32,
    c: u32,
    mortar: f32,
    bevel: f32,
    _pad0: f32,
    _pad1: f32,
}

// h and its derivatives ∂h/∂u, ∂h/∂v.
struct HeightSample {
    h: f32,
    du: f32,
    dv: f32,
}

// The f32 nearest π (Rust's std::f32::consts::PI), and the f32 nearest 1/√2.
const HEIGHT_PI: f32 = 3.14159265;
const HEIGHT_S: f32 = 0.70710677;

// Finite by its exponent bits (a comparison could be folded away under fast-math).
fn height_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

// i.rem_euclid(n) for n > 0.
fn height_wrap(i: i32, n: i32) -> i32 {
    let r = i % n;
    return select(r, r + n, r < 0);
}

// height.rs `bump`: sin²(π·r·u) and its derivative, the angle from the fraction of r·u.
fn height_bump(r: u32, u: f32) -> vec2<f32> {
    let x = u * f32(r);
    let a = HEIGHT_PI * (x - floor(x));
    let s = sin(a);
    let c = cos(a);
    return vec2<f32>(s * s, 2.0 * HEIGHT_PI * f32(r) * s * c);
}

// height.rs `smoothstep`: the ramp and its derivative 6t(1 − t)/(e1 − e0).
fn height_smoothstep(e0: f32, e1: f32, d: f32) -> vec2<f32> {
    let w = e1 - e0;
    let t = clamp((d - e0) / w, 0.0, 1.0);
    return vec2<f32>(t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t) / w);
}

// height.rs `brick_cell` and `bricks`.
fn height_bricks(count_u: u32, count_v: u32, mortar: f32, bevel: f32, u: f32, v: f32) -> HeightSample {
    let y = v * f32(count_v);
    let row_f = floor(y);
    let row = height_wrap(i32(row_f), i32(count_v));
    let x = u * f32(count_u) + select(0.0, 0.5, row % 2 == 1);
    let fx = x - floor(x);
    let fy = y - row_f;
    let e0 = mortar * 0.5;
    let e1 = e0 + bevel;
    let sx = height_smoothstep(e0, e1, min(fx, 1.0 - fx) / f32(count_u));
    let sy = height_smoothstep(e0, e1, min(fy, 1.0 - fy) / f32(count_v));
    let gx = select(-sx.y, sx.y, fx < 0.5);
    let gy = select(-sy.y, sy.y, fy < 0.5);
    return HeightSample(sx.x * sy.x, gx * sy.x, sx.x * gy);
}

// t³(t(6t − 15) + 10).
fn height_fade(t: f32) -> f32 {
    return t * t * t * (t * (6.0 * t - 15.0) + 10.0);
}

// 30·(t(t − 1))².
fn height_fade_derivative(t: f32) -> f32 {
    let w = t * (t - 1.0);
    return 30.0 * (w * w);
}

// height.rs `gradient`: one of 8 directions by a hash of the wrapped corner, seed and octave.
fn height_gradient(i: i32, j: i32, seed: u32, octave: u32) -> vec2<f32> {
    var h = (bitcast<u32>(i) * 0x8da6b343u)
        ^ (bitcast<u32>(j) * 0xd8163841u)
        ^ (seed * 0xcb1ab31fu)
        ^ (octave * 0x27d4eb2fu);
    h = h ^ (h >> 16u);
    h = h * 0x85ebca6bu;
    h = h ^ (h >> 13u);
    h = h * 0xc2b2ae35u;
    h = h ^ (h >> 16u);
    switch h & 7u {
        case 0u: { return vec2<f32>(1.0, 0.0); }
        case 1u: { return vec2<f32>(-1.0, 0.0); }
        case 2u: { return vec2<f32>(0.0, 1.0); }
        case 3u: { return vec2<f32>(0.0, -1.0); }
        case 4u: { return vec2<f32>(HEIGHT_S, HEIGHT_S); }
        case 5u: { return vec2<f32>(-HEIGHT_S, HEIGHT_S); }
        case 6u: { return vec2<f32>(HEIGHT_S, -HEIGHT_S); }
        default: { return vec2<f32>(-HEIGHT_S, -HEIGHT_S); }
    }
}

// height.rs `perlin`: one octave of period p cells, (n, ∂n/∂x, ∂n/∂y) per cell.
fn height_perlin(p: u32, seed: u32, octave: u32, u: f32, v: f32) -> vec3<f32> {
    let x = u * f32(p);
    let y = v * f32(p);
    let xf = floor(x);
    let yf = floor(y);
    let tx = x - xf;
    let ty = y - yf;
    let n = i32(p);
    let i = i32(xf);
    let j = i32(yf);
    let i1 = height_wrap(i + 1, n);
    let j1 = height_wrap(j + 1, n);
    let i0 = height_wrap(i, n);
    let j0 = height_wrap(j, n);
    let g00 = height_gradient(i0, j0, seed, octave);
    let g10 = height_gradient(i1, j0, seed, octave);
    let g01 = height_gradient(i0, j1, seed, octave);
    let g11 = height_gradient(i1, j1, seed, octave);
    let va = g00.x * tx + g00.y * ty;
    let vb = g10.x * (tx - 1.0) + g10.y * ty;
    let vc = g01.x * tx + g01.y * (ty - 1.0);
    let vd = g11.x * (tx - 1.0) + g11.y * (ty - 1.0);
    let a = height_fade(tx);
    let b = height_fade(ty);
    let da = height_fade_derivative(tx);
    let db = height_fade_derivative(ty);
    let k1 = vb - va;
    let k2 = vc - va;
    let k3 = va - vb - vc + vd;
    let ab = a * b;
    let value = va + a * k1 + b * k2 + ab * k3;
    let dx = g00.x
        + a * (g10.x - g00.x)
        + b * (g01.x - g00.x)
        + ab * (g00.x - g10.x - g01.x + g11.x)
        + da * (k1 + b * k3);
    let dy = g00.y
        + a * (g10.y - g00.y)
        + b * (g01.y - g00.y)
        + ab * (g00.y - g10.y - g01.y + g11.y)
        + db * (k2 + a * k3);
    return vec3<f32>(value, dx, dy);
}

// height.rs `noise`: fBm of `octaves` octaves, octave k of period repeat·2^k, amplitude 0.5^k.
fn height_noise(repeat: u32, octaves: u32, seed: u32, u: f32, v: f32) -> HeightSample {
    var sum = 0.0;
    var sum_u = 0.0;
    var sum_v = 0.0;
    var total = 0.0;
    var amp = 1.0;
    for (var k = 0u; k < octaves; k = k + 1u) {
        let p = repeat << k;
        let o = height_perlin(p, seed, k, u, v);
        let pf = f32(p);
        sum = sum + amp * o.x;
        sum_u = sum_u + amp * (o.y * pf);
        sum_v = sum_v + amp * (o.z * pf);
        total = total + amp;
        amp = amp * 0.5;
    }
    return HeightSample(0.5 + 0.5 * (sum / total), 0.5 * (sum_u / total), 0.5 * (sum_v / total));
}

// Height::sample: the height and its derivatives at (u, v), which wrap; zeros for non-finite
// (u, v).
fn height_sample(p: HeightParams, u_in: f32, v_in: f32) -> HeightSample {
    if !(height_finite(u_in) && height_finite(v_in)) {
        return HeightSample(0.0, 0.0, 0.0);
    }
    let u = u_in - floor(u_in);
    let v = v_in - floor(v_in);
    if p.kind == 0u {
        let bu = height_bump(p.a, u);
        let bv = height_bump(p.b, v);
        return HeightSample(bu.x * bv.x, bu.y * bv.x, bu.x * bv.y);
    }
    if p.kind == 1u {
        return height_bricks(p.a, p.b, p.mortar, p.bevel, u, v);
    }
    return height_noise(p.a, p.b, p.c, u, v);
}
