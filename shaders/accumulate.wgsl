// accumulate.wgsl: the accumulation buffer (mirage_core::accum), one texel per fragment.
//
// Each operation reads the buffer as it stands and writes the next one (the node ping-pongs
// between two textures), rounded here to what the buffer's format holds exactly as the CPU
// rounds it after every operation (mirage_core::PixelFormat::quantize_pixel): the store then
// converts nothing, whatever rounding the device's render-target conversion uses (lavapipe's
// f32 → f16 truncates; the CPU rounds to nearest). 8-bit texels are read back as the CPU holds
// them too (see `decode`).

// One subframe's op, acc = mult·acc + weight·C (mirage_nodes' SubframeOp): mult 0 is LOAD,
// 1 ACCUM, anything else a running mean's MULT (rounded) before the ACCUM.
struct AccumParams {
    // The subframe's weight (glAccum's value).
    weight: f32,
    mult: f32,
    // Always 1.0: an opaque factor that keeps the shader compiler from simplifying Kahan's
    // (t − acc) − y, which is 0 in exact arithmetic, to 0.
    one: f32,
    // How the texture at binding 1 holds its values (a format code, see `round_to`).
    input_format: u32,
    // What the buffer holds (fs_accum: how binding 2 is read and how the result is rounded), or
    // the output's format (fs_accum_return: how the result is rounded).
    format: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> accum_params: AccumParams;
// The subframe's colour (fs_accum*) or the texture to return (fs_accum_return).
@group(0) @binding(1) var accum_input: texture_2d<f32>;
// The buffer as it stands: the sum, and Kahan's compensation.
@group(0) @binding(2) var accum_sum: texture_2d<f32>;
@group(0) @binding(3) var accum_comp: texture_2d<f32>;

// Format codes: 0 f32, 1 f16, 2 8-bit UNORM.
const FORMAT_F16: u32 = 1u;
const FORMAT_UNORM8: u32 = 2u;

// half::f16::from_f32(x).to_f32(): round to the nearest f16, ties to even; beyond the largest
// finite f16 (65504, with ties from 65520) to infinity.
fn round_f16(x: f32) -> f32 {
    let a = abs(x);
    var r = a;
    if a >= 65520.0 {
        r = bitcast<f32>(0x7f800000u);
    } else if a < 6.103515625e-5 {
        // Subnormal f16: multiples of 2^-24 (scaling by powers of two is exact).
        r = round(a * 16777216.0) / 16777216.0;
    } else {
        // Normal f16: 11 significant bits, a quantum of 2^(e − 10) for a in [2^e, 2^(e+1)).
        let e = (bitcast<u32>(a) >> 23u) & 0xffu;
        let q = bitcast<f32>((e - 10u) << 23u);
        r = round(a / q) * q;
    }
    return select(r, -r, x < 0.0);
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

// LOAD, or MULT then ACCUM, into a rounded buffer (mirage_core::accum::apply, each followed by
// quantize_pixel).
@fragment
fn fs_accum(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    let format = accum_params.format;
    let c = decode(accum_params.input_format, textureLoad(accum_input, px, 0));
    let w = accum_params.weight;
    let mult = accum_params.mult;
    if mult == 0.0 {
        return round_to(format, w * c);
    }
    var acc = decode(format, textureLoad(accum_sum, px, 0));
    if mult != 1.0 {
        acc = round_to(format, mult * acc);
    }
    return round_to(format, acc + w * c);
}

struct KahanBuffer {
    @location(0) sum: vec4<f32>,
    @location(1) comp: vec4<f32>,
}

// LOAD (sum = w·C, no compensation) or Kahan-compensated ACCUM (mirage_core::accum::accum_kahan)
// into the Rgba32Float pair, a running mean scaling sum and compensation by mult first.
@fragment
fn fs_accum_kahan(@builtin(position) position: vec4<f32>) -> KahanBuffer {
    let px = pixel_of(position);
    let c = decode(accum_params.input_format, textureLoad(accum_input, px, 0));
    let w = accum_params.weight;
    let mult = accum_params.mult;
    if mult == 0.0 {
        return KahanBuffer(w * c, vec4<f32>(0.0));
    }
    var acc = textureLoad(accum_sum, px, 0);
    var comp = textureLoad(accum_comp, px, 0);
    if mult != 1.0 {
        acc = acc * mult;
        comp = comp * mult;
    }
    let y = w * c - comp;
    let t = acc + y;
    // mirage_core::accum::accum_kahan: no compensation once the sum is past f32's range.
    let finite = abs(t) <= vec4<f32>(3.40282347e38);
    return KahanBuffer(t, select(vec4<f32>(0.0), (t * accum_params.one - acc) - y, finite));
}

// RETURN with value 1 (the weights sum to 1), or the input passed through, rounded to the
// output's format as the CPU backend rounds a node's output.
@fragment
fn fs_accum_return(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = decode(accum_params.input_format, textureLoad(accum_input, pixel_of(position), 0));
    return round_to(accum_params.format, p);
}
