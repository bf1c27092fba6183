// vertex_fog.wgsl: `VertexFog` (crates/mirage-nodes/src/fog), compiled after raster.wgsl, whose
// bindings (group 0: frame, object slot, texture), vertex layout and helpers it shares.
// `vs_vertex_fog` places the vertex as `vs_raster` does and computes the fog factor there, as
// the CPU's per-vertex closure does (eye_from_world · world position; EyeZ: −z, Radial: |p|,
// then mirage_core::fog::fog_factor); the hardware interpolates it perspective-correctly.

struct VertexFogParams {
    // Linear: (start, end); Exp, Exp2: (density, 0).
    p0: f32,
    p1: f32,
    // 0 Linear, 1 Exp, 2 Exp2 (FogMode::index).
    mode: u32,
    // bit 0: radial distance.
    flags: u32,
}

@group(1) @binding(0) var<uniform> vertex_fog: VertexFogParams;

// mirage_core::fog::fog_factor (the same as fog.wgsl's, on this file's parameters); NaN is
// found from the bits, so no compiler may fold the test away.
fn vertex_fog_factor(d: f32) -> f32 {
    var f: f32;
    if vertex_fog.mode == 0u {
        f = (vertex_fog.p1 - d) / (vertex_fog.p1 - vertex_fog.p0);
    } else if vertex_fog.mode == 1u {
        f = exp(-vertex_fog.p0 * d);
    } else {
        let x = vertex_fog.p0 * d;
        f = exp(-x * x);
    }
    if (bitcast<u32>(f) & 0x7fffffffu) > 0x7f800000u {
        return 1.0;
    }
    return clamp(f, 0.0, 1.0);
}

struct VertexFogVaryings {
    // Invariant, as in vs_raster: both culling pipelines place a vertex identically.
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) factor: f32,
}

@vertex
fn vs_vertex_fog(v: RasterVertex) -> VertexFogVaryings {
    let world = raster_point(raster_object.world, v.position);
    let eye = raster_point(raster_frame.eye_from_world, world);
    // glam's Vec3::length: sqrt of the dot product, summed left to right.
    let d = select(-eye.z, sqrt(eye.x * eye.x + eye.y * eye.y + eye.z * eye.z), (vertex_fog.flags & 1u) != 0u);
    var out: VertexFogVaryings;
    out.clip = raster_clip(world);
    out.factor = vertex_fog_factor(d);
    return out;
}

@fragment
fn fs_vertex_fog(in: VertexFogVaryings) -> @location(0) vec4<f32> {
    return vec4<f32>(in.factor, 0.0, 0.0, 1.0);
}
