//! The built-in techniques, one folder each (spec in `mod.rs`, then `cpu.rs` and `gpu.rs`),
//! registered through [`Registry::register`] — the same call a plugin crate makes.

mod accumulate;
mod bump;
mod composite;
#[cfg(test)]
mod decoding;
mod envmap;
mod fog;
mod image_file;
mod intern;
mod mirror;
mod pattern;
mod pixel_node;
mod raster;
mod registry;
mod shade;
mod shift;
mod tonemap;
mod transparent;
#[cfg(test)]
mod uniform_layout;
pub mod wgsl;

pub use accumulate::splittable_subframes;
pub use pixel_node::{PixelWgsl, pixel_node};
pub use registry::{NodeKind, Registry};

use mirage_core::PixelFormat;
use mirage_graph::ParamSpec;

/// Registers every built-in node kind.
pub fn register_builtins(registry: &mut Registry) -> Result<(), mirage_graph::registry::DuplicateKind> {
    for kind in [pattern::kind(), image_file::kind(), composite::mix_kind(), composite::over_kind(), composite::blend_kind(), tonemap::kind(), raster::kind(), shade::kind(), shade::gouraud_kind(), fog::fog_kind(), fog::vertex_fog_kind(), accumulate::kind(), shift::kind(), envmap::kind(), envmap::reflect_kind(), envmap::background_kind(), envmap::texgen_kind(), envmap::irradiance_kind(), envmap::diffuse_kind(), mirror::kind(), bump::bump_map_kind(), bump::normal_map_kind(), bump::bake_kind(), transparent::kind()] {
        registry.register(kind)?;
    }
    Ok(())
}

/// The `format` parameter of nodes that output colour: f32 RGBA unless the graph asks for less
/// (fewer bits, or fewer channels for an image whose other channels nothing needs).
pub fn color_format_param() -> ParamSpec {
    ParamSpec::pixel_format(PixelFormat::Rgba32Float, &PixelFormat::ALL)
}
