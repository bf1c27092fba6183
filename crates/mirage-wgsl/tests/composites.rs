//! Swizzles, stores through pointers to parts of variables, matrices, arrays and structs.

mod common;

use common::*;
use mirage_wgsl::{Env, RuntimeError, ScalarType, Value, ValueType};

const SWIZZLES: &str = r#"
fn reorder(v: vec4<f32>) -> vec4<f32> { return v.wzyx; }
fn widen(v: vec2<f32>) -> vec4<f32> { return v.xxyy + v.yxyx; }
fn narrow(v: vec4<f32>) -> vec3<f32> { return v.yzw * v.x; }
fn rgba(c: vec4<f32>) -> vec4<f32> { return vec4(c.bgr, c.a * 2.0); }
fn parts(v: vec4<f32>) -> vec4<f32> { return vec4(v.zw, v.xy); }
fn store_components(v: vec4<f32>, i: i32) -> vec4<f32> {
    var w = v;
    w.y = 10.0;
    w[i] = w[i] + 100.0;
    w.z += w.x;
    return w;
}
fn swap(v: vec2<f32>) -> vec2<f32> {
    var w = v;
    w = w.yx;
    return w;
}
fn keep_old(v: vec2<f32>) -> vec4<f32> {
    var w = v;
    let old = w;
    w.x = 7.0;
    return vec4(old, w);
}
"#;

#[test]
fn swizzles_read_and_build_vectors() {
    let v = Value::vec4(1.0, 2.0, 3.0, 4.0);
    assert_eq!(
        vec_of(&call(SWIZZLES, "reorder", std::slice::from_ref(&v))),
        vec![4.0, 3.0, 2.0, 1.0]
    );
    assert_eq!(
        vec_of(&call(SWIZZLES, "widen", &[Value::vec2(1.0, 2.0)])),
        vec![3.0, 2.0, 4.0, 3.0]
    );
    assert_eq!(
        vec_of(&call(SWIZZLES, "narrow", std::slice::from_ref(&v))),
        vec![2.0, 3.0, 4.0]
    );
    assert_eq!(
        vec_of(&call(SWIZZLES, "rgba", std::slice::from_ref(&v))),
        vec![3.0, 2.0, 1.0, 8.0]
    );
    assert_eq!(
        vec_of(&call(SWIZZLES, "parts", &[v])),
        vec![3.0, 4.0, 1.0, 2.0]
    );
}

#[test]
fn stores_through_component_pointers() {
    let p = program(SWIZZLES, "store_components");
    let run = |i: i32| {
        vec_of(
            &p.call(
                &[Value::vec4(1.0, 2.0, 3.0, 4.0), Value::I32(i)],
                &Env::EMPTY,
            )
            .unwrap(),
        )
    };
    assert_eq!(run(0), vec![101.0, 10.0, 3.0 + 101.0, 4.0]);
    assert_eq!(run(3), vec![1.0, 10.0, 4.0, 104.0]);
    // Out of range indices clamp (one of the behaviours WGSL's robustness allows).
    assert_eq!(run(9), vec![1.0, 10.0, 4.0, 104.0]);
    assert_eq!(run(-5), vec![101.0, 10.0, 104.0, 4.0]);
    assert_eq!(
        vec_of(&call(SWIZZLES, "swap", &[Value::vec2(1.0, 2.0)])),
        vec![2.0, 1.0]
    );
    assert_eq!(
        vec_of(&call(SWIZZLES, "keep_old", &[Value::vec2(1.0, 2.0)])),
        vec![1.0, 2.0, 7.0, 2.0]
    );
}

const MATRICES: &str = r#"
fn mat_vec(m: mat3x3<f32>, v: vec3<f32>) -> vec3<f32> { return m * v; }
fn vec_mat(v: vec3<f32>, m: mat3x3<f32>) -> vec3<f32> { return v * m; }
fn rect_vec(m: mat2x3<f32>, v: vec2<f32>) -> vec3<f32> { return m * v; }
fn mat_mat(a: mat2x3<f32>, b: mat3x2<f32>) -> mat3x3<f32> { return a * b; }
fn transposed(m: mat2x3<f32>) -> mat3x2<f32> { return transpose(m); }
fn det2(m: mat2x2<f32>) -> f32 { return determinant(m); }
fn det3(m: mat3x3<f32>) -> f32 { return determinant(m); }
fn det4(m: mat4x4<f32>) -> f32 { return determinant(m); }
fn arith(a: mat2x2<f32>, b: mat2x2<f32>) -> mat2x2<f32> { return (a + b) * 2.0 - a; }
fn columns(a: vec2<f32>, b: vec2<f32>) -> vec4<f32> {
    let m = mat2x2<f32>(a, b);
    var n = m;
    n[1][0] = 9.0;
    n[0] = n[0] * 3.0;
    return vec4(n[0], n[1]);
}
fn column_at(m: mat3x3<f32>, i: u32) -> vec3<f32> { return m[i]; }
fn scale_by_own_entry(m: mat3x3<f32>) -> mat3x3<f32> {
    var w = m;
    w = w * w[1][1];
    return w;
}
fn scale_by_own_component(v: vec4<f32>) -> vec4<f32> {
    var w = v;
    w = w * w.y;
    return w;
}
fn scaled_rotation(angle: f32, v: vec2<f32>) -> vec2<f32> {
    let c = cos(angle);
    let s = sin(angle);
    return mat2x2<f32>(c, s, -s, c) * v;
}
"#;

