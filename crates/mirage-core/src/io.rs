//! Image files: decode into linear, premultiplied RGBA f32; encode atomically (temp + rename).

use crate::color::{Alpha, Transfer, premultiply, srgb_decode, srgb_encode, unpremultiply};
use crate::color_space::ColorSpace;
pub use crate::exr_output::{ExrCompression, ExrEncoding, ExrPixels};
use crate::exr_output::{write_exr, write_exr_layers};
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

/// As a graph file writes it: `Png8`, `Png16`, `Exr(pixels: Float, compression: Zip, color_space: LinearRec709)`.
impl std::fmt::Display for FileFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FileFormat::Exr(e) => write!(f, "Exr(pixels: {}, compression: {}, color_space: {})", e.pixels.name(), e.compression.name(), e.color_space.name()),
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

/// Loads PNG (8/16-bit), JPEG, OpenEXR or Radiance HDR by extension as linear Rec. 709,
/// premultiplied, in the colour space the file states ([`file_color_space`]), after
/// [`probe_image`] has accepted it against `max_pixels`.
pub fn load_image_within(path: &Path, max_pixels: u64) -> Result<RgbaImage, IoError> {
    load_image_as(path, "", max_pixels, Reading::FromFile)
}

/// Loads an image file of data (a normal or height map) as [`load_image_within`] does, with its
/// channels as the file stores them: no transfer function, no alpha arithmetic (8- and 16-bit
/// PNG channels are code / 255 and code / 65535).
pub fn load_data_within(path: &Path, max_pixels: u64) -> Result<RgbaImage, IoError> {
    load_image_as(path, "", max_pixels, Reading::Data)
}

/// How to read an image file's channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reading {
    /// Colour in the space the file states (see [`file_color_space`]).
    FromFile,
    /// Colour in this space, whatever the file says.
    As(ColorSpace),
    /// Data: the channels as stored.
    Data,
}

/// Loads `layer` of an image file (`""` for anything but a multi-layer EXR; see
/// [`crate::exr_input`]) as `reading` says: colour becomes linear Rec. 709, premultiplied (PNG
/// and JPEG store straight alpha, EXR premultiplied, HDR none).
pub fn load_image_as(path: &Path, layer: &str, max_pixels: u64, reading: Reading) -> Result<RgbaImage, IoError> {
    let err = |message: String| IoError::Read { path: path.display().to_string(), message };
    probe_image(path, max_pixels)?;
    let ext = extension(path);
    let mut image = match ext.as_str() {
        "exr" => crate::exr_input::load_exr_layer(path, layer).map_err(err)?,
        _ => {
            // Decoded as what the bytes are, as `probe_image` read the header.
            let decoded = image::ImageReader::open(path)
                .and_then(|r| r.with_guessed_format())
                .map_err(|e| err(e.to_string()))?
                .decode()
                .map_err(|e| err(e.to_string()))?;
            let (w, h) = (decoded.width(), decoded.height());
            let pixels = decoded.into_rgba32f().pixels().map(|p| p.0).collect();
            RgbaImage::from_pixels(w, h, pixels).ok_or_else(|| err("decoded size mismatch".into()))?
        }
    };
    let space = match reading {
        Reading::Data => return Ok(image),
        Reading::As(space) => space,
        Reading::FromFile => file_color_space(path).map_err(err)?,
    };
    let to_rec709 = space.to_rec709();
    let straight = !matches!(ext.as_str(), "exr" | "hdr");
    for p in image.pixels_mut() {
        let linear = if space.is_linear() { *p } else { [srgb_decode(p[0]), srgb_decode(p[1]), srgb_decode(p[2]), p[3]] };
        let linear = crate::color_space::transform(to_rec709, linear);
        *p = if straight { premultiply(linear) } else { linear };
    }
    Ok(image)
}

