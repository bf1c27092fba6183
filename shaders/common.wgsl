// common.wgsl: the prelude of every technique module (mirage-gpu's `shader_source` puts it
// first). It mirrors mirage-core: keep the constants identical to color.rs.
//
// Binding convention of a full-screen pass (mirage_gpu::FullscreenPass):
//   @group(0) @binding(0)      the node's uniform block, when it has one
//   @group(0) @binding(1 + i)  input i, a texture_2d<f32> read with textureLoad at the pixel
// Every resource has the plan's size, so the fragment's pixel is the texel to read.

// A triangle that covers the whole target: (-1,-1), (3,-1), (-1,3) in clip space.
@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

// mirage_core::image::lerp_texel: a + (b − a)·t, and `a` as it is where t = 0 (a neighbour of
// weight 0 cannot make NaN of an infinite or NaN texel).
fn lerp_texel(a: vec4<f32>, b: vec4<f32>, t: f32) -> vec4<f32> {
    return select(a + (b - a) * t, a, t == 0.0);
}

// Whether x is neither infinite nor NaN, from its bits (no comparison a compiler may fold).
fn is_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

// glam's normalize_or_zero: v · (1/|v|) where that reciprocal is finite and > 0, else 0.
// 1/|v| is finite and > 0 exactly when |v|² is finite and > 0, so no division by zero is done.
fn normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    let d = v.x * v.x + v.y * v.y + v.z * v.z;
    if d > 0.0 && is_finite(d) {
        return v * (1.0 / sqrt(d));
    }
    return vec3<f32>(0.0);
}

// (i as i64).rem_euclid(n) for a whole-number i (exact while |i| < 2³¹; WGSL's f32 → i32
// conversion saturates beyond).
fn wrap_index(i: f32, n: i32) -> i32 {
    let r = i32(i) % n;
    return select(r, r + n, r < 0);
}

// mirage_core::RgbaImage::bilinear_repeat: texel centres at +0.5, repeat wrapping, exact f32
// weights (the same arithmetic as the CPU, not the sampler's 8-bit sub-texel weights); 0 for a
// non-finite uv.
fn bilinear_repeat(t: texture_2d<f32>, uv: vec2<f32>) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(t));
    if !is_finite(uv.x) || !is_finite(uv.y) {
        return vec4<f32>(0.0);
    }
    let x = uv.x * f32(size.x) - 0.5;
    let y = uv.y * f32(size.y) - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let xa = wrap_index(x0, size.x);
    let xb = wrap_index(x0 + 1.0, size.x);
    let ya = wrap_index(y0, size.y);
    let yb = wrap_index(y0 + 1.0, size.y);
    let a = textureLoad(t, vec2<i32>(xa, ya), 0);
    let b = textureLoad(t, vec2<i32>(xb, ya), 0);
    let c = textureLoad(t, vec2<i32>(xa, yb), 0);
    let d = textureLoad(t, vec2<i32>(xb, yb), 0);
    let top = lerp_texel(a, b, fx);
    let bottom = lerp_texel(c, d, fx);
    return lerp_texel(top, bottom, fy);
}

// The integer pixel (x, y) of a fragment, row 0 at the top (pixel centres are at +0.5).
fn pixel_of(position: vec4<f32>) -> vec2<i32> {
    return vec2<i32>(floor(position.xy));
}

