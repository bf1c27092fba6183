//! Texture and sampler parameters: each call binds them to globals at compile time, and the
//! callee is compiled once per distinct binding.

mod common;

use std::sync::Mutex;

use common::*;
use mirage_wgsl::{Env, Textures, Value};

/// (texture, sampler, u, v, level) of one textureSampleLevel.
type Sample = ((u32, u32), (u32, u32), f32, f32, f32);

/// (binding, (width, height), texels row by row) of one image.
type Image = ((u32, u32), (u32, u32), Vec<[f32; 4]>);

/// A few small images, each at its own binding, with texel values unlike each other's.
struct Images {
    images: Vec<Image>,
    samples: Mutex<Vec<Sample>>,
}

impl Images {
    fn new() -> Images {
        let image = |w: u32, h: u32, seed: u32| {
            let texels = (0..w * h)
                .map(|i| {
                    // A cheap hash: texel values differ between texels and between images.
                    let mut x = i.wrapping_mul(2_654_435_761) ^ seed.wrapping_mul(40_503);
                    std::array::from_fn(|_| {
                        x ^= x << 13;
                        x ^= x >> 17;
                        x ^= x << 5;
                        (x % 10_000) as f32 / 10_000.0 * 4.0 - 1.0
                    })
                })
                .collect();
            ((w, h), texels)
        };
        let (s1, t1) = image(5, 3, 1);
        let (s2, t2) = image(3, 4, 2);
        let (s3, t3) = image(2, 2, 3);
        Images {
            images: vec![((0, 1), s1, t1), ((0, 2), s2, t2), ((1, 0), s3, t3)],
            samples: Mutex::new(Vec::new()),
        }
    }

    fn image(&self, binding: (u32, u32)) -> (u32, u32, &[[f32; 4]]) {
        let (_, (w, h), texels) = self
            .images
            .iter()
            .find(|i| i.0 == binding)
            .unwrap_or_else(|| panic!("no image at {binding:?}"));
        (*w, *h, texels)
    }
}

impl Textures for Images {
    fn dimensions(&self, binding: (u32, u32)) -> (u32, u32) {
        let (w, h, _) = self.image(binding);
        (w, h)
    }
    fn load(&self, binding: (u32, u32), x: i32, y: i32) -> [f32; 4] {
        let (w, h, texels) = self.image(binding);
        if x < 0 || y < 0 || x >= w as i32 || y >= h as i32 {
            return [0.0; 4];
        }
        texels[(y as u32 * w + x as u32) as usize]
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

fn env(images: &Images) -> Env<'_> {
    Env {
        uniforms: &[],
        textures: images,
    }
}

fn vec4s(v: Value) -> Vec<[f32; 4]> {
    match v {
        Value::Array(items) => items.iter().map(|i| i.as_vec4().unwrap()).collect(),
        other => panic!("not an array: {other:?}"),
    }
}

/// The helper mirage appends to every user module, as it is.
const SAMPLE_BILINEAR: &str = r#"
fn lerp_texel(a: vec4<f32>, b: vec4<f32>, t: f32) -> vec4<f32> {
    return select(a + (b - a) * t, a, t == 0.0);
}
fn sample_bilinear(t: texture_2d<f32>, uv: vec2<f32>) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(t));
    let p = uv * vec2<f32>(size) - 0.5;
    let p0 = floor(p);
    let f = p - p0;
    let lo = clamp(vec2<i32>(p0), vec2<i32>(0), size - 1);
    let hi = clamp(vec2<i32>(p0) + 1, vec2<i32>(0), size - 1);
    let top = lerp_texel(textureLoad(t, lo, 0), textureLoad(t, vec2<i32>(hi.x, lo.y), 0), f.x);
    let bottom = lerp_texel(textureLoad(t, vec2<i32>(lo.x, hi.y), 0), textureLoad(t, hi, 0), f.x);
    return lerp_texel(top, bottom, f.y);
}
"#;

