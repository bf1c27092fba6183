//! Fused passes on the CPU: a chain of per-pixel steps runs a band of rows at a time, each row
//! through the whole chain before the next, its intermediates in band buffers that stay in cache
//! and are never stored as images; behind a step that writes rows (the raster) the chain runs on
//! each band as the raster finishes it.
//!
//! The per-pixel kernel is the same function fused and unfused, and every intermediate is
//! rounded to its declared format after each step as the unfused executor rounds whole images,
//! so fusing changes no bit of any result.

use crate::execution::CpuExecution;
use crate::kernel::fill_texels;
use crate::node::CpuPass;
use crate::pass_layout::{Source, kernel};
use crate::runs::Segments;
use mirage_core::{PixelFormat, Rgba, StoredImage, StoredRowsMut, SubframeContext};
use mirage_graph::{NodeError, ResourceId};
use rayon::prelude::*;
use std::sync::Mutex;

/// Rows per band of a fused pass: the unit of parallel work, and of the buffers that carry
/// intermediates from one step to the next. Four rows: at 1920 wide a raster's band buffers
/// (120 KiB each as f32 RGBA, its depth a quarter of that) stay in a core's L2 cache (512 KiB
/// here); at 16 rows they did not, and callgrind's simulated L2 misses were 1.9× as many for
/// peer scene (a), 2.3× for (c).
pub const BAND_ROWS: u32 = 4;

/// The CPU kernel of a per-pixel node (its spec says [`Fusion::PerPixel`](mirage_graph::Fusion)).
pub trait PixelKernel: Send + Sync {
    /// Computes row `y` of every live output from row `y` of the inputs: `inputs[i]` is that row
    /// of input `i` (empty when it is not connected), `outputs[o]` that row of output `o` (empty
    /// when it is culled). It must write every pixel of every live output.
    fn row(&self, y: u32, inputs: &[&[Rgba]], outputs: &mut [&mut [Rgba]], subframe: &SubframeContext);

    /// Whether an output pixel may depend on where the pixel is (its x, or the row `y`), not
    /// only on the same pixel of the inputs. `false` lets a fused pass behind a raster compute
    /// a stretch of pixels with equal inputs once (runs.rs), calling `row` on part of a row; the
    /// default assumes it may.
    fn reads_position(&self) -> bool {
        true
    }
}

/// Where a node that writes rows (a raster) hands each band of its outputs once it is done.
pub struct Bands<'a> {
    rows: u32,
    sink: &'a (dyn Fn(usize, &mut [&mut [Rgba]], Option<&[[u32; 2]]>) + Sync),
}

impl<'a> Bands<'a> {
    /// Rows per band: band `b` covers rows `b·rows .. (b + 1)·rows` (fewer at the bottom).
    pub fn rows(&self) -> u32 {
        self.rows
    }
    /// Band `band` of every declared output is final: `outputs[o]` holds its rows one after
    /// another (empty for a culled output). Each band is handed over exactly once.
    pub fn done(&self, band: usize, outputs: &mut [&mut [Rgba]]) {
        (self.sink)(band, outputs, None)
    }

    /// [`done`](Self::done), saying which columns `[x0, x1)` of each row of the band were drawn:
    /// outside them every output holds one texel in every pixel of the row (the band was cleared
    /// to it), which a fused chain then need not compare pixel by pixel.
    pub fn done_drawn(&self, band: usize, outputs: &mut [&mut [Rgba]], drawn: &[[u32; 2]]) {
        (self.sink)(band, outputs, Some(drawn))
    }
}

