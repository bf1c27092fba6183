//! `Accumulate`: the accumulation buffer driving jittered subframes of its upstream subgraph
//! (anti-aliasing, depth of field, motion blur, filtering), returning their weighted mean.

mod cpu;
mod gpu;

use crate::NodeKind;
use glam::Vec2;
use mirage_core::jitter::{Pattern, to_disk};
use mirage_core::{ContextDims, SubframeContext};
use mirage_graph::param::ParamError;
use mirage_graph::{NodeSpec, OutputFormat, ParamSpec, Params, PortPattern, PortType, VariantSpec};
use std::sync::Arc;

pub fn kind() -> NodeKind {
    let seed = || vec![ParamSpec::int("seed", 1, 0, i64::MAX, "generator seed")];
    let spec = NodeSpec::new(
        "Accumulate",
        "Runs its upstream subgraph once per subframe — only the nodes that depend on what it drives; the rest run once — and returns the weighted mean of the subframes, summed in an accumulation buffer of the chosen precision (glAccum's ACCUM, then RETURN). Drives pixel jitter (anti-aliasing), lens samples (depth of field), shutter time (motion blur) and image offsets (filtering, read by Shift).",
    )
    .input("input", PortPattern::COLOR, "the image to accumulate")
    .output("out", PortType::COLOR, OutputFormat::FromParam, "the weighted mean of the subframes")
    .param(ParamSpec::int("subframes", 16, 1, 1 << 20, "how many subframes"))
    .param(ParamSpec::choice(
        "pattern",
        "Halton",
        vec![
            VariantSpec::unit("Grid", "regular k × k grid of cell centres (a square number of subframes)"),
            VariantSpec::unit("Halton", "Halton (2, 3) low-discrepancy sequence"),
            VariantSpec::unit("R2", "Roberts' R2 low-discrepancy sequence"),
            VariantSpec::with("Random", "independent uniform samples", seed()),
            VariantSpec::with("Stratified", "one uniform sample per cell of a k × k grid (a square number of subframes)", seed()),
            VariantSpec::with(
                "Offsets",
                "an explicit list: one subframe per point, (x, y) in [−0.5, 0.5] (pixels of jitter at filter_width 1), weights normalised; `subframes` is ignored",
                vec![ParamSpec { name: "points", ty: mirage_graph::ParamType::Points, default: None, doc: "[(x, y, weight), ...]" }],
            ),
        ],
        "where the subframes' samples lie",
    ))
    .param(ParamSpec::bool("jitter", true, "jitter the pixel grid (anti-aliasing)"))
    .param(ParamSpec::float("filter_width", 1.0, 0.0, 16.0, "width in pixels of the box the jitter covers"))
    .param(ParamSpec::bool("lens", false, "sample the camera's lens (depth of field; needs an aperture)"))
    .param(ParamSpec::bool("time", false, "sample the shutter interval (motion blur)"))
    .param(ParamSpec::vec2("shutter", [0.0, 1.0], "shutter open and close times, seconds"))
    .param(ParamSpec::choice(
        "offset",
        "None",
        vec![
            VariantSpec::unit("None", "no image-space offset"),
            VariantSpec::with("Box", "offsets uniform over a square, equal weights", vec![ParamSpec::float("radius", 1.0, 0.0, 64.0, "pixels")]),
            VariantSpec::with(
                "Gaussian",
                "offsets over a square, weighted by a Gaussian",
                vec![ParamSpec::float("sigma", 1.0, 1e-3, 64.0, "pixels"), ParamSpec::float("radius", 3.0, 0.0, 64.0, "pixels")],
            ),
        ],
        "image-space offsets with kernel weights (filtering by accumulation; Shift reads them)",
    ))
    .param(ParamSpec::choice(
        "buffer",
        "Rgba32Float",
        vec![
            VariantSpec::unit("Rgba8Unorm", "8 bits a channel, rounded after every operation"),
            VariantSpec::unit("Rgba16Float", "half floats, rounded after every operation"),
            VariantSpec::unit("Rgba32Float", "f32"),
            VariantSpec::unit("Kahan", "f32 with Kahan-compensated sums, for long runs"),
            VariantSpec::unit("Float64", "f64: the reference (CPU backend only)"),
        ],
        "accumulation buffer precision",
    ))
    .param(ParamSpec::choice(
        "progressive",
        "Off",
        vec![
            VariantSpec::unit("Off", "each frame returns the mean of its own subframes"),
            VariantSpec::with(
                "Stop",
                "frames add their subframes to a running mean until `max` subframes, then it holds still",
                vec![ParamSpec::int("max", 1024, 1, 1 << 24, "subframes before the mean stops")],
            ),
            VariantSpec::with(
                "Ema",
                "a running mean up to `max` subframes, then an exponential moving average with weight 1/max",
                vec![ParamSpec::int("max", 1024, 1, 1 << 24, "subframes before the average starts to forget")],
            ),
        ],
        "progressive rendering: what repeated frames of one execution do",
    ))
    .param(crate::color_format_param())
    .drives_by(driven)
    .check(check);
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

fn driven(params: &Params) -> ContextDims {
    let on = |name: &str| params.bool(name).unwrap_or(false);
    let mut d = ContextDims::NONE;
    if on("jitter") {
        d = d.union(ContextDims::JITTER);
    }
    if on("lens") {
        d = d.union(ContextDims::LENS);
    }
    if on("time") {
        d = d.union(ContextDims::TIME);
    }
    if params.variant("offset").is_ok_and(|(v, _)| v != "None") {
        d = d.union(ContextDims::OFFSET);
    }
    d
}

fn check(params: &Params) -> Result<(), (&'static str, String)> {
    let n = params.int("subframes").unwrap_or(1);
    let square = |n: i64| ((n as f64).sqrt().round() as i64).pow(2) == n;
    if let Ok((p @ ("Grid" | "Stratified"), _)) = params.variant("pattern")
        && !square(n)
    {
        let k = (n as f64).sqrt().floor() as i64;
        return Err(("subframes", format!("pattern {p} needs a square number of subframes, not {n} (try {} or {})", k * k, (k + 1) * (k + 1))));
    }
    if let Ok(("Offsets", f)) = params.variant("pattern")
        && let Ok(points) = f.points("points")
    {
        if points.is_empty() {
            return Err(("pattern", "an Offsets pattern needs at least one point".into()));
        }
        if let Some(p) = points.iter().find(|p| p[0].abs() > 0.5 || p[1].abs() > 0.5) {
            return Err(("pattern", format!("offset ({}, {}) is outside [−0.5, 0.5]²", p[0], p[1])));
        }
        if points.iter().any(|p| p[2] < 0.0) || points.iter().map(|p| p[2]).sum::<f32>() <= 0.0 {
            return Err(("pattern", "offset weights must be ≥ 0 and not all 0".into()));
        }
    }
    // A progressive running mean weighs every subframe alike, so kernel weights have no place in it.
    if params.variant("progressive").is_ok_and(|(v, _)| v != "Off") {
        let weighted_offsets = params.variant("offset").is_ok_and(|(v, _)| v == "Gaussian");
        let weighted_points = matches!(params.variant("pattern"), Ok(("Offsets", f)) if f.points("points").is_ok_and(|p| p.iter().any(|q| q[2] != p[0][2])));
        if weighted_offsets || weighted_points {
            return Err(("progressive", "progressive accumulation weighs subframes equally: use it with equal weights (no Gaussian offsets, equal Offsets weights)".into()));
        }
    }
    if let Ok(s) = params.vec2("shutter")
        && s[0] > s[1]
    {
        return Err(("shutter", format!("the shutter closes ({}) before it opens ({})", s[1], s[0])));
    }
    Ok(())
}

/// The accumulation buffer's precision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Buffer {
    Rgba8,
    Rgba16,
    Rgba32,
    Kahan,
    Float64,
}

