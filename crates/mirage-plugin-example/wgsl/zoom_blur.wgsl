// Radial zoom blur: a loop of bilinear lookups towards the centre. `input` (a texture) and
// `params` are declared by mirage; `sample_bilinear` is mirage's (clamped to the edge).
fn zoom_blur(px: vec2<i32>) -> vec4<f32> {
    let size = vec2<f32>(textureDimensions(input));
    let uv = (vec2<f32>(px) + 0.5) / size;
    let center = vec2<f32>(params.center_x, params.center_y);
    var sum = vec4<f32>(0.0);
    for (var i = 0; i < params.samples; i++) {
        let scale = 1.0 - params.strength * f32(i) / f32(params.samples);
        sum += sample_bilinear(input, center + (uv - center) * scale);
    }
    return sum / f32(params.samples);
}
