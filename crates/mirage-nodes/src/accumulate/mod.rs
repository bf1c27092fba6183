//! `Accumulate`: the accumulation buffer driving jittered subframes of its upstream subgraph
//! (anti-aliasing, depth of field, motion blur, filtering), returning their weighted mean.

mod cpu;
mod gpu;

#[cfg(test)]
pub(crate) use gpu::uniform_mirrors;

use crate::NodeKind;
use glam::Vec2;
use mirage_core::jitter::{Pattern, coprime_stride, permuted, to_disk};
use mirage_core::{ContextDims, SubframeContext};
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::{NodeSpec, OutputFormat, ParamSpec, Params, PortPattern, PortType, VariantSpec};
use std::sync::Arc;

pub fn kind() -> NodeKind {
    let seed = || vec![ParamSpec::int("seed", 1, 0, i64::MAX, "generator seed")];
    let spec = NodeSpec::new(
        "Accumulate",
        "Runs its upstream subgraph once per subframe — only the nodes that depend on what it drives; the rest run once — and returns the weighted mean of the subframes, summed in an accumulation buffer of the chosen precision (glAccum's ACCUM, then RETURN). Drives pixel jitter (anti-aliasing), lens samples (depth of field), shutter time (motion blur) and image offsets (filtering, read by Shift).",
    )
    .numbers("each weight·C is added in f32 and the sum rounded to the buffer's format after every operation: NaN propagates; ±∞ stays ±∞ (Kahan too: no compensation once the sum is infinite); Rgba16Float overflows to ±∞ from 65520; Rgba8Unorm clamps each step to [0, 1], NaN to 0")
    .accumulates_per_pixel()
    .input("input", PortPattern::COLOR, "the image to accumulate")
    .output("out", PortType::COLOR, OutputFormat::FromParam, "the weighted mean of the subframes")
    .output(
        "residual",
        PortType::COLOR,
        OutputFormat::Fixed(mirage_core::PixelFormat::Rgba32Float),
        "how far `out` is from the buffer's exact sum (out − sum): the f64 sum's rounding to f32 (Float64), the Kahan compensation (Kahan), 0 for the other buffers; `mirage merge` adds partial sums with it to ~2^-48",
    )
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
            VariantSpec::unit("RotatedGrid", "a k × k grid rotated by atan(1/k) and wrapped: N-rooks, no two samples in a row or column of the N × N grid (RGSS at 4; a square number of subframes)"),
            VariantSpec::with("Sobol", "the Sobol (0, 2)-sequence, Owen-scrambled (Burley's hash) from the seed: each first 2^m samples stratified in every elementary interval", seed()),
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
    .param(ParamSpec::vec2("shutter", [0.0, 1.0], "shutter open and close times, seconds from the frame's time (`mirage run --time`)"))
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
        "progressive rendering: what repeated frames of one execution do. Sequences continue across frames; Grid, Stratified and Offsets take their points again every frame, so `max` must be a multiple of their subframes (an unbiased mean)",
    ))
    .param(ParamSpec::choice(
        "partial",
        "All",
        vec![
            VariantSpec::unit("All", "every subframe"),
            VariantSpec::with(
                "Range",
                "only subframes first to last (both included, from 0) of the `subframes`, each with its weight in the whole run: the output is their weighted partial sum, which `mirage merge` adds up (`mirage run --subframes A..B --partial DIR` sets it)",
                vec![ParamSpec::int("first", 0, 0, 1 << 20, "first subframe"), ParamSpec::int("last", 0, 0, 1 << 20, "last subframe")],
            ),
        ],
        "which of the subframes this run takes: all, or a range of them for splitting one accumulation across machines",
    ))
    .param(crate::color_format_param())
    .drives_by(driven)
    .check(check);
    NodeKind { spec, cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

/// The weights of the subframes of an `Accumulate` with these parameters (one per subframe), where its run can be split into
/// ranges whose partial sums add up to the whole run's (`partial: Range`): not where the buffer
/// rounds every subframe's sum to 8 or 16 bits (the parts' roundings are not the whole's), nor in
/// a progressive accumulation. The error says why.
pub fn splittable_subframes(params: &Params) -> Result<Vec<f32>, String> {
    let s = AccumSettings::new(params).map_err(|e| e.to_string())?;
    match s.buffer {
        Buffer::Rgba8 | Buffer::Rgba16 => Err("its buffer (Rgba8Unorm or Rgba16Float) rounds the running sum after every subframe, so partial sums cannot add up to the whole run's: use Rgba32Float, Kahan or Float64".into()),
        _ if s.progressive.is_some() => Err("a progressive accumulation cannot be split".into()),
        // The whole run's subframes (not a range of them) with their weights.
        _ => Ok(AccumSettings { partial: None, ..s }.subframes(&SubframeContext::default()).iter().map(|c| c.weight).collect()),
    }
}

fn driven(params: &Params) -> ContextDims {
    // A graph that reaches the compiler has passed `check`, which decodes these same settings.
    let Ok(s) = AccumSettings::new(params) else { return ContextDims::NONE };
    let mut d = ContextDims::NONE;
    for (on, dims) in [(s.jitter.is_some(), ContextDims::JITTER), (s.lens, ContextDims::LENS), (s.time.is_some(), ContextDims::TIME), (s.offset.is_some(), ContextDims::OFFSET)] {
        if on {
            d = d.union(dims);
        }
    }
    d
}

fn check(params: &Params) -> Result<(), (&'static str, String)> {
    let s = AccumSettings::new(params).map_err(|e| ("pattern", e.to_string()))?;
    let n = s.subframes;
    let square = |n: usize| ((n as f64).sqrt().round() as usize).pow(2) == n;
    if let Samples::Sequence(p) = &s.samples
        && p.needs_square()
        && !square(n)
    {
        let name = match p {
            Pattern::Grid => "Grid",
            Pattern::RotatedGrid => "RotatedGrid",
            _ => "Stratified",
        };
        let k = (n as f64).sqrt().floor() as usize;
        return Err(("subframes", format!("pattern {name} needs a square number of subframes, not {n} (try {} or {})", k * k, (k + 1) * (k + 1))));
    }
    if let Samples::Offsets(points) = &s.samples {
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
    if let Some((max, _)) = s.progressive {
        // A progressive running mean weighs every subframe alike, so kernel weights have no place in it.
        let weighted_offsets = matches!(s.offset, Some((_, Some(_))));
        let weighted_points = matches!(&s.samples, Samples::Offsets(p) if p.iter().any(|q| q[2] != p[0][2]));
        if weighted_offsets || weighted_points {
            return Err(("progressive", "progressive accumulation weighs subframes equally: use it with equal weights (no Gaussian offsets, equal Offsets weights)".into()));
        }
        // A pattern that repeats its points every frame reaches `max` with whole repetitions only
        // when `max` is a multiple of them; otherwise the last frame's first points count once
        // more than the rest and the mean is biased.
        if s.repeats_per_frame() && max % n != 0 {
            let (below, above) = (max / n * n, (max / n + 1) * n);
            let hint = if below == 0 { format!("{above}") } else { format!("{below} or {above}") };
            return Err((
                "progressive",
                format!("progressive `max` ({max}) must be a multiple of the pattern's {n} points, which every frame repeats, or the mean is biased (try {hint})"),
            ));
        }
    }
    if let Some((first, last)) = s.partial {
        if first > last || last >= n {
            return Err(("partial", format!("the range {first}..{last} is not within the {n} subframes 0..{}", n - 1)));
        }
        if s.progressive.is_some() {
            return Err(("partial", "a progressive accumulation cannot be split into ranges of subframes".into()));
        }
    }
        if let Ok([open, close]) = params.vec2("shutter")
        && open > close
    {
        return Err(("shutter", format!("the shutter closes ({close}) before it opens ({open})")));
    }
    Ok(())
}

/// Where the subframes' samples come from.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Samples {
    /// `subframes` points of a pattern.
    Sequence(Pattern),
    /// An explicit list of points in [−0.5, 0.5]² with weights; `subframes` is its length.
    Offsets(Vec<[f32; 3]>),
}

/// The `pattern` variants the spec declares.
const PATTERNS: &Variants<Samples> = &[
    ("Grid", |_| Ok(Samples::Sequence(Pattern::Grid))),
    ("Halton", |_| Ok(Samples::Sequence(Pattern::Halton))),
    ("R2", |_| Ok(Samples::Sequence(Pattern::R2))),
    ("Random", |f| Ok(Samples::Sequence(Pattern::Random { seed: f.int("seed")? as u64 }))),
    ("Stratified", |f| Ok(Samples::Sequence(Pattern::Stratified { seed: f.int("seed")? as u64 }))),
    ("RotatedGrid", |_| Ok(Samples::Sequence(Pattern::RotatedGrid))),
    ("Sobol", |f| Ok(Samples::Sequence(Pattern::Sobol { seed: f.int("seed")? as u64 }))),
    ("Offsets", |f| Ok(Samples::Offsets(f.points("points")?.to_vec()))),
];

/// The `offset` variants: (radius, Gaussian sigma or none for a box), or no offset.
const OFFSETS: &Variants<Option<(f32, Option<f32>)>> = &[
    ("None", |_| Ok(None)),
    ("Box", |f| Ok(Some((f.float("radius")?, None)))),
    ("Gaussian", |f| Ok(Some((f.float("radius")?, Some(f.float("sigma")?))))),
];

const BUFFERS: &Variants<Buffer> = &[
    ("Rgba8Unorm", |_| Ok(Buffer::Rgba8)),
    ("Rgba16Float", |_| Ok(Buffer::Rgba16)),
    ("Rgba32Float", |_| Ok(Buffer::Rgba32)),
    ("Kahan", |_| Ok(Buffer::Kahan)),
    ("Float64", |_| Ok(Buffer::Float64)),
];

/// The `partial` variants: (first, last) subframe, or all of them.
const PARTIAL: &Variants<Option<(usize, usize)>> = &[("All", |_| Ok(None)), ("Range", |f| Ok(Some((f.int("first")? as usize, f.int("last")? as usize))))];

/// The `progressive` variants: (max subframes, exponential moving average past it), or off.
const PROGRESSIVE: &Variants<Option<(usize, bool)>> = &[
    ("Off", |_| Ok(None)),
    ("Stop", |f| Ok(Some((f.int("max")?.max(1) as usize, false)))),
    ("Ema", |f| Ok(Some((f.int("max")?.max(1) as usize, true)))),
];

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
    pub samples: Samples,
    pub jitter: Option<f32>,
    pub lens: bool,
    pub time: Option<[f32; 2]>,
    /// (radius, Gaussian sigma or none for a box)
    pub offset: Option<(f32, Option<f32>)>,
    pub buffer: Buffer,
    /// Progressive accumulation over frames: (max subframes, exponential moving average past it).
    pub progressive: Option<(usize, bool)>,
    /// Only subframes first..=last of the whole run, each with its weight in the whole run.
    pub partial: Option<(usize, usize)>,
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
        let samples = p.decode("pattern", PATTERNS)?;
        Ok(Self {
            subframes: match &samples {
                Samples::Offsets(list) => list.len(),
                Samples::Sequence(_) => p.int("subframes")?.max(1) as usize,
            },
            samples,
            jitter: p.bool("jitter")?.then_some(p.float("filter_width")?),
            lens: p.bool("lens")?,
            time: p.bool("time")?.then_some(p.vec2("shutter")?),
            offset: p.decode("offset", OFFSETS)?,
            buffer: p.decode("buffer", BUFFERS)?,
            progressive: p.decode("progressive", PROGRESSIVE)?,
            partial: p.decode("partial", PARTIAL)?,
        })
    }

    /// Whether every frame of a progressive run takes the same points again (grids, a seeded
    /// stratification, an explicit list) rather than continuing a sequence.
    fn repeats_per_frame(&self) -> bool {
        match &self.samples {
            Samples::Sequence(p) => p.needs_square(),
            Samples::Offsets(_) => true,
        }
    }

    /// This frame's subframes, `done` subframes into a progressive run (0 otherwise).
    pub fn ops(&self, outer: &SubframeContext, done: usize) -> Vec<SubframeOp> {
        let Some((max, ema)) = self.progressive else {
            // A partial run takes its range of the whole run's subframes, the first a LOAD.
            let (first, last) = self.partial.unwrap_or((0, usize::MAX));
            return self
                .subframes(outer)
                .into_iter()
                .enumerate()
                .filter(|(i, _)| (first..=last).contains(i))
                .map(|(i, c)| SubframeOp { context: c, mult: if i == first { 0.0 } else { 1.0 }, weight: c.weight })
                .collect();
        };
        let n = if ema { self.subframes } else { self.subframes.min(max.saturating_sub(done)) };
        // Sequences continue where the last frame stopped; grids and lists repeat their points.
        let all = self.with_subframes(if self.repeats_per_frame() { n } else { done + n }).subframes(outer);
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
        let points: Vec<[f32; 2]> = match &self.samples {
            // Shifted into the unit square. A progressive run's last frame may take fewer than
            // the list (never more: it repeats the list rather than extend it).
            Samples::Offsets(list) => {
                (0..n).map(|i| list[i % list.len()]).map(|q| [(q[0] + 0.5).min(1.0 - f32::EPSILON), (q[1] + 0.5).min(1.0 - f32::EPSILON)]).collect()
            }
            Samples::Sequence(pattern) => pattern.points(n),
        };
        // Other dimensions read the same points in another order (a stride coprime with n), so
        // jitter, lens and time are not correlated.
        let stride = coprime_stride(n as u64);
        let at = |i: usize, k: u32| points[permuted(i as u64, stride, k, n as u64) as usize];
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
                    // Stratified in time: the i-th of n equal slices, at its centre, in a shuffled
                    // order; the shutter opens and closes relative to the frame's time.
                    let slot = permuted(i as u64, stride, 1, n as u64);
                    c.time = outer.time + (open + (close - open) * (slot as f32 + 0.5) / n as f32);
                }
                c.weight = match &self.samples {
                    Samples::Offsets(list) => list[i % list.len()][2],
                    Samples::Sequence(_) => 1.0,
                };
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
        for c in &mut subs {
            // Weights that all underflow (a Gaussian far narrower than its taps) fall back to
            // the plain mean, not to zero weights and a black image.
            c.weight = if total > 0.0 && total.is_finite() { c.weight / total } else { 1.0 / n as f32 };
        }
        subs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mirage_graph::ParamValue;

    fn params(pattern: &str, fields: Params, subframes: i64, progressive: Option<(&str, i64)>) -> Params {
        let mut p = Params::defaults_of(&kind().spec.params);
        p.set("pattern", ParamValue::Enum { variant: pattern.into(), fields }, None);
        p.set("subframes", ParamValue::Int(subframes), None);
        if let Some((v, max)) = progressive {
            let mut f = Params::default();
            f.set("max", ParamValue::Int(max), None);
            p.set("progressive", ParamValue::Enum { variant: v.into(), fields: f }, None);
        }
        p
    }

    fn seed_of(seed: i64) -> Params {
        let mut p = Params::default();
        p.set("seed", ParamValue::Int(seed), None);
        p
    }

    #[test]
    fn progressive_repeating_patterns_stop_after_whole_repetitions() {
        let err = |p: &Params| check(p).err().map(|(param, m)| (param, m.split(" (try").next().unwrap().to_string()));
        let grid = |max| params("Grid", Params::default(), 16, Some(("Stop", max)));
        assert_eq!(err(&grid(40)), Some(("progressive", "progressive `max` (40) must be a multiple of the pattern's 16 points, which every frame repeats, or the mean is biased".into())));
        assert_eq!(check(&grid(40)).unwrap_err().1.split("(try ").nth(1), Some("32 or 48)"));
        assert_eq!(err(&grid(48)), None);
        assert_eq!(err(&params("Grid", Params::default(), 16, Some(("Ema", 24)))).map(|e| e.0), Some("progressive"));
        let mut seed = Params::default();
        seed.set("seed", ParamValue::Int(1), None);
        assert_eq!(err(&params("Stratified", seed, 9, Some(("Stop", 10)))).map(|e| e.0), Some("progressive"));
        assert_eq!(check(&grid(8)).unwrap_err().1.split("(try ").nth(1), Some("16)"));
        // The rotated grid is a square set too: it needs a square count and repeats per frame.
        assert_eq!(err(&params("RotatedGrid", Params::default(), 8, None)), Some(("subframes", "pattern RotatedGrid needs a square number of subframes, not 8".into())));
        assert_eq!(err(&params("RotatedGrid", Params::default(), 16, Some(("Stop", 40)))).map(|e| e.0), Some("progressive"));
        // Sequences continue across frames, so any maximum is unbiased.
        assert_eq!(err(&params("Halton", Params::default(), 16, Some(("Stop", 40)))), None);
        assert_eq!(err(&params("Sobol", seed_of(1), 16, Some(("Stop", 40)))), None);
        assert_eq!(err(&params("Grid", Params::default(), 16, None)), None);
    }

    #[test]
    fn lens_time_and_offsets_read_the_points_in_stride_order() {
        let mut p = params("Halton", Params::default(), 64, None);
        for on in ["lens", "time"] {
            p.set(on, ParamValue::Bool(true), None);
        }
        let mut radius = Params::default();
        radius.set("radius", ParamValue::Float(2.0), None);
        p.set("offset", ParamValue::Enum { variant: "Box".into(), fields: radius }, None);
        let subs = AccumSettings::new(&p).unwrap().subframes(&SubframeContext::default());
        let points = Pattern::Halton.points(64);
        // 64 · 0.618 rounds to 40, which shares a factor with 64; 39 does not.
        let s = 39;
        for (i, c) in subs.iter().enumerate() {
            let d = to_disk(points[i * s % 64]);
            assert_eq!([c.lens.x, c.lens.y], d, "lens of subframe {i}");
            assert_eq!(c.time, ((i * s % 64) as f32 + 0.5) / 64.0, "time of subframe {i}");
            let q = points[i * s * s % 64];
            assert_eq!([c.offset.x, c.offset.y], [(2.0 * q[0] - 1.0) * 2.0, (2.0 * q[1] - 1.0) * 2.0], "offset of subframe {i}");
        }
    }

    #[test]
    fn progressive_offsets_take_the_list_again_every_frame() {
        let list = vec![[-0.25, -0.25, 1.0], [0.25, -0.25, 1.0], [-0.25, 0.25, 1.0], [0.25, 0.25, 1.0]];
        let mut f = Params::default();
        f.set("points", ParamValue::Points(list.clone()), None);
        let p = params("Offsets", f, 16, Some(("Stop", 8)));
        assert_eq!(check(&p), Ok(()));
        let s = AccumSettings::new(&p).unwrap();
        // The second frame: 4 subframes done, 4 left, the list's own points with the running
        // mean's weights 1/5 … 1/8.
        let ops = s.ops(&SubframeContext::default(), 4);
        assert_eq!(ops.len(), 4);
        for (i, op) in ops.iter().enumerate() {
            assert_eq!([op.context.jitter.x, op.context.jitter.y], [list[i][0], list[i][1]], "subframe {i}");
            assert_eq!(op.weight, 1.0 / (5 + i) as f32);
        }
        assert!(s.ops(&SubframeContext::default(), 8).is_empty(), "the mean has stopped");
    }
}
