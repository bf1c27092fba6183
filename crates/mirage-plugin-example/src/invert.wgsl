// invert.wgsl: mirrors mirage_plugin_example::inverted. mirage declares `params` (of the struct
// InvertParams declares, as `Params`), the bindings and the entry point around it.

// mirage_core::composite::mix, as the CPU side calls it: a·(1 − t) + b·t.
fn invert_pixel(px: vec2<i32>, c: vec4<f32>) -> vec4<f32> {
    let inv = vec4<f32>(vec3<f32>(c.a) - c.rgb, c.a);
    return c * (1.0 - params.amount) + inv * params.amount;
}