// IEC 61966-2-1 sRGB encode of one linear channel (mirage_core::color::srgb_encode).
fn srgb_encode(c: f32) -> f32 {
    if c <= 0.0031308 {
        return 12.92 * c;
    }
    return 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

// Inverse of srgb_encode (mirage_core::color::srgb_decode).
fn srgb_decode(c: f32) -> f32 {
    if c <= 0.04045 {
        return c / 12.92;
    }
    return pow((c + 0.055) / 1.055, 2.4);
}

fn premultiply(p: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(p.rgb * p.a, p.a);
}

// Straight alpha from premultiplied; a fully transparent pixel becomes transparent black.
fn unpremultiply(p: vec4<f32>) -> vec4<f32> {
    if p.a > 0.0 {
        return vec4<f32>(p.rgb / p.a, p.a);
    }
    return vec4<f32>(0.0);
}

// Storing in a format, as the CPU rounds (mirage_core::PixelFormat::quantize_pixel): a pass
// rounds what it writes here, so that the store converts nothing, whatever rounding the device's
// render-target conversion uses (lavapipe's f32 → f16 truncates; the CPU rounds to nearest).
// A pipeline's fragment stage gets the format code of each target (0 f32, 1 f16, 2 8-bit
// UNORM) as TARGET_FORMAT_i (mirage-gpu's pipeline cache sets them).
override TARGET_FORMAT_0: u32 = 0u;
override TARGET_FORMAT_1: u32 = 0u;
override TARGET_FORMAT_2: u32 = 0u;
override TARGET_FORMAT_3: u32 = 0u;
override TARGET_FORMAT_4: u32 = 0u;
override TARGET_FORMAT_5: u32 = 0u;
override TARGET_FORMAT_6: u32 = 0u;
override TARGET_FORMAT_7: u32 = 0u;

// Format codes: 0 f32, 1 f16, 2 8-bit UNORM.
const FORMAT_F16: u32 = 1u;
const FORMAT_UNORM8: u32 = 2u;

// half::f16::from_f32(x).to_f32(): round to the nearest f16, ties to even; beyond the largest
// finite f16 (65504, with ties from 65520) to infinity. Without branches or divisions (a SIMD
// device such as lavapipe runs both sides of a branch): a normal f16 keeps 11 significant bits,
// so adding half a unit of the 13 bits dropped (less one, plus the last bit kept: ties to even)
// and clearing them rounds the f32; a subnormal f16 is a multiple of 2^-24 (scaling by powers of
// two is exact). A NaN is kept as it is (its payload may lie in the bits the rounding clears).
fn round_f16(x: f32) -> f32 {
    let a = abs(x);
    let bits = bitcast<u32>(a);
    let normal = bitcast<f32>((bits + 0xfffu + ((bits >> 13u) & 1u)) & 0xffffe000u);
    let subnormal = round(a * 16777216.0) * 5.9604644775390625e-8;
    var r = select(normal, subnormal, a < 6.103515625e-5);
    r = select(r, bitcast<f32>(0x7f800000u), a >= 65520.0);
    r = select(r, a, bits > 0x7f800000u);
    // x's sign bit back (−0 stays −0).
    return bitcast<f32>(bitcast<u32>(r) | (bitcast<u32>(x) & 0x80000000u));
}

// The 8-bit code of a channel: mirage_core::format::unorm8 (clamped to [0, 1], the nearest
// 1/255, ties to even) before its division.
fn unorm8_code(x: f32) -> u32 {
    return u32(round(clamp(x, 0.0, 1.0) * 255.0));
}

// The f32 nearest to code / 255, as the CPU computes it (`(c · 255).round() / 255`): a device
// may widen an 8-bit texel as code · (1/255), an ulp away, which moves ties later on.
fn unorm8_value(code: u32) -> f32 {
    return f32(code) / 255.0;
}

fn round_channel(format: u32, x: f32) -> f32 {
    switch format {
        case FORMAT_F16: {
            return round_f16(x);
        }
        case FORMAT_UNORM8: {
            return unorm8_value(unorm8_code(x));
        }
        default: {
            return x;
        }
    }
}

fn round_to(format: u32, p: vec4<f32>) -> vec4<f32> {
    if format == 0u {
        return p;
    }
    return vec4<f32>(round_channel(format, p.x), round_channel(format, p.y), round_channel(format, p.z), round_channel(format, p.w));
}

// A texel of a texture in `format` as the CPU holds it: 8-bit codes as the CPU's f32 values;
// f16 and f32 widen exactly.
fn decode(format: u32, p: vec4<f32>) -> vec4<f32> {
    if format != FORMAT_UNORM8 {
        return p;
    }
    return vec4<f32>(unorm8_value(unorm8_code(p.x)), unorm8_value(unorm8_code(p.y)), unorm8_value(unorm8_code(p.z)), unorm8_value(unorm8_code(p.w)));
}

