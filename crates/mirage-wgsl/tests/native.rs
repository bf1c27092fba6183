//! Interpreted calls equal the same functions written in Rust (their speed: `benches/call.rs`).

mod common;
#[path = "common/native.rs"]
mod native;

use mirage_wgsl::{Env, NoTextures, Value};
use native::{BLUR, SEPIA, blur_native, image, sepia_native, sepia_params};

#[test]
fn sepia_and_a_box_filter_equal_their_rust() {
    let sepia = common::program(SEPIA, "sepia");
    let (params, bytes) = sepia_params();
    let uniforms = [((0, 0), &bytes[..])];
    let env = Env { uniforms: &uniforms, textures: &NoTextures };
    for i in 0..1000 {
        let c = [(i % 255) as f32 / 255.0, 0.5, 0.25, 1.0];
        let got = sepia.call(&[Value::vec4(c[0], c[1], c[2], c[3])], &env).unwrap().as_vec4().unwrap();
        let want = sepia_native(c, &params);
        assert!((0..4).all(|k| (got[k] - want[k]).abs() < 1e-6), "{got:?} vs {want:?}");
    }
    let blur = common::program(BLUR, "blur");
    let img = image();
    let env = Env { uniforms: &[], textures: &img };
    for i in 0..1000u32 {
        let (x, y) = (((i * 37) % 256) as i32, (((i * 37) / 256) % 256) as i32);
        let got = blur.call(&[Value::vec2_i32(x, y)], &env).unwrap().as_vec4().unwrap();
        let want = blur_native(&img, x, y);
        assert!((0..4).all(|k| (got[k] - want[k]).abs() < 1e-5), "{got:?} vs {want:?}");
    }
}
