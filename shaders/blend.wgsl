// blend.wgsl: mirage_core::blend::blend, the fixed-function blend equation, for `Blend`. The pixel
// library above the end marker reads the constant from `blend_params`; the factors, operations
// and the unorm clamp are specialisation constants (codes: the positions in Factor::ALL and
// Op::ALL).

// @pixel-library blend
struct BlendParams {
    constant: vec4<f32>,
}

override blend_color_src: u32 = 1u;
override blend_color_dst: u32 = 7u;
override blend_color_op: u32 = 0u;
override blend_alpha_src: u32 = 1u;
override blend_alpha_dst: u32 = 7u;
override blend_alpha_op: u32 = 0u;
// 1: an 8-bit target, whose inputs are clamped to [0, 1] (NaN to 0) first.
override blend_unorm: u32 = 0u;

fn blend_clamp(p: vec4<f32>) -> vec4<f32> {
    if blend_unorm == 0u {
        return p;
    }
    return select(clamp(p, vec4<f32>(0.0), vec4<f32>(1.0)), vec4<f32>(0.0), p != p);
}

// Factor::value for component i.
fn blend_factor(f: u32, i: u32, s: vec4<f32>, d: vec4<f32>, k: vec4<f32>) -> f32 {
    switch f {
        case 0u: { return 0.0; }
        case 1u: { return 1.0; }
        case 2u: { return s[i]; }
        case 3u: { return 1.0 - s[i]; }
        case 4u: { return d[i]; }
        case 5u: { return 1.0 - d[i]; }
        case 6u: { return s.w; }
        case 7u: { return 1.0 - s.w; }
        case 8u: { return d.w; }
        case 9u: { return 1.0 - d.w; }
        case 10u: { return k[i]; }
        case 11u: { return 1.0 - k[i]; }
        default: {
            if i == 3u {
                return 1.0;
            }
            return min(s.w, 1.0 - d.w);
        }
    }
}

fn blend_component(src: u32, dst: u32, op: u32, i: u32, s: vec4<f32>, d: vec4<f32>, k: vec4<f32>) -> f32 {
    switch op {
        case 3u: { return min(s[i], d[i]); }
        case 4u: { return max(s[i], d[i]); }
        default: {
            let ws = s[i] * blend_factor(src, i, s, d, k);
            let wd = d[i] * blend_factor(dst, i, s, d, k);
            if op == 1u {
                return ws - wd;
            }
            if op == 2u {
                return wd - ws;
            }
            return ws + wd;
        }
    }
}

fn blend_pixel(px: vec2<i32>, src: vec4<f32>, dst: vec4<f32>) -> vec4<f32> {
    let s = blend_clamp(src);
    let d = blend_clamp(dst);
    let k = blend_clamp(blend_params.constant);
    return vec4<f32>(
        blend_component(blend_color_src, blend_color_dst, blend_color_op, 0u, s, d, k),
        blend_component(blend_color_src, blend_color_dst, blend_color_op, 1u, s, d, k),
        blend_component(blend_color_src, blend_color_dst, blend_color_op, 2u, s, d, k),
        blend_component(blend_alpha_src, blend_alpha_dst, blend_alpha_op, 3u, s, d, k),
    );
}

// @end-pixel-library

@group(0) @binding(0) var<uniform> blend_params: BlendParams;
@group(0) @binding(1) var blend_src: texture_2d<f32>;
@group(0) @binding(2) var blend_dst: texture_2d<f32>;

@fragment
fn fs_blend(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = pixel_of(position);
    return round_to(TARGET_FORMAT_0, blend_pixel(p, textureLoad(blend_src, p, 0), textureLoad(blend_dst, p, 0)));
}
