// gouraud.wgsl, compiled after raster.wgsl and shade.wgsl's pixel library, is `Gouraud`
// (crates/mirage-nodes/src/shade/gouraud.rs): raster.wgsl's bindings, vertex layout and helpers,
// and Shade's lighting formula.
// `vs_gouraud` places the vertex as `vs_raster` does and lights it as `vertex_color` does: Shade's
// formula at a covered texel with the vertex's position, normal and the object's material; the
// hardware interpolates the colour perspective-correctly.

@group(1) @binding(0) var<uniform> shade_params: ShadeParams;

struct GouraudVaryings {
    // Invariant, as in vs_raster: both culling pipelines place a vertex identically.
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) color: vec4<f32>,
}

@vertex
fn vs_gouraud(v: RasterVertex) -> GouraudVaryings {
    let o = raster_object;
    let world = raster_point(o.world, v.position);
    let n = raster_world_normal(v.normal);
    // Raster's untextured albedo (the texture's 1 included).
    let c = o.base_color;
    let albedo = vec4<f32>(c.x * 1.0 * o.k, c.y * 1.0 * o.k, c.z * 1.0 * o.k, o.k * 1.0);
    var out: GouraudVaryings;
    out.clip = raster_clip(world);
    out.color = shade_pixel(vec2<i32>(0), vec4<f32>(0.0, 0.0, 0.0, 1.0), vec4<f32>(world, 1.0), vec4<f32>(n, 1.0), albedo, o.material);
    return out;
}

@fragment
fn fs_gouraud(in: GouraudVaryings) -> @location(0) vec4<f32> {
    return round_to(TARGET_FORMAT_0, in.color);
}
