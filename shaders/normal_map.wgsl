// normal_map.wgsl, compiled after height.wgsl and bump.wgsl, is NormalMap (mirage_nodes'
// bump::normal_map, NormalMapSettings::pixel).

struct NormalMapParams {
    strength: f32,
    // 1: green up the image.
    green_up: u32,
    // MaterialMask::words.
    materials: vec2<u32>,
}

@group(0) @binding(0) var<uniform> normal_map: NormalMapParams;
@group(0) @binding(1) var normal_map_depth: texture_2d<f32>;
@group(0) @binding(2) var normal_map_normal: texture_2d<f32>;
@group(0) @binding(3) var normal_map_tangent: texture_2d<f32>;
@group(0) @binding(4) var normal_map_uv: texture_2d<f32>;
@group(0) @binding(5) var normal_map_texture: texture_2d<f32>;

@fragment
fn fs_normal_map(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    let normal = textureLoad(normal_map_normal, px, 0);
    let uv = textureLoad(normal_map_uv, px, 0);
    if !(clamp(textureLoad(normal_map_depth, px, 0).w, 0.0, 1.0) > 0.0) || !material_selected(normal_map.materials, uv.z) {
        return round_to(TARGET_FORMAT_0, normal);
    }
    let n = normalize_or_zero(normal.xyz);
    let t = normal_map_decode(bilinear_repeat(normal_map_texture, uv.xy), normal_map.strength);
    var m = n;
    if t.x != 0.0 || t.y != 0.0 || t.z != 0.0 {
        let tangent = textureLoad(normal_map_tangent, px, 0);
        m = normal_map_to_world(n, tangent.xyz, tangent.w, t, normal_map.green_up);
    }
    return round_to(TARGET_FORMAT_0, vec4<f32>(m, normal.w));
}