/// Column-major 3×3 with distinct entries.
fn m3() -> [[f32; 3]; 3] {
    [[1.0, 2.0, 3.0], [-1.0, 0.5, 4.0], [2.0, -3.0, 1.5]]
}

fn m3_value(m: [[f32; 3]; 3]) -> Value {
    Value::matrix(&[&m[0], &m[1], &m[2]])
}

#[test]
fn matrix_products() {
    let m = m3();
    let v = [0.5f32, -2.0, 3.0];
    let want: Vec<f32> = (0..3)
        .map(|r| (0..3).map(|c| m[c][r] * v[c]).sum())
        .collect();
    assert_all_close(
        &vec_of(&call(
            MATRICES,
            "mat_vec",
            &[m3_value(m), Value::vec3(v[0], v[1], v[2])],
        )),
        &want,
    );
    let want: Vec<f32> = (0..3)
        .map(|c| (0..3).map(|r| v[r] * m[c][r]).sum())
        .collect();
    assert_all_close(
        &vec_of(&call(
            MATRICES,
            "vec_mat",
            &[Value::vec3(v[0], v[1], v[2]), m3_value(m)],
        )),
        &want,
    );

    let a = [[1.0f32, 2.0, 3.0], [4.0, 5.0, 6.0]]; // 2 columns of 3
    let b = [[1.0f32, -1.0], [0.5, 2.0], [3.0, 0.0]]; // 3 columns of 2
    let got = call(
        MATRICES,
        "rect_vec",
        &[Value::matrix(&[&a[0], &a[1]]), Value::vec2(2.0, -1.0)],
    );
    assert_all_close(&vec_of(&got), &[2.0 - 4.0, 4.0 - 5.0, 6.0 - 6.0]);
    let got = call(
        MATRICES,
        "mat_mat",
        &[
            Value::matrix(&[&a[0], &a[1]]),
            Value::matrix(&[&b[0], &b[1], &b[2]]),
        ],
    );
    let mut want = [[0.0f32; 3]; 3];
    for (c, column) in want.iter_mut().enumerate() {
        for (r, entry) in column.iter_mut().enumerate() {
            *entry = (0..2).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    assert_eq!(got, m3_value(want));
    let got = call(MATRICES, "transposed", &[Value::matrix(&[&a[0], &a[1]])]);
    assert_eq!(got, Value::matrix(&[&[1.0, 4.0], &[2.0, 5.0], &[3.0, 6.0]]));
}

#[test]
fn determinants() {
    assert_eq!(
        f32_of(call(
            MATRICES,
            "det2",
            &[Value::matrix(&[&[3.0, 1.0], &[2.0, 4.0]])]
        )),
        10.0
    );
    let m = m3();
    let at = |c: usize, r: usize| m[c][r];
    let want = at(0, 0) * (at(1, 1) * at(2, 2) - at(2, 1) * at(1, 2))
        - at(1, 0) * (at(0, 1) * at(2, 2) - at(2, 1) * at(0, 2))
        + at(2, 0) * (at(0, 1) * at(1, 2) - at(1, 1) * at(0, 2));
    assert_close(f32_of(call(MATRICES, "det3", &[m3_value(m)])), want);
    // Upper triangular: the product of the diagonal.
    let m4 = Value::matrix(&[
        &[2.0, 0.0, 0.0, 0.0],
        &[1.0, 3.0, 0.0, 0.0],
        &[4.0, 5.0, 1.0, 0.0],
        &[7.0, 8.0, 9.0, 0.5],
    ]);
    assert_close(f32_of(call(MATRICES, "det4", &[m4])), 3.0);
}

#[test]
fn matrix_arithmetic_and_columns() {
    let a = Value::matrix(&[&[1.0, 2.0], &[3.0, 4.0]]);
    let b = Value::matrix(&[&[0.5, 0.5], &[-1.0, 2.0]]);
    let got = call(MATRICES, "arith", &[a, b]);
    assert_eq!(got, Value::matrix(&[&[2.0, 3.0], &[1.0, 8.0]]));
    let got = vec_of(&call(
        MATRICES,
        "columns",
        &[Value::vec2(1.0, 2.0), Value::vec2(3.0, 4.0)],
    ));
    assert_eq!(got, vec![3.0, 6.0, 9.0, 4.0]);
    let p = program(MATRICES, "column_at");
    let m = m3();
    for (i, want) in [(0u32, m[0]), (2, m[2]), (7, m[2])] {
        let got = vec_of(&p.call(&[m3_value(m), Value::U32(i)], &Env::EMPTY).unwrap());
        assert_eq!(got, want.to_vec(), "column {i}");
    }
    // The product is written straight into `w`; it must not read an entry it already overwrote.
    let scaled = m.map(|column| column.map(|x| x * m[1][1]));
    assert_eq!(
        call(MATRICES, "scale_by_own_entry", &[m3_value(m)]),
        m3_value(scaled)
    );
    let got = vec_of(&call(
        MATRICES,
        "scale_by_own_component",
        &[Value::vec4(1.0, 2.0, 3.0, 4.0)],
    ));
    assert_eq!(got, vec![2.0, 4.0, 6.0, 8.0]);
    let got = vec_of(&call(
        MATRICES,
        "scaled_rotation",
        &[
            Value::F32(std::f32::consts::FRAC_PI_2),
            Value::vec2(1.0, 0.0),
        ],
    ));
    assert!(
        (got[0]).abs() < 1e-6 && (got[1] - 1.0).abs() < 1e-6,
        "{got:?}"
    );
}

const AGGREGATES: &str = r#"
struct Light {
    dir: vec3<f32>,
    power: f32,
    tint: vec3<f32>,
}
struct Pair { a: Light, weights: array<f32, 3> }

const KERNEL = array<f32, 5>(1.0, 4.0, 6.0, 4.0, 1.0);

fn kernel_at(i: i32) -> f32 { return KERNEL[i] / 16.0; }
fn local_array(i: u32) -> f32 {
    let values = array<f32, 4>(10.0, 20.0, 30.0, 40.0);
    return values[i];
}
fn var_array(i: i32, x: f32) -> vec4<f32> {
    var values = array<f32, 4>();
    values[i] = x;
    values[(i + 1) % 4] += 1.0;
    return vec4(values[0], values[1], values[2], values[3]);
}
fn nested(i: i32, j: i32) -> f32 {
    var grid: array<array<f32, 3>, 2>;
    for (var r = 0; r < 2; r++) {
        for (var c = 0; c < 3; c++) {
            grid[r][c] = f32(r * 10 + c);
        }
    }
    return grid[i][j];
}
fn vectors_in_array(i: i32) -> vec2<f32> {
    var points = array<vec2<f32>, 3>(vec2(1.0, 2.0), vec2(3.0, 4.0), vec2(5.0, 6.0));
    points[i].y = -1.0;
    return points[i] + points[0];
}
fn make_light(p: f32) -> Light { return Light(vec3(0.0, 1.0, 0.0), p, vec3(1.0, 0.5, 0.25)); }
fn light_color(l: Light) -> vec3<f32> { return l.tint * l.power * l.dir.y; }
fn struct_var(p: f32) -> vec4<f32> {
    var l = make_light(p);
    l.power *= 2.0;
    l.tint.z = 1.0;
    return vec4(light_color(l), l.power);
}
fn pair(p: f32) -> Pair {
    var out: Pair;
    out.a = make_light(p);
    out.weights[1] = 2.0;
    return out;
}
fn sum_array(values: array<f32, 3>) -> f32 { return values[0] + values[1] + values[2]; }
"#;

#[test]
fn arrays() {
    let k = program(AGGREGATES, "kernel_at");
    for (i, want) in [(0, 1.0), (2, 6.0), (4, 1.0), (9, 1.0), (-3, 1.0)] {
        assert_eq!(
            f32_of(k.call(&[Value::I32(i)], &Env::EMPTY).unwrap()),
            want / 16.0,
            "KERNEL[{i}]"
        );
    }
    let p = program(AGGREGATES, "local_array");
    for (i, want) in [(0u32, 10.0), (3, 40.0), (100, 40.0)] {
        assert_eq!(f32_of(p.call(&[Value::U32(i)], &Env::EMPTY).unwrap()), want);
    }
    let p = program(AGGREGATES, "var_array");
    assert_eq!(
        vec_of(
            &p.call(&[Value::I32(1), Value::F32(5.0)], &Env::EMPTY)
                .unwrap()
        ),
        vec![0.0, 5.0, 1.0, 0.0]
    );
    assert_eq!(
        vec_of(
            &p.call(&[Value::I32(3), Value::F32(5.0)], &Env::EMPTY)
                .unwrap()
        ),
        vec![1.0, 0.0, 0.0, 5.0]
    );
    let p = program(AGGREGATES, "nested");
    assert_eq!(
        f32_of(
            p.call(&[Value::I32(1), Value::I32(2)], &Env::EMPTY)
                .unwrap()
        ),
        12.0
    );
    assert_eq!(
        f32_of(
            p.call(&[Value::I32(0), Value::I32(1)], &Env::EMPTY)
                .unwrap()
        ),
        1.0
    );
    let p = program(AGGREGATES, "vectors_in_array");
    assert_eq!(
        vec_of(&p.call(&[Value::I32(2)], &Env::EMPTY).unwrap()),
        vec![6.0, 1.0]
    );
    assert_eq!(
        vec_of(&p.call(&[Value::I32(0)], &Env::EMPTY).unwrap()),
        vec![2.0, -2.0]
    );
    let got = call(
        AGGREGATES,
        "sum_array",
        &[Value::Array(vec![
            Value::F32(1.0),
            Value::F32(2.0),
            Value::F32(4.5),
        ])],
    );
    assert_eq!(f32_of(got), 7.5);
}

#[test]
fn structs() {
    let got = vec_of(&call(AGGREGATES, "struct_var", &[Value::F32(3.0)]));
    assert_eq!(got, vec![6.0, 3.0, 6.0, 6.0]);
    let light = |p: f32| {
        Value::Struct(vec![
            Value::vec3(0.0, 1.0, 0.0),
            Value::F32(p),
            Value::vec3(1.0, 0.5, 0.25),
        ])
    };
    assert_eq!(
        call(AGGREGATES, "make_light", &[Value::F32(2.0)]),
        light(2.0)
    );
    assert_eq!(
        vec_of(&call(AGGREGATES, "light_color", &[light(4.0)])),
        vec![4.0, 2.0, 1.0]
    );
    let got = call(AGGREGATES, "pair", &[Value::F32(1.5)]);
    let weights = Value::Array(vec![Value::F32(0.0), Value::F32(2.0), Value::F32(0.0)]);
    assert_eq!(got, Value::Struct(vec![light(1.5), weights]));
}

#[test]
fn signature_and_argument_checks() {
    let p = program(AGGREGATES, "light_color");
    let (params, result) = p.signature();
    assert!(matches!(params, [ValueType::Other(_)]), "{params:?}");
    assert_eq!(result, Some(ValueType::Vector(3, ScalarType::F32)));
    let p = program(MATRICES, "mat_vec");
    assert_eq!(
        p.signature(),
        (
            &[
                ValueType::Matrix {
                    columns: 3,
                    rows: 3
                },
                ValueType::Vector(3, ScalarType::F32)
            ][..],
            Some(ValueType::Vector(3, ScalarType::F32))
        )
    );
    assert_eq!(
        p.call(&[Value::F32(1.0)], &Env::EMPTY).unwrap_err(),
        RuntimeError::ArgumentCount {
            expected: 2,
            got: 1
        }
    );
    assert_eq!(
        p.call(&[m3_value(m3()), Value::vec2(1.0, 2.0)], &Env::EMPTY)
            .unwrap_err(),
        RuntimeError::ArgumentType {
            index: 1,
            expected: ValueType::Vector(3, ScalarType::F32)
        }
    );
}

const CONSTANTS: &str = r#"
override scale: f32 = 2.0;
override offset = scale * 3.0;
const WEIGHTS = vec3(0.25, 0.5, 0.25);
const COUNT: i32 = 3;

fn weighted(v: vec3<f32>) -> f32 { return dot(v, WEIGHTS) * scale + offset + f32(COUNT); }
"#;

#[test]
fn constants_and_override_defaults() {
    let got = f32_of(call(CONSTANTS, "weighted", &[Value::vec3(4.0, 8.0, 4.0)]));
    assert_eq!(got, (1.0 + 4.0 + 1.0) * 2.0 + 6.0 + 3.0);
}
