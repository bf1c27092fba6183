//! Uniform buffers decoded from the bytes the GPU would hold.

mod common;

use common::*;
use mirage_wgsl::{Env, NoTextures, RuntimeError, Value};

const SRC: &str = r#"
struct Inner { a: f32, b: vec2<f32> }
struct Params {
    tint: vec3<f32>,
    strength: f32,
    offsets: array<vec4<f32>, 3>,
    scale: vec2<f32>,
    count: u32,
    flag: i32,
    m: mat3x3<f32>,
    inner: Inner,
    m2: mat2x2<f32>,
    tail: vec3<u32>,
}
struct Light { color: vec3<f32>, intensity: f32 }

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<uniform> lights: array<Light, 2>;
@group(1) @binding(3) var<uniform> extra: vec4<f32>;

fn tint() -> vec4<f32> { return vec4(params.tint, params.strength); }
fn offset(i: i32) -> vec4<f32> { return params.offsets[i]; }
fn scalars() -> vec4<f32> { return vec4(params.scale, f32(params.count), f32(params.flag)); }
fn transform(v: vec3<f32>) -> vec3<f32> { return params.m * v; }
fn column(i: u32) -> vec2<f32> { return params.m2[i]; }
fn inner() -> vec3<f32> { return vec3(params.inner.a, params.inner.b); }
fn tail() -> vec3<u32> { return params.tail; }
fn whole() -> vec4<f32> {
    let p = params;
    return vec4(p.strength, p.offsets[2].w, p.inner.b.y, p.m[2][1]);
}
fn light(i: u32) -> vec4<f32> { return vec4(lights[i].color * lights[i].intensity, lights[i].intensity); }
fn both() -> vec4<f32> { return extra * params.strength; }
"#;

/// The uniform bytes, built at the offsets the layout test checks against naga.
struct Bytes(Vec<u8>);

impl Bytes {
    fn new(len: usize) -> Bytes {
        Bytes(vec![0xAA; len]) // padding deliberately not zero
    }
    fn f32s(&mut self, at: usize, values: &[f32]) -> &mut Bytes {
        for (i, v) in values.iter().enumerate() {
            self.0[at + 4 * i..at + 4 * i + 4].copy_from_slice(&v.to_le_bytes());
        }
        self
    }
    fn u32s(&mut self, at: usize, values: &[u32]) -> &mut Bytes {
        for (i, v) in values.iter().enumerate() {
            self.0[at + 4 * i..at + 4 * i + 4].copy_from_slice(&v.to_le_bytes());
        }
        self
    }
}

fn params() -> Bytes {
    let mut b = Bytes::new(176);
    b.f32s(0, &[0.1, 0.2, 0.3])
        .f32s(12, &[0.75])
        .f32s(
            16,
            &[
                1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0,
            ],
        )
        .f32s(64, &[2.0, 3.0])
        .u32s(72, &[5])
        .u32s(76, &[(-7i32) as u32])
        // mat3x3: three columns, each padded to 16 bytes
        .f32s(80, &[1.0, 2.0, 3.0])
        .f32s(96, &[4.0, 5.0, 6.0])
        .f32s(112, &[7.0, 8.0, 9.0])
        .f32s(128, &[0.5])
        .f32s(136, &[0.25, 0.125])
        // mat2x2: columns 8 bytes apart
        .f32s(144, &[1.5, 2.5, 3.5, 4.5])
        .u32s(160, &[7, 8, 9]);
    b
}

fn lights() -> Bytes {
    let mut b = Bytes::new(32);
    b.f32s(0, &[1.0, 0.5, 0.25, 2.0])
        .f32s(16, &[0.0, 1.0, 0.0, 3.0]);
    b
}

fn extra() -> Bytes {
    let mut b = Bytes::new(16);
    b.f32s(0, &[1.0, 2.0, 4.0, 8.0]);
    b
}

