//! Mutations: token-aware edits of graph text, byte edits of binary files.

use mirage_core::jitter::SplitMix64;

/// The fuzzer's generator: mirage-core's SplitMix64, reproducible from a seed.
pub struct Rng(SplitMix64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(SplitMix64(seed))
    }
    pub fn next(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Values that sit at the edges of what graph files hold: numbers beyond f32 and u32, special
/// floats, paths that leave their directory, kinds, fields and the punctuation of RON.
const TOKENS: &[&str] = &[
    "0", "-0", "1", "-1", "0.5", "1e39", "-1e39", "3e38", "-3e38", "1e-45", "1e-30", "1e30", "NaN", "inf", "-inf", "4294967295",
    "4294967296", "18446744073709551616", "-2147483649", "65536", "16384", "16385", "100000", "\"\"", "\"..\"", "\"/\"",
    "\"../../../../etc/passwd\"", "\"/dev/zero\"", "\"a\\u{0}b\"", "\"\\u{202e}\"", "(", ")", "[", "]", "{", "}", ",", ":", "\"", "//",
    "/*", "*/", "Pattern", "Raster", "Accumulate", "Fog", "Shade", "Mix", "Over", "Tonemap", "ImageFile", "Shift", "VertexFog",
    "Scene(", "Graph(", "Some(", "None", "true", "false", "subframes", "samples", "size", "format", "outputs", "nodes", "input",
    "path", "file", "gbuf.depth", "\"gbuf.albedo\"", "Exp2(density: 1e39)", "Linear(start: 1, end: 1)", "Offsets(points: [])",
    "Stop(max: 3)", "Grid", "Kahan", "Float64", "Rgba8Unorm", "(0, 0)", "(65536, 65536)", "(16384, 16384)", "(1, 1)",
    "Plane(size: (1, 1), subdivisions: (4096, 4096))", "Sphere(segments: 4096, rings: 4096)",
];

/// One to four token-aware edits of `text` (always at character boundaries).
pub fn mutate_text(text: &str, rng: &mut Rng) -> String {
    let mut s = text.to_string();
    for _ in 0..1 + rng.below(4) {
        let bounds: Vec<usize> = s.char_indices().map(|(i, _)| i).chain([s.len()]).collect();
        let at = |rng: &mut Rng| bounds[rng.below(bounds.len())];
        match rng.below(6) {
            0 => {
                // Replace the token (a run of word characters) around a random position.
                let i = at(rng);
                let start = s[..i].rfind(|c: char| !(c.is_alphanumeric() || c == '.' || c == '_' || c == '-')).map_or(0, |p| p + 1);
                let end = s[i..].find(|c: char| !(c.is_alphanumeric() || c == '.' || c == '_' || c == '-')).map_or(s.len(), |p| i + p);
                s.replace_range(start..end, *rng.pick(TOKENS));
            }
            1 => {
                let i = at(rng);
                s.insert_str(i, *rng.pick(TOKENS));
            }
            2 | 3 => {
                let (a, b) = (at(rng), at(rng));
                let (a, b) = (a.min(b), a.max(b));
                if rng.below(2) == 0 {
                    s.replace_range(a..b.min(a + 64).max(a), "");
                } else {
                    let piece = s[a..b].to_string();
                    let i = at(rng);
                    s.insert_str(i, &piece);
                }
            }
            4 => {
                // One ASCII character becomes another.
                let ascii: Vec<usize> = s.char_indices().filter(|(_, c)| c.is_ascii()).map(|(i, _)| i).collect();
                if !ascii.is_empty() {
                    let i = *rng.pick(&ascii);
                    let c = (32 + rng.below(95)) as u8 as char;
                    s.replace_range(i..i + 1, &c.to_string());
                }
            }
            _ => {
                // A number scaled to an edge.
                let i = at(rng);
                if let Some(p) = s[i..].find(|c: char| c.is_ascii_digit()) {
                    let start = i + p;
                    let end = s[start..].find(|c: char| !(c.is_ascii_digit() || c == '.')).map_or(s.len(), |q| start + q);
                    s.replace_range(start..end, *rng.pick(&["0", "1e38", "99999999999", "0.0000001", "4096", "1048577"]));
                }
            }
        }
        if s.len() > 1 << 20 {
            let cut = (0..=1usize << 20).rev().find(|&i| s.is_char_boundary(i)).unwrap_or(0);
            s.truncate(cut);
        }
    }
    s
}

const INTERESTING: &[u32] = &[0, 1, 2, 0x7F, 0x80, 0xFF, 0x100, 0xFFFF, 0x1_0000, 100_000, 0x7FFF_FFFF, 0x8000_0000, 0xFFFF_FFFF];

/// One to four byte edits of a binary file: bit flips, edge values over 1, 2 or 4 bytes (both
/// byte orders, as headers hold sizes), cuts and repeats.
pub fn mutate_bytes(data: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut d = data.to_vec();
    for _ in 0..1 + rng.below(4) {
        if d.is_empty() {
            d.push(rng.next() as u8);
            continue;
        }
        let i = rng.below(d.len());
        match rng.below(5) {
            0 => d[i] ^= 1 << rng.below(8),
            1 => d[i] = *rng.pick(&[0u8, 0xFF, 0x7F, 0x80, 1]),
            2 => {
                let v = *rng.pick(INTERESTING);
                let bytes = if rng.below(2) == 0 { v.to_le_bytes() } else { v.to_be_bytes() };
                let n = [1usize, 2, 4][rng.below(3)];
                for (k, b) in bytes.iter().take(n).enumerate() {
                    if let Some(x) = d.get_mut(i + k) {
                        *x = *b;
                    }
                }
            }
            3 => d.truncate(i),
            _ => {
                let end = (i + 1 + rng.below(256)).min(d.len());
                let piece = d[i..end].to_vec();
                let at = rng.below(d.len() + 1);
                d.splice(at..at, piece);
            }
        }
    }
    d
}