/// Hands `f` a [`Bands`] that stores every band into `outputs` (full images, each rounded to
/// its format; a culled one is 0×0): how a node that writes rows runs on its own.
pub fn store_bands<R>(outputs: &mut [StoredImage], rows: u32, f: impl FnOnce(&Bands<'_>) -> R) -> R {
    let width = outputs.iter().map(|o| o.width()).max().unwrap_or(0) as usize;
    let bands = split_bands(outputs, width * rows as usize);
    let sink = |band: usize, done: &mut [&mut [Rgba]], _: Option<&[[u32; 2]]>| {
        if let Some(targets) = bands.get(band) {
            let mut targets = targets.lock().unwrap_or_else(|e| e.into_inner());
            for (target, done) in targets.iter_mut().zip(done.iter()) {
                let n = target.len();
                target.write(0, &done[..n]);
            }
        }
    };
    f(&Bands { rows, sink: &sink })
}

/// Each image cut into bands of `band_len` pixels, one lock per band (taken by the one task that
/// finishes that band, so never contended). A 0×0 image gives empty bands.
fn split_bands(images: &mut [StoredImage], band_len: usize) -> Vec<Mutex<Vec<StoredRowsMut<'_>>>> {
    let count = images.iter().map(|i| i.pixel_count().div_ceil(band_len.max(1))).max().unwrap_or(0);
    let mut bands: Vec<Vec<StoredRowsMut<'_>>> = (0..count).map(|_| Vec::with_capacity(images.len())).collect();
    for image in images.iter_mut() {
        let mut chunks = image.chunks_mut(band_len).into_iter();
        for band in &mut bands {
            band.push(chunks.next().unwrap_or_default());
        }
    }
    bands.into_iter().map(Mutex::new).collect()
}

/// Runs a per-pixel kernel over whole images: how a per-pixel node runs on its own. Inputs not
/// in Rgba32Float are widened a row at a time, outputs stored a row at a time.
pub fn run_per_pixel(kernel: &dyn PixelKernel, pass: &mut CpuPass<'_>) {
    let width = pass.outputs.iter().map(|o| o.width()).max().unwrap_or(0) as usize;
    if width == 0 {
        return;
    }
    let (inputs, subframe) = (&pass.inputs, pass.subframe);
    let bands = split_bands(pass.outputs, width * BAND_ROWS as usize);
    bands.into_par_iter().enumerate().for_each(|(band, outs)| {
        let mut outs = outs.into_inner().unwrap_or_else(|e| e.into_inner());
        let rows = outs.iter().map(|o| o.len() / width).max().unwrap_or(0);
        let lens = Held::collect(inputs.iter().map(|_| width).chain(outs.iter().map(|o| if o.is_empty() { 0 } else { width })));
        with_band_buffers(&lens, |buffers| {
            let (in_rows, out_rows) = buffers.split_at_mut(inputs.len());
            for row in 0..rows {
                let y = band * BAND_ROWS as usize + row;
                let rows_in = inputs.iter().zip(in_rows.iter_mut()).map(|(i, scratch)| i.map_or(&[][..], |i| i.pixels_from(y * width, width, scratch)));
                let ins = Held::collect(rows_in);
                with_rows(out_rows.iter_mut().map(|o| &mut o[..]), |out_rows| kernel.row(y as u32, &ins, out_rows, subframe));
                for (target, computed) in outs.iter_mut().zip(out_rows.iter()) {
                    if !target.is_empty() {
                        target.write(row * width, computed);
                    }
                }
            }
        })
    });
}

/// Up to this many values a band task keeps on the stack rather than in a `Vec`: a band allocates
/// nothing for its lists of rows and buffer lengths (more only in unusually long chains).
const HELD: usize = 16;

/// Values kept on the stack for up to 16 of them, else in a `Vec`; derefs to a slice.
pub enum Held<T> {
    Stack([T; HELD], usize),
    Heap(Vec<T>),
}

impl<T: Copy + Default> Held<T> {
    pub fn collect(items: impl IntoIterator<Item = T>) -> Self {
        let mut held = [T::default(); HELD];
        let mut items = items.into_iter();
        let mut n = 0;
        while let Some(item) = items.next() {
            if n == HELD {
                return Held::Heap(held.into_iter().chain(std::iter::once(item)).chain(items).collect());
            }
            held[n] = item;
            n += 1;
        }
        Held::Stack(held, n)
    }
}

impl<T> std::ops::Deref for Held<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        match self {
            Held::Stack(held, n) => &held[..*n],
            Held::Heap(all) => all,
        }
    }
}

