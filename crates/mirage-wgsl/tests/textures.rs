//! textureLoad, textureSampleLevel and textureDimensions through a test `Textures`.

mod common;

use std::sync::Mutex;

use common::*;
use mirage_wgsl::{Env, Textures, Value};

/// (texture, sampler, u, v, level) of one textureSampleLevel.
type Sample = ((u32, u32), (u32, u32), f32, f32, f32);

/// Texel (x, y) of the texture at binding (g, b) is [x, y, 10 g + b, 1]; samples echo their inputs.
struct Probe {
    size: (u32, u32),
    samples: Mutex<Vec<Sample>>,
}

impl Probe {
    fn new() -> Probe {
        Probe {
            size: (4, 3),
            samples: Mutex::new(Vec::new()),
        }
    }
}

impl Textures for Probe {
    fn dimensions(&self, binding: (u32, u32)) -> (u32, u32) {
        (self.size.0 + binding.1, self.size.1)
    }
    fn load(&self, binding: (u32, u32), x: i32, y: i32) -> [f32; 4] {
        let (w, h) = self.dimensions(binding);
        if x < 0 || y < 0 || x >= w as i32 || y >= h as i32 {
            return [0.0; 4];
        }
        [x as f32, y as f32, (10 * binding.0 + binding.1) as f32, 1.0]
    }
    fn sample_level(
        &self,
        binding: (u32, u32),
        sampler: (u32, u32),
        u: f32,
        v: f32,
        level: f32,
    ) -> [f32; 4] {
        self.samples
            .lock()
            .unwrap()
            .push((binding, sampler, u, v, level));
        [u, v, level, (10 * sampler.0 + sampler.1) as f32]
    }
}

const SRC: &str = r#"
@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(2) var other: texture_2d<f32>;
@group(1) @binding(5) var linear: sampler;

fn size() -> vec4<u32> { return vec4(textureDimensions(src), textureDimensions(other, 0)); }
fn load(p: vec2<i32>) -> vec4<f32> { return textureLoad(src, p, 0); }
fn load_u(p: vec2<u32>) -> vec4<f32> { return textureLoad(other, p, 0u); }
fn sample(uv: vec2<f32>, level: f32) -> vec4<f32> { return textureSampleLevel(src, linear, uv, level); }
fn sample_zero(uv: vec2<f32>) -> vec4<f32> { return textureSampleLevel(other, linear, uv, 0.0); }
fn clamped(uv: vec2<f32>) -> vec4<f32> { return textureSampleBaseClampToEdge(src, linear, uv); }
fn box(p: vec2<i32>) -> vec4<f32> {
    var sum = vec4(0.0);
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            sum += textureLoad(src, p + vec2(dx, dy), 0);
        }
    }
    return sum / 9.0;
}
fn normalized(p: vec2<i32>) -> vec2<f32> {
    let size = vec2<f32>(textureDimensions(src));
    return (vec2<f32>(p) + 0.5) / size;
}
"#;

fn run(probe: &Probe, entry: &str, args: &[Value]) -> Value {
    program(SRC, entry)
        .call(
            args,
            &Env {
                uniforms: &[],
                textures: probe,
            },
        )
        .unwrap()
}

#[test]
fn dimensions() {
    let probe = Probe::new();
    assert_eq!(run(&probe, "size", &[]), Value::vec4_u32(4, 3, 6, 3));
    assert_all_close(
        &vec_of(&run(&probe, "normalized", &[Value::vec2_i32(1, 2)])),
        &[1.5 / 4.0, 2.5 / 3.0],
    );
}

#[test]
fn loads_pass_coordinates_and_binding() {
    let probe = Probe::new();
    assert_eq!(
        run(&probe, "load", &[Value::vec2_i32(2, 1)]).as_vec4(),
        Some([2.0, 1.0, 0.0, 1.0])
    );
    assert_eq!(
        run(&probe, "load", &[Value::vec2_i32(-1, 0)]).as_vec4(),
        Some([0.0; 4])
    );
    assert_eq!(
        run(&probe, "load_u", &[Value::vec2_u32(5, 2)]).as_vec4(),
        Some([5.0, 2.0, 2.0, 1.0])
    );
    // A u32 coordinate past i32::MAX stays outside the image.
    assert_eq!(
        run(&probe, "load_u", &[Value::vec2_u32(u32::MAX, 0)]).as_vec4(),
        Some([0.0; 4])
    );
}

#[test]
fn box_filter_over_loads() {
    let probe = Probe::new();
    let want = |x: i32, y: i32| {
        let mut sum = [0.0f32; 4];
        for dy in -1..=1 {
            for dx in -1..=1 {
                let t = probe.load((0, 0), x + dx, y + dy);
                for k in 0..4 {
                    sum[k] += t[k];
                }
            }
        }
        sum.map(|s| s / 9.0)
    };
    let p = program(SRC, "box");
    let env = Env {
        uniforms: &[],
        textures: &probe,
    };
    for (x, y) in [(0, 0), (1, 1), (3, 2), (2, 0)] {
        let got = p
            .call(&[Value::vec2_i32(x, y)], &env)
            .unwrap()
            .as_vec4()
            .unwrap();
        assert_all_close(&got, &want(x, y));
    }
}

#[test]
fn samples_pass_sampler_and_level() {
    let probe = Probe::new();
    let got = run(
        &probe,
        "sample",
        &[Value::vec2(0.25, 0.75), Value::F32(1.5)],
    );
    assert_eq!(got.as_vec4(), Some([0.25, 0.75, 1.5, 15.0]));
    let got = run(&probe, "sample_zero", &[Value::vec2(0.5, 0.5)]);
    assert_eq!(got.as_vec4(), Some([0.5, 0.5, 0.0, 15.0]));
    let samples = probe.samples.lock().unwrap();
    assert_eq!(samples[0], ((0, 0), (1, 5), 0.25, 0.75, 1.5));
    assert_eq!(samples[1], ((0, 2), (1, 5), 0.5, 0.5, 0.0));
}

#[test]
fn sample_base_clamp_to_edge_keeps_half_a_texel_inside() {
    let probe = Probe::new();
    let got = run(&probe, "clamped", &[Value::vec2(-1.0, 0.5)])
        .as_vec4()
        .unwrap();
    assert_all_close(&got[..3], &[0.5 / 4.0, 0.5, 0.0]);
    let got = run(&probe, "clamped", &[Value::vec2(2.0, 1.0)])
        .as_vec4()
        .unwrap();
    assert_all_close(&got[..2], &[1.0 - 0.5 / 4.0, 1.0 - 0.5 / 3.0]);
}
