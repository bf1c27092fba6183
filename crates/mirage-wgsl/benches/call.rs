//! The speed of an interpreted call against the same function in Rust (criterion; the results
//! are held equal by `tests/native.rs`).

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "../tests/common/native.rs"]
mod native;

use criterion::{Criterion, criterion_group, criterion_main};
use mirage_wgsl::{Env, NoTextures, Value};
use native::{BLUR, SEPIA, blur_native, image, sepia_native, sepia_params};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("wgsl_call");
    let sepia = common::program(SEPIA, "sepia");
    let (params, bytes) = sepia_params();
    let uniforms = [((0, 0), &bytes[..])];
    let env = Env { uniforms: &uniforms, textures: &NoTextures };
    let input = [0.3, 0.5, 0.25, 1.0];
    group.bench_function("sepia_interpreted", |b| b.iter(|| sepia.call(black_box(&[Value::vec4(input[0], input[1], input[2], input[3])]), &env).unwrap()));
    group.bench_function("sepia_native", |b| b.iter(|| sepia_native(black_box(input), black_box(&params))));
    let blur = common::program(BLUR, "blur");
    let img = image();
    let env = Env { uniforms: &[], textures: &img };
    group.bench_function("box_filter_interpreted", |b| b.iter(|| blur.call(black_box(&[Value::vec2_i32(100, 60)]), &env).unwrap()));
    group.bench_function("box_filter_native", |b| b.iter(|| blur_native(black_box(&img), black_box(100), 60)));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
