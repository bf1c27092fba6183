//! Operators, broadcasting, WGSL's integer edge cases and conversions.

mod common;

use common::*;
use mirage_wgsl::{Components, Value};

const SRC: &str = r#"
fn float_ops(a: vec4<f32>, s: f32) -> vec4<f32> {
    return (a + s) * 2.0 - a / vec4(2.0) + s * a - a % vec4(1.5);
}
fn scalar_first(a: vec3<f32>, s: f32) -> vec3<f32> { return s / a - s; }
fn negate(a: vec2<f32>) -> vec2<f32> { return -a; }
fn int_vec(a: vec4<i32>, s: i32) -> vec4<i32> { return (a * s + 1) - vec4(a.w); }
fn idiv(a: i32, b: i32) -> i32 { return a / b; }
fn imod(a: i32, b: i32) -> i32 { return a % b; }
fn udiv(a: u32, b: u32) -> u32 { return a / b; }
fn umod(a: u32, b: u32) -> u32 { return a % b; }
fn fmod(a: f32, b: f32) -> f32 { return a % b; }
fn wrap_add(a: i32) -> i32 { return a + 1; }
fn wrap_sub(a: u32) -> u32 { return a - 1u; }
fn wrap_mul(a: i32, b: i32) -> i32 { return a * b; }
fn ineg(a: i32) -> i32 { return -a; }
fn shifts(a: i32, b: u32) -> vec4<i32> {
    return vec4(a << b, a >> b, i32(u32(a) >> b), a << (b + 32u));
}
fn bits(a: u32, b: u32) -> vec4<u32> { return vec4(a & b, a | b, a ^ b, ~a); }
fn compare(a: vec4<f32>, b: vec4<f32>) -> vec4<bool> { return a < b; }
fn compare_all(a: vec3<i32>, b: vec3<i32>) -> vec4<bool> {
    return vec4(all((a <= b)), any((a == b)), all((a != b)), any((a > b)));
}
fn compare_u(a: u32, b: u32) -> vec4<bool> { return vec4((a < b), (a >= b), (a == b), (a != b)); }
fn logic(a: bool, b: bool) -> vec4<bool> { return vec4((a && b), (a || b), !a, (a != b)); }
fn bool_vec(a: vec4<bool>, b: vec4<bool>) -> vec4<bool> { return (a & b) | !b; }
fn pick(a: vec3<f32>, b: vec3<f32>, c: vec3<bool>) -> vec3<f32> { return select(a, b, c); }
fn pick_scalar(a: vec2<f32>, b: vec2<f32>, c: bool) -> vec2<f32> { return select(a, b, c); }
fn to_i32(x: f32) -> i32 { return i32(x); }
fn to_u32(x: f32) -> u32 { return u32(x); }
fn i_to_f(x: i32) -> f32 { return f32(x); }
fn u_to_f(x: u32) -> f32 { return f32(x); }
fn i_to_u(x: i32) -> u32 { return u32(x); }
fn to_bool(x: f32, i: i32) -> vec2<bool> { return vec2(bool(x), bool(i)); }
fn from_bool(b: bool) -> vec3<f32> { return vec3(f32(b), f32(i32(b)), f32(u32(b))); }
fn vec_convert(v: vec4<f32>) -> vec4<i32> { return vec4<i32>(v); }
fn bitcast_u(x: f32) -> u32 { return bitcast<u32>(x); }
fn bitcast_f(x: u32) -> f32 { return bitcast<f32>(x); }
fn bitcast_vec(v: vec2<u32>) -> vec2<i32> { return bitcast<vec2<i32>>(v); }
"#;

fn call_src(entry: &str, args: &[Value]) -> Value {
    call(SRC, entry, args)
}

fn i32_of(v: Value) -> i32 {
    match v {
        Value::I32(x) => x,
        other => panic!("not an i32: {other:?}"),
    }
}

fn u32_of(v: Value) -> u32 {
    match v {
        Value::U32(x) => x,
        other => panic!("not a u32: {other:?}"),
    }
}

fn bools(v: Value) -> Vec<bool> {
    match v {
        Value::Vector {
            len,
            components: Components::Bool(b),
        } => b[..len as usize].to_vec(),
        other => panic!("not a bool vector: {other:?}"),
    }
}

fn ints(v: Value) -> Vec<i32> {
    match v {
        Value::Vector {
            len,
            components: Components::I32(c),
        } => c[..len as usize].to_vec(),
        other => panic!("not an i32 vector: {other:?}"),
    }
}

