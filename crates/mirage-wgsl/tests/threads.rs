//! One program called from several threads at once, and several programs on one thread.

mod common;

use common::*;
use mirage_wgsl::{Env, NoTextures, Program, Value};

const SRC: &str = r#"
struct Params { gain: f32, bias: f32 }
@group(0) @binding(0) var<uniform> params: Params;

fn shade(p: vec2<f32>) -> vec4<f32> {
    var acc = 0.0;
    for (var i = 0; i < 8; i++) {
        acc += sin(p.x * f32(i)) * cos(p.y + f32(i));
    }
    return vec4(acc * params.gain + params.bias, p, 1.0);
}
"#;

fn expected(x: f32, y: f32, gain: f32, bias: f32) -> [f32; 4] {
    let mut acc = 0.0f32;
    for i in 0..8 {
        acc += (x * i as f32).sin() * (y + i as f32).cos();
    }
    [acc * gain + bias, x, y, 1.0]
}

fn bytes(gain: f32, bias: f32) -> Vec<u8> {
    [gain.to_le_bytes(), bias.to_le_bytes()].concat()
}

#[test]
fn calls_from_several_threads_at_once() {
    let program = program(SRC, "shade");
    let uniforms = bytes(2.0, 0.5);
    let bindings = [((0, 0), &uniforms[..])];
    let env = Env {
        uniforms: &bindings,
        textures: &NoTextures,
    };
    std::thread::scope(|scope| {
        for thread in 0..4 {
            let (program, env) = (&program, &env);
            scope.spawn(move || {
                for i in 0..20_000 {
                    let (x, y) = (
                        (i % 97) as f32 * 0.1,
                        thread as f32 + (i % 13) as f32 * 0.01,
                    );
                    let got = program
                        .call(&[Value::vec2(x, y)], env)
                        .unwrap()
                        .as_vec4()
                        .unwrap();
                    let want = expected(x, y, 2.0, 0.5);
                    for k in 0..4 {
                        assert!(
                            (got[k] - want[k]).abs() < 1e-5,
                            "thread {thread} call {i}: {got:?} vs {want:?}"
                        );
                    }
                }
            });
        }
    });
}

#[test]
fn programs_alternating_on_one_thread() {
    let (module, info) = module(SRC);
    // More programs than frames are cached per thread, used round-robin.
    let programs: Vec<Program> = (0..11)
        .map(|_| Program::new(&module, &info, "shade").unwrap())
        .collect();
    let other = program("fn f(x: f32) -> f32 { let k = 3.0; return x * k; }", "f");
    for round in 0..50 {
        for (n, p) in programs.iter().enumerate() {
            let uniforms = bytes(n as f32, round as f32);
            let bindings = [((0, 0), &uniforms[..])];
            let env = Env {
                uniforms: &bindings,
                textures: &NoTextures,
            };
            let got = p
                .call(&[Value::vec2(0.3, 0.7)], &env)
                .unwrap()
                .as_vec4()
                .unwrap();
            let want = expected(0.3, 0.7, n as f32, round as f32);
            assert!((got[0] - want[0]).abs() < 1e-5, "{got:?} vs {want:?}");
            assert_eq!(
                f32_of(other.call(&[Value::F32(n as f32)], &Env::EMPTY).unwrap()),
                3.0 * n as f32
            );
        }
    }
}

#[test]
fn programs_are_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<Program>();
}

/// A `Textures` whose loads run another program: calls nest on one thread.
struct Nested<'p> {
    inner: &'p Program,
}

impl mirage_wgsl::Textures for Nested<'_> {
    fn dimensions(&self, _: (u32, u32)) -> (u32, u32) {
        (1, 1)
    }
    fn load(&self, _: (u32, u32), x: i32, _: i32) -> [f32; 4] {
        let v = f32_of(
            self.inner
                .call(&[Value::F32(x as f32)], &Env::EMPTY)
                .unwrap(),
        );
        [v, 0.0, 0.0, 1.0]
    }
    fn sample_level(&self, _: (u32, u32), _: (u32, u32), _: f32, _: f32, _: f32) -> [f32; 4] {
        [0.0; 4]
    }
}

#[test]
fn calls_nest_inside_texture_callbacks() {
    let inner = program(
        "fn f(x: f32) -> f32 { var y = x; y *= 10.0; return y; }",
        "f",
    );
    let outer = program(
        "@group(0) @binding(0) var t: texture_2d<f32>;\n\
         fn g(x: i32) -> f32 { var a = 1.0; a += textureLoad(t, vec2(x, 0), 0).x; return a; }",
        "g",
    );
    let textures = Nested { inner: &inner };
    let env = Env {
        uniforms: &[],
        textures: &textures,
    };
    assert_eq!(f32_of(outer.call(&[Value::I32(4)], &env).unwrap()), 41.0);
    assert_eq!(f32_of(outer.call(&[Value::I32(-2)], &env).unwrap()), -19.0);
}
