// env_bake.wgsl, compiled after envmap.wgsl, is EnvMap's bake (mirage_core::envmap::bake). Each
// texel of the map made is the mean of samples × samples radiances at directions spread evenly
// over it, summed in row-major sample order; rounded to the output's format as the CPU stores it.

struct EnvBakeParams {
    // The map made: its layout and size in texels.
    map_layout: u32,
    samples: u32,
    // The source: a map in this layout at binding 1, or (procedural = 1) the formula `env`.
    source_layout: u32,
    procedural: u32,
    width: f32,
    height: f32,
    _pad0: u32,
    _pad1: u32,
    env: EnvProcedural,
}

@group(0) @binding(0) var<uniform> bake: EnvBakeParams;
@group(0) @binding(1) var bake_source: texture_2d<f32>;

@fragment
fn fs_env_bake(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    let size = vec2<f32>(bake.width, bake.height);
    let k = max(bake.samples, 1u);
    var sum = vec4<f32>(0.0);
    for (var b = 0u; b < k; b++) {
        for (var a = 0u; a < k; a++) {
            let sx = f32(px.x) + (f32(a) + 0.5) / f32(k);
            let sy = f32(px.y) + (f32(b) + 0.5) / f32(k);
            let d = env_texel_dir(bake.map_layout, size, sx, sy);
            if bake.procedural == 1u {
                sum = sum + vec4<f32>(env_procedural(bake.env, d), 1.0);
            } else {
                sum = sum + env_lookup(bake.source_layout, bake_source, d);
            }
        }
    }
    return round_to(TARGET_FORMAT_0, sum * (1.0 / f32(k * k)));
}
