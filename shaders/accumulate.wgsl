// accumulate.wgsl: the accumulation buffer (mirage_core::accum), one texel per fragment.
//
// Each operation reads the buffer as it stands and writes the next one (the node ping-pongs
// between two textures), rounded to what the buffer's format holds exactly as the CPU rounds it
// after every operation (common.wgsl's `round_to`, by the format codes of its overrides, which
// also say how its input is held). 8-bit texels are read back as the CPU holds them (`decode`).

// @pixel-library accumulate
// One subframe's op, acc = mult·acc + weight·C (mirage_nodes' SubframeOp): mult 0 is LOAD,
// 1 ACCUM, anything else a running mean's MULT (rounded) before the ACCUM.
struct AccumParams {
    // The subframe's weight (glAccum's value).
    weight: f32,
    mult: f32,
    // Always 1.0: an opaque factor that keeps the shader compiler from simplifying Kahan's
    // (t − acc) − y, which is 0 in exact arithmetic, to 0.
    one: f32,
    _pad0: u32,
}

// What the buffer holds (how its texel is read and every result rounded), or the output's
// format (fs_accum_return: how the result is rounded).
override accum_format: u32 = 0u;

// LOAD, or MULT then ACCUM, into a rounded buffer (mirage_core::accum::apply, each followed by
// quantize_pixel): the buffer's next texel from the subframe's colour `c` (as its format holds
// it) and the buffer's texel as it stands (`texel`, unread for LOAD). `accum_params` is the
// module-scope uniform: a fused pass that takes the subframe in declares it.
fn accum_op(c: vec4<f32>, texel: vec4<f32>) -> vec4<f32> {
    let format = accum_format;
    let w = accum_params.weight;
    let mult = accum_params.mult;
    if mult == 0.0 {
        return round_to(format, w * c);
    }
    var acc = decode(format, texel);
    if mult != 1.0 {
        acc = round_to(format, mult * acc);
    }
    return round_to(format, acc + w * c);
}
// @end-pixel-library

// Set per pipeline (format codes, see `round_to`; the branches on them compile away): how the
// texture at binding 1 holds its values (fs_accum*), or the output's format (fs_accum_return).
override accum_input_format: u32 = 0u;

@group(0) @binding(0) var<uniform> accum_params: AccumParams;
// The subframe's colour (fs_accum*) or the texture to return (fs_accum_return).
@group(0) @binding(1) var accum_input: texture_2d<f32>;
// The buffer as it stands: the sum, and Kahan's compensation.
@group(0) @binding(2) var accum_sum: texture_2d<f32>;
@group(0) @binding(3) var accum_comp: texture_2d<f32>;

// One subframe taken in by a pass of its own (`accum_op`).
@fragment
fn fs_accum(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    return accum_op(decode(accum_input_format, textureLoad(accum_input, px, 0)), textureLoad(accum_sum, px, 0));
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
    let c = decode(accum_input_format, textureLoad(accum_input, px, 0));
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
    let p = decode(accum_input_format, textureLoad(accum_input, pixel_of(position), 0));
    return round_to(accum_format, p);
}
