//! Environment maps: the radiance arriving from far away, as a function of direction only
//! (Blinn and Newell's assumption: the environment is distant and nothing reflects itself, so
//! the reflection at a point depends on the reflection vector alone).
//!
//! An environment map is a plain image whose shape says its layout ([`Layout`]): a
//! latitude-longitude map is 2N × N, a cube map N × 6N (its six faces stacked), a sphere map
//! N × N. [`bake`] samples an environment into a map; [`layout`] holds each layout's direction ↔ texel-coordinate mapping and the orientation
//! convention it states; [`cross`] unfolds a cube map stored as one cross-shaped image;
//! [`lookup`] the bilinear lookup by direction with the seams handled; [`mips`] mip chains
//! and the trilinear lookup, the level chosen by the angle a pixel's reflection spans;
//! [`procedural`] environments with an exact value for every direction (the ground truth);
//! [`irradiance`] diffuse lighting by an environment (its cosine-weighted integral); and
//! [`reflect`] the mirror reflection `r = e − 2(n·e)n`. `shaders/envmap.wgsl` mirrors all of it.

pub mod bake;
pub mod cross;
pub mod irradiance;
pub mod layout;
pub mod lookup;
pub mod mips;
pub mod procedural;

pub use layout::Layout;
pub use lookup::EnvImage;
pub use mips::EnvMips;
pub use procedural::Procedural;

use glam::Vec3;

/// The mirror reflection of the unit vector `e` (from the eye towards the surface) about the
/// unit normal `n`: `r = e − 2(n·e)n`.
pub fn reflect(e: Vec3, n: Vec3) -> Vec3 {
    let d = n.x * e.x + n.y * e.y + n.z * e.z;
    e - n * (2.0 * d)
}
