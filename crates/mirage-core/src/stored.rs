//! `StoredImage`: an image held in its pixel format's own layout (channel count and precision),
//! as a GPU texture of that format holds it: a resource takes the bytes its format says.
//!
//! Kernels compute in f32 RGBA; writing a pixel rounds it to the format and reading it back
//! widens it, so that `read(write(p)) == format.quantize_pixel(p)` bit for bit.

use crate::format::{Precision, UNORM8, unorm8_code, unorm8_codes_into, unorm8_values_into, widen};
use crate::{PixelFormat, Rgba, RgbaImage};
use half::f16;
use half::slice::HalfFloatSliceExt;

/// The channel values of an image, one vector per precision.
#[derive(Clone, Debug, PartialEq)]
enum Texels {
    F32(Vec<f32>),
    F16(Vec<f16>),
    U8(Vec<u8>),
}

#[derive(Clone, Debug, PartialEq)]
pub struct StoredImage {
    width: u32,
    height: u32,
    format: PixelFormat,
    texels: Texels,
}

/// A run of whole pixels of a [`StoredImage`], writable: one band of rows.
pub struct StoredRowsMut<'a> {
    format: PixelFormat,
    texels: TexelsMut<'a>,
}

enum TexelsMut<'a> {
    F32(&'a mut [f32]),
    F16(&'a mut [f16]),
    U8(&'a mut [u8]),
}

impl StoredImage {
    /// A `width` × `height` image of zero texels (which read as 0, or as 1 for a missing alpha).
    pub fn new(format: PixelFormat, width: u32, height: u32) -> Self {
        let n = width as usize * height as usize * format.channels();
        let texels = match format.precision() {
            Precision::F32 => Texels::F32(vec![0.0; n]),
            Precision::F16 => Texels::F16(vec![f16::ZERO; n]),
            Precision::Unorm8 => Texels::U8(vec![0; n]),
        };
        Self { width, height, format, texels }
    }

    /// A 0×0 image: what stands for a resource that is not held here.
    pub fn empty(format: PixelFormat) -> Self {
        Self::new(format, 0, 0)
    }

    /// `image` rounded to `format`.
    pub fn from_rgba(format: PixelFormat, image: &RgbaImage) -> Self {
        let mut stored = Self::new(format, image.width(), image.height());
        stored.write(0, image.pixels());
        stored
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
    pub fn format(&self) -> PixelFormat {
        self.format
    }
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }
    pub fn is_empty(&self) -> bool {
        self.pixel_count() == 0
    }
    /// The bytes the texels take (what is allocated, not what the format says it should be).
    pub fn byte_len(&self) -> u64 {
        let bytes = match &self.texels {
            Texels::F32(v) => std::mem::size_of_val(&v[..]),
            Texels::F16(v) => std::mem::size_of_val(&v[..]),
            Texels::U8(v) => v.len(),
        };
        bytes as u64
    }

    /// The pixels themselves when the format is Rgba32Float (no conversion needed).
    pub fn as_rgba(&self) -> Option<&[Rgba]> {
        match (&self.texels, self.format) {
            (Texels::F32(v), PixelFormat::Rgba32Float) => Some(v.as_chunks::<4>().0),
            _ => None,
        }
    }

    pub fn as_rgba_mut(&mut self) -> Option<&mut [Rgba]> {
        match (&mut self.texels, self.format) {
            (Texels::F32(v), PixelFormat::Rgba32Float) => Some(v.as_chunks_mut::<4>().0),
            _ => None,
        }
    }

    /// Pixels `start .. start + out.len()` (row-major), widened to f32 RGBA.
    pub fn read(&self, start: usize, out: &mut [Rgba]) {
        let c = self.format.channels();
        let range = start * c..(start + out.len()) * c;
        match &self.texels {
            Texels::F32(v) => widen_from(c, &v[range], out, |x| x),
            Texels::F16(v) => {
                let v = &v[range];
                if c == 4 {
                    v.convert_to_f32_slice(out.as_flattened_mut());
                } else {
                    widen_from(c, v, out, f16::to_f32);
                }
            }
            Texels::U8(v) if c == 4 => unorm8_values_into(&v[range], out.as_flattened_mut()),
            Texels::U8(v) => widen_from(c, &v[range], out, |b| UNORM8[b as usize]),
        }
    }

    /// Pixels from `start` on: `pixels` where the format is Rgba32Float, else decoded into
    /// `scratch` (at least as long as wanted) and that.
    pub fn pixels_from<'a>(&'a self, start: usize, len: usize, scratch: &'a mut [Rgba]) -> &'a [Rgba] {
        match self.as_rgba() {
            Some(p) => &p[start..start + len],
            None => {
                self.read(start, &mut scratch[..len]);
                &scratch[..len]
            }
        }
    }

    /// The pixel at (x, y), widened; `None` outside the image.
    pub fn get(&self, x: u32, y: u32) -> Option<Rgba> {
        (x < self.width && y < self.height).then(|| {
            let mut p = [[0.0; 4]];
            self.read(y as usize * self.width as usize + x as usize, &mut p);
            p[0]
        })
    }

    /// Writes `pixels` from pixel `start` on, each rounded to the format.
    pub fn write(&mut self, start: usize, pixels: &[Rgba]) {
        self.rows_mut().write(start, pixels);
    }

    /// The whole image as one writable run.
    pub fn rows_mut(&mut self) -> StoredRowsMut<'_> {
        let format = self.format;
        let texels = match &mut self.texels {
            Texels::F32(v) => TexelsMut::F32(v),
            Texels::F16(v) => TexelsMut::F16(v),
            Texels::U8(v) => TexelsMut::U8(v),
        };
        StoredRowsMut { format, texels }
    }

    /// The image cut into runs of `len` pixels (the last may be shorter), for bands of rows
    /// written in parallel.
    pub fn chunks_mut(&mut self, len: usize) -> Vec<StoredRowsMut<'_>> {
        let (format, c) = (self.format, self.format.channels());
        let len = len.max(1) * c;
        match &mut self.texels {
            Texels::F32(v) => v.chunks_mut(len).map(|t| StoredRowsMut { format, texels: TexelsMut::F32(t) }).collect(),
            Texels::F16(v) => v.chunks_mut(len).map(|t| StoredRowsMut { format, texels: TexelsMut::F16(t) }).collect(),
            Texels::U8(v) => v.chunks_mut(len).map(|t| StoredRowsMut { format, texels: TexelsMut::U8(t) }).collect(),
        }
    }

    /// Texels from pixel `start` on, from `bytes`: tightly packed little-endian texels of this
    /// format, as a GPU copies a texture out.
    pub fn write_texel_bytes(&mut self, start: usize, bytes: &[u8]) {
        let c = self.format.channels();
        match &mut self.texels {
            Texels::F32(v) => {
                for (t, b) in v[start * c..].iter_mut().zip(bytes.as_chunks::<4>().0) {
                    *t = f32::from_le_bytes(*b);
                }
            }
            Texels::F16(v) => {
                for (t, b) in v[start * c..].iter_mut().zip(bytes.as_chunks::<2>().0) {
                    *t = f16::from_le_bytes(*b);
                }
            }
            Texels::U8(v) => {
                let n = bytes.len().min(v.len() - start * c);
                v[start * c..start * c + n].copy_from_slice(&bytes[..n]);
            }
        }
    }

    /// Every pixel set to `value`, rounded to the format.
    pub fn fill(&mut self, value: Rgba) {
        let buffer = [value; 256];
        for start in (0..self.pixel_count()).step_by(buffer.len()) {
            let n = buffer.len().min(self.pixel_count() - start);
            self.write(start, &buffer[..n]);
        }
    }

    /// Copies `source`'s pixels (same size) into this image, rounded to this image's format.
    pub fn copy_from(&mut self, source: &StoredImage) {
        debug_assert_eq!(self.size(), source.size());
        // Vec::clone_from reuses the allocation (a derived enum clone_from would not).
        match (&mut self.texels, &source.texels) {
            (Texels::F32(a), Texels::F32(b)) if self.format == source.format => return a.clone_from(b),
            (Texels::F16(a), Texels::F16(b)) if self.format == source.format => return a.clone_from(b),
            (Texels::U8(a), Texels::U8(b)) if self.format == source.format => return a.clone_from(b),
            _ => {}
        }
        let mut buffer = [[0.0; 4]; 256];
        for start in (0..self.pixel_count().min(source.pixel_count())).step_by(buffer.len()) {
            let n = buffer.len().min(source.pixel_count() - start);
            source.read(start, &mut buffer[..n]);
            self.write(start, &buffer[..n]);
        }
    }

    /// Every pixel, widened, into `out` (resized to this image's size where it differs).
    pub fn read_into(&self, out: &mut RgbaImage) {
        if out.size() != self.size() {
            *out = RgbaImage::filled(self.width, self.height, [0.0; 4]);
        }
        self.read(0, out.pixels_mut());
    }

    pub fn to_rgba(&self) -> RgbaImage {
        let mut out = RgbaImage::filled(self.width, self.height, [0.0; 4]);
        self.read(0, out.pixels_mut());
        out
    }
}

