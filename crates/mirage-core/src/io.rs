//! Image files: decode into linear, premultiplied RGBA f32; encode atomically (temp + rename).

use crate::color::{Alpha, Transfer, linear_premultiplied, premultiply, srgb_decode, srgb_encode, unpremultiply};
use crate::{Rgba, RgbaImage};
use std::io::{BufWriter, Write};
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("cannot read image `{path}`: {message}")]
    Read { path: String, message: String },
    #[error("cannot write image `{path}`: {message}")]
    Write { path: String, message: String },
}

/// The file encodings an output can be written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FileFormat {
    /// OpenEXR, linear, premultiplied alpha, in half or float channels.
    Exr(ExrEncoding),
    /// PNG, 8 bits per channel, sRGB, straight alpha.
    Png8,
    /// PNG, 16 bits per channel, sRGB, straight alpha.
    Png16,
}

/// How an EXR output stores its channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ExrEncoding {
    pub pixels: ExrPixels,
    pub compression: ExrCompression,
}

impl ExrEncoding {
    /// 32-bit float channels, ZIP-compressed scan lines in blocks of 16 (lossless; what
    /// compositors write by default).
    pub const DEFAULT: ExrEncoding = ExrEncoding { pixels: ExrPixels::Float, compression: ExrCompression::Zip };
}

impl Default for ExrEncoding {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// An EXR channel's sample type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ExrPixels {
    /// 16-bit float (IEEE 754 binary16, rounded to nearest even).
    Half,
    /// 32-bit float.
    Float,
}

/// An EXR file's compression; all are lossless.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ExrCompression {
    None,
    Rle,
    /// ZIP, one scan line per block.
    Zip1,
    /// ZIP, 16 scan lines per block.
    Zip,
    /// Wavelet and Huffman (best on noisy, photographic images).
    Piz,
}

impl ExrPixels {
    pub const NAMES: [&'static str; 2] = ["Half", "Float"];
    pub fn from_name(name: &str) -> Option<Self> {
        [ExrPixels::Half, ExrPixels::Float].into_iter().find(|p| p.name() == name)
    }
    pub fn name(self) -> &'static str {
        match self {
            ExrPixels::Half => "Half",
            ExrPixels::Float => "Float",
        }
    }
}

impl ExrCompression {
    pub const NAMES: [&'static str; 5] = ["None", "Rle", "Zip1", "Zip", "Piz"];
    pub fn from_name(name: &str) -> Option<Self> {
        [ExrCompression::None, ExrCompression::Rle, ExrCompression::Zip1, ExrCompression::Zip, ExrCompression::Piz].into_iter().find(|c| c.name() == name)
    }
    pub fn name(self) -> &'static str {
        match self {
            ExrCompression::None => "None",
            ExrCompression::Rle => "Rle",
            ExrCompression::Zip1 => "Zip1",
            ExrCompression::Zip => "Zip",
            ExrCompression::Piz => "Piz",
        }
    }
    fn exr(self) -> exr::compression::Compression {
        use exr::compression::Compression as C;
        match self {
            ExrCompression::None => C::Uncompressed,
            ExrCompression::Rle => C::RLE,
            ExrCompression::Zip1 => C::ZIP1,
            ExrCompression::Zip => C::ZIP16,
            ExrCompression::Piz => C::PIZ,
        }
    }
}

/// As a graph file writes it: `Png8`, `Png16`, `Exr(pixels: Float, compression: Zip)`.
impl std::fmt::Display for FileFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FileFormat::Exr(e) => write!(f, "Exr(pixels: {}, compression: {})", e.pixels.name(), e.compression.name()),
            other => f.write_str(other.name()),
        }
    }
}

impl FileFormat {
    /// EXR in the default encoding.
    pub const EXR: FileFormat = FileFormat::Exr(ExrEncoding::DEFAULT);

