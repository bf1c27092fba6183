// Sepia tone. The matrix is linear, so it applies to premultiplied colour as it is; a channel
// is clamped to alpha so the result stays a valid premultiplied colour.
// `params` (the manifest's parameters) is declared by mirage.
fn sepia(px: vec2<i32>, input: vec4<f32>) -> vec4<f32> {
    // Columns: what red, green and blue contribute.
    let m = mat3x3<f32>(
        vec3<f32>(0.393, 0.349, 0.272),
        vec3<f32>(0.769, 0.686, 0.534),
        vec3<f32>(0.189, 0.168, 0.131),
    );
    let toned = min(m * input.rgb, vec3<f32>(input.a));
    return vec4<f32>(mix(input.rgb, toned, params.amount), input.a);
}
