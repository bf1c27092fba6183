// bake_normal_map.wgsl, compiled after height.wgsl and bump.wgsl, is BakeNormalMap
// (mirage_nodes' bump::bake, BakeSettings::texel).

struct BakeParams {
    // kind 3: the height file bound at 1.
    height: HeightParams,
    // A plane's (|P_u|, |P_v|), or a sphere's (radius, 0).
    size: vec2<f32>,
    scale: f32,
    // 1: green up the image.
    green_up: u32,
    // The map's side in texels.
    side: f32,
    // 1 for a sphere.
    sphere: u32,
    _pad0: f32,
    _pad1: f32,
}

// Surface::frame: (|P_u|, |P_v|) at v, and the curvature.
struct BakeFrame {
    size: vec2<f32>,
    curvature: f32,
}

fn bake_frame(v: f32) -> BakeFrame {
    if bake.sphere == 1u {
        let pi = 3.14159265358979323846;
        let r = bake.size.x;
        return BakeFrame(vec2<f32>(2.0 * pi * r * sin(pi * v), pi * r), 1.0 / r);
    }
    return BakeFrame(bake.size, 0.0);
}

@group(0) @binding(0) var<uniform> bake: BakeParams;
@group(0) @binding(1) var bake_height_map: texture_2d<f32>;

@fragment
fn fs_bake_normal_map(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    let n = bake.side;
    let uv = vec2<f32>((f32(px.x) + 0.5) / n, (f32(px.y) + 0.5) / n);
    let h = height_at(bake.height, bake_height_map, uv);
    let frame = bake_frame(uv.y);
    let t = normal_map_from_height(h.h * bake.scale, h.du * bake.scale, h.dv * bake.scale, frame.size, frame.curvature, bake.green_up);
    return round_to(TARGET_FORMAT_0, normal_map_encode(t));
}
