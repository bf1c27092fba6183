// bump_map.wgsl, compiled after height.wgsl and bump.wgsl, is BumpMap (mirage_nodes'
// bump::bump_map, BumpSettings::pixel).

struct BumpParams {
    // kind 3: the height file bound at 6.
    height: HeightParams,
    // MaterialMask::words.
    materials: vec2<u32>,
    scale: f32,
    _pad0: f32,
}

@group(0) @binding(0) var<uniform> bump: BumpParams;
@group(0) @binding(1) var bump_depth: texture_2d<f32>;
@group(0) @binding(2) var bump_normal_in: texture_2d<f32>;
@group(0) @binding(3) var bump_tangent: texture_2d<f32>;
@group(0) @binding(4) var bump_bitangent: texture_2d<f32>;
@group(0) @binding(5) var bump_uv: texture_2d<f32>;
@group(0) @binding(6) var bump_height_map: texture_2d<f32>;

@fragment
fn fs_bump_map(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    let normal = textureLoad(bump_normal_in, px, 0);
    let uv = textureLoad(bump_uv, px, 0);
    if !(clamp(textureLoad(bump_depth, px, 0).w, 0.0, 1.0) > 0.0) || !material_selected(bump.materials, uv.z) {
        return round_to(TARGET_FORMAT_0, normal);
    }
    let n = normalize_or_zero(normal.xyz);
    let h = height_at(bump.height, bump_height_map, uv.xy);
    let m = bump_normal(n, textureLoad(bump_tangent, px, 0).xyz, textureLoad(bump_bitangent, px, 0).xyz, h.du * bump.scale, h.dv * bump.scale);
    return round_to(TARGET_FORMAT_0, vec4<f32>(m, normal.w));
}
