//! Constructs outside the subset fail to compile with a message naming them and the span of
//! the offending expression or statement.

mod common;

use common::*;

const HEADER: &str = r#"
@group(0) @binding(0) var t: texture_2d<f32>;
@group(0) @binding(1) var s: sampler;
@group(0) @binding(2) var<storage, read_write> buf: array<f32>;
@group(0) @binding(3) var depth: texture_depth_2d;
@group(0) @binding(4) var cmp: sampler_comparison;
@group(0) @binding(5) var volume: texture_3d<f32>;
@group(0) @binding(6) var out_image: texture_storage_2d<rgba8unorm, write>;
var<workgroup> counter: atomic<u32>;
var<workgroup> shared_value: f32;
override unset: f32;
"#;

/// (function body, the construct the message must name, the text the span must start at)
const CASES: &[(&str, &str, &str)] = &[
    (
        "let c = textureSample(t, s, uv); return c;",
        "textureSample (implicit derivatives; use textureSampleLevel)",
        "textureSample(t",
    ),
    (
        "return textureSampleBias(t, s, uv, 1.0);",
        "textureSampleBias",
        "textureSampleBias(",
    ),
    (
        "return textureSampleGrad(t, s, uv, uv, uv);",
        "textureSampleGrad",
        "textureSampleGrad(",
    ),
    ("let d = dpdx(uv.x); return vec4(d);", "dpdx", "dpdx("),
    (
        "return vec4(fwidthFine(uv.y));",
        "fwidthFine",
        "fwidthFine(",
    ),
    (
        "let a = atomicAdd(&counter, 1u); return vec4(f32(a));",
        "atomics",
        "atomicAdd(",
    ),
    (
        "let b = buf[u32(uv.x)]; return vec4(b);",
        "storage buffers",
        "buf[u32",
    ),
    (
        "return vec4(f32(arrayLength(&buf)));",
        "arrayLength",
        "arrayLength(",
    ),
    (
        "let w = shared_value; return vec4(w);",
        "workgroup variables",
        "shared_value;",
    ),
    (
        "if uv.x > 0.5 { discard; } return vec4(1.0);",
        "discard",
        "discard;",
    ),
    (
        "workgroupBarrier(); return vec4(1.0);",
        "barriers",
        "workgroupBarrier()",
    ),
    (
        "textureStore(out_image, vec2(0), vec4(1.0)); return vec4(1.0);",
        "textureStore",
        "textureStore(",
    ),
    (
        "return textureGather(0, t, s, uv);",
        "textureGather",
        "textureGather(",
    ),
    (
        "return vec4(textureSampleCompareLevel(depth, cmp, uv, 0.5));",
        "textureSampleCompare",
        "textureSampleCompareLevel(",
    ),
    (
        "return textureLoad(volume, vec3(0), 0);",
        "texture_3d",
        "volume, vec3",
    ),
    (
        "return vec4(f32(textureNumLevels(t)));",
        "textureNumLevels",
        "textureNumLevels(",
    ),
    (
        "return textureLoad(t, vec2(0), 1);",
        "mip level",
        "textureLoad(t, vec2(0), 1)",
    ),
    (
        "return vec4(unset);",
        "override without a default",
        "unset);",
    ),
];

fn function(body: &str) -> String {
    format!("{HEADER}\nfn entry(uv: vec2<f32>) -> vec4<f32> {{\n    {body}\n}}\n")
}

#[test]
fn unsupported_constructs_name_themselves_at_their_span() {
    for (body, construct, at) in CASES {
        let src = function(body);
        let err = compile(&src, "entry").expect_err(body);
        assert!(
            err.message.contains(construct),
            "{body}: message `{err}` does not name `{construct}`"
        );
        assert!(
            err.to_string().contains(construct),
            "Display is the message"
        );
        assert_eq!(
            line_col(&err, &src),
            position_of(&src, at),
            "{body}: `{err}` at the wrong place"
        );
    }
}

