// sphere_texgen.wgsl, compiled after raster.wgsl and envmap.wgsl, is SphereTexgen
// (crates/mirage-nodes/src/envmap/texgen.rs): raster.wgsl's bindings (group 0: frame, object
// slot), vertex layout and helpers place the vertex as `vs_raster` does; s and t are computed
// there as the CPU's `vertex_st` computes them (the unit eye-space position reflected by the
// unit eye-space normal, envmap.wgsl's GL_SPHERE_MAP formula) and interpolated by the hardware.

struct SphereTexgenVaryings {
    // Invariant, as in vs_raster: both culling pipelines place a vertex identically.
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) st: vec2<f32>,
}

@vertex
fn vs_sphere_texgen(v: RasterVertex) -> SphereTexgenVaryings {
    let o = raster_object;
    let world = raster_point(o.world, v.position);
    // vs_raster's world normal, then the view's rotation (Mat4::transform_vector3).
    let n = raster_world_normal(v.normal);
    let e = raster_frame.eye_from_world;
    let u = normalize_or_zero(raster_point(e, world));
    let ne = normalize_or_zero(e[0].xyz * n.x + e[1].xyz * n.y + e[2].xyz * n.z);
    // mirage_core::envmap::reflect
    let d = ne.x * u.x + ne.y * u.y + ne.z * u.z;
    let r = u - ne * (2.0 * d);
    var out: SphereTexgenVaryings;
    out.clip = raster_clip(world);
    out.st = env_sphere_st(r);
    return out;
}

@fragment
fn fs_sphere_texgen(in: SphereTexgenVaryings) -> @location(0) vec4<f32> {
    return vec4<f32>(in.st, 0.0, 1.0);
}