/// Calls `f` with the rows `rows` gives, kept on the stack for up to [`HELD`] of them: a kernel
/// call per row allocates nothing.
fn with_rows<'b, R>(rows: impl ExactSizeIterator<Item = &'b mut [Rgba]>, f: impl FnOnce(&mut [&'b mut [Rgba]]) -> R) -> R {
    let n = rows.len();
    if n <= HELD {
        let mut held: [&mut [Rgba]; HELD] = Default::default();
        for (slot, row) in held.iter_mut().zip(rows) {
            *slot = row;
        }
        f(&mut held[..n])
    } else {
        f(&mut rows.collect::<Vec<_>>())
    }
}

/// Band buffers not in use, shared by every thread: a repeated run takes them from here and
/// gives them back, so it allocates no band memory. [`reserve_band_buffers`] fills it when an
/// execution is prepared, so that no thread allocates on the first band it ever runs either.
static FREE_BUFFERS: Mutex<Vec<Vec<Rgba>>> = Mutex::new(Vec::new());

fn free_buffers() -> std::sync::MutexGuard<'static, Vec<Vec<Rgba>>> {
    FREE_BUFFERS.lock().unwrap_or_else(|e| e.into_inner())
}

/// Makes sure the free list holds at least `count` buffers of at least `len` pixels.
pub fn reserve_band_buffers(count: usize, len: usize) {
    let mut free = free_buffers();
    let have = free.iter().filter(|b| b.len() >= len).count();
    free.extend((have..count).map(|_| vec![[0.0; 4]; len]));
    // Longest last: `with_band_buffers` pops from the end.
    free.sort_by_key(Vec::len);
}

/// Calls `f` with one buffer of each length in `lens` (contents unspecified), from the free
/// list; they go back to it after. A buffer never shrinks, so it is zeroed only where it grows.
/// The lists of buffers are on the stack for up to 16 of them: a band allocates nothing.
pub fn with_band_buffers<R>(lens: &[usize], f: impl FnOnce(&mut [&mut [Rgba]]) -> R) -> R {
    if lens.len() <= HELD {
        let mut buffers: [Vec<Rgba>; HELD] = Default::default();
        lend_buffers(lens, &mut buffers[..lens.len()], f)
    } else {
        lend_buffers(lens, &mut vec![Vec::new(); lens.len()], f)
    }
}

fn lend_buffers<R>(lens: &[usize], buffers: &mut [Vec<Rgba>], f: impl FnOnce(&mut [&mut [Rgba]]) -> R) -> R {
    {
        let mut free = free_buffers();
        // An empty buffer (a culled output) takes nothing from the list.
        for (b, &len) in buffers.iter_mut().zip(lens).filter(|(_, len)| **len > 0) {
            *b = free.pop().unwrap_or_default();
            if b.len() < len {
                b.resize(len, [0.0; 4]);
            }
        }
    }
    let result = with_rows(buffers.iter_mut().zip(lens).map(|(b, &len)| &mut b[..len]), f);
    free_buffers().extend(buffers.iter_mut().map(std::mem::take).filter(|b| !b.is_empty()));
    result
}