/// `sample_bilinear` in Rust, operation for operation.
fn bilinear(images: &Images, binding: (u32, u32), u: f32, v: f32) -> [f32; 4] {
    let (w, h, _) = images.image(binding);
    let size = [w as i32, h as i32];
    let p = [u * size[0] as f32 - 0.5, v * size[1] as f32 - 0.5];
    let p0 = p.map(f32::floor);
    let f = [p[0] - p0[0], p[1] - p0[1]];
    let lo = [0, 1].map(|k| (p0[k] as i32).clamp(0, size[k] - 1));
    let hi = [0, 1].map(|k| (p0[k] as i32 + 1).clamp(0, size[k] - 1));
    let lerp = |a: [f32; 4], b: [f32; 4], t: f32| {
        std::array::from_fn(|k| {
            if t == 0.0 {
                a[k]
            } else {
                a[k] + (b[k] - a[k]) * t
            }
        })
    };
    let load = |x, y| images.load(binding, x, y);
    let top = lerp(load(lo[0], lo[1]), load(hi[0], lo[1]), f[0]);
    let bottom = lerp(load(lo[0], hi[1]), load(hi[0], hi[1]), f[0]);
    lerp(top, bottom, f[1])
}

#[test]
fn sample_bilinear_on_two_textures_matches_rust() {
    let src = format!(
        "@group(0) @binding(1) var input: texture_2d<f32>;\n\
         @group(0) @binding(2) var other: texture_2d<f32>;\n\
         {SAMPLE_BILINEAR}\n\
         fn entry(uv: vec2<f32>) -> array<vec4<f32>, 2> {{\n\
             return array(sample_bilinear(input, uv), sample_bilinear(other, uv));\n\
         }}\n"
    );
    let images = Images::new();
    let p = program(&src, "entry");
    let uvs = [
        (0.5, 0.5),
        (0.0, 0.0),
        (1.0, 1.0),
        (0.0, 1.0),
        (1.0, 0.0),
        (0.1, 0.9),
        (0.37, 0.61),
        (0.73, 0.12),
        (-0.3, 0.4),
        (1.4, -0.2),
        (2.5, 3.0),
        (-1.0, -1.0),
        (0.5 / 5.0, 0.5 / 3.0),
    ];
    for (u, v) in uvs {
        let got = vec4s(p.call(&[Value::vec2(u, v)], &env(&images)).unwrap());
        let want_input = bilinear(&images, (0, 1), u, v);
        let want_other = bilinear(&images, (0, 2), u, v);
        assert_ne!(
            want_input, want_other,
            "the images must differ at ({u}, {v})"
        );
        assert_all_close(&got[0], &want_input);
        assert_all_close(&got[1], &want_other);
    }
}

const CHAIN: &str = r#"
@group(0) @binding(1) var a: texture_2d<f32>;
@group(0) @binding(2) var b: texture_2d<f32>;
@group(1) @binding(0) var c: texture_2d<f32>;

// The texture parameter after a value parameter, and a second texture parameter.
fn g(scale: f32, t: texture_2d<f32>, p: vec2<i32>) -> vec4<f32> {
    let size = vec2<f32>(textureDimensions(t));
    return textureLoad(t, p, 0) * scale + vec4(size, 0.0, 0.0);
}
fn f(t: texture_2d<f32>, p: vec2<i32>, u: texture_2d<f32>) -> vec4<f32> {
    return g(2.0, t, p) - textureLoad(u, p, 0);
}
fn entry(p: vec2<i32>) -> array<vec4<f32>, 5> {
    return array(f(a, p, c), f(b, p, c), f(a, p, c), g(1.0, b, p), f(c, p, a));
}
"#;

#[test]
fn handle_parameters_pass_through_a_chain_of_calls() {
    let images = Images::new();
    let p = program(CHAIN, "entry");
    let g = |scale: f32, t: (u32, u32), x: i32, y: i32| {
        let (w, h) = images.dimensions(t);
        let texel = images.load(t, x, y);
        let size = [w as f32, h as f32, 0.0, 0.0];
        std::array::from_fn::<f32, 4, _>(|k| texel[k] * scale + size[k])
    };
    let f = |t: (u32, u32), x: i32, y: i32, u: (u32, u32)| {
        let (gt, ut) = (g(2.0, t, x, y), images.load(u, x, y));
        std::array::from_fn::<f32, 4, _>(|k| gt[k] - ut[k])
    };
    let (a, b, c) = ((0, 1), (0, 2), (1, 0));
    for (x, y) in [(0, 0), (1, 1), (1, 0), (0, 1)] {
        let got = vec4s(p.call(&[Value::vec2_i32(x, y)], &env(&images)).unwrap());
        let want = [
            f(a, x, y, c),
            f(b, x, y, c),
            f(a, x, y, c),
            g(1.0, b, x, y),
            f(c, x, y, a),
        ];
        assert_ne!(want[0], want[1], "a and b must differ at ({x}, {y})");
        for (got, want) in got.iter().zip(&want) {
            assert_all_close(got, want);
        }
    }
}