impl Default for StoredRowsMut<'_> {
    /// An empty run.
    fn default() -> Self {
        StoredRowsMut { format: PixelFormat::Rgba32Float, texels: TexelsMut::F32(&mut []) }
    }
}

impl StoredRowsMut<'_> {
    /// Pixels in this run.
    pub fn len(&self) -> usize {
        let n = match &self.texels {
            TexelsMut::F32(v) => v.len(),
            TexelsMut::F16(v) => v.len(),
            TexelsMut::U8(v) => v.len(),
        };
        n / self.format.channels()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes `pixels` from pixel `start` of the run on, each rounded to the format (as
    /// [`PixelFormat::quantize_pixel`] rounds).
    pub fn write(&mut self, start: usize, pixels: &[Rgba]) {
        let c = self.format.channels();
        let range = start * c..(start + pixels.len()) * c;
        match &mut self.texels {
            TexelsMut::F32(v) => narrow_into(c, pixels, &mut v[range], |x| x),
            TexelsMut::F16(v) => {
                let v = &mut v[range];
                if c == 4 {
                    v.convert_from_f32_slice(pixels.as_flattened());
                } else {
                    narrow_into(c, pixels, v, f16::from_f32);
                }
            }
            TexelsMut::U8(v) if c == 4 => unorm8_codes_into(pixels.as_flattened(), &mut v[range]),
            TexelsMut::U8(v) => narrow_into(c, pixels, &mut v[range], unorm8_code),
        }
    }
}

/// Entry `index` of a list of named outputs that is filled again on every run: the image there
/// when its format and size fit (so a repeated run allocates no image memory and takes no page
/// faults), else a new one. Entries past `index` are left for the caller to truncate.
pub fn reused_output<'a>(outputs: &'a mut Vec<(String, StoredImage)>, index: usize, name: &str, format: PixelFormat, size: (u32, u32)) -> &'a mut StoredImage {
    let fits = outputs.get(index).is_some_and(|(_, image)| image.size() == size && image.format() == format);
    if !fits {
        let entry = (name.to_owned(), StoredImage::new(format, size.0, size.1));
        if index < outputs.len() {
            outputs[index] = entry;
        } else {
            outputs.push(entry);
        }
    }
    let entry = &mut outputs[index];
    if entry.0 != name {
        entry.0 = name.to_owned();
    }
    &mut entry.1
}

