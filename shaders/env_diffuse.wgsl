// env_diffuse.wgsl, compiled after envmap.wgsl, is EnvDiffuse (mirage_nodes' envmap::diffuse,
// DiffuseSettings::pixel): color + albedo · D(n), D the irradiance map looked up along the unit
// normal (mirage_core::envmap::irradiance::lit_diffuse).

// The irradiance map's layout code (ENV_LATLONG …); 1 where `color` is connected.
override env_layout: u32 = 0u;
override diffuse_has_color: u32 = 0u;

// Binding 0 is the parameters' (EnvDiffuse has none).

@group(0) @binding(1) var diffuse_depth: texture_2d<f32>;
@group(0) @binding(2) var diffuse_normal: texture_2d<f32>;
@group(0) @binding(3) var diffuse_albedo: texture_2d<f32>;
@group(0) @binding(4) var diffuse_irradiance: texture_2d<f32>;
@group(0) @binding(5) var diffuse_color: texture_2d<f32>;


@fragment
fn fs_env_diffuse(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    let albedo = textureLoad(diffuse_albedo, px, 0);
    var color = vec4<f32>(0.0, 0.0, 0.0, albedo.w);
    if diffuse_has_color == 1u {
        color = textureLoad(diffuse_color, px, 0);
    }
    if !(clamp(textureLoad(diffuse_depth, px, 0).w, 0.0, 1.0) > 0.0) {
        if diffuse_has_color == 1u {
            return round_to(TARGET_FORMAT_0, color);
        }
        return round_to(TARGET_FORMAT_0, vec4<f32>(0.0));
    }
    let n = normalize_or_zero(textureLoad(diffuse_normal, px, 0).xyz);
    let d = env_lookup(env_layout, diffuse_irradiance, n);
    return round_to(TARGET_FORMAT_0, vec4<f32>(color.xyz + albedo.xyz * d.xyz, color.w));
}
