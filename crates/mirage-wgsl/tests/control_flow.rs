//! Branches, switches, loops, calls, private globals and the loop limit.

mod common;

use std::time::{Duration, Instant};

use common::*;
use mirage_wgsl::{Env, LOOP_LIMIT, RuntimeError, Value};

const BRANCHES: &str = r#"
fn classify(x: f32) -> i32 {
    if x < 0.0 {
        return -1;
    } else if x == 0.0 {
        return 0;
    } else if x < 10.0 {
        return 1;
    }
    return 2;
}
fn abs_by_branch(x: f32) -> f32 {
    var y = x;
    if y < 0.0 { y = -y; }
    return y;
}
fn switch_i(s: i32) -> f32 {
    var x = 0.0;
    switch s {
        case 0, 1: { x = 10.0; }
        default: { x = -1.0; }
        case 2: { x = 20.0; if s == 2 { break; } x = 99.0; }
        case -3: { x = 30.0; }
    }
    return x;
}
fn switch_u(s: u32) -> u32 {
    switch s {
        case 7u: { return 70u; }
        case 8u, 9u: { return 80u; }
        default: { return 0u; }
    }
}
fn switch_in_loop(n: i32) -> i32 {
    var total = 0;
    for (var i = 0; i < n; i++) {
        switch i % 3 {
            case 0: { continue; }
            case 1: { total += 10; }
            default: { total += 1; break; }
        }
        total += 100;
    }
    return total;
}
"#;

#[test]
fn if_chains() {
    let p = program(BRANCHES, "classify");
    for (x, want) in [(-5.0, -1), (0.0, 0), (3.0, 1), (10.0, 2)] {
        assert_eq!(
            p.call(&[Value::F32(x)], &Env::EMPTY).unwrap(),
            Value::I32(want),
            "classify({x})"
        );
    }
    assert_eq!(
        f32_of(call(BRANCHES, "abs_by_branch", &[Value::F32(-2.5)])),
        2.5
    );
    assert_eq!(
        f32_of(call(BRANCHES, "abs_by_branch", &[Value::F32(1.5)])),
        1.5
    );
}

#[test]
fn switches() {
    let p = program(BRANCHES, "switch_i");
    for (s, want) in [
        (0, 10.0),
        (1, 10.0),
        (2, 20.0),
        (-3, 30.0),
        (5, -1.0),
        (-1, -1.0),
    ] {
        assert_eq!(
            f32_of(p.call(&[Value::I32(s)], &Env::EMPTY).unwrap()),
            want,
            "switch {s}"
        );
    }
    let p = program(BRANCHES, "switch_u");
    for (s, want) in [(7, 70), (8, 80), (9, 80), (10, 0), (u32::MAX, 0)] {
        assert_eq!(
            p.call(&[Value::U32(s)], &Env::EMPTY).unwrap(),
            Value::U32(want),
            "switch {s}"
        );
    }
    // i = 0..6: i%3 == 0 continues, 1 adds 110, 2 adds 101.
    let p = program(BRANCHES, "switch_in_loop");
    assert_eq!(
        p.call(&[Value::I32(6)], &Env::EMPTY).unwrap(),
        Value::I32(2 * 110 + 2 * 101)
    );
}

