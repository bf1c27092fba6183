//! `Image<P>`: a width × height grid of pixels, row 0 at the top.

use crate::floor::floor;

/// One linear-light RGBA pixel.
pub type Rgba = [f32; 4];

/// The image type every node exchanges: linear RGBA f32.
pub type RgbaImage = Image<Rgba>;

#[derive(Clone, Debug, PartialEq)]
pub struct Image<P> {
    width: u32,
    height: u32,
    data: Vec<P>,
}

impl<P: Copy> Image<P> {
    pub fn filled(width: u32, height: u32, value: P) -> Self {
        Self { width, height, data: vec![value; width as usize * height as usize] }
    }

    /// Wraps row-major pixels; `None` when the length is not `width * height`.
    pub fn from_pixels(width: u32, height: u32, data: Vec<P>) -> Option<Self> {
        (data.len() == width as usize * height as usize).then_some(Self { width, height, data })
    }

    pub fn width(&self) -> u32 {
        self.width
    }
    pub fn height(&self) -> u32 {
        self.height
    }
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
    pub fn pixels(&self) -> &[P] {
        &self.data
    }
    pub fn pixels_mut(&mut self) -> &mut [P] {
        &mut self.data
    }
    pub fn into_pixels(self) -> Vec<P> {
        self.data
    }
    pub fn get(&self, x: u32, y: u32) -> Option<P> {
        (x < self.width && y < self.height).then(|| self.data[(y * self.width + x) as usize])
    }
    pub fn row(&self, y: u32) -> &[P] {
        let w = self.width as usize;
        &self.data[y as usize * w..(y as usize + 1) * w]
    }
    /// Row-major mutable rows, for kernels that split an image into bands.
    pub fn rows_mut(&mut self) -> std::slice::ChunksExactMut<'_, P> {
        self.data.chunks_exact_mut(self.width.max(1) as usize)
    }
}

impl RgbaImage {
    /// Clamp-to-edge bilinear lookup at normalised (u, v), texel centres at +0.5.
    pub fn bilinear(&self, u: f32, v: f32) -> Rgba {
        let x = u * self.width as f32 - 0.5;
        let y = v * self.height as f32 - 0.5;
        let (x0, y0) = (floor(x), floor(y));
        let (fx, fy) = (x - x0, y - y0);
        let clampx = |x: f32| (x.max(0.0) as u32).min(self.width - 1);
        let clampy = |y: f32| (y.max(0.0) as u32).min(self.height - 1);
        let (xa, xb, ya, yb) = (clampx(x0), clampx(x0 + 1.0), clampy(y0), clampy(y0 + 1.0));
        self.blend4([xa, xb], [ya, yb], fx, fy)
    }

    /// The bilinear blend of the four texels at columns `xs` and rows `ys` (mirrored by
    /// shift.wgsl and raster.wgsl's `lerp_texel`).
    fn blend4(&self, xs: [u32; 2], ys: [u32; 2], fx: f32, fy: f32) -> Rgba {
        let p = |x: u32, y: u32| self.data[(y * self.width + x) as usize];
        let (a, b, c, d) = (p(xs[0], ys[0]), p(xs[1], ys[0]), p(xs[0], ys[1]), p(xs[1], ys[1]));
        // `lerp_texel` on all four channels at once: one weight for the four, the same
        // operations lane by lane.
        let lerp4 = |a: Rgba, b: Rgba, t: f32| -> Rgba {
            if t == 0.0 {
                a
            } else {
                let a = glam::Vec4::from_array(a);
                (a + (glam::Vec4::from_array(b) - a) * t).to_array()
            }
        };
        lerp4(lerp4(a, b, fx), lerp4(c, d, fx), fy)
    }

    /// Bilinear resample to a new size (texel centres aligned).
    pub fn resized(&self, width: u32, height: u32) -> RgbaImage {
        if self.size() == (width, height) {
            return self.clone();
        }
        let mut out = RgbaImage::filled(width, height, [0.0; 4]);
        for (y, row) in out.rows_mut().enumerate() {
            let v = (y as f32 + 0.5) / height as f32;
            for (x, px) in row.iter_mut().enumerate() {
                *px = self.bilinear((x as f32 + 0.5) / width as f32, v);
            }
        }
        out
    }
}

impl RgbaImage {
    /// Bilinear lookup with repeat wrapping at normalised (u, v), texel centres at +0.5: how
    /// material textures are sampled (a GPU sampler with `Repeat` and `Linear`, no mipmaps).
    pub fn bilinear_repeat(&self, u: f32, v: f32) -> Rgba {
        if self.width == 0 || self.height == 0 || !u.is_finite() || !v.is_finite() {
            return [0.0; 4];
        }
        let (w, h) = (self.width as i64, self.height as i64);
        let x = u * self.width as f32 - 0.5;
        let y = v * self.height as f32 - 0.5;
        let (x0, y0) = (floor(x), floor(y));
        let (fx, fy) = (x - x0, y - y0);
        let wrap = |i: f32, n: i64| (i as i64).rem_euclid(n) as u32;
        let (xa, xb) = (wrap(x0, w), wrap(x0 + 1.0, w));
        let (ya, yb) = (wrap(y0, h), wrap(y0 + 1.0, h));
        self.blend4([xa, xb], [ya, yb], fx, fy)
    }
}

/// `a + (b − a)·t`, where a weight of 0 takes `a` as it is: a neighbour that does not count
/// cannot turn a pixel into NaN (∞·0), so a lookup at a texel centre returns the texel, whatever
/// its neighbours hold. (WGSL: common.wgsl's `lerp_texel`.)
#[inline]
pub fn lerp_texel(a: f32, b: f32, t: f32) -> f32 {
    if t == 0.0 { a } else { a + (b - a) * t }
}