/// The colour space an image file states: an EXR's `chromaticities` (none: linear Rec. 709); a
/// PNG's `sRGB` chunk, its `iCCP` chunk (the space whose primaries and tone curves the ICC
/// profile states: [`crate::icc`]), else its `gAMA`
/// (1: linear; 1/2.2: sRGB) and `cHRM` (Rec. 709 only); JPEG is sRGB, Radiance HDR linear
/// Rec. 709. What mirage cannot convert is an error that says how to state the space instead.
pub fn file_color_space(path: &Path) -> Result<ColorSpace, String> {
    let override_hint = "set `color_space:` to read it as one of Srgb, LinearRec709, AcesCg, Aces2065, or Raw for data";
    match extension(path).as_str() {
        "exr" => {
            let meta = exr::meta::MetaData::read_from_file(path, false).map_err(|e| e.to_string())?;
            let Some(c) = meta.headers.first().and_then(|h| h.shared_attributes.chromaticities) else { return Ok(ColorSpace::LinearRec709) };
            let c = [[c.red.0, c.red.1], [c.green.0, c.green.1], [c.blue.0, c.blue.1], [c.white.0, c.white.1]];
            ColorSpace::from_chromaticities(c).ok_or_else(|| format!("its chromaticities {c:?} are none of Rec. 709, ACEScg (AP1) or ACES2065-1 (AP0): {override_hint}"))
        }
        "png" => {
            let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
            // Bytes of another kind under a .png name decode as what they are: sRGB.
            let Ok(reader) = png::Decoder::new(std::io::BufReader::new(file)).read_info() else { return Ok(ColorSpace::Srgb) };
            let info = reader.info();
            if info.srgb.is_some() {
                return Ok(ColorSpace::Srgb);
            }
            if let Some(profile) = &info.icc_profile {
                return crate::icc::icc_color_space(profile).map_err(|e| format!("{e}: {override_hint}"));
            }
            if let Some(c) = info.chrm_chunk {
                let xy = |p: (png::ScaledFloat, png::ScaledFloat)| [p.0.into_value(), p.1.into_value()];
                let c = [xy(c.red), xy(c.green), xy(c.blue), xy(c.white)];
                if ColorSpace::from_chromaticities(c) != Some(ColorSpace::LinearRec709) {
                    return Err(format!("its cHRM chunk {c:?} is not Rec. 709: {override_hint}"));
                }
            }
            match info.gama_chunk.map(|g| g.into_value()) {
                None => Ok(ColorSpace::Srgb),
                Some(g) if (g - 1.0).abs() < 0.01 => Ok(ColorSpace::LinearRec709),
                Some(g) if (g - 1.0 / 2.2).abs() < 0.01 => Ok(ColorSpace::Srgb),
                Some(g) => Err(format!("its gAMA chunk says gamma {g}, neither sRGB's (1/2.2) nor linear (1): {override_hint}")),
            }
        }
        "hdr" => Ok(ColorSpace::LinearRec709),
        _ => Ok(ColorSpace::Srgb),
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
    stage_with(path, |tmp| match format {
        FileFormat::Exr(encoding) => write_exr(tmp.path(), image, content, encoding),
        FileFormat::Png8 | FileFormat::Png16 => {
            let mut w = BufWriter::new(tmp.as_file());
            write_png(&mut w, image, format == FileFormat::Png16, content)?;
            w.flush().map_err(|e| e.to_string())
        }
    })
}

/// Encodes `layers` (name, image, what it holds; all one size) as one EXR file beside `path`:
/// one part whose channels are `NAME.R`, `NAME.G`, `NAME.B`, `NAME.A` for each layer (the
/// `layer.channel` naming of OpenEXR's multi-layer convention, as Nuke reads and writes it; a
/// layer named `""` has plain `R`, `G`, `B`, `A`).
/// Colour layers are converted and tagged as `encoding` says; data layers are written as they are.
pub fn stage_exr_layers(path: &Path, layers: &[(&str, &RgbaImage, Content)], encoding: ExrEncoding) -> Result<StagedImage, IoError> {
    stage_with(path, |tmp| write_exr_layers(tmp.path(), layers, encoding))
}

/// Runs `write` on a temporary file beside `path`; the file is staged once it succeeds.
fn stage_with(path: &Path, write: impl FnOnce(&tempfile::NamedTempFile) -> Result<(), String>) -> Result<StagedImage, IoError> {
    let err = |message: String| IoError::Write { path: path.display().to_string(), message };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let prefix = format!("{TEMP_PREFIX}{}-", std::process::id());
    let tmp = tempfile::Builder::new().prefix(&prefix).suffix(".tmp").tempfile_in(dir).map_err(|e| err(e.to_string()))?;
    write(&tmp).map_err(err)?;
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

fn write_png(out: &mut impl Write, image: &RgbaImage, sixteen: bool, content: Content) -> Result<(), String> {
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
    let mut encoder = png::Encoder::new(out, w, h);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(if sixteen { png::BitDepth::Sixteen } else { png::BitDepth::Eight });
    // Colour is tagged sRGB (the chunk, with the gAMA and cHRM fallbacks it implies); data is not
    // colour and claims no colour space.
    if matches!(content, Content::Color { .. }) {
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    }
    let bytes: Vec<u8> = if sixteen {
        image.pixels().iter().flat_map(|p| display(*p).map(|c| quantize_channel(c, 65535.0) as u16)).flat_map(u16::to_be_bytes).collect()
    } else {
        image.pixels().iter().flat_map(|p| display(*p).map(|c| quantize_channel(c, 255.0) as u8)).collect()
    };
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(&bytes).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())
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
