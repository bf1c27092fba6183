//! What a call reads besides its arguments: uniform bytes and textures.

/// The resources of one call (typically the same for every pixel of an image).
#[derive(Clone, Copy)]
pub struct Env<'a> {
    /// The bytes of every `var<uniform>` global by (group, binding), laid out as WGSL lays out
    /// a uniform buffer: the bytes the GPU's uniform buffer holds.
    pub uniforms: &'a [((u32, u32), &'a [u8])],
    pub textures: &'a dyn Textures,
}

/// The module's `texture_2d<f32>` globals, answered by the caller.
pub trait Textures: Sync {
    /// `texture_2d<f32>` global at (group, binding): its size at mip level 0.
    fn dimensions(&self, binding: (u32, u32)) -> (u32, u32);
    /// textureLoad(t, coords, 0): the caller returns 0 outside the image (WGSL's robust access allows that).
    fn load(&self, binding: (u32, u32), x: i32, y: i32) -> [f32; 4];
    /// textureSampleLevel(t, s, uv, level) with the sampler global at `sampler` (group, binding): the caller
    /// implements the filtering. `level` is passed through (the caller may require 0).
    fn sample_level(
        &self,
        binding: (u32, u32),
        sampler: (u32, u32),
        u: f32,
        v: f32,
        level: f32,
    ) -> [f32; 4];
}

/// For programs that use no textures.
pub struct NoTextures;

impl Textures for NoTextures {
    fn dimensions(&self, _: (u32, u32)) -> (u32, u32) {
        (0, 0)
    }
    fn load(&self, _: (u32, u32), _: i32, _: i32) -> [f32; 4] {
        [0.0; 4]
    }
    fn sample_level(&self, _: (u32, u32), _: (u32, u32), _: f32, _: f32, _: f32) -> [f32; 4] {
        [0.0; 4]
    }
}

impl Env<'static> {
    /// No uniforms and no textures.
    pub const EMPTY: Env<'static> = Env {
        uniforms: &[],
        textures: &NoTextures,
    };
}
