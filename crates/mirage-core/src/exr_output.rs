//! EXR as mirage writes it: half or float channels, the compression chosen per output, scan
//! lines in increasing order (deterministic bytes), colour converted to and tagged with its
//! colour space, and several outputs as the layers of one file.

use crate::color::linear_premultiplied;
use crate::color_space::ColorSpace;
use crate::io::Content;
use crate::{Rgba, RgbaImage};
use std::path::Path;

/// How an EXR output stores its channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ExrEncoding {
    pub pixels: ExrPixels,
    pub compression: ExrCompression,
    /// The linear space colour is written in (converted from mirage's linear Rec. 709) and
    /// tagged with as the `chromaticities` attribute; data is neither converted nor tagged.
    pub color_space: ColorSpace,
}

impl ExrEncoding {
    /// 32-bit float channels, ZIP-compressed scan lines in blocks of 16 (lossless; what
    /// compositors write by default).
    pub const DEFAULT: ExrEncoding = ExrEncoding { pixels: ExrPixels::Float, compression: ExrCompression::Zip, color_space: ColorSpace::LinearRec709 };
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
    pub(crate) fn exr(self) -> exr::compression::Compression {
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

/// One image as an EXR file: channels R, G, B, A with no layer name.
pub(crate) fn write_exr(path: &Path, image: &RgbaImage, content: Content, encoding: ExrEncoding) -> Result<(), String> {
    write_exr_layers(path, &[("", image, content)], encoding)
}

/// The block layout and image attributes of every EXR mirage writes.
fn exr_header(w: usize, h: usize, encoding: ExrEncoding, colour: bool) -> (exr::image::Encoding, exr::meta::header::ImageAttributes) {
    use exr::meta::attribute::{Chromaticities, LineOrder};
    // Blocks in increasing order: the compression runs in parallel and, with an unspecified
    // order, writes blocks as they finish, so two runs of one image gave different bytes (a
    // render farm's rerun must reproduce a file exactly). Scan lines, as compositors write.
    let blocks = exr::image::Encoding { compression: encoding.compression.exr(), blocks: exr::image::Blocks::ScanLines, line_order: LineOrder::Increasing };
    let mut attributes = exr::meta::header::ImageAttributes::new(exr::meta::attribute::IntegerBounds::from_dimensions((w, h)));
    if colour {
        let v = |c: [f32; 2]| exr::math::Vec2(c[0], c[1]);
        let [r, g, b, white] = encoding.color_space.chromaticities();
        attributes.chromaticities = Some(Chromaticities { red: v(r), green: v(g), blue: v(b), white: v(white) });
    }
    (blocks, attributes)
}

/// The layer attributes of every EXR mirage writes: who wrote it.
fn exr_software() -> exr::meta::header::LayerAttributes {
    exr::meta::header::LayerAttributes { software_name: Some(exr::meta::attribute::Text::from(concat!("mirage ", env!("CARGO_PKG_VERSION")))), ..Default::default() }
}

pub(crate) fn write_exr_layers(path: &Path, layers: &[(&str, &RgbaImage, Content)], encoding: ExrEncoding) -> Result<(), String> {
    use exr::image::{AnyChannel, AnyChannels, FlatSamples, Image, Layer};
    use exr::prelude::WritableImage as _;
    let Some((_, first, _)) = layers.first() else { return Err("no layers to write".into()) };
    let (w, h) = (first.width() as usize, first.height() as usize);
    if layers.iter().any(|(_, image, _)| image.size() != first.size()) {
        return Err("the layers of one EXR file differ in size".into());
    }
    let from_rec709 = encoding.color_space.from_rec709();
    let mut channels = Vec::new();
    for (name, image, content) in layers {
        let stored: Vec<Rgba> = image
            .pixels()
            .iter()
            .map(|&p| match *content {
                Content::Data => p,
                Content::Color { transfer, alpha } => crate::color_space::transform(from_rec709, linear_premultiplied(p, transfer, alpha)),
            })
            .collect();
        for (c, letter) in ["R", "G", "B", "A"].into_iter().enumerate() {
            let values = stored.iter().map(|p| p[c]);
            let samples = match encoding.pixels {
                ExrPixels::Float => FlatSamples::F32(values.collect()),
                ExrPixels::Half => FlatSamples::F16(values.map(half::f16::from_f32).collect()),
            };
            let channel = if name.is_empty() { letter.to_string() } else { format!("{name}.{letter}") };
            channels.push(AnyChannel::new(channel.as_str(), samples));
        }
    }
    let any_colour = layers.iter().any(|(_, _, c)| matches!(c, Content::Color { .. }));
    let (blocks, attributes) = exr_header(w, h, encoding, any_colour);
    let layer = Layer::new((w, h), exr_software(), blocks, AnyChannels::sort(channels.into()));
    Image::new(attributes, layer).write().to_file(path).map_err(|e| e.to_string())
}
