//! The seed corpus: every graph the tree holds (example graphs, graph tests and their inline
//! graphs, bad-graph tests), and small image and OBJ files of every kind the loaders read.

use mirage_core::RgbaImage;
use mirage_core::color::{Alpha, Transfer};
use mirage_core::io::{ExrCompression, ExrEncoding, ExrPixels, FileFormat, write_image};
use std::path::{Path, PathBuf};

/// A graph text and the directory its relative paths start from.
pub struct GraphSeed {
    pub text: String,
    pub dir: PathBuf,
    pub name: String,
}

/// Graph texts under `roots` (recursively): whole `Graph(...)` files, and each inline
/// `graph: Graph(...)` of a graph test. Scene files are left out (they are read through graphs).
pub fn graph_seeds(roots: &[PathBuf]) -> Vec<GraphSeed> {
    let mut files = Vec::new();
    for root in roots {
        collect(root, &mut files);
    }
    files.sort();
    let mut seeds = Vec::new();
    for path in files {
        let Ok(text) = std::fs::read_to_string(&path) else { continue };
        let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let name = path.display().to_string();
        let mut from = 0;
        while let Some(p) = text[from..].find("Graph(") {
            let start = from + p;
            // `GraphTest(` and `Graph(` inside a comment still make fine seeds.
            if let Some(end) = balanced_end(&text[start..]) {
                seeds.push(GraphSeed { text: text[start..start + end].to_string(), dir: dir.clone(), name: name.clone() });
                from = start + end;
            } else {
                break;
            }
        }
    }
    seeds
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() && p.file_name().is_some_and(|n| n != "scenes") {
            collect(&p, out);
        } else if p.extension().is_some_and(|x| x == "ron") {
            out.push(p);
        }
    }
}

/// The length of the parenthesised value that starts `s` (at its first `(`), skipping strings.
fn balanced_end(s: &str) -> Option<usize> {
    let (mut depth, mut in_string, mut escaped) = (0i32, false, false);
    for (i, c) in s.char_indices() {
        match c {
            _ if in_string => {
                if escaped {
                    escaped = false;
                } else if c == '\\' {
                    escaped = true;
                } else if c == '"' {
                    in_string = false;
                }
            }
            '"' => in_string = true,
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    return Some(i + 1);
                }
            }
            _ => {}
        }
    }
    None
}

/// A small image of every format the loaders read, and `plate.png` when it is at hand, as
/// (extension, bytes); written through mirage's own encoders where it has them.
pub fn image_seeds(dir: &Path, plate: Option<&Path>) -> Vec<(&'static str, Vec<u8>)> {
    let pixels = (0..12).map(|i| [i as f32 / 12.0, 0.5, 1.0 - i as f32 / 12.0, 0.25 + i as f32 / 16.0]).collect();
    let image = RgbaImage::from_pixels(4, 3, pixels).expect("4 × 3");
    let mut seeds = Vec::new();
    // EXR in the encodings mirage writes: the decoder's paths for half and float, and for each
    // kind of compression.
    let exr = |pixels, compression| ("exr", FileFormat::Exr(ExrEncoding { pixels, compression, ..ExrEncoding::DEFAULT }));
    let formats = [
        ("png", FileFormat::Png8),
        ("png", FileFormat::Png16),
        ("exr", FileFormat::EXR),
        exr(ExrPixels::Half, ExrCompression::Piz),
        exr(ExrPixels::Float, ExrCompression::Rle),
    ];
    for (i, (ext, format)) in formats.into_iter().enumerate() {
        let path = dir.join(format!("seed-{i}.{ext}"));
        if write_image(&path, &image, format, Transfer::Linear, Alpha::Premultiplied).is_ok()
            && let Ok(bytes) = std::fs::read(&path)
        {
            seeds.push((ext, bytes));
        }
    }
    // A Radiance file with one RLE scanline and one flat one, written by hand.
    let mut hdr = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 8\n".to_vec();
    hdr.extend([2, 2, 0, 8]);
    for channel in [128u8, 100, 60, 129] {
        hdr.extend([128 + 8, channel]);
    }
    hdr.extend(std::iter::repeat_n([120u8, 110, 90, 128], 8).flatten());
    seeds.push(("hdr", hdr));
    if let Some(bytes) = plate.and_then(|p| std::fs::read(p).ok()) {
        seeds.push(("png", bytes));
    }
    seeds
}

/// OBJ files: a quad with uvs and normals, a tetrahedron, negative and out-of-range indices.
pub fn obj_seeds() -> Vec<Vec<u8>> {
    [
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1 4/4/1\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\no second\nv 2 2 2\nf 1 2 4\n",
    ]
    .into_iter()
    .map(|s| s.as_bytes().to_vec())
    .collect()
}