#[test]
fn pointer_arguments_point_at_the_parameter() {
    let src = "fn take(p: ptr<function, f32>) -> f32 { return *p; }\n\
               fn entry(x: f32) -> f32 { var v = x; return take(&v); }\n";
    let err = compile(src, "entry").unwrap_err();
    assert!(err.message.contains("pointer arguments"), "{err}");
    assert_eq!(line_col(&err, src), position_of(src, "p: ptr"));
}

#[test]
fn texture_and_sampler_parameters_of_the_entry_point_at_the_parameter() {
    let src = format!(
        "{HEADER}\nfn entry(p: vec2<i32>,\n         tex: texture_2d<f32>) -> vec4<f32> {{ return textureLoad(tex, p, 0); }}\n"
    );
    let err = compile(&src, "entry").unwrap_err();
    assert!(
        err.message
            .contains("texture and sampler parameters of the called function"),
        "{err}"
    );
    assert_eq!(line_col(&err, &src), position_of(&src, "tex: texture_2d"));

    let src = format!(
        "{HEADER}\nfn entry(uv: vec2<f32>,\n    smp: sampler) -> vec4<f32> {{ return textureSampleLevel(t, smp, uv, 0.0); }}\n"
    );
    let err = compile(&src, "entry").unwrap_err();
    assert!(
        err.message
            .contains("texture and sampler parameters of the called function"),
        "{err}"
    );
    assert_eq!(line_col(&err, &src), position_of(&src, "smp: sampler"));
}

#[test]
fn texture_parameters_of_helpers_compile() {
    let src = format!(
        "{HEADER}\nfn helper(tex: texture_2d<f32>, p: vec2<i32>) -> vec4<f32> {{ return textureLoad(tex, p, 0); }}\n\
         fn entry(uv: vec2<f32>) -> vec4<f32> {{ return helper(t, vec2<i32>(uv)); }}\n"
    );
    assert!(compile(&src, "entry").is_ok());
}

#[test]
fn unsupported_textures_through_a_parameter_point_at_the_parameter() {
    let src = format!(
        "{HEADER}\nfn helper(vol: texture_3d<f32>) -> vec4<f32> {{ return textureLoad(vol, vec3(0), 0); }}\n\
         fn entry(uv: vec2<f32>) -> vec4<f32> {{ return helper(volume); }}\n"
    );
    let err = compile(&src, "entry").unwrap_err();
    assert!(err.message.contains("texture_3d"), "{err}");
    assert_eq!(line_col(&err, &src), position_of(&src, "vol: texture_3d"));
}

#[test]
fn errors_in_callees_point_into_the_callee() {
    let src = format!(
        "{HEADER}\nfn helper(uv: vec2<f32>) -> vec4<f32> {{\n    return textureSample(t, s, uv) * 2.0;\n}}\n\
         fn entry(uv: vec2<f32>) -> vec4<f32> {{ return helper(uv); }}\n"
    );
    let err = compile(&src, "entry").unwrap_err();
    assert!(err.message.contains("textureSample"), "{err}");
    assert_eq!(line_col(&err, &src), position_of(&src, "textureSample(t"));
}

#[test]
fn unused_unsupported_globals_do_not_matter() {
    // The header declares storage buffers, atomics and storage textures; this function uses none.
    let src = function("return textureSampleLevel(t, s, uv, 0.0);");
    assert!(compile(&src, "entry").is_ok());
}

#[test]
fn entry_must_be_a_regular_function() {
    let src = "@fragment fn main() -> @location(0) vec4<f32> { return vec4(1.0); }\nfn f() -> f32 { return 1.0; }\n";
    let err = compile(src, "main").unwrap_err();
    assert!(err.message.contains("entry point"), "{err}");
    let err = compile(src, "nope").unwrap_err();
    assert!(err.message.contains("no function named `nope`"), "{err}");
    assert!(compile(src, "f").is_ok());
}
