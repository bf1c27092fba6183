// invert.wgsl: mirrors mirage_plugin_example::inverted.

struct InvertParams {
    amount: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

@group(0) @binding(0) var<uniform> params: InvertParams;
@group(0) @binding(1) var input0: texture_2d<f32>;

@fragment
fn fs_invert(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let c = textureLoad(input0, pixel_of(position), 0);
    let inv = vec4<f32>(vec3<f32>(c.a) - c.rgb, c.a);
    // mirage_core::composite::mix, as the CPU side calls it: a·(1 − t) + b·t, rounded to the
    // output's format as the CPU stores it (common.wgsl).
    return round_to(TARGET_FORMAT_0, c * (1.0 - params.amount) + inv * params.amount);
}