#[test]
fn sampler_parameters_reach_texture_sample_level() {
    let src = r#"
@group(0) @binding(1) var a: texture_2d<f32>;
@group(0) @binding(2) var b: texture_2d<f32>;
@group(2) @binding(3) var linear: sampler;
@group(2) @binding(4) var nearest: sampler;

fn sample_at(t: texture_2d<f32>, s: sampler, uv: vec2<f32>, level: f32) -> vec4<f32> {
    return textureSampleLevel(t, s, uv, level);
}
fn twice(s: sampler, t: texture_2d<f32>, uv: vec2<f32>) -> vec4<f32> {
    return sample_at(t, s, uv, 0.5) + sample_at(t, s, uv * 2.0, 1.0);
}
fn entry(uv: vec2<f32>) -> array<vec4<f32>, 3> {
    return array(sample_at(a, linear, uv, 2.0), twice(nearest, b, uv), sample_at(b, linear, uv, 0.0));
}
"#;
    let images = Images::new();
    let got = vec4s(
        program(src, "entry")
            .call(&[Value::vec2(0.25, 0.5)], &env(&images))
            .unwrap(),
    );
    assert_eq!(
        got,
        [
            [0.25, 0.5, 2.0, 23.0],
            [0.25 + 0.5, 0.5 + 1.0, 1.5, 48.0],
            [0.25, 0.5, 0.0, 23.0],
        ]
    );
    assert_eq!(
        *images.samples.lock().unwrap(),
        [
            ((0, 1), (2, 3), 0.25, 0.5, 2.0),
            ((0, 2), (2, 4), 0.25, 0.5, 0.5),
            ((0, 2), (2, 4), 0.5, 1.0, 1.0),
            ((0, 2), (2, 3), 0.25, 0.5, 0.0),
        ]
    );
}

#[test]
fn a_global_used_directly_and_through_a_parameter_agree() {
    let src = format!(
        "@group(0) @binding(1) var input: texture_2d<f32>;\n\
         {SAMPLE_BILINEAR}\n\
         fn direct(uv: vec2<f32>) -> vec4<f32> {{\n\
             let size = vec2<i32>(textureDimensions(input));\n\
             let p = uv * vec2<f32>(size) - 0.5;\n\
             let p0 = floor(p);\n\
             let f = p - p0;\n\
             let lo = clamp(vec2<i32>(p0), vec2<i32>(0), size - 1);\n\
             let hi = clamp(vec2<i32>(p0) + 1, vec2<i32>(0), size - 1);\n\
             let top = lerp_texel(textureLoad(input, lo, 0), textureLoad(input, vec2<i32>(hi.x, lo.y), 0), f.x);\n\
             let bottom = lerp_texel(textureLoad(input, vec2<i32>(lo.x, hi.y), 0), textureLoad(input, hi, 0), f.x);\n\
             return lerp_texel(top, bottom, f.y);\n\
         }}\n\
         fn through(uv: vec2<f32>) -> vec4<f32> {{ return sample_bilinear(input, uv); }}\n"
    );
    let images = Images::new();
    let (direct, through) = (program(&src, "direct"), program(&src, "through"));
    for (u, v) in [(0.3, 0.7), (0.0, 0.0), (1.2, -0.1), (0.9, 0.5)] {
        let args = [Value::vec2(u, v)];
        assert_eq!(
            direct.call(&args, &env(&images)).unwrap(),
            through.call(&args, &env(&images)).unwrap()
        );
    }
}
