//! What the files a graph names may cost and where they may be: checked before anything is
//! read, decoded or built, so that no file can make a run allocate what the machine cannot hold.
//! `mirage … --limit NAME=VALUE` raises (or lowers) each limit, `--sandbox` sets where.

use crate::ReadPolicy;

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputLimits {
    /// Which files may be read.
    pub read: ReadPolicy,
    /// The most pixels an image file may decode to, from the size its header claims (the
    /// default, 2^26, is 1 GiB as f32 RGBA).
    pub image_pixels: u64,
    /// The most triangles a scene's distinct meshes may have together (the default, 2^24, is
    /// about 0.8 GB of vertices and indices at 48 bytes a triangle): a cap per mesh alone would
    /// let a few large meshes exhaust memory.
    pub scene_triangles: u64,
}

/// The defaults, for what borrows limits and has none of its own.
pub static DEFAULT_INPUTS: InputLimits = InputLimits { read: ReadPolicy::Anywhere, image_pixels: 1 << 26, scene_triangles: 1 << 24 };

impl Default for InputLimits {
    fn default() -> Self {
        DEFAULT_INPUTS.clone()
    }
}