/// Named outputs in their formats, widened to f32 RGBA.
pub fn widened(outputs: Vec<(String, StoredImage)>) -> Vec<(String, RgbaImage)> {
    outputs.into_iter().map(|(name, image)| (name, image.to_rgba())).collect()
}

/// Widens texels of `c` channels into RGBA pixels through `f`.
#[inline]
fn widen_from<T: Copy>(c: usize, texels: &[T], out: &mut [Rgba], f: impl Fn(T) -> f32) {
    match c {
        4 => {
            for (o, t) in out.iter_mut().zip(texels.as_chunks::<4>().0) {
                *o = t.map(&f);
            }
        }
        _ => {
            for (o, t) in out.iter_mut().zip(texels.chunks_exact(c)) {
                let mut p = [0.0; 4];
                for (p, &t) in p.iter_mut().zip(t) {
                    *p = f(t);
                }
                *o = widen(c, p);
            }
        }
    }
}

/// Narrows RGBA pixels to texels of `c` channels through `f`.
#[inline]
fn narrow_into<T: Copy>(c: usize, pixels: &[Rgba], texels: &mut [T], f: impl Fn(f32) -> T) {
    match c {
        4 => {
            for (t, p) in texels.as_chunks_mut::<4>().0.iter_mut().zip(pixels) {
                *t = p.map(&f);
            }
        }
        _ => {
            for (t, p) in texels.chunks_exact_mut(c).zip(pixels) {
                for (t, &p) in t.iter_mut().zip(p) {
                    *t = f(p);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values across every rounding case: ties, out of range, negative, NaN, tiny, huge.
    fn samples() -> Vec<Rgba> {
        let v = [0.0, 1.0, -0.25, 0.3, 0.7, 76.5 / 255.0, 1.0 + 2f32.powi(-11), 1e-8, 65520.0, 3.0e38, f32::NAN, f32::INFINITY];
        v.iter().flat_map(|&a| v.iter().map(move |&b| [a, b, 1.0 - a, b * 0.5])).collect()
    }

    #[test]
    fn reading_back_gives_the_rounding_of_the_format() {
        let pixels = samples();
        for format in PixelFormat::ALL {
            let image = RgbaImage::from_pixels(pixels.len() as u32, 1, pixels.clone()).unwrap();
            let stored = StoredImage::from_rgba(format, &image);
            assert_eq!(stored.byte_len(), pixels.len() as u64 * format.bytes_per_pixel(), "{format:?}");
            let back = stored.to_rgba();
            for (p, b) in pixels.iter().zip(back.pixels()) {
                let want = format.quantize_pixel(*p);
                let same = want.iter().zip(b).all(|(w, b)| w.to_bits() == b.to_bits() || (w.is_nan() && b.is_nan()));
                assert!(same, "{format:?}: {p:?} reads back as {b:?}, the format rounds it to {want:?}");
            }
        }
    }

    #[test]
    fn missing_channels_read_as_a_sampler_returns_them() {
        let mut r = StoredImage::new(PixelFormat::R8Unorm, 2, 1);
        assert_eq!(r.get(1, 0), Some([0.0, 0.0, 0.0, 1.0]), "zero texels: alpha is 1 where there is none");
        r.write(1, &[[0.5, 0.9, 0.9, 0.2]]);
        assert_eq!(r.get(1, 0), Some([128.0 / 255.0, 0.0, 0.0, 1.0]));
        let mut rg = StoredImage::new(PixelFormat::Rg32Float, 1, 1);
        rg.write(0, &[[0.25, -3.0, 7.0, 0.0]]);
        assert_eq!(rg.get(0, 0), Some([0.25, -3.0, 0.0, 1.0]));
        assert_eq!(rg.get(1, 0), None);
    }

    #[test]
    fn texel_bytes_as_a_gpu_copies_them_read_back_in_every_format() {
        let f32s: Vec<u8> = [0.5f32, -1.0, 2.0, 1.0, 0.0, 0.25, 3.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect();
        let halves: Vec<u8> = [1.0f32, 0.5, -2.0, 65504.0].iter().flat_map(|&f| f16::from_f32(f).to_bits().to_le_bytes()).collect();
        let pixel = |format, bytes: &[u8], at| {
            let mut image = StoredImage::new(format, 2, 1);
            image.write_texel_bytes(at, bytes);
            image.get(at as u32, 0).unwrap()
        };
        assert_eq!(pixel(PixelFormat::Rgba32Float, &f32s[16..], 1), [0.0, 0.25, 3.0, 0.0]);
        assert_eq!(pixel(PixelFormat::Rgba16Float, &halves, 0), [1.0, 0.5, -2.0, 65504.0]);
        assert_eq!(pixel(PixelFormat::Rgba8Unorm, &[0, 255, 51, 128], 0), [0.0, 1.0, 0.2, 128.0 / 255.0]);
        assert_eq!(pixel(PixelFormat::R32Float, &f32s[4..8], 1), [-1.0, 0.0, 0.0, 1.0]);
        assert_eq!(pixel(PixelFormat::Rg32Float, &f32s[..8], 0), [0.5, -1.0, 0.0, 1.0]);
        assert_eq!(pixel(PixelFormat::Rg16Float, &halves[4..], 1), [-2.0, 65504.0, 0.0, 1.0]);
        assert_eq!(pixel(PixelFormat::R16Float, &halves[2..4], 0), [0.5, 0.0, 0.0, 1.0]);
        assert_eq!(pixel(PixelFormat::R8Unorm, &[51], 1), [0.2, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn chunks_write_their_own_pixels() {
        let mut image = StoredImage::new(PixelFormat::Rgba16Float, 5, 1);
        for (i, mut chunk) in image.chunks_mut(2).into_iter().enumerate() {
            let n = chunk.len();
            chunk.write(0, &vec![[i as f32; 4]; n]);
        }
        let firsts: Vec<f32> = image.to_rgba().pixels().iter().map(|p| p[0]).collect();
        assert_eq!(firsts, [0.0, 0.0, 1.0, 1.0, 2.0]);
        assert!(image.as_rgba().is_none());
        let f32s = StoredImage::new(PixelFormat::Rgba32Float, 3, 2);
        assert_eq!(f32s.as_rgba().map(<[Rgba]>::len), Some(6));
    }
}
