//! A run's outputs as the library hands them back: each image with what its values mean, so a
//! program need not look its encoding up in the plan.

use mirage_core::color::{Alpha, Transfer, linear_premultiplied};
use mirage_core::{Rgba, RgbaImage};
use mirage_graph::{Plan, PortType};

/// One output of a graph after a run.
#[derive(Clone, Debug)]
pub struct Output {
    /// The output's name in the graph (`outputs: { "beauty": … }`).
    pub name: String,
    /// The file name `mirage run` writes it to, inside `--out`.
    pub file: String,
    pub image: OutputImage,
}

/// An output's pixels, typed by what they hold.
#[derive(Clone, Debug)]
pub enum OutputImage {
    /// Colour, `transfer`-encoded (linear light or sRGB for display) with the `alpha` convention.
    Color { pixels: RgbaImage, alpha: Alpha, transfer: Transfer },
    /// Depth: NDC depth in red, linear eye distance in green.
    Depth(RgbaImage),
    /// One value per pixel, in red.
    Scalar(RgbaImage),
    /// A G-buffer attribute (`normal`, `albedo`, …) as the raster pass wrote it.
    GBuffer { attribute: &'static str, pixels: RgbaImage },
    /// An environment map in its layout.
    EnvMap(RgbaImage),
}

impl OutputImage {
    fn new(ty: PortType, pixels: RgbaImage) -> Self {
        match ty {
            PortType::Color { alpha, transfer } => OutputImage::Color { pixels, alpha, transfer },
            PortType::Depth => OutputImage::Depth(pixels),
            PortType::Scalar => OutputImage::Scalar(pixels),
            PortType::GBuffer(attribute) => OutputImage::GBuffer { attribute, pixels },
            PortType::EnvMap => OutputImage::EnvMap(pixels),
        }
    }

    /// The values as stored, whatever they mean.
    pub fn pixels(&self) -> &RgbaImage {
        match self {
            OutputImage::Color { pixels, .. } | OutputImage::GBuffer { pixels, .. } => pixels,
            OutputImage::Depth(p) | OutputImage::Scalar(p) | OutputImage::EnvMap(p) => p,
        }
    }

    pub fn size(&self) -> (u32, u32) {
        self.pixels().size()
    }

    /// Colour as linear, premultiplied light (what EXR stores and compositing nodes take);
    /// `None` for data (depth, scalars, G-buffer attributes, environment maps).
    pub fn linear_premultiplied(&self) -> Option<RgbaImage> {
        let OutputImage::Color { pixels, alpha, transfer } = self else { return None };
        let linear: Vec<Rgba> = pixels.pixels().iter().map(|&p| linear_premultiplied(p, *transfer, *alpha)).collect();
        RgbaImage::from_pixels(pixels.width(), pixels.height(), linear)
    }
}

/// Pairs the images a run returned with the plan's outputs, in the plan's order.
pub(crate) fn typed(plan: &Plan, images: Vec<(String, RgbaImage)>) -> Result<Vec<Output>, crate::MirageError> {
    let mut images = images;
    plan.outputs
        .iter()
        .map(|out| {
            let i = images.iter().position(|(n, _)| *n == out.name).ok_or_else(|| crate::MirageError::Internal(format!("output `{}` was not produced", out.name)))?;
            let (_, pixels) = images.swap_remove(i);
            Ok(Output { name: out.name.clone(), file: out.file.clone(), image: OutputImage::new(out.ty, pixels) })
        })
        .collect()
}
