// pattern.wgsl: mirage_core::pattern::Pattern::eval at each pixel, then premultiply.

// @pixel-library pattern
struct PatternParams {
    // Constant: a. Gradient: from a to b. Checker: a and b.
    a: vec4<f32>,
    b: vec4<f32>,
    // 0 constant, 1 gradient, 2 checker.
    kind: u32,
    cell: u32,
    vertical: u32,
    _pad0: u32,
    size: vec2<u32>,
    _pad1: vec2<u32>,
}

fn pattern_eval(x: u32, y: u32) -> vec4<f32> {
    switch pattern.kind {
        case 1u: {
            var i = x;
            var n = pattern.size.x;
            if pattern.vertical != 0u {
                i = y;
                n = pattern.size.y;
            }
            var t = 0.0;
            if n > 1u {
                t = f32(i) / f32(n - 1u);
            }
            // mirage_core::composite::mix, written the same way (not WGSL's mix()).
            return pattern.a * (1.0 - t) + pattern.b * t;
        }
        case 2u: {
            let cell = max(pattern.cell, 1u);
            if ((x / cell) + (y / cell)) % 2u == 0u {
                return pattern.a;
            }
            return pattern.b;
        }
        default: {
            return pattern.a;
        }
    }
}

// The node's pixel function (the library reads its parameters from `pattern`, see fog.wgsl).
fn pattern_pixel(px: vec2<i32>) -> vec4<f32> {
    let p = vec2<u32>(px);
    return premultiply(pattern_eval(p.x, p.y));
}

// @end-pixel-library

@group(0) @binding(0) var<uniform> pattern: PatternParams;

@fragment
fn fs_pattern(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    return round_to(TARGET_FORMAT_0, pattern_pixel(pixel_of(position)));
}
