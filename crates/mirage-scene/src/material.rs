//! Surface appearance: Phong / Blinn-Phong parameters and the maps bump and normal
//! mapping read.

use glam::{Vec3, Vec4};
use mirage_core::RgbaImage;
use mirage_core::color::{srgb_encode, unpremultiply};
use mirage_core::io::load_image_within;
use std::path::Path;
use std::sync::Arc;

/// A validated material (finite values, opacity and reflectivity in [0, 1], shininess and
/// height_scale ≥ 0). Maps are loaded once and shared between materials that name the
/// same file.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Linear diffuse colour, straight alpha.
    pub base_color: Vec4,
    /// Linear specular colour.
    pub specular: Vec3,
    pub shininess: f32,
    /// Colour texture (linear, premultiplied, as `mirage_core::io::load_image` decodes it)
    /// that modulates `base_color`.
    pub texture: Option<Arc<RgbaImage>>,
    /// Tangent-space normal map as stored in the file (PNG values are not sRGB-decoded):
    /// n = 2·rgb − 1 in the (tangent, bitangent, normal) frame of the mesh.
    pub normal_map: Option<Arc<RgbaImage>>,
    /// Height map as stored in the file; the height is the red channel.
    pub height_map: Option<Arc<RgbaImage>>,
    /// Object-space displacement per unit of height: P' = P + height_scale · h · N.
    pub height_scale: f32,
    /// Mirror reflection weight in [0, 1].
    pub reflectivity: f32,
    /// Coverage in [0, 1] (translucency = 1 − opacity); multiplies `base_color.w`.
    pub opacity: f32,
    pub double_sided: bool,
}

impl Default for Material {
    /// The scene-file defaults: grey diffuse (0.8), no specular, shininess 32, no maps,
    /// height scale 0.05, not reflective, opaque, single-sided.
    fn default() -> Self {
        Material {
            name: String::new(),
            base_color: Vec4::new(0.8, 0.8, 0.8, 1.0),
            specular: Vec3::ZERO,
            shininess: 32.0,
            texture: None,
            normal_map: None,
            height_map: None,
            height_scale: 0.05,
            reflectivity: 0.0,
            opacity: 1.0,
            double_sided: false,
        }
    }
}

/// Loads a colour image: linear, premultiplied.
pub(crate) fn load_color_map(path: &Path, max_pixels: u64) -> Result<RgbaImage, String> {
    load_image_within(path, max_pixels).map_err(|e| e.to_string())
}

/// Loads a data image (normal or height map): the values as stored. `load_image` decodes a
/// PNG's sRGB and premultiplies; both are undone here, since a map's numbers are not light.
pub(crate) fn load_data_map(path: &Path, max_pixels: u64) -> Result<RgbaImage, String> {
    let mut image = load_image_within(path, max_pixels).map_err(|e| e.to_string())?;
    let is_png = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png {
        for p in image.pixels_mut() {
            let q = unpremultiply(*p);
            *p = [srgb_encode(q[0]), srgb_encode(q[1]), srgb_encode(q[2]), q[3]];
        }
    }
    Ok(image)
}

#[cfg(test)]
mod tests {
    use super::*;
    use mirage_core::color::{Alpha, Transfer};
    use mirage_core::io::{FileFormat, write_image};

    #[test]
    fn data_maps_keep_stored_values() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("n.png");
        let stored = [128.0 / 255.0, 64.0 / 255.0, 1.0, 1.0];
        let img = RgbaImage::from_pixels(1, 1, vec![stored]).unwrap();
        // Written as already-encoded values, i.e. the file holds exactly these bytes.
        write_image(&path, &img, FileFormat::Png8, Transfer::Srgb, Alpha::Straight).unwrap();
        let data = load_data_map(&path, u64::MAX).unwrap();
        let colour = load_color_map(&path, u64::MAX).unwrap();
        // The sRGB decode and re-encode: measured 0 on 128/255 and 64/255, 6.0e-8 (1 ulp
        // below 1) on 1.0; ×3.
        for (got, want) in data.pixels()[0].iter().zip(stored) {
            assert!((got - want).abs() < 2e-7, "{:?}", data.pixels()[0]);
        }
        // The colour path decodes sRGB: mid grey is darker in linear light.
        assert!(colour.pixels()[0][0] < 0.25);
        assert!(load_data_map(&dir.path().join("missing.png"), u64::MAX).is_err());
    }
}
