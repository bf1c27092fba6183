//! A sepia and a 3 × 3 box filter in WGSL and the same in Rust: the calls `tests/native.rs`
//! holds equal and `benches/call.rs` times.
#![allow(dead_code)]

use mirage_wgsl::Textures;

pub const SEPIA: &str = r#"
struct Sepia { strength: f32, tint: vec3<f32> }
@group(0) @binding(0) var<uniform> params: Sepia;

fn sepia(c: vec4<f32>) -> vec4<f32> {
    let r = dot(c.rgb, vec3(0.393, 0.769, 0.189));
    let g = dot(c.rgb, vec3(0.349, 0.686, 0.168));
    let b = dot(c.rgb, vec3(0.272, 0.534, 0.131));
    let toned = clamp(vec3(r, g, b) * params.tint, vec3(0.0), vec3(1.0));
    return vec4(mix(c.rgb, toned, params.strength), c.a);
}
"#;

pub const BLUR: &str = r#"
@group(0) @binding(1) var src: texture_2d<f32>;

fn blur(p: vec2<i32>) -> vec4<f32> {
    var sum = vec4(0.0);
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            sum += textureLoad(src, p + vec2(dx, dy), 0);
        }
    }
    return sum / 9.0;
}
"#;

pub struct SepiaParams {
    pub strength: f32,
    pub tint: [f32; 3],
}

fn dot3(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn sepia_native(c: [f32; 4], p: &SepiaParams) -> [f32; 4] {
    let rgb = [c[0], c[1], c[2]];
    let toned = [
        dot3(rgb, [0.393, 0.769, 0.189]),
        dot3(rgb, [0.349, 0.686, 0.168]),
        dot3(rgb, [0.272, 0.534, 0.131]),
    ];
    let mut out = [0.0; 4];
    for i in 0..3 {
        // max/min as WGSL's clamp does (never panics, unlike f32::clamp).
        #[allow(clippy::manual_clamp)]
        let t = (toned[i] * p.tint[i]).max(0.0).min(1.0);
        out[i] = rgb[i] * (1.0 - p.strength) + t * p.strength;
    }
    out[3] = c[3];
    out
}

pub struct Image {
    width: u32,
    height: u32,
    texels: Vec<[f32; 4]>,
}

impl Textures for Image {
    fn dimensions(&self, _: (u32, u32)) -> (u32, u32) {
        (self.width, self.height)
    }
    fn load(&self, _: (u32, u32), x: i32, y: i32) -> [f32; 4] {
        if x < 0 || y < 0 || x >= self.width as i32 || y >= self.height as i32 {
            return [0.0; 4];
        }
        self.texels[(y as u32 * self.width + x as u32) as usize]
    }
    fn sample_level(&self, _: (u32, u32), _: (u32, u32), _: f32, _: f32, _: f32) -> [f32; 4] {
        [0.0; 4]
    }
}

pub fn blur_native(t: &dyn Textures, x: i32, y: i32) -> [f32; 4] {
    let mut sum = [0.0f32; 4];
    for dy in -1..=1 {
        for dx in -1..=1 {
            let texel = t.load((0, 1), x + dx, y + dy);
            for i in 0..4 {
                sum[i] += texel[i];
            }
        }
    }
    sum.map(|s| s / 9.0)
}

pub fn image() -> Image {
    let (width, height) = (256, 256);
    let texels = (0..width * height)
        .map(|i| [(i % 7) as f32, (i % 13) as f32, (i % 5) as f32, 1.0])
        .collect();
    Image {
        width,
        height,
        texels,
    }
}


/// The sepia parameters and their uniform bytes (vec3 at offset 16, as WGSL lays it out).
pub fn sepia_params() -> (SepiaParams, [u8; 32]) {
    let params = SepiaParams {
        strength: 0.8,
        tint: [1.0, 0.95, 0.8],
    };
    let mut bytes = [0u8; 32];
    bytes[0..4].copy_from_slice(&params.strength.to_le_bytes());
    for (i, t) in params.tint.iter().enumerate() {
        bytes[16 + 4 * i..20 + 4 * i].copy_from_slice(&t.to_le_bytes());
    }
    (params, bytes)
}
