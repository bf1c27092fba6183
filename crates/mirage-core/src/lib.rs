//! Math and formulas shared by both backends, and the image type with its file IO.
//!
//! Everything here is plain Rust over `f32` (glam where vectors help). The CPU kernels call
//! these functions; the WGSL in `shaders/` mirrors them and tests hold both to the same numbers.

pub mod accum;
pub mod blend;
pub mod bump;
pub mod color;
pub mod color_space;
pub mod composite;
pub mod coverage;
pub mod envmap;
pub mod exr_input;
pub mod exr_output;
pub mod floor;
pub mod fog;
pub mod format;
pub mod height;
pub mod icc;
pub mod image;
pub mod inputs;
pub mod io;
pub mod jitter;
pub mod metrics;
pub mod normal_map;
pub mod pattern;
pub mod read_policy;
pub mod resample;
pub mod shading;
pub mod stored;
pub mod subframe;
pub mod tonemap;

pub use format::PixelFormat;
pub use image::{Image, Rgba, RgbaImage};
pub use inputs::InputLimits;
pub use read_policy::ReadPolicy;
pub use stored::{StoredImage, StoredRowsMut, reused_output, widened};
pub use subframe::{ContextDims, SubframeContext};
