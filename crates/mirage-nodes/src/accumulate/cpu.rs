use super::{AccumSettings, Buffer};
use mirage_core::accum::{AccumOp, accum_kahan, apply, apply_row};
use mirage_core::{PixelFormat, Rgba, SubframeContext};
use mirage_cpu::{BandAdder, CpuNode, CpuPass, par_rows, with_band_buffers};
use mirage_graph::{NodeError, Plan, Step};
use rayon::prelude::*;

/// The buffer itself: its storage follows its precision.
enum Storage {
    /// f32 storage, rounded to `format` after every operation.
    Rounded { acc: Vec<Rgba>, format: PixelFormat },
    Kahan { acc: Vec<Rgba>, comp: Vec<Rgba> },
    Float64(Vec<[f64; 4]>),
}

struct AccumulateCpu {
    settings: AccumSettings,
    storage: Storage,
    /// This frame's (mult, weight) per subframe.
    ops: Vec<(f32, f32)>,
    /// Subframes in the buffer so far (progressive runs keep it across frames).
    done: usize,
}

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let settings = AccumSettings::new(&step.params).map_err(|e| NodeError::param(&step.node, e))?;
    let n = plan.size.0 as usize * plan.size.1 as usize;
    let rounded = |format| Storage::Rounded { acc: vec![[0.0; 4]; n], format };
    let storage = match settings.buffer {
        Buffer::Rgba8 => rounded(PixelFormat::Rgba8Unorm),
        Buffer::Rgba16 => rounded(PixelFormat::Rgba16Float),
        Buffer::Rgba32 => rounded(PixelFormat::Rgba32Float),
        Buffer::Kahan => Storage::Kahan { acc: vec![[0.0; 4]; n], comp: vec![[0.0; 4]; n] },
        Buffer::Float64 => Storage::Float64(vec![[0.0; 4]; n]),
    };
    Ok(Box::new(AccumulateCpu { settings, storage, ops: Vec::new(), done: 0 }))
}

impl AccumulateCpu {
    /// Subframe `index` as one adder per band of `band_len` pixels of the buffer: ACCUM (or
    /// LOAD for the first of a frame, MULT first for a running mean), rounded to the buffer's
    /// precision after every operation.
    fn band_adders(&mut self, index: usize, band_len: usize) -> Vec<BandAdder<'_>> {
        let (mult, w) = self.ops.get(index).copied().unwrap_or((1.0, 0.0));
        self.done += 1;
        // LOAD (mult 0) needs no clear; a running mean first MULTs the buffer, then ACCUMs.
        let load = mult == 0.0;
        let op = if load { AccumOp::Load(w) } else { AccumOp::Accum(w) };
        let band_len = band_len.max(1);
        match &mut self.storage {
            Storage::Rounded { acc, format } => {
                let format = *format;
                acc.chunks_mut(band_len)
                    .map(|a| -> BandAdder<'_> {
                        Box::new(move |c: &[Rgba]| {
                            if !(mult == 1.0 || load) {
                                a.iter_mut().for_each(|a| *a = apply(AccumOp::Mult(mult), *a, *a));
                                format.quantize(a);
                            }
                            apply_row(op, a, c);
                            format.quantize(a);
                        })
                    })
                    .collect()
            }
            Storage::Kahan { acc, comp } => acc
                .chunks_mut(band_len)
                .zip(comp.chunks_mut(band_len))
                .map(|(a, k)| -> BandAdder<'_> {
                    Box::new(move |c: &[Rgba]| {
                        for ((a, k), c) in a.iter_mut().zip(k.iter_mut()).zip(c) {
                            if load {
                                *a = apply(op, *a, *c);
                                *k = [0.0; 4];
                            } else {
                                if mult != 1.0 {
                                    *a = a.map(|x| x * mult);
                                    *k = k.map(|x| x * mult);
                                }
                                accum_kahan(a, k, w, *c);
                            }
                        }
                    })
                })
                .collect(),
            Storage::Float64(acc) => acc
                .chunks_mut(band_len)
                .map(|a| -> BandAdder<'_> {
                    Box::new(move |c: &[Rgba]| {
                        for (a, c) in a.iter_mut().zip(c) {
                            for i in 0..4 {
                                a[i] = if load { w as f64 * c[i] as f64 } else { a[i] * mult as f64 + w as f64 * c[i] as f64 };
                            }
                        }
                    })
                })
                .collect(),
        }
    }
}

impl CpuNode for AccumulateCpu {
    fn subframes(&mut self, outer: &SubframeContext) -> Result<Vec<SubframeContext>, NodeError> {
        let done = if self.settings.progressive.is_some() { self.done } else { 0 };
        let ops = self.settings.ops(outer, done);
        self.ops = ops.iter().map(|o| (o.mult, o.weight)).collect();
        Ok(ops.into_iter().map(|o| o.context).collect())
    }

    fn accumulate(&mut self, pass: &mut CpuPass<'_>, index: usize) -> Result<(), NodeError> {
        const CHUNK: usize = 4096;
        let input = pass.input(0)?;
        let adders = self.band_adders(index, CHUNK);
        adders.into_par_iter().enumerate().for_each(|(i, mut add)| {
            let start = i * CHUNK;
            let len = CHUNK.min(input.pixel_count() - start);
            with_band_buffers(&[len], |scratch| add(input.pixels_from(start, len, scratch[0])));
        });
        Ok(())
    }

    fn accumulate_bands(&mut self, index: usize, band_len: usize) -> Option<Vec<BandAdder<'_>>> {
        Some(self.band_adders(index, band_len))
    }

    /// RETURN with value 1 (the weights sum to 1). With nothing to drive (jitter, lens, time
    /// and offset all off) there are no subframes: the input passes through. A progressive run
    /// that has stopped returns its buffer as it stands.
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        if self.done == 0 {
            let input = pass.input(0)?;
            // (A culled output is 0×0.)
            if pass.outputs[0].width() > 0 {
                if input.size() != pass.outputs[0].size() {
                    return Err(NodeError::internal(&pass.step.node, "no subframe ran and the input was kept in a fused pass"));
                }
                pass.outputs[0].copy_from(input);
            }
            par_rows(&mut pass.outputs[1], |_, row| row.fill([0.0; 4]));
            return Ok(());
        }
        // The input is not read here: a fused pass may have kept it in band buffers only.
        let w = pass.outputs[0].width().max(pass.outputs[1].width()) as usize;
        let storage = &self.storage;
        par_rows(&mut pass.outputs[0], |y, row| {
            let start = y as usize * w;
            match storage {
                Storage::Rounded { acc, .. } | Storage::Kahan { acc, .. } => row.copy_from_slice(&acc[start..start + row.len()]),
                Storage::Float64(acc) => {
                    for (o, a) in row.iter_mut().zip(&acc[start..]) {
                        *o = a.map(|v| v as f32);
                    }
                }
            }
        });
        // out − sum: what the f32 output leaves out of the buffer's sum.
        par_rows(&mut pass.outputs[1], |y, row| {
            let start = y as usize * w;
            for (x, o) in row.iter_mut().enumerate() {
                *o = match storage {
                    Storage::Rounded { .. } => [0.0; 4],
                    Storage::Kahan { comp, .. } => comp[start + x],
                    Storage::Float64(acc) => acc[start + x].map(|v| (f64::from(v as f32) - v) as f32),
                };
            }
        });
        Ok(())
    }
}