    /// As a graph file writes it.
    pub fn name(self) -> &'static str {
        match self {
            FileFormat::Exr(_) => "Exr",
            FileFormat::Png8 => "Png8",
            FileFormat::Png16 => "Png16",
        }
    }
    pub fn extension(self) -> &'static str {
        match self {
            FileFormat::Exr(_) => "exr",
            FileFormat::Png8 | FileFormat::Png16 => "png",
        }
    }
}

/// Why `path` cannot be read as an input file, if it cannot: graphs read regular files only (a
/// FIFO would hang a run, a device such as /dev/zero never ends).
pub fn not_a_regular_file(path: &Path) -> Option<String> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => None,
        Ok(m) if m.is_dir() => Some("is a directory, not a file".into()),
        Ok(_) => Some("is not a regular file (a FIFO, device or socket)".into()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Some("does not exist".into()),
        Err(e) => Some(format!("cannot be read: {e}")),
    }
}

/// What an image file holds, read from its header alone: checks the extension, that it is a
/// regular file (a directory, FIFO or device is an error, not a hang) and that its size is at
/// most `max_pixels` (a small file that claims a huge image is an error, not an allocation).
/// Validation calls it; [`load_image_within`] calls it before decoding.
pub fn probe_image(path: &Path, max_pixels: u64) -> Result<(u64, u64), IoError> {
    let err = |message: String| IoError::Read { path: path.display().to_string(), message };
    let ext = extension(path);
    if !matches!(ext.as_str(), "exr" | "png" | "hdr" | "jpg" | "jpeg") {
        return Err(err(format!("unsupported extension `.{ext}` (expected .png, .jpg, .exr or .hdr)")));
    }
    if let Some(problem) = not_a_regular_file(path) {
        return Err(err(problem));
    }
    let (w, h) = match ext.as_str() {
        // What decoding allocates: each layer's data window and the display window they sit in.
        "exr" => exr::meta::MetaData::read_from_file(path, false)
            .map_err(|e| err(e.to_string()))?
            .headers
            .iter()
            .flat_map(|h| [h.layer_size, h.shared_attributes.display_window.size])
            .map(|s| (s.width() as u64, s.height() as u64))
            .max_by_key(|&(w, h)| w * h)
            .ok_or_else(|| err("no image layer".into()))?,
        _ => image::ImageReader::open(path)
            .and_then(|r| r.with_guessed_format())
            .map_err(|e| err(e.to_string()))?
            .into_dimensions()
            .map(|(w, h)| (w as u64, h as u64))
            .map_err(|e| err(e.to_string()))?,
    };
    if w * h > max_pixels {
        return Err(err(format!("the file says it is {w}×{h}, more than the limit of {max_pixels} pixels (raise it with `--limit image-pixels=N`)")));
    }
    Ok((w, h))
}

/// A file's extension in lower case (`""` if it has none).
pub fn extension(path: &Path) -> String {
    path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase()
}

/// [`load_image_within`] the default limit of [`DEFAULT_INPUTS`](crate::inputs::DEFAULT_INPUTS).
pub fn load_image(path: &Path) -> Result<RgbaImage, IoError> {
    load_image_within(path, crate::inputs::DEFAULT_INPUTS.image_pixels)
}

/// Loads PNG (8/16-bit, sRGB), JPEG (sRGB), OpenEXR or Radiance HDR (linear) by extension, after
/// [`probe_image`] has accepted it against `max_pixels`.
pub fn load_image_within(path: &Path, max_pixels: u64) -> Result<RgbaImage, IoError> {
    load_within(path, "", max_pixels, Content::Color { transfer: Transfer::Srgb, alpha: Alpha::Straight })
}

/// [`load_image_within`] reading `layer` of an EXR file (see [`crate::exr_input`]; `""` is the
/// unnamed layer, or the file's only one).
pub fn load_image_layer_within(path: &Path, layer: &str, max_pixels: u64) -> Result<RgbaImage, IoError> {
    load_within(path, layer, max_pixels, Content::Color { transfer: Transfer::Srgb, alpha: Alpha::Straight })
}

