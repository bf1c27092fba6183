//! Every supported builtin at a few points, against values computed here.

mod common;

use std::f32::consts::{FRAC_PI_4, PI};

use common::*;
use mirage_wgsl::{Components, Env, Program, Value};

type F1 = fn(f32) -> f32;
type F2 = fn(f32, f32) -> f32;
type F3 = fn(f32, f32, f32) -> f32;

const UNARY: &[(&str, F1)] = &[
    ("abs", f32::abs),
    ("floor", f32::floor),
    ("ceil", f32::ceil),
    ("round", f32::round_ties_even),
    ("fract", |x| x - x.floor()),
    ("trunc", f32::trunc),
    ("sqrt", f32::sqrt),
    ("inverseSqrt", |x| 1.0 / x.sqrt()),
    ("exp", f32::exp),
    ("exp2", f32::exp2),
    ("log", f32::ln),
    ("log2", f32::log2),
    ("sin", f32::sin),
    ("cos", f32::cos),
    ("tan", f32::tan),
    ("asin", f32::asin),
    ("acos", f32::acos),
    ("atan", f32::atan),
    ("sinh", f32::sinh),
    ("cosh", f32::cosh),
    ("tanh", f32::tanh),
    ("asinh", f32::asinh),
    ("acosh", f32::acosh),
    ("atanh", f32::atanh),
    ("sign", |x| {
        if x > 0.0 {
            1.0
        } else if x < 0.0 {
            -1.0
        } else {
            0.0
        }
    }),
    ("saturate", |x| x.clamp(0.0, 1.0)),
    ("radians", f32::to_radians),
    ("degrees", f32::to_degrees),
];

const BINARY: &[(&str, F2)] = &[
    ("min", f32::min),
    ("max", f32::max),
    ("pow", f32::powf),
    ("atan2", f32::atan2),
    ("step", |edge, x| if edge <= x { 1.0 } else { 0.0 }),
];

const TERNARY: &[(&str, F3)] = &[
    ("clamp", |e, lo, hi| e.max(lo).min(hi)),
    ("mix", |a, b, t| a * (1.0 - t) + b * t),
    ("smoothstep", |lo, hi, x| {
        let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    }),
    ("fma", f32::mul_add),
];

/// One function per builtin: `t_NAME(a, b, c)` applies NAME to its first arguments.
fn source() -> String {
    let mut src = String::new();
    for (name, _) in UNARY {
        src += &format!("fn t_{name}(a: f32) -> f32 {{ return {name}(a); }}\n");
        src += &format!("fn v_{name}(a: vec3<f32>) -> vec3<f32> {{ return {name}(a); }}\n");
    }
    for (name, _) in BINARY {
        src += &format!("fn t_{name}(a: f32, b: f32) -> f32 {{ return {name}(a, b); }}\n");
    }
    for (name, _) in TERNARY {
        src +=
            &format!("fn t_{name}(a: f32, b: f32, c: f32) -> f32 {{ return {name}(a, b, c); }}\n");
        src += &format!(
            "fn v_{name}(a: vec2<f32>, b: vec2<f32>, c: vec2<f32>) -> vec2<f32> {{ return {name}(a, b, c); }}\n"
        );
    }
    src
}

fn programs() -> (String, impl Fn(&str) -> Program) {
    let src = source();
    let (module, info) = module(&src);
    let make = move |entry: &str| {
        Program::new(&module, &info, entry).unwrap_or_else(|e| panic!("{entry}: {e}"))
    };
    (src, make)
}

fn same(got: f32, want: f32, what: &str) {
    if want.is_nan() {
        assert!(got.is_nan(), "{what}: got {got}, want NaN");
    } else if want.is_infinite() {
        assert_eq!(got, want, "{what}");
    } else {
        let tolerance = 1e-6 * want.abs().max(1.0);
        assert!(
            (got - want).abs() <= tolerance,
            "{what}: got {got}, want {want}"
        );
    }
}

#[test]
fn unary_float_builtins() {
    let (_, program) = programs();
    let points = [-2.5f32, -0.75, -0.5, 0.0, 0.3, 0.5, 1.5, 2.5, 3.5, 10.0];
    for (name, f) in UNARY {
        let p = program(&format!("t_{name}"));
        let v = program(&format!("v_{name}"));
        for &x in &points {
            let got = f32_of(p.call(&[Value::F32(x)], &Env::EMPTY).unwrap());
            same(got, f(x), &format!("{name}({x})"));
        }
        let got = vec_of(&v.call(&[Value::vec3(-0.5, 0.5, 2.5)], &Env::EMPTY).unwrap());
        for (g, x) in got.iter().zip([-0.5f32, 0.5, 2.5]) {
            same(*g, f(x), &format!("{name}(vec3 … {x} …)"));
        }
    }
}