const LOOPS: &str = r#"
fn sum_for(n: i32) -> i32 {
    var total = 0;
    for (var i = 1; i <= n; i++) {
        if i % 2 == 0 { continue; }
        total += i;
    }
    return total;
}
fn sum_while(n: u32) -> u32 {
    var i = 0u;
    var total = 0u;
    while i < n {
        total += i * i;
        i += 1u;
    }
    return total;
}
fn loop_break_if(n: i32) -> i32 {
    var i = 0;
    var steps = 0;
    loop {
        steps += 1;
        continuing {
            i += 2;
            break if i >= n;
        }
    }
    return steps * 100 + i;
}
fn nested_break(n: i32) -> i32 {
    var count = 0;
    for (var i = 0; i < n; i++) {
        for (var j = 0; j < n; j++) {
            if j > i { break; }
            count += 1;
        }
    }
    return count;
}
fn continuing_reads_body(n: i32) -> i32 {
    var i = 0;
    var last = 0;
    loop {
        let v = i;
        if v >= n { break; }
        last = v * 10;
        continuing { i = v + 1; }
    }
    return last + i;
}
fn fibonacci(n: i32) -> i32 {
    var a = 0;
    var b = 1;
    for (var i = 0; i < n; i++) {
        let t = a;
        a = b;
        b = t + b;
    }
    return a;
}
fn captured_before_loop(n: i32) -> vec2<i32> {
    var x = 5;
    let old = x;
    var seen = 0;
    for (var i = 0; i < n; i++) {
        seen += old;
        x = x + 1;
    }
    return vec2(seen, x);
}
fn captured_before_branch(c: bool) -> vec2<f32> {
    var x = 1.0;
    let old = x;
    if c { x = 2.0; }
    return vec2(old, x);
}
fn swap_parts(v: vec2<f32>) -> vec2<f32> {
    var a = v.x;
    var b = v.y;
    let t = a;
    a = b;
    b = t;
    return vec2(a, b);
}
fn loop_vectors(n: i32) -> vec4<f32> {
    var acc = vec4(0.0);
    var step = vec4(1.0, 2.0, 3.0, 4.0);
    for (var i = 0; i < n; i++) {
        acc = acc + step;
        step = step.yzwx;
        acc.w = acc.w * 0.5;
    }
    return acc;
}
fn condition_before_loop(x: i32) -> i32 {
    let small = x < 5;
    var count = 0;
    var i = 0;
    loop {
        if small { count += 10; }
        i++;
        if i >= 3 { break; }
    }
    return count + i;
}
fn value_before_loop(x: i32) -> i32 {
    let start = x + 1;
    var v = 0;
    var total = 0;
    for (var i = 0; i < 3; i++) {
        v = start;
        v *= 2;
        total += v;
    }
    return total;
}
fn spin(x: f32) -> f32 {
    var v = x;
    loop {
        v = v + 1.0;
        if v < -1.0 { break; }
    }
    return v;
}
fn count_to(n: u32) -> u32 {
    var i = 0u;
    for (; i < n; i++) {}
    return i;
}
"#;

#[test]
fn loops() {
    let run = |entry: &str, args: &[Value]| call(LOOPS, entry, args);
    assert_eq!(
        run("sum_for", &[Value::I32(10)]),
        Value::I32(1 + 3 + 5 + 7 + 9)
    );
    assert_eq!(
        run("sum_while", &[Value::U32(5)]),
        Value::U32(1 + 4 + 9 + 16)
    );
    assert_eq!(run("sum_while", &[Value::U32(0)]), Value::U32(0));
    assert_eq!(
        run("loop_break_if", &[Value::I32(7)]),
        Value::I32(4 * 100 + 8)
    );
    assert_eq!(
        run("loop_break_if", &[Value::I32(-1)]),
        Value::I32(100 + 2),
        "the body runs once"
    );
    assert_eq!(
        run("nested_break", &[Value::I32(4)]),
        Value::I32(1 + 2 + 3 + 4)
    );
    assert_eq!(
        run("continuing_reads_body", &[Value::I32(4)]),
        Value::I32(30 + 4)
    );
}

/// A value computed just before a loop and used first thing inside it is used every iteration.
#[test]
fn values_computed_before_a_loop() {
    let run = |entry: &str, args: &[Value]| call(LOOPS, entry, args);
    assert_eq!(
        run("condition_before_loop", &[Value::I32(1)]),
        Value::I32(30 + 3)
    );
    assert_eq!(
        run("condition_before_loop", &[Value::I32(9)]),
        Value::I32(3)
    );
    assert_eq!(
        run("value_before_loop", &[Value::I32(4)]),
        Value::I32(3 * 10)
    );
}

/// Values read from variables before the variables change must keep their old values.
#[test]
fn loads_keep_their_values_across_later_stores() {
    let run = |entry: &str, args: &[Value]| call(LOOPS, entry, args);
    let fib = [0, 1, 1, 2, 3, 5, 8, 13, 21, 34, 55];
    for (n, want) in fib.iter().enumerate() {
        assert_eq!(
            run("fibonacci", &[Value::I32(n as i32)]),
            Value::I32(*want),
            "fib({n})"
        );
    }
    assert_eq!(
        run("captured_before_loop", &[Value::I32(3)]),
        Value::vec2_i32(15, 8)
    );
    assert_eq!(
        vec_of(&run("captured_before_branch", &[Value::Bool(true)])),
        vec![1.0, 2.0]
    );
    assert_eq!(
        vec_of(&run("captured_before_branch", &[Value::Bool(false)])),
        vec![1.0, 1.0]
    );
    assert_eq!(
        vec_of(&run("swap_parts", &[Value::vec2(1.0, 2.0)])),
        vec![2.0, 1.0]
    );
    let mut acc = [0.0f32; 4];
    let mut step = [1.0f32, 2.0, 3.0, 4.0];
    for _ in 0..3 {
        for k in 0..4 {
            acc[k] += step[k];
        }
        step = [step[1], step[2], step[3], step[0]];
        acc[3] *= 0.5;
    }
    assert_eq!(vec_of(&run("loop_vectors", &[Value::I32(3)])), acc.to_vec());
}