#[test]
fn float_arithmetic_broadcasts_scalars() {
    let a = [1.0f32, -2.0, 3.5, 4.0];
    let s = 0.5f32;
    let got = vec_of(&call_src(
        "float_ops",
        &[Value::vec4(a[0], a[1], a[2], a[3]), Value::F32(s)],
    ));
    let want: Vec<f32> = a
        .iter()
        .map(|&x| (x + s) * 2.0 - x / 2.0 + s * x - x % 1.5)
        .collect();
    assert_all_close(&got, &want);

    let got = vec_of(&call_src(
        "scalar_first",
        &[Value::vec3(2.0, 4.0, -8.0), Value::F32(3.0)],
    ));
    assert_all_close(&got, &[3.0 / 2.0 - 3.0, 3.0 / 4.0 - 3.0, 3.0 / -8.0 - 3.0]);
    assert_eq!(
        vec_of(&call_src("negate", &[Value::vec2(1.5, -0.0)])),
        vec![-1.5, 0.0]
    );
}

#[test]
fn integer_vectors_broadcast() {
    let got = ints(call_src(
        "int_vec",
        &[Value::vec4_i32(1, -2, 3, 10), Value::I32(3)],
    ));
    assert_eq!(got, vec![3 + 1 - 10, -6 + 1 - 10, 9 + 1 - 10, 30 + 1 - 10]);
}

#[test]
fn integer_division_follows_wgsl() {
    let idiv = |a, b| i32_of(call_src("idiv", &[Value::I32(a), Value::I32(b)]));
    let imod = |a, b| i32_of(call_src("imod", &[Value::I32(a), Value::I32(b)]));
    assert_eq!(idiv(7, 2), 3);
    assert_eq!(idiv(-7, 2), -3);
    assert_eq!(idiv(7, 0), 7, "x / 0 is x");
    assert_eq!(idiv(i32::MIN, -1), i32::MIN, "MIN / -1 is MIN");
    assert_eq!(imod(7, 3), 1);
    assert_eq!(imod(-7, 3), -1);
    assert_eq!(imod(7, 0), 0, "x % 0 is 0");
    assert_eq!(imod(i32::MIN, -1), 0);
    assert_eq!(u32_of(call_src("udiv", &[Value::U32(7), Value::U32(0)])), 7);
    assert_eq!(
        u32_of(call_src("udiv", &[Value::U32(u32::MAX), Value::U32(2)])),
        u32::MAX / 2
    );
    assert_eq!(u32_of(call_src("umod", &[Value::U32(7), Value::U32(0)])), 0);
    assert_eq!(u32_of(call_src("umod", &[Value::U32(7), Value::U32(4)])), 3);
    assert_close(
        f32_of(call_src("fmod", &[Value::F32(5.5), Value::F32(2.0)])),
        1.5,
    );
    assert_close(
        f32_of(call_src("fmod", &[Value::F32(-5.5), Value::F32(2.0)])),
        -1.5,
    );
}

#[test]
fn integers_wrap() {
    assert_eq!(
        i32_of(call_src("wrap_add", &[Value::I32(i32::MAX)])),
        i32::MIN
    );
    assert_eq!(u32_of(call_src("wrap_sub", &[Value::U32(0)])), u32::MAX);
    assert_eq!(
        i32_of(call_src("wrap_mul", &[Value::I32(1 << 30), Value::I32(4)])),
        0
    );
    assert_eq!(
        i32_of(call_src("wrap_mul", &[Value::I32(-3), Value::I32(7)])),
        -21
    );
    assert_eq!(i32_of(call_src("ineg", &[Value::I32(i32::MIN)])), i32::MIN);
    assert_eq!(i32_of(call_src("ineg", &[Value::I32(5)])), -5);
}

#[test]
fn shifts_mask_their_amount_and_keep_sign() {
    let got = ints(call_src("shifts", &[Value::I32(-8), Value::U32(1)]));
    assert_eq!(got, vec![-16, -4, (0xffff_fff8u32 >> 1) as i32, -16]);
}

#[test]
fn bitwise_operators() {
    let got = call_src("bits", &[Value::U32(0b1100), Value::U32(0b1010)]);
    assert_eq!(got, Value::vec4_u32(0b1000, 0b1110, 0b0110, !0b1100));
}