/// What an Accumulate step does, for both backends.
#[derive(Clone, Debug)]
pub(crate) struct AccumSettings {
    pub subframes: usize,
    pub pattern: Pattern,
    /// An explicit list of unit-square points with weights, replacing `pattern`.
    pub explicit: Option<Vec<[f32; 3]>>,
    pub jitter: Option<f32>,
    pub lens: bool,
    pub time: Option<[f32; 2]>,
    /// (radius, Gaussian sigma or none for a box)
    pub offset: Option<(f32, Option<f32>)>,
    pub buffer: Buffer,
    /// Progressive accumulation over frames: (max subframes, exponential moving average past it).
    pub progressive: Option<(usize, bool)>,
}

/// One subframe to run and how its image enters the buffer: `acc = mult · acc + weight · C`
/// (LOAD is mult 0, ACCUM mult 1, a running mean or moving average mult 1 − weight).
#[derive(Clone, Copy, Debug)]
pub(crate) struct SubframeOp {
    pub context: SubframeContext,
    pub mult: f32,
    pub weight: f32,
}

impl AccumSettings {
    pub fn new(p: &Params) -> Result<Self, ParamError> {
        let explicit = match p.variant("pattern")? {
            ("Offsets", f) => Some(f.points("points")?.iter().map(|q| [q[0] + 0.5, q[1] + 0.5, q[2]]).collect::<Vec<_>>()),
            _ => None,
        };
        let pattern = match p.variant("pattern")? {
            ("Grid", _) => Pattern::Grid,
            ("R2", _) => Pattern::R2,
            ("Random", f) => Pattern::Random { seed: f.int("seed")? as u64 },
            ("Stratified", f) => Pattern::Stratified { seed: f.int("seed")? as u64 },
            _ => Pattern::Halton,
        };
        let offset = match p.variant("offset")? {
            ("Box", f) => Some((f.float("radius")?, None)),
            ("Gaussian", f) => Some((f.float("radius")?, Some(f.float("sigma")?))),
            _ => None,
        };
        let buffer = match p.variant("buffer")?.0 {
            "Rgba8Unorm" => Buffer::Rgba8,
            "Rgba16Float" => Buffer::Rgba16,
            "Kahan" => Buffer::Kahan,
            "Float64" => Buffer::Float64,
            _ => Buffer::Rgba32,
        };
        Ok(Self {
            subframes: explicit.as_ref().map_or(p.int("subframes")?.max(1) as usize, Vec::len),
            pattern,
            explicit,
            jitter: p.bool("jitter")?.then_some(p.float("filter_width")?),
            lens: p.bool("lens")?,
            time: p.bool("time")?.then_some(p.vec2("shutter")?),
            offset,
            buffer,
            progressive: match p.variant("progressive")? {
                ("Stop", f) => Some((f.int("max")?.max(1) as usize, false)),
                ("Ema", f) => Some((f.int("max")?.max(1) as usize, true)),
                _ => None,
            },
        })
    }

