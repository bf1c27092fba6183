// env_background.wgsl, compiled after envmap.wgsl, is EnvBackground (mirage_nodes'
// envmap::background): the map along the camera's ray through each pixel centre, opaque.

// The map's layout code (ENV_LATLONG …); TARGET_FORMAT_0 (common.wgsl) rounds the result.
override env_background_layout: u32 = 0u;

@group(0) @binding(0) var<uniform> background_camera: EnvCamera;
@group(0) @binding(1) var background_env: texture_2d<f32>;

@fragment
fn fs_env_background(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let px = pixel_of(position);
    let d = env_camera_dir(background_camera, env_background_layout, env_camera_ray(background_camera, px));
    let c = env_lookup(env_background_layout, background_env, d);
    return round_to(TARGET_FORMAT_0, vec4<f32>(c.xyz, 1.0));
}