/// Loads an image file of data (a normal or height map) as [`load_image_within`] does, with its
/// channels as the file stores them: no transfer function, no alpha arithmetic (8- and 16-bit
/// PNG channels are code / 255 and code / 65535).
pub fn load_data_within(path: &Path, max_pixels: u64) -> Result<RgbaImage, IoError> {
    load_within(path, "", max_pixels, Content::Data)
}

/// `content`: what an sRGB file (PNG, JPEG) holds (colour with straight alpha, or data).
fn load_within(path: &Path, layer: &str, max_pixels: u64, content: Content) -> Result<RgbaImage, IoError> {
    let err = |message: String| IoError::Read { path: path.display().to_string(), message };
    probe_image(path, max_pixels)?;
    let ext = extension(path);
    match ext.as_str() {
        "exr" => crate::exr_input::load_exr_layer(path, layer).map_err(err),
        _ => {
            // Decoded as what the bytes are, as `probe_image` read the header.
            let decoded = image::ImageReader::open(path)
                .and_then(|r| r.with_guessed_format())
                .map_err(|e| err(e.to_string()))?
                .decode()
                .map_err(|e| err(e.to_string()))?;
            let (w, h) = (decoded.width(), decoded.height());
            let linear_source = ext == "hdr";
            let pixels: Vec<Rgba> = decoded
                .into_rgba32f()
                .pixels()
                .map(|p| {
                    let [r, g, b, a] = p.0;
                    match content {
                        Content::Data => [r, g, b, a],
                        Content::Color { .. } if linear_source => premultiply([r, g, b, a]),
                        Content::Color { .. } => premultiply([srgb_decode(r), srgb_decode(g), srgb_decode(b), a]),
                    }
                })
                .collect();
            RgbaImage::from_pixels(w, h, pixels).ok_or_else(|| err("decoded size mismatch".into()))
        }
    }
}

/// What an image's channels hold, which decides how a file stores them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Content {
    /// Colour, `transfer`-encoded with the `alpha` convention: an EXR file gets linear
    /// premultiplied colour, a PNG file sRGB with straight alpha.
    Color { transfer: Transfer, alpha: Alpha },
    /// Data (depth, positions, normals, texture coordinates): the channels as they are, with no
    /// transfer function and no alpha arithmetic; a PNG file clamps them to [0, 1].
    Data,
}

/// Temporary files are named `.mirage-<pid>-<random>.tmp` beside their target, so that a later
/// run can tell the leftovers of a killed run (whose process is gone) from another run's.
pub const TEMP_PREFIX: &str = ".mirage-";

/// An encoded image in a temporary file beside its target: [`StagedImage::commit`] renames it
/// into place; dropping it deletes it.
pub struct StagedImage {
    tmp: tempfile::NamedTempFile,
    path: std::path::PathBuf,
}

impl StagedImage {
    pub fn path(&self) -> &Path {
        &self.path
    }
    pub fn commit(self) -> Result<(), IoError> {
        let path = self.path;
        self.tmp.persist(&path).map(drop).map_err(|e| IoError::Write { path: path.display().to_string(), message: e.to_string() })
    }
}

/// Encodes `image` as `format` into a temporary file beside `path`, which is not touched yet.
pub fn stage_image(path: &Path, image: &RgbaImage, format: FileFormat, content: Content) -> Result<StagedImage, IoError> {
    let err = |message: String| IoError::Write { path: path.display().to_string(), message };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let prefix = format!("{TEMP_PREFIX}{}-", std::process::id());
    let tmp = tempfile::Builder::new().prefix(&prefix).suffix(".tmp").tempfile_in(dir).map_err(|e| err(e.to_string()))?;
    match format {
        FileFormat::Exr(encoding) => write_exr(tmp.path(), image, content, encoding).map_err(err)?,
        FileFormat::Png8 | FileFormat::Png16 => {
            let mut w = BufWriter::new(tmp.as_file());
            write_png(&mut w, image, format == FileFormat::Png16, content).map_err(err)?;
            w.flush().map_err(|e| err(e.to_string()))?;
        }
    }
    // Temporary files are private (0600); an output is an ordinary file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o644)).map_err(|e| err(e.to_string()))?;
    }
    Ok(StagedImage { tmp, path: path.to_path_buf() })
}

