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
// mirage_core::tonemap::ToneCurve::index, 0 linear, 1 Reinhard, 2 ACES, 3 Khronos PBR Neutral, 4 AgX.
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

// mirage_core::tonemap::pbr_neutral (Khronos PBR Neutral), on the colour as a whole.
fn pbr_neutral(c_in: vec3<f32>) -> vec3<f32> {
    let start_compression = 0.8 - 0.04;
    let desaturation = 0.15;
    let cc = vec3<f32>(hdr_input(c_in.r, 1e6), hdr_input(c_in.g, 1e6), hdr_input(c_in.b, 1e6));
    let x = min(cc.r, min(cc.g, cc.b));
    let offset = select(0.04, x - 6.25 * x * x, x < 0.08);
    let c = cc - vec3<f32>(offset);
    let peak = max(c.r, max(c.g, c.b));
    if peak < start_compression {
        return c;
    }
    let d = 1.0 - start_compression;
    let new_peak = 1.0 - d * d / (peak + d - start_compression);
    let g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    let scaled = c * (new_peak / peak);
    return scaled + (vec3<f32>(new_peak) - scaled) * g;
}

// mirage_core::tonemap::agx_contrast: Wrensch's fit of AgX's contrast curve.
fn agx_contrast(x: vec3<f32>) -> vec3<f32> {
    let x2 = x * x;
    let x4 = x2 * x2;
    return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232;
}

// mirage_core::tonemap::agx (three.js's AgXToneMapping). WGSL's mat3x3 takes columns, so each
// vec3 below is a column of the matrix mirage-core writes by rows.
fn agx(c_in: vec3<f32>) -> vec3<f32> {
    let rec709_to_rec2020 = mat3x3<f32>(vec3<f32>(0.6274, 0.0691, 0.0164), vec3<f32>(0.3293, 0.9195, 0.0880), vec3<f32>(0.0433, 0.0113, 0.8956));
    let rec2020_to_rec709 = mat3x3<f32>(vec3<f32>(1.6605, -0.1246, -0.0182), vec3<f32>(-0.5876, 1.1329, -0.1006), vec3<f32>(-0.0728, -0.0083, 1.1187));
    let inset = mat3x3<f32>(
        vec3<f32>(0.856627153315983, 0.137318972929847, 0.11189821299995),
        vec3<f32>(0.0951212405381588, 0.761241990602591, 0.0767994186031903),
        vec3<f32>(0.0482516061458583, 0.101439036467562, 0.811302368396859),
    );
    let outset = mat3x3<f32>(
        vec3<f32>(1.1271005818144368, -0.1413297634984383, -0.14132976349843826),
        vec3<f32>(-0.11060664309660323, 1.157823702216272, -0.11060664309660294),
        vec3<f32>(-0.016493938717834573, -0.016493938717834257, 1.2519364065950405),
    );
    let min_ev = -12.47393;
    let max_ev = 4.026069;
    // NaN is 0 (x != x), ±∞ and huge values ±1e30.
    let sane = select(clamp(c_in, vec3<f32>(-1e30), vec3<f32>(1e30)), vec3<f32>(0.0), c_in != c_in);
    var c = inset * (rec709_to_rec2020 * sane);
    c = clamp((log2(max(c, vec3<f32>(1e-10))) - vec3<f32>(min_ev)) / (max_ev - min_ev), vec3<f32>(0.0), vec3<f32>(1.0));
    c = outset * agx_contrast(c);
    c = pow(max(c, vec3<f32>(0.0)), vec3<f32>(2.2));
    return clamp(rec2020_to_rec709 * c, vec3<f32>(0.0), vec3<f32>(1.0));
}

fn tonemap_pixel(px: vec2<i32>, input: vec4<f32>) -> vec4<f32> {
    let p = unpremultiply(input);
    let exposed = p.rgb * tonemap_params.scale;
    var t: vec3<f32>;
    if tonemap_curve == 3u {
        t = pbr_neutral(exposed);
    } else if tonemap_curve == 4u {
        t = agx(exposed);
    } else {
        t = vec3<f32>(tone_curve(tonemap_curve, exposed.r), tone_curve(tonemap_curve, exposed.g), tone_curve(tonemap_curve, exposed.b));
    }
    return vec4<f32>(srgb_encode(max(t.r, 0.0)), srgb_encode(max(t.g, 0.0)), srgb_encode(max(t.b, 0.0)), p.a);
}

// @end-pixel-library

@group(0) @binding(0) var<uniform> tonemap_params: TonemapParams;
@group(0) @binding(1) var tonemap_input: texture_2d<f32>;

@fragment
fn fs_tonemap(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    return round_to(TARGET_FORMAT_0, tonemap_pixel(px, textureLoad(tonemap_input, px, 0)));
}