#[test]
fn runaway_loops_fail_quickly() {
    let p = program(LOOPS, "spin");
    let start = Instant::now();
    assert_eq!(
        p.call(&[Value::F32(0.0)], &Env::EMPTY).unwrap_err(),
        RuntimeError::LoopLimit
    );
    assert!(
        start.elapsed() < Duration::from_secs(2),
        "took {:?}",
        start.elapsed()
    );
    // The program still works afterwards, and the limit counts all iterations of the call.
    let p = program(LOOPS, "count_to");
    assert_eq!(
        p.call(&[Value::U32(1000)], &Env::EMPTY).unwrap(),
        Value::U32(1000)
    );
    let limit = LOOP_LIMIT as u32;
    assert_eq!(
        p.call(&[Value::U32(limit)], &Env::EMPTY).unwrap(),
        Value::U32(limit)
    );
    assert_eq!(
        p.call(&[Value::U32(limit + 1)], &Env::EMPTY).unwrap_err(),
        RuntimeError::LoopLimit
    );
    let p = program(LOOPS, "nested_break");
    assert_eq!(
        p.call(&[Value::I32(3000)], &Env::EMPTY).unwrap_err(),
        RuntimeError::LoopLimit
    );
    assert_eq!(
        p.call(&[Value::I32(3)], &Env::EMPTY).unwrap(),
        Value::I32(6)
    );
}

const CALLS: &str = r#"
var<private> total: f32;
var<private> calls: u32 = 10u;

fn square(x: f32) -> f32 { return x * x; }
fn hypot(a: f32, b: f32) -> f32 { return sqrt(square(a) + square(b)); }
fn twice(a: f32, b: f32) -> f32 { return hypot(a, b) + hypot(b, a) * square(2.0); }
fn fresh_local(x: f32) -> f32 {
    var acc: f32;
    acc += x;
    return acc;
}
fn locals_reset(x: f32) -> f32 { return fresh_local(x) + fresh_local(x * 2.0); }
fn add(x: f32) {
    total += x;
    calls += 1u;
}
fn accumulate(x: f32) -> vec2<f32> {
    let before = total;
    add(x);
    add(2.0 * x);
    return vec2(before + total, f32(calls));
}
fn early_return(x: f32) -> f32 {
    for (var i = 0; i < 10; i++) {
        if f32(i) > x { return f32(i) * 100.0; }
    }
    return -1.0;
}
fn helper_loop(n: i32) -> i32 {
    var s = 0;
    for (var i = 0; i < n; i++) { s += i; }
    return s;
}
fn calls_in_loop(n: i32) -> i32 {
    var s = 0;
    for (var i = 0; i < n; i++) { s += helper_loop(i); }
    return s;
}
"#;

#[test]
fn nested_calls() {
    let hypot = |a: f32, b: f32| (a * a + b * b).sqrt();
    assert_close(
        f32_of(call(CALLS, "twice", &[Value::F32(3.0), Value::F32(4.0)])),
        hypot(3.0, 4.0) * 5.0,
    );
    assert_eq!(f32_of(call(CALLS, "locals_reset", &[Value::F32(1.5)])), 4.5);
    assert_eq!(
        f32_of(call(CALLS, "early_return", &[Value::F32(3.5)])),
        400.0
    );
    assert_eq!(
        f32_of(call(CALLS, "early_return", &[Value::F32(20.0)])),
        -1.0
    );
    // sum over i < 5 of sum over j < i of j.
    assert_eq!(
        call(CALLS, "calls_in_loop", &[Value::I32(5)]),
        Value::I32(1 + 3 + 6)
    );
}

#[test]
fn private_globals_start_fresh_each_call() {
    let p = program(CALLS, "accumulate");
    for _ in 0..3 {
        // `before` is read before the calls change `total`.
        assert_eq!(
            vec_of(&p.call(&[Value::F32(1.0)], &Env::EMPTY).unwrap()),
            vec![3.0, 12.0]
        );
    }
}