/// Writes `image` (whose colour is `transfer`-encoded with `alpha` convention) as `format`.
/// The file appears whole or not at all: it is written beside the target and renamed.
pub fn write_image(path: &Path, image: &RgbaImage, format: FileFormat, transfer: Transfer, alpha: Alpha) -> Result<(), IoError> {
    stage_image(path, image, format, Content::Color { transfer, alpha })?.commit()
}

fn write_exr(path: &Path, image: &RgbaImage, content: Content, encoding: ExrEncoding) -> Result<(), String> {
    use exr::image::{Encoding, Image, Layer, SpecificChannels};
    use exr::math::Vec2;
    use exr::meta::attribute::{Chromaticities, LineOrder, Text};
    use exr::meta::header::{ImageAttributes, LayerAttributes};
    use exr::prelude::WritableImage as _;
    let (w, h) = (image.width() as usize, image.height() as usize);
    let stored = |x: usize, y: usize| -> Rgba {
        let p = image.pixels()[y * w + x];
        match content {
            Content::Data => p,
            Content::Color { transfer, alpha } => linear_premultiplied(p, transfer, alpha),
        }
    };
    // Blocks in increasing order: the compression runs in parallel and, with an unspecified
    // order, writes blocks as they finish, so two runs of one image gave different bytes (a
    // render farm's rerun must reproduce a file exactly). Scan lines, as compositors write.
    let blocks = Encoding { compression: encoding.compression.exr(), blocks: exr::image::Blocks::ScanLines, line_order: LineOrder::Increasing };
    let mut attributes = ImageAttributes::new(exr::meta::attribute::IntegerBounds::from_dimensions((w, h)));
    if matches!(content, Content::Color { .. }) {
        // Colour is linear Rec. 709 / sRGB primaries with a D65 white point.
        attributes.chromaticities = Some(Chromaticities {
            red: Vec2(0.64, 0.33),
            green: Vec2(0.30, 0.60),
            blue: Vec2(0.15, 0.06),
            white: Vec2(0.3127, 0.3290),
        });
    }
    let layer = LayerAttributes { software_name: Some(Text::from(concat!("mirage ", env!("CARGO_PKG_VERSION")))), ..LayerAttributes::default() };
    let write = |result: exr::error::UnitResult| result.map_err(|e| e.to_string());
    match encoding.pixels {
        ExrPixels::Float => {
            let channels = SpecificChannels::rgba(|Vec2(x, y): Vec2<usize>| {
                let p = stored(x, y);
                (p[0], p[1], p[2], p[3])
            });
            write(Image::new(attributes.clone(), Layer::new((w, h), layer.clone(), blocks, channels)).write().to_file(path))
        }
        ExrPixels::Half => {
            let channels = SpecificChannels::rgba(|Vec2(x, y): Vec2<usize>| {
                let p = stored(x, y).map(half::f16::from_f32);
                (p[0], p[1], p[2], p[3])
            });
            write(Image::new(attributes.clone(), Layer::new((w, h), layer.clone(), blocks, channels)).write().to_file(path))
        }
    }
}

