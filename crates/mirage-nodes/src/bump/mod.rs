//! Normals with detail the geometry does not have: `BumpMap` (a height field through the
//! lecture's bump formula), `NormalMap` (a tangent-space normal map) and `BakeNormalMap` (a height
//! field baked into such a map). Each writes a G-buffer normal that Shade (or EnvReflect, …)
//! reads in place of the Raster's.

mod bake;
mod bake_cpu;
mod bake_gpu;
mod bump_map;
mod bump_map_cpu;
mod bump_map_gpu;
mod height;
mod height_gpu;
mod normal_map;
mod normal_map_cpu;
mod normal_map_gpu;
mod surfaces;

pub use bake::bake_kind;
pub use bump_map::bump_map_kind;
pub use normal_map::normal_map_kind;
#[cfg(test)]
pub(crate) use {bake::surface_of, height::height_of, normal_map::{green_of, is_file}};

#[cfg(test)]
pub(crate) fn uniform_mirrors() -> Vec<crate::uniform_layout::Mirror> {
    [bump_map_gpu::uniform_mirrors(), normal_map_gpu::uniform_mirrors(), bake_gpu::uniform_mirrors()].into_iter().flatten().collect()
}