impl CpuExecution {
    /// Runs fused pass `index` of the plan: its first step's bands (or bands of the image), each
    /// through the whole chain before the next.
    pub(crate) fn run_fused(&mut self, index: usize, subframe: &SubframeContext) -> Result<(), NodeError> {
        let plan = self.plan.clone();
        let layout = &self.layouts[index];
        let (w, h) = plan.size;
        let width = w as usize;
        let band_len = width * BAND_ROWS as usize;
        let mut images: Vec<StoredImage> =
            layout.exported.iter().map(|&r| std::mem::replace(&mut self.slots[plan.resources[r].slot], StoredImage::empty(plan.resources[r].format))).collect();
        let result = {
            let targets = split_bands(&mut images, band_len);
            let slots = &self.slots;
            let slot_of = |r: ResourceId| &slots[plan.resources[r].slot];
            let image_band = |r: ResourceId, y0: usize, len: usize| slot_of(r).as_rgba().map_or(&[][..], |p| &p[y0 * width..y0 * width + len]);
            // The driver a pass accumulates into comes after every step of the pass; the first
            // step's node runs mutably when it writes rows, the others only lend their kernels.
            let first = plan.fused[index].steps[0];
            let (members, drivers) = self.nodes.split_at_mut(layout.accumulated.map_or(plan.steps.len(), |(d, _)| d));
            let adders = match layout.accumulated {
                Some((d, _)) => match drivers[0].accumulate_bands(self.subframe_index[d], band_len) {
                    Some(adders) => Ok(Some(adders.into_iter().map(Mutex::new).collect::<Vec<_>>())),
                    None => Err(NodeError::internal(&plan.steps[d].node, "it accumulates per pixel but gives no band adders")),
                },
                None => Ok(None),
            };
            let (before, after) = members.split_at_mut(first + 1);
            let first_node = &mut before[first];
            let (head_node, first_kernel) = if layout.head.is_some() { (Some(first_node), None) } else { (None, Some(&**first_node)) };
            let kernels = layout
                .chain
                .iter()
                .map(|&s| match (s == first, first_kernel) {
                    (true, Some(node)) => kernel(&plan, s, node),
                    (true, None) => Err(NodeError::internal(&plan.steps[s].node, "the first step of a pass both writes rows and is per-pixel")),
                    (false, _) => kernel(&plan, s, &*after[s - first - 1]),
                })
                .collect::<Result<Vec<_>, _>>();
            match (kernels, adders) {
                (Err(e), _) | (_, Err(e)) => Err(e),
                (Ok(kernels), Ok(adders)) => {
                    // Stretches of equal head texels are computed once where every value the
                    // chain reads comes from the head or the chain and no kernel reads where a
                    // pixel is (an image read at the pixel would vary along them).
                    let runs = layout.head.is_some()
                        && kernels.iter().all(|k| !k.reads_position())
                        && layout.sources.iter().flatten().all(|s| matches!(s, Source::Head(_) | Source::Buffer(_) | Source::Unconnected));
                    let band = |band: usize, head_outputs: &mut [&mut [Rgba]], drawn: Option<&[[u32; 2]]>| {
                        let y0 = band * BAND_ROWS as usize;
                        let rows = (BAND_ROWS as usize).min(h as usize - y0);
                        let len = rows * width;
                        // No band targets when nothing leaves the pass as an image.
                        let mut targets = targets.get(band).map(|t| t.lock().unwrap_or_else(|e| e.into_inner()));
                        let mut export = |to: Option<usize>, at: usize, pixels: &[Rgba]| {
                            if let (Some(i), Some(targets)) = (to, targets.as_mut()) {
                                let n = targets[i].len().saturating_sub(at).min(pixels.len());
                                targets[i].write(at, &pixels[..n]);
                            }
                        };
                        let count = layout.buffer_formats.len() + layout.decoded.len();
                        with_band_buffers(&Held::collect(std::iter::repeat_n(len, count)), |buffers| {
                            let (buffers, decoded) = buffers.split_at_mut(layout.buffer_formats.len());
                            for (&r, d) in layout.decoded.iter().zip(decoded.iter_mut()) {
                                slot_of(r).read(y0 * width, d);
                            }
                            let decoded = &*decoded;
                            // Row by row through the whole chain: each intermediate row is read
                            // while it is still in the L1 cache (a band of it is not).
                            for row in 0..rows {
                                let span = row * width..(row + 1) * width;
                                if let Some(hs) = layout.head {
                                    for (port, out) in head_outputs.iter_mut().enumerate() {
                                        if plan.steps[hs].is_live(port) {
                                            let out = &mut out[span.clone()];
                                            round(plan.steps[hs].formats[port], out);
                                            export(layout.head_export[port], span.start, out);
                                        }
                                    }
                                }
                                let segments = if runs {
                                    let head_rows = Held::collect(head_outputs.iter().filter(|o| !o.is_empty()).map(|o| &o[span.clone()]));
                                    let drawn = drawn.and_then(|d| d.get(row)).map(|&[x0, x1]| [x0 as usize, x1 as usize]);
                                    Segments::of(&head_rows, width, drawn)
                                } else {
                                    Segments::whole(width)
                                };
                                for (k, &s) in layout.chain.iter().enumerate() {
                                    let (done, own) = buffers.split_at_mut(layout.first_buffer[k]);
                                    let own = &mut own[..layout.first_buffer[k + 1] - layout.first_buffer[k]];
                                    for segment in segments.iter() {
                                        let part = span.start + segment.start..span.start + segment.computed().end;
                                        let in_rows = layout.sources[k].iter().map(|&src| {
                                            let band: &[Rgba] = match src {
                                                Source::Unconnected => &[],
                                                Source::Head(port) => &head_outputs[port][..],
                                                Source::Buffer(b) => &done[b][..],
                                                Source::Image(r) => image_band(r, y0, len),
                                                Source::Decoded(i) => &decoded[i][..],
                                            };
                                            band.get(part.clone()).unwrap_or_default()
                                        });
                                        let mut own_rows = own.iter_mut();
                                        let out_rows = plan.steps[s].outputs.iter().map(|r| match r {
                                            Some(_) => own_rows.next().map_or(&mut [][..], |b| &mut b[part.clone()]),
                                            None => &mut [][..],
                                        });
                                        let ins = Held::collect(in_rows);
                                        with_rows(out_rows, |out_rows| kernels[k].row((y0 + row) as u32, &ins, out_rows, subframe));
                                        for (i, b) in own.iter_mut().enumerate() {
                                            let buffer = layout.first_buffer[k] + i;
                                            if layout.buffer_read[buffer] {
                                                round(layout.buffer_formats[buffer], &mut b[part.clone()]);
                                            }
                                            // The stretch's first pixel, as the kernel computed it, for all of it.
                                            if segment.uniform {
                                                let first = b[part.start];
                                                fill_texels(&mut b[part.end..span.start + segment.end], first);
                                            }
                                        }
                                    }
                                    for (i, b) in own.iter().enumerate() {
                                        export(layout.buffer_export[layout.first_buffer[k] + i], span.start, &b[span.clone()]);
                                    }
                                }
                            }
                            // The band, final, straight into the driver's buffer.
                            if let (Some(adders), Some((_, src))) = (&adders, layout.accumulated) {
                                let input: &[Rgba] = match src {
                                    Source::Head(port) => &head_outputs[port][..],
                                    Source::Buffer(b) => &buffers[b][..],
                                    Source::Image(r) => image_band(r, y0, len),
                                    Source::Decoded(i) => &decoded[i][..],
                                    Source::Unconnected => &[],
                                };
                                if let Some(adder) = adders.get(band) {
                                    (adder.lock().unwrap_or_else(|e| e.into_inner()))(input);
                                }
                            }
                        });
                    };
                    match (layout.head, head_node) {
                        (Some(hs), Some(node)) => {
                            let step = &plan.steps[hs];
                            let inputs = step.inputs.iter().map(|r| r.map(|r| &slots[plan.resources[r].slot])).collect();
                            let mut none: [StoredImage; 0] = [];
                            let mut pass = CpuPass { step, inputs, outputs: &mut none, subframe };
                            self.pool.install(|| node.run_bands(&mut pass, &Bands { rows: BAND_ROWS, sink: &band }))
                        }
                        _ => {
                            self.pool.install(|| (0..h.div_ceil(BAND_ROWS) as usize).into_par_iter().for_each(|b| band(b, &mut [], None)));
                            Ok(())
                        }
                    }
                }
            }
        };
        for (image, r) in images.into_iter().zip(&layout.exported) {
            self.slots[plan.resources[*r].slot] = image;
        }
        result
    }
}

/// Rounds pixels to `format`, as the executor rounds every stored output.
fn round(format: PixelFormat, pixels: &mut [Rgba]) {
    if format != PixelFormat::Rgba32Float {
        format.quantize(pixels);
    }
}