    /// This frame's subframes, `done` subframes into a progressive run (0 otherwise).
    pub fn ops(&self, outer: &SubframeContext, done: usize) -> Vec<SubframeOp> {
        let Some((max, ema)) = self.progressive else {
            return self
                .subframes(outer)
                .into_iter()
                .enumerate()
                .map(|(i, c)| SubframeOp { context: c, mult: if i == 0 { 0.0 } else { 1.0 }, weight: c.weight })
                .collect();
        };
        let n = if ema { self.subframes } else { self.subframes.min(max.saturating_sub(done)) };
        // Sequences continue where the last frame stopped; grids repeat their cells.
        let all = self.with_subframes(if self.pattern.needs_square() { n } else { done + n }).subframes(outer);
        let start = all.len() - n;
        all[start..]
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let g = done + i;
                let weight = if g < max { 1.0 / (g + 1) as f32 } else { 1.0 / max as f32 };
                SubframeOp { context: *c, mult: 1.0 - weight, weight }
            })
            .collect()
    }

    fn with_subframes(&self, n: usize) -> AccumSettings {
        AccumSettings { subframes: n.max(1), ..self.clone() }
    }

    /// The subframes' contexts inside `outer`: each driven part from the pattern, the rest
    /// kept. Weights sum to 1 (the mean); Gaussian taps are weighted by their kernel.
    pub fn subframes(&self, outer: &SubframeContext) -> Vec<SubframeContext> {
        let n = self.subframes;
        let points: Vec<[f32; 2]> = match &self.explicit {
            Some(list) => list.iter().map(|q| [q[0].min(1.0 - f32::EPSILON), q[1].min(1.0 - f32::EPSILON)]).collect(),
            None => self.pattern.points(n),
        };
        // Other dimensions read the same points in another order (a stride coprime with n), so
        // jitter, lens and time are not correlated.
        let stride = coprime_stride(n);
        let at = |i: usize, k: usize| points[(i * stride.pow(k as u32)) % n];
        let mut subs: Vec<SubframeContext> = (0..n)
            .map(|i| {
                let mut c = *outer;
                if let Some(w) = self.jitter {
                    let p = points[i];
                    c.jitter = Vec2::new((p[0] - 0.5) * w, (p[1] - 0.5) * w);
                }
                if self.lens {
                    let d = to_disk(at(i, 1));
                    c.lens = Vec2::new(d[0], d[1]);
                }
                if let Some([open, close]) = self.time {
                    // Stratified in time: the i-th of n equal slices, at its centre, in a shuffled order.
                    let slot = (i * stride) % n;
                    c.time = open + (close - open) * (slot as f32 + 0.5) / n as f32;
                }
                c.weight = self.explicit.as_ref().map_or(1.0, |l| l[i][2]);
                if let Some((radius, sigma)) = self.offset {
                    let p = at(i, 2);
                    let o = Vec2::new((2.0 * p[0] - 1.0) * radius, (2.0 * p[1] - 1.0) * radius);
                    c.offset = o;
                    c.weight *= sigma.map_or(1.0, |s| (-o.length_squared() / (2.0 * s * s)).exp());
                }
                c
            })
            .collect();
        let total: f32 = subs.iter().map(|c| c.weight).sum();
        let scale = if total > 0.0 && total.is_finite() { 1.0 / total } else { 1.0 / n as f32 };
        for c in &mut subs {
            c.weight *= scale;
        }
        subs
    }
}

/// A stride near n/φ that shares no factor with n (1 when n ≤ 2).
fn coprime_stride(n: usize) -> usize {
    let gcd = |mut a: usize, mut b: usize| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let mut s = ((n as f64) * 0.618_034).round().max(1.0) as usize;
    while s > 1 && gcd(s, n) != 1 {
        s -= 1;
    }
    s.max(1)
}