#[test]
fn comparisons_and_logic() {
    let got = bools(call_src(
        "compare",
        &[
            Value::vec4(1.0, 2.0, f32::NAN, -1.0),
            Value::vec4(2.0, 2.0, 0.0, -2.0),
        ],
    ));
    assert_eq!(got, vec![true, false, false, false]);
    let ivec3 = |x, y, z| Value::Vector {
        len: 3,
        components: Components::I32([x, y, z, 0]),
    };
    let got = bools(call_src("compare_all", &[ivec3(1, 2, 3), ivec3(1, 5, 9)]));
    assert_eq!(got, vec![true, true, false, false]);
    let got = bools(call_src(
        "compare_u",
        &[Value::U32(1), Value::U32(u32::MAX)],
    ));
    assert_eq!(got, vec![true, false, false, true]);
    for (a, b) in [(false, false), (false, true), (true, false), (true, true)] {
        let got = bools(call_src("logic", &[Value::Bool(a), Value::Bool(b)]));
        assert_eq!(got, vec![a && b, a || b, !a, a != b]);
    }
    let got = bools(call_src(
        "bool_vec",
        &[
            Value::vec4_bool(true, true, false, false),
            Value::vec4_bool(true, false, true, false),
        ],
    ));
    assert_eq!(got, vec![true, true, false, true]);
}

#[test]
fn select_per_component_and_scalar() {
    let cond = Value::Vector {
        len: 3,
        components: Components::Bool([true, false, true, false]),
    };
    let got = vec_of(&call_src(
        "pick",
        &[Value::vec3(1.0, 2.0, 3.0), Value::vec3(4.0, 5.0, 6.0), cond],
    ));
    assert_eq!(got, vec![4.0, 2.0, 6.0]);
    let got = vec_of(&call_src(
        "pick_scalar",
        &[
            Value::vec2(1.0, 2.0),
            Value::vec2(3.0, 4.0),
            Value::Bool(false),
        ],
    ));
    assert_eq!(got, vec![1.0, 2.0]);
}

#[test]
fn float_to_int_saturates() {
    let to_i32 = |x| i32_of(call_src("to_i32", &[Value::F32(x)]));
    let to_u32 = |x| u32_of(call_src("to_u32", &[Value::F32(x)]));
    assert_eq!(to_i32(-1.7), -1);
    assert_eq!(to_i32(2.9), 2);
    assert_eq!(to_i32(3e9), 2147483520, "the largest f32 below 2^31");
    assert_eq!(to_i32(-3e9), i32::MIN);
    assert_eq!(to_i32(f32::INFINITY), 2147483520);
    assert_eq!(to_u32(-1.5), 0);
    assert_eq!(to_u32(5e9), 4294967040, "the largest f32 below 2^32");
    assert_eq!(to_u32(7.99), 7);
    let got = ints(call_src(
        "vec_convert",
        &[Value::vec4(1.5, -1.5, 1e10, -1e10)],
    ));
    assert_eq!(got, vec![1, -1, 2147483520, i32::MIN]);
}

#[test]
fn other_conversions() {
    assert_eq!(f32_of(call_src("i_to_f", &[Value::I32(-7)])), -7.0);
    assert_eq!(
        f32_of(call_src("u_to_f", &[Value::U32(u32::MAX)])),
        4294967296.0
    );
    assert_eq!(u32_of(call_src("i_to_u", &[Value::I32(-1)])), u32::MAX);
    assert_eq!(
        bools(call_src("to_bool", &[Value::F32(-0.5), Value::I32(0)])),
        vec![true, false]
    );
    assert_eq!(
        bools(call_src("to_bool", &[Value::F32(0.0), Value::I32(-3)])),
        vec![false, true]
    );
    assert_eq!(
        vec_of(&call_src("from_bool", &[Value::Bool(true)])),
        vec![1.0, 1.0, 1.0]
    );
    assert_eq!(
        vec_of(&call_src("from_bool", &[Value::Bool(false)])),
        vec![0.0, 0.0, 0.0]
    );
}

#[test]
fn bitcasts_keep_bits() {
    assert_eq!(
        u32_of(call_src("bitcast_u", &[Value::F32(1.0)])),
        0x3f80_0000
    );
    assert_eq!(
        f32_of(call_src("bitcast_f", &[Value::U32(0xc000_0000)])),
        -2.0
    );
    assert_eq!(
        ints(call_src("bitcast_vec", &[Value::vec2_u32(u32::MAX, 5)])),
        vec![-1, 5]
    );
}
