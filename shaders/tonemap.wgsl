// tonemap.wgsl: mirage_core::tonemap::tonemap(unpremultiply(p), scale, curve, true). The pixel
// library above the end marker reads its parameters from `tonemap_params` (see fog.wgsl).

// @pixel-library tonemap
struct TonemapParams {
    // 2^exposure (mirage_core::tonemap::exposure_scale).
    scale: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// Set per node when its pipeline is made (the curve's switch compiles away):
// mirage_core::tonemap::ToneCurve::index, 0 linear, 1 Reinhard, 2 ACES.
override tonemap_curve: u32 = 0u;

// mirage_core::tonemap::hdr_input: NaN and negatives to 0, huge values capped.
fn hdr_input(c: f32, cap: f32) -> f32 {
    return select(0.0, min(c, cap), c > 0.0);
}

// mirage_core::tonemap::tone_curve.
fn tone_curve(curve: u32, c_in: f32) -> f32 {
    switch curve {
        case 1u: {
            let c = hdr_input(c_in, 3.40282347e38);
            return c / (1.0 + c);
        }
        case 2u: {
            // Narkowicz's ACES filmic fit.
            let c = hdr_input(c_in, 1e4);
            return clamp((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), 0.0, 1.0);
        }
        default: {
            return c_in;
        }
    }
}

fn tonemap_channel(c: f32) -> f32 {
    let t = tone_curve(tonemap_curve, c * tonemap_params.scale);
    return srgb_encode(max(t, 0.0));
}

fn tonemap_pixel(px: vec2<i32>, input: vec4<f32>) -> vec4<f32> {
    let p = unpremultiply(input);
    return vec4<f32>(tonemap_channel(p.r), tonemap_channel(p.g), tonemap_channel(p.b), p.a);
}

// @end-pixel-library

@group(0) @binding(0) var<uniform> tonemap_params: TonemapParams;
@group(0) @binding(1) var tonemap_input: texture_2d<f32>;

@fragment
fn fs_tonemap(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    return round_to(TARGET_FORMAT_0, tonemap_pixel(px, textureLoad(tonemap_input, px, 0)));
}
