use super::{AccumSettings, Buffer};
use mirage_core::accum::{AccumOp, accum_kahan, apply};
use mirage_core::{PixelFormat, Rgba, SubframeContext};
use mirage_cpu::{CpuNode, CpuPass, par_rows_with};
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
    weights: Vec<f32>,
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
    Ok(Box::new(AccumulateCpu { settings, storage, weights: Vec::new() }))
}

impl CpuNode for AccumulateCpu {
    fn subframes(&mut self, outer: &SubframeContext) -> Result<Vec<SubframeContext>, NodeError> {
        let subs = self.settings.subframes(outer);
        self.weights = subs.iter().map(|s| s.weight).collect();
        Ok(subs)
    }

    fn accumulate(&mut self, pass: &mut CpuPass<'_>, index: usize) -> Result<(), NodeError> {
        let input = pass.input(0)?.pixels();
        let w = self.weights.get(index).copied().unwrap_or(0.0);
        // The first subframe LOADs (no clear needed), the rest ACCUM.
        let op = if index == 0 { AccumOp::Load(w) } else { AccumOp::Accum(w) };
        const CHUNK: usize = 4096;
        match &mut self.storage {
            Storage::Rounded { acc, format } => acc.par_chunks_mut(CHUNK).zip(input.par_chunks(CHUNK)).for_each(|(a, c)| {
                for (a, c) in a.iter_mut().zip(c) {
                    *a = format.quantize_pixel(apply(op, *a, *c));
                }
            }),
            Storage::Kahan { acc, comp } => {
                acc.par_chunks_mut(CHUNK).zip(comp.par_chunks_mut(CHUNK)).zip(input.par_chunks(CHUNK)).for_each(|((a, k), c)| {
                    for ((a, k), c) in a.iter_mut().zip(k.iter_mut()).zip(c) {
                        if index == 0 {
                            *a = apply(op, *a, *c);
                            *k = [0.0; 4];
                        } else {
                            accum_kahan(a, k, w, *c);
                        }
                    }
                })
            }
            Storage::Float64(acc) => acc.par_chunks_mut(CHUNK).zip(input.par_chunks(CHUNK)).for_each(|(a, c)| {
                for (a, c) in a.iter_mut().zip(c) {
                    for i in 0..4 {
                        a[i] = if index == 0 { w as f64 * c[i] as f64 } else { a[i] + w as f64 * c[i] as f64 };
                    }
                }
            }),
        }
        Ok(())
    }

    /// RETURN with value 1 (the weights sum to 1). With nothing to drive (jitter, lens, time
    /// and offset all off) there are no subframes: the input passes through.
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        let input = pass.input(0)?;
        if self.weights.is_empty() {
            pass.outputs[0].pixels_mut().copy_from_slice(input.pixels());
            return Ok(());
        }
        let w = pass.outputs[0].width() as usize;
        let storage = &self.storage;
        par_rows_with(&mut pass.outputs[0], [input], |y, row, _| {
            let start = y as usize * w;
            for (x, o) in row.iter_mut().enumerate() {
                *o = match storage {
                    Storage::Rounded { acc, .. } | Storage::Kahan { acc, .. } => acc[start + x],
                    Storage::Float64(acc) => acc[start + x].map(|v| v as f32),
                };
            }
        });
        Ok(())
    }
}