#[test]
fn binary_and_ternary_float_builtins() {
    let (_, program) = programs();
    let points = [
        (-2.0f32, 0.5f32, 1.5f32),
        (0.25, 3.0, 0.75),
        (2.0, -1.0, 0.5),
        (1.0, 1.0, 0.0),
        (0.6, 0.5, 3.0),
    ];
    for (name, f) in BINARY {
        let p = program(&format!("t_{name}"));
        for &(a, b, _) in &points {
            let got = f32_of(
                p.call(&[Value::F32(a), Value::F32(b)], &Env::EMPTY)
                    .unwrap(),
            );
            same(got, f(a, b), &format!("{name}({a}, {b})"));
        }
    }
    for (name, f) in TERNARY {
        let p = program(&format!("t_{name}"));
        let v = program(&format!("v_{name}"));
        for &(a, b, c) in &points {
            let got = f32_of(
                p.call(&[Value::F32(a), Value::F32(b), Value::F32(c)], &Env::EMPTY)
                    .unwrap(),
            );
            same(got, f(a, b, c), &format!("{name}({a}, {b}, {c})"));
        }
        let got = vec_of(
            &v.call(
                &[
                    Value::vec2(0.0, -1.0),
                    Value::vec2(2.0, 1.0),
                    Value::vec2(0.5, 0.25),
                ],
                &Env::EMPTY,
            )
            .unwrap(),
        );
        same(got[0], f(0.0, 2.0, 0.5), name);
        same(got[1], f(-1.0, 1.0, 0.25), name);
    }
}

/// Values checked by hand rather than against Rust's functions.
#[test]
fn builtin_special_values() {
    let (_, program) = programs();
    let one = |name: &str, x: f32| {
        f32_of(
            program(&format!("t_{name}"))
                .call(&[Value::F32(x)], &Env::EMPTY)
                .unwrap(),
        )
    };
    let two = |name: &str, a: f32, b: f32| {
        f32_of(
            program(&format!("t_{name}"))
                .call(&[Value::F32(a), Value::F32(b)], &Env::EMPTY)
                .unwrap(),
        )
    };
    let three = |name: &str, a: f32, b: f32, c: f32| {
        f32_of(
            program(&format!("t_{name}"))
                .call(&[Value::F32(a), Value::F32(b), Value::F32(c)], &Env::EMPTY)
                .unwrap(),
        )
    };
    // round: halfway cases to even.
    assert_eq!(one("round", 0.5), 0.0);
    assert_eq!(one("round", 1.5), 2.0);
    assert_eq!(one("round", 2.5), 2.0);
    assert_eq!(one("round", -2.5), -2.0);
    assert_eq!(one("round", 2.6), 3.0);
    assert_eq!(one("fract", -0.25), 0.75, "fract is x - floor(x)");
    assert_eq!(one("sign", 0.0), 0.0);
    assert_eq!(one("sign", -3.0), -1.0);
    assert_eq!(one("saturate", -1.0), 0.0);
    assert_eq!(one("saturate", 1.5), 1.0);
    assert_eq!(one("inverseSqrt", 4.0), 0.5);
    assert_eq!(one("exp2", 3.0), 8.0);
    assert_eq!(one("log2", 8.0), 3.0);
    assert_close(one("degrees", PI), 180.0);
    assert_close(one("radians", 180.0), PI);
    assert!(one("sqrt", -1.0).is_nan());
    // atan2 in all four quadrants.
    assert_close(two("atan2", 1.0, 1.0), FRAC_PI_4);
    assert_close(two("atan2", 1.0, -1.0), 3.0 * FRAC_PI_4);
    assert_close(two("atan2", -1.0, -1.0), -3.0 * FRAC_PI_4);
    assert_close(two("atan2", -1.0, 1.0), -FRAC_PI_4);
    assert_close(two("atan2", 0.0, -1.0), PI);
    assert_eq!(two("pow", 2.0, 10.0), 1024.0);
    assert_eq!(two("step", 0.5, 0.5), 1.0);
    assert_eq!(two("step", 0.6, 0.5), 0.0);
    assert_eq!(two("min", 1.0, -1.0), -1.0);
    assert_eq!(three("clamp", 5.0, 0.0, 1.0), 1.0);
    assert_eq!(three("clamp", -5.0, 0.0, 1.0), 0.0);
    assert_eq!(three("clamp", 0.25, 0.0, 1.0), 0.25);
    assert_eq!(three("smoothstep", 0.0, 1.0, 0.5), 0.5);
    assert_eq!(three("smoothstep", 0.0, 2.0, 0.5), 0.15625);
    assert_eq!(three("smoothstep", 0.0, 1.0, -1.0), 0.0);
    assert_eq!(three("smoothstep", 0.0, 1.0, 2.0), 1.0);
    assert_eq!(three("mix", 2.0, 4.0, 0.25), 2.5);
    assert_eq!(three("fma", 2.0, 3.0, 4.0), 10.0);
}

