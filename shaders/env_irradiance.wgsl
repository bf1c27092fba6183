// env_irradiance.wgsl, compiled after envmap.wgsl, is EnvIrradiance's sum
// (mirage_core::envmap::irradiance::diffuse_map): each texel of the map made is
// D(n) = Σ L_j · Δω_j · max(0, n·ω_j) / π over the latitude-longitude grid at binding 1, n the
// texel's centre direction, ω_j a grid texel's centre direction, Δω_j its solid angle.

struct EnvIrradianceParams {
    // The map made: its layout and size in texels.
    map_layout: u32,
    _pad0: u32,
    width: f32,
    height: f32,
}

@group(0) @binding(0) var<uniform> irr: EnvIrradianceParams;
@group(0) @binding(1) var irr_grid: texture_2d<f32>;

const IRR_PI: f32 = 3.14159265358979323846;

// mirage_core::envmap::irradiance::latlong_texel_solid_angle.
fn irr_solid_angle(y: u32, w: f32, h: f32) -> f32 {
    let top = cos(IRR_PI * f32(y) / h);
    let bottom = cos(IRR_PI * f32(y + 1u) / h);
    return (2.0 * IRR_PI / w) * (top - bottom);
}

@fragment
fn fs_env_irradiance(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    let n = env_texel_dir(irr.map_layout, vec2<f32>(irr.width, irr.height), f32(px.x) + 0.5, f32(px.y) + 0.5);
    let size = textureDimensions(irr_grid);
    let grid = vec2<f32>(f32(size.x), f32(size.y));
    var sum = vec3<f32>(0.0);
    for (var y = 0u; y < size.y; y++) {
        let solid = irr_solid_angle(y, grid.x, grid.y);
        for (var x = 0u; x < size.x; x++) {
            let w = env_texel_dir(ENV_LATLONG, grid, f32(x) + 0.5, f32(y) + 0.5);
            let d = n.x * w.x + n.y * w.y + n.z * w.z;
            let k = solid * max(d, 0.0);
            sum = sum + textureLoad(irr_grid, vec2<u32>(x, y), 0).xyz * k;
        }
    }
    return round_to(TARGET_FORMAT_0, vec4<f32>(sum / IRR_PI, 1.0));
}