fn with_env<R>(f: impl FnOnce(&Env<'_>) -> R) -> R {
    let (p, l, e) = (params(), lights(), extra());
    let uniforms = [((0, 0), &p.0[..]), ((0, 1), &l.0[..]), ((1, 3), &e.0[..])];
    f(&Env {
        uniforms: &uniforms,
        textures: &NoTextures,
    })
}

fn run(entry: &str, args: &[Value]) -> Value {
    let p = program(SRC, entry);
    with_env(|env| p.call(args, env).unwrap())
}

#[test]
fn layout_matches_naga() {
    let (module, _) = module(SRC);
    let offsets = |name: &str| -> Vec<u32> {
        let ty = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap()
            .1;
        match &ty.inner {
            naga::TypeInner::Struct { members, .. } => members.iter().map(|m| m.offset).collect(),
            _ => unreachable!(),
        }
    };
    assert_eq!(
        offsets("Params"),
        vec![0, 12, 16, 64, 72, 76, 80, 128, 144, 160]
    );
    assert_eq!(offsets("Inner"), vec![0, 8]);
    assert_eq!(offsets("Light"), vec![0, 12]);
}

#[test]
fn struct_members_with_padding() {
    assert_all_close(&vec_of(&run("tint", &[])), &[0.1, 0.2, 0.3, 0.75]);
    assert_eq!(vec_of(&run("scalars", &[])), vec![2.0, 3.0, 5.0, -7.0]);
    assert_eq!(vec_of(&run("inner", &[])), vec![0.5, 0.25, 0.125]);
    assert_eq!(
        run("tail", &[]),
        Value::Vector {
            len: 3,
            components: mirage_wgsl::Components::U32([7, 8, 9, 0])
        }
    );
    assert_eq!(vec_of(&run("whole", &[])), vec![0.75, 12.0, 0.125, 8.0]);
}

#[test]
fn arrays_by_dynamic_index() {
    let p = program(SRC, "offset");
    with_env(|env| {
        for (i, want) in [
            (0, [1.0, 2.0, 3.0, 4.0]),
            (2, [9.0, 10.0, 11.0, 12.0]),
            (5, [9.0, 10.0, 11.0, 12.0]),
            (-1, [1.0, 2.0, 3.0, 4.0]),
        ] {
            assert_eq!(
                p.call(&[Value::I32(i)], env).unwrap().as_vec4(),
                Some(want),
                "offsets[{i}]"
            );
        }
    });
    let p = program(SRC, "light");
    with_env(|env| {
        assert_eq!(
            vec_of(&p.call(&[Value::U32(0)], env).unwrap()),
            vec![2.0, 1.0, 0.5, 2.0]
        );
        assert_eq!(
            vec_of(&p.call(&[Value::U32(1)], env).unwrap()),
            vec![0.0, 3.0, 0.0, 3.0]
        );
    });
}

#[test]
fn matrices_with_column_padding() {
    let got = vec_of(&run("transform", &[Value::vec3(1.0, 0.0, -1.0)]));
    assert_eq!(got, vec![1.0 - 7.0, 2.0 - 8.0, 3.0 - 9.0]);
    let p = program(SRC, "column");
    with_env(|env| {
        assert_eq!(
            vec_of(&p.call(&[Value::U32(0)], env).unwrap()),
            vec![1.5, 2.5]
        );
        assert_eq!(
            vec_of(&p.call(&[Value::U32(1)], env).unwrap()),
            vec![3.5, 4.5]
        );
    });
}

#[test]
fn several_bindings() {
    assert_eq!(vec_of(&run("both", &[])), vec![0.75, 1.5, 3.0, 6.0]);
}

#[test]
fn missing_or_short_uniforms_are_errors() {
    let p = program(SRC, "both");
    let e = extra();
    let only_extra = [((1, 3), &e.0[..])];
    let err = p
        .call(
            &[],
            &Env {
                uniforms: &only_extra,
                textures: &NoTextures,
            },
        )
        .unwrap_err();
    assert_eq!(
        err,
        RuntimeError::MissingUniform {
            group: 0,
            binding: 0
        }
    );
    let short = [0u8; 8];
    let uniforms = [((1, 3), &e.0[..]), ((0, 0), &short[..])];
    let err = p
        .call(
            &[],
            &Env {
                uniforms: &uniforms,
                textures: &NoTextures,
            },
        )
        .unwrap_err();
    assert_eq!(
        err,
        RuntimeError::UniformTooShort {
            group: 0,
            binding: 0,
            len: 8,
            needed: 16
        }
    );
}