const GEOMETRY: &str = r#"
fn t_dot(a: vec3<f32>, b: vec3<f32>) -> f32 { return dot(a, b); }
fn t_dot4(a: vec4<f32>, b: vec4<f32>) -> f32 { return dot(a, b); }
fn t_idot(a: vec2<i32>, b: vec2<i32>) -> i32 { return dot(a, b); }
fn t_cross(a: vec3<f32>, b: vec3<f32>) -> vec3<f32> { return cross(a, b); }
fn t_length(a: vec3<f32>) -> f32 { return length(a); }
fn t_length1(a: f32) -> f32 { return length(a); }
fn t_distance(a: vec2<f32>, b: vec2<f32>) -> f32 { return distance(a, b); }
fn t_normalize(a: vec3<f32>) -> vec3<f32> { return normalize(a); }
fn t_reflect(i: vec3<f32>, n: vec3<f32>) -> vec3<f32> { return reflect(i, n); }
fn t_refract(i: vec3<f32>, n: vec3<f32>, eta: f32) -> vec3<f32> { return refract(i, n, eta); }
fn t_face(n: vec3<f32>, i: vec3<f32>, r: vec3<f32>) -> vec3<f32> { return faceForward(n, i, r); }
fn t_mix_scalar(a: vec3<f32>, b: vec3<f32>, t: f32) -> vec3<f32> { return mix(a, b, t); }
fn t_min_vec(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> { return min(a, b); }
fn t_max_vec(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> { return max(a, b); }
fn t_clamp_vec(a: vec4<f32>) -> vec4<f32> { return clamp(a, vec4(0.0), vec4(1.0)); }
fn t_step_vec(e: vec2<f32>, x: vec2<f32>) -> vec2<f32> { return step(e, x); }
fn t_modf(x: f32) -> vec2<f32> { let m = modf(x); return vec2(m.fract, m.whole); }
fn t_modf_vec(x: vec2<f32>) -> vec4<f32> { let m = modf(x); return vec4(m.fract, m.whole); }
fn t_frexp(x: f32) -> vec2<f32> { let r = frexp(x); return vec2(r.fract, f32(r.exp)); }
fn t_ldexp(x: f32, e: i32) -> f32 { return ldexp(x, e); }
"#;

#[test]
fn geometric_builtins() {
    let run = |entry: &str, args: &[Value]| call(GEOMETRY, entry, args);
    let (a, b) = ([1.0f32, 2.0, 3.0], [-4.0f32, 0.5, 2.0]);
    let v3 = |v: [f32; 3]| Value::vec3(v[0], v[1], v[2]);
    assert_close(f32_of(run("t_dot", &[v3(a), v3(b)])), -4.0 + 1.0 + 6.0);
    assert_close(
        f32_of(run(
            "t_dot4",
            &[
                Value::vec4(1.0, 2.0, 3.0, 4.0),
                Value::vec4(4.0, 3.0, 2.0, 1.0),
            ],
        )),
        20.0,
    );
    assert_eq!(
        run("t_idot", &[Value::vec2_i32(3, -4), Value::vec2_i32(5, 6)]),
        Value::I32(15 - 24)
    );
    let cross = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    assert_all_close(&vec_of(&run("t_cross", &[v3(a), v3(b)])), &cross);
    assert_close(
        f32_of(run("t_length", &[Value::vec3(3.0, 4.0, 12.0)])),
        13.0,
    );
    assert_close(f32_of(run("t_length1", &[Value::F32(-2.5)])), 2.5);
    assert_close(
        f32_of(run(
            "t_distance",
            &[Value::vec2(1.0, 1.0), Value::vec2(4.0, 5.0)],
        )),
        5.0,
    );
    assert_all_close(
        &vec_of(&run("t_normalize", &[Value::vec3(3.0, 0.0, 4.0)])),
        &[0.6, 0.0, 0.8],
    );
    // reflect(i, n) = i - 2 dot(n, i) n
    assert_all_close(
        &vec_of(&run(
            "t_reflect",
            &[Value::vec3(1.0, -1.0, 0.0), Value::vec3(0.0, 1.0, 0.0)],
        )),
        &[1.0, 1.0, 0.0],
    );
    // refract straight through with eta 1, and total internal reflection giving zero.
    assert_all_close(
        &vec_of(&run(
            "t_refract",
            &[
                Value::vec3(0.0, -1.0, 0.0),
                Value::vec3(0.0, 1.0, 0.0),
                Value::F32(1.0),
            ],
        )),
        &[0.0, -1.0, 0.0],
    );
    let s = std::f32::consts::FRAC_1_SQRT_2;
    assert_all_close(
        &vec_of(&run(
            "t_refract",
            &[
                Value::vec3(s, -s, 0.0),
                Value::vec3(0.0, 1.0, 0.0),
                Value::F32(1.5),
            ],
        )),
        &[0.0, 0.0, 0.0],
    );
    let eta = 0.5f32;
    let d = -s;
    let k = 1.0 - eta * eta * (1.0 - d * d);
    let want = [eta * s, eta * -s - (eta * d + k.sqrt()), 0.0];
    assert_all_close(
        &vec_of(&run(
            "t_refract",
            &[
                Value::vec3(s, -s, 0.0),
                Value::vec3(0.0, 1.0, 0.0),
                Value::F32(eta),
            ],
        )),
        &want,
    );
    // faceForward(n, i, r): n if dot(i, r) < 0, else -n.
    let n = Value::vec3(0.0, 0.0, 1.0);
    assert_eq!(
        vec_of(&run(
            "t_face",
            &[
                n.clone(),
                Value::vec3(0.0, 0.0, -1.0),
                Value::vec3(0.0, 0.0, 1.0)
            ]
        )),
        vec![0.0, 0.0, 1.0]
    );
    assert_eq!(
        vec_of(&run(
            "t_face",
            &[n, Value::vec3(0.0, 0.0, 1.0), Value::vec3(0.0, 0.0, 1.0)]
        )),
        vec![-0.0, -0.0, -1.0]
    );
    assert_all_close(
        &vec_of(&run(
            "t_mix_scalar",
            &[
                Value::vec3(0.0, 10.0, -2.0),
                Value::vec3(1.0, 20.0, 2.0),
                Value::F32(0.25),
            ],
        )),
        &[0.25, 12.5, -1.0],
    );
    let (p, q) = (
        Value::vec4(1.0, -2.0, 3.0, 0.5),
        Value::vec4(0.0, 5.0, 3.0, -0.5),
    );
    assert_eq!(
        vec_of(&run("t_min_vec", &[p.clone(), q.clone()])),
        vec![0.0, -2.0, 3.0, -0.5]
    );
    assert_eq!(
        vec_of(&run("t_max_vec", &[p.clone(), q])),
        vec![1.0, 5.0, 3.0, 0.5]
    );
    assert_eq!(vec_of(&run("t_clamp_vec", &[p])), vec![1.0, 0.0, 1.0, 0.5]);
    assert_eq!(
        vec_of(&run(
            "t_step_vec",
            &[Value::vec2(0.5, 0.5), Value::vec2(0.25, 0.75)]
        )),
        vec![0.0, 1.0]
    );
    assert_eq!(
        vec_of(&run("t_modf", &[Value::F32(-2.75)])),
        vec![-0.75, -2.0]
    );
    assert_eq!(
        vec_of(&run("t_modf_vec", &[Value::vec2(1.5, -0.25)])),
        vec![0.5, -0.25, 1.0, -0.0]
    );
    assert_eq!(
        vec_of(&run("t_frexp", &[Value::F32(12.0)])),
        vec![0.75, 4.0]
    );
    assert_eq!(
        vec_of(&run("t_frexp", &[Value::F32(-0.125)])),
        vec![-0.5, -2.0]
    );
    assert_eq!(
        f32_of(run("t_ldexp", &[Value::F32(0.75), Value::I32(4)])),
        12.0
    );
    assert_eq!(
        f32_of(run("t_ldexp", &[Value::F32(3.0), Value::I32(-1)])),
        1.5
    );
}

const INTEGER: &str = r#"
fn t_abs(x: i32) -> i32 { return abs(x); }
fn t_uabs(x: u32) -> u32 { return abs(x); }
fn t_sign(x: i32) -> i32 { return sign(x); }
fn t_minmax(a: i32, b: i32) -> vec2<i32> { return vec2(min(a, b), max(a, b)); }
fn t_uminmax(a: u32, b: u32) -> vec2<u32> { return vec2(min(a, b), max(a, b)); }
fn t_clamp(x: i32) -> i32 { return clamp(x, -3, 5); }
fn t_uclamp(x: u32) -> u32 { return clamp(x, 3u, 5u); }
fn t_count(x: u32) -> vec4<u32> {
    return vec4(countOneBits(x), reverseBits(x), countLeadingZeros(x), countTrailingZeros(x));
}
fn t_first(x: i32, y: u32) -> vec4<u32> {
    return vec4(bitcast<u32>(firstLeadingBit(x)), firstLeadingBit(y), bitcast<u32>(firstTrailingBit(x)), firstTrailingBit(y));
}
fn t_extract(x: i32, y: u32, o: u32, c: u32) -> vec2<u32> {
    return vec2(bitcast<u32>(extractBits(x, o, c)), extractBits(y, o, c));
}
fn t_insert(x: u32, y: u32, o: u32, c: u32) -> u32 { return insertBits(x, y, o, c); }
fn t_ivec(a: vec2<i32>) -> vec2<i32> { return abs(a) + clamp(a, vec2(-1), vec2(1)); }
"#;

fn u32s(v: Value) -> Vec<u32> {
    match v {
        Value::Vector {
            len,
            components: Components::U32(c),
        } => c[..len as usize].to_vec(),
        other => panic!("not a u32 vector: {other:?}"),
    }
}

#[test]
fn integer_builtins() {
    let run = |entry: &str, args: &[Value]| call(INTEGER, entry, args);
    assert_eq!(run("t_abs", &[Value::I32(-5)]), Value::I32(5));
    assert_eq!(
        run("t_abs", &[Value::I32(i32::MIN)]),
        Value::I32(i32::MIN),
        "abs wraps"
    );
    assert_eq!(run("t_uabs", &[Value::U32(7)]), Value::U32(7));
    assert_eq!(run("t_sign", &[Value::I32(-9)]), Value::I32(-1));
    assert_eq!(run("t_sign", &[Value::I32(0)]), Value::I32(0));
    assert_eq!(
        run("t_minmax", &[Value::I32(-2), Value::I32(3)]),
        Value::vec2_i32(-2, 3)
    );
    assert_eq!(
        run("t_uminmax", &[Value::U32(u32::MAX), Value::U32(3)]),
        Value::vec2_u32(3, u32::MAX)
    );
    assert_eq!(run("t_clamp", &[Value::I32(-10)]), Value::I32(-3));
    assert_eq!(run("t_clamp", &[Value::I32(10)]), Value::I32(5));
    assert_eq!(run("t_uclamp", &[Value::U32(1)]), Value::U32(3));
    let x = 0b1011_0000u32;
    assert_eq!(
        u32s(run("t_count", &[Value::U32(x)])),
        vec![3, x.reverse_bits(), 24, 4]
    );
    assert_eq!(u32s(run("t_count", &[Value::U32(0)])), vec![0, 0, 32, 32]);
    // Bit 0 of -1 is set: its first trailing bit is 0; it has no leading bit differing from the sign.
    assert_eq!(
        u32s(run("t_first", &[Value::I32(-1), Value::U32(0)])),
        vec![u32::MAX, u32::MAX, 0, u32::MAX]
    );
    assert_eq!(
        u32s(run("t_first", &[Value::I32(0), Value::U32(0)])),
        vec![u32::MAX; 4]
    );
    assert_eq!(
        u32s(run("t_first", &[Value::I32(12), Value::U32(12)])),
        vec![3, 3, 2, 2]
    );
    assert_eq!(
        u32s(run("t_first", &[Value::I32(-12), Value::U32(1 << 31)])),
        vec![3, 31, 2, 31]
    );
    let extract = |x: i32, y: u32, o: u32, c: u32| {
        u32s(run(
            "t_extract",
            &[Value::I32(x), Value::U32(y), Value::U32(o), Value::U32(c)],
        ))
    };
    assert_eq!(
        extract(0b1101_0000, 0b1101_0000, 4, 4),
        vec![(-3i32) as u32, 0b1101]
    );
    assert_eq!(extract(-1, u32::MAX, 0, 32), vec![u32::MAX, u32::MAX]);
    assert_eq!(extract(5, 5, 40, 4), vec![0, 0]);
    let insert = |x: u32, y: u32, o: u32, c: u32| {
        run(
            "t_insert",
            &[Value::U32(x), Value::U32(y), Value::U32(o), Value::U32(c)],
        )
    };
    assert_eq!(insert(0xffff_0000, 0xab, 4, 8), Value::U32(0xffff_0ab0));
    assert_eq!(insert(1, 0x1234_5678, 0, 32), Value::U32(0x1234_5678));
    assert_eq!(
        run("t_ivec", &[Value::vec2_i32(-7, 0)]),
        Value::vec2_i32(6, 0)
    );
}

const PACKING: &str = r#"
fn p4u(v: vec4<f32>) -> u32 { return pack4x8unorm(v); }
fn p4s(v: vec4<f32>) -> u32 { return pack4x8snorm(v); }
fn p2u(v: vec2<f32>) -> u32 { return pack2x16unorm(v); }
fn p2s(v: vec2<f32>) -> u32 { return pack2x16snorm(v); }
fn u4u(x: u32) -> vec4<f32> { return unpack4x8unorm(x); }
fn u4s(x: u32) -> vec4<f32> { return unpack4x8snorm(x); }
fn u2u(x: u32) -> vec2<f32> { return unpack2x16unorm(x); }
fn u2s(x: u32) -> vec2<f32> { return unpack2x16snorm(x); }
fn pi8(v: vec4<i32>) -> u32 { return pack4xI8(v); }
fn pu8c(v: vec4<u32>) -> u32 { return pack4xU8Clamp(v); }
fn ui8(x: u32) -> vec4<i32> { return unpack4xI8(x); }
fn uu8(x: u32) -> vec4<u32> { return unpack4xU8(x); }
"#;

#[test]
fn packing_builtins() {
    let run = |entry: &str, args: &[Value]| call(PACKING, entry, args);
    // floor(0.5 + 255 * clamp(e, 0, 1)) per byte, x in the lowest byte.
    assert_eq!(
        run("p4u", &[Value::vec4(0.0, 0.5, 1.0, 2.0)]),
        Value::U32(0xffff_8000)
    );
    assert_eq!(
        run("p4s", &[Value::vec4(-1.0, 0.5, 1.0, 0.0)]),
        Value::U32(0x007f_4081)
    );
    assert_eq!(
        run("p2u", &[Value::vec2(1.0, 0.5)]),
        Value::U32(0x8000_ffff)
    );
    assert_eq!(
        run("p2s", &[Value::vec2(-1.0, 0.5)]),
        Value::U32(0x4000_8001)
    );
    assert_all_close(
        &vec_of(&run("u4u", &[Value::U32(0xffff_8000)])),
        &[0.0, 128.0 / 255.0, 1.0, 1.0],
    );
    assert_all_close(
        &vec_of(&run("u4s", &[Value::U32(0x0080_7f81)])),
        &[-1.0, 1.0, -1.0, 0.0],
    );
    assert_all_close(
        &vec_of(&run("u2u", &[Value::U32(0x8000_ffff)])),
        &[1.0, 32768.0 / 65535.0],
    );
    assert_all_close(
        &vec_of(&run("u2s", &[Value::U32(0x4000_8001)])),
        &[-1.0, 16384.0 / 32767.0],
    );
    assert_eq!(
        run("pi8", &[Value::vec4_i32(-1, 2, -128, 127)]),
        Value::U32(0x7f80_02ff)
    );
    assert_eq!(
        run("pu8c", &[Value::vec4_u32(300, 2, 255, 0)]),
        Value::U32(0x00ff_02ff)
    );
    assert_eq!(
        run("ui8", &[Value::U32(0x7f80_02ff)]),
        Value::vec4_i32(-1, 2, -128, 127)
    );
    assert_eq!(
        run("uu8", &[Value::U32(0x7f80_02ff)]),
        Value::vec4_u32(255, 2, 128, 127)
    );
}