fn write_png(out: &mut impl Write, image: &RgbaImage, sixteen: bool, content: Content) -> Result<(), String> {
    use image::ImageEncoder;
    let display = |p: Rgba| -> Rgba {
        match content {
            Content::Data => p,
            Content::Color { transfer, alpha } => {
                let p = if alpha == Alpha::Premultiplied { unpremultiply(p) } else { p };
                let e = |c: f32| if transfer == Transfer::Linear { srgb_encode(c.max(0.0)) } else { c };
                [e(p[0]), e(p[1]), e(p[2]), p[3]]
            }
        }
    };
    let (w, h) = image.size();
    let encoder = image::codecs::png::PngEncoder::new(out);
    if sixteen {
        let bytes: Vec<u8> = image
            .pixels()
            .iter()
            .flat_map(|p| display(*p).map(|c| quantize_channel(c, 65535.0) as u16))
            .flat_map(u16::to_ne_bytes)
            .collect();
        encoder.write_image(&bytes, w, h, image::ExtendedColorType::Rgba16).map_err(|e| e.to_string())
    } else {
        let bytes: Vec<u8> = image.pixels().iter().flat_map(|p| display(*p).map(|c| quantize_channel(c, 255.0) as u8)).collect();
        encoder.write_image(&bytes, w, h, image::ExtendedColorType::Rgba8).map_err(|e| e.to_string())
    }
}

fn quantize_channel(c: f32, max: f32) -> f32 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (c * max).round()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> RgbaImage {
        let px = (0..12).map(|i| premultiply([i as f32 / 12.0, 0.5, 1.0 - i as f32 / 12.0, 0.25 + i as f32 / 16.0])).collect();
        RgbaImage::from_pixels(4, 3, px).unwrap()
    }

    #[test]
    fn exr_round_trips_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.exr");
        write_image(&path, &sample(), FileFormat::EXR, Transfer::Linear, Alpha::Premultiplied).unwrap();
        assert_eq!(load_image(&path).unwrap(), sample());
    }

    #[test]
    fn an_exr_written_twice_is_the_same_bytes() {
        // Many tiles with different contents, compressed in parallel: the blocks must still be
        // stored in one order.
        let (w, h) = (512u32, 384u32);
        let px = (0..w * h).map(|i| [((i * 7919) % 256) as f32 / 255.0, (i % w) as f32 / w as f32, (i / w) as f32 / h as f32, 1.0]).collect();
        let image = RgbaImage::from_pixels(w, h, px).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let bytes: Vec<Vec<u8>> = (0..6)
            .map(|i| {
                let path = dir.path().join(format!("{i}.exr"));
                write_image(&path, &image, FileFormat::EXR, Transfer::Linear, Alpha::Premultiplied).unwrap();
                std::fs::read(&path).unwrap()
            })
            .collect();
        assert!(bytes.iter().all(|b| *b == bytes[0]));
        assert_eq!(load_image(&dir.path().join("0.exr")).unwrap(), image);
    }

    #[test]
    fn png16_round_trips_within_quantisation() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.png");
        write_image(&path, &sample(), FileFormat::Png16, Transfer::Linear, Alpha::Premultiplied).unwrap();
        let back = load_image(&path).unwrap();
        let m = crate::metrics::compare(&back, &sample()).unwrap();
        assert!(m.max_abs < 1e-4, "{m:?}");
        let path8 = dir.path().join("b.png");
        write_image(&path8, &sample(), FileFormat::Png8, Transfer::Linear, Alpha::Premultiplied).unwrap();
        let m8 = crate::metrics::compare(&load_image(&path8).unwrap(), &sample()).unwrap();
        assert!(m8.max_abs < 1e-2 && m8.max_abs > m.max_abs, "{m8:?}");
    }

    #[test]
    fn failed_write_leaves_the_old_file_alone() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("keep.exr");
        std::fs::write(&path, b"old").unwrap();
        // A directory that does not exist: the write fails before anything is renamed.
        let bad = dir.path().join("missing").join("x.exr");
        assert!(write_image(&bad, &sample(), FileFormat::EXR, Transfer::Linear, Alpha::Premultiplied).is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left behind");
    }

    #[test]
    fn unknown_extension_is_an_error() {
        assert!(load_image(Path::new("x.bmp")).unwrap_err().to_string().contains("unsupported"));
        assert!(load_image(Path::new("/nonexistent/x.png")).is_err());
    }
}
