//! Triangle rasterisation by the Vulkan rules that wgpu follows, so that CPU and GPU cover
//! the same pixels: clipping against the near and far planes (and a guard band far outside
//! the viewport), vertex positions snapped to 1/256 pixel, edge functions in integers, pixel
//! centres at +0.5, the top-left fill rule, depth interpolated linearly in screen space and
//! attributes perspective-correctly.
//!
//! The rasteriser interpolates only barycentric weights over the *original* triangle; the
//! caller blends its own vertex attributes with them, so clipping never has to know what the
//! attributes are.

use glam::{DVec4, Vec4};

/// Sub-pixel precision of snapped vertex positions (lavapipe and most GPUs: 8 bits).
pub const SUBPIXEL_BITS: u32 = 8;
const ONE: i64 = 1 << SUBPIXEL_BITS;
/// Guard band, in multiples of the viewport: geometry beyond it is clipped, which keeps snapped
/// coordinates small enough for exact i64 edge functions and changes no visible pixel.
const GUARD_BAND: f32 = 16.0;

/// Which faces to discard.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cull {
    None,
    Back,
}

/// Which winding in NDC (+y up) is a front face, as wgpu's `FrontFace`: counter-clockwise by
/// default; clockwise for a view through a mirror, which reverses every triangle's winding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrontFace {
    Ccw,
    Cw,
}

/// One covered pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fragment {
    pub x: u32,
    pub y: u32,
    /// NDC depth in [0, 1].
    pub depth: f32,
    /// Perspective-correct barycentric weights of the original triangle's three vertices.
    pub bary: [f32; 3],
    /// Whether the triangle faces the viewer.
    pub front_facing: bool,
}

/// A clipped, snapped triangle ready to be scanned in any rectangle of the image.
#[derive(Clone, Debug)]
pub struct SetupTriangle {
    /// Snapped screen positions (1/256 pixel), wound so that every edge function is ≥ 0 inside.
    p: [[i64; 2]; 3],
    /// Twice the signed area in snapped units (> 0).
    area: i64,
    z: [f32; 3],
    inv_w: [f32; 3],
    /// Barycentric coordinates of each vertex in the original triangle.
    bary: [[f32; 3]; 3],
    /// Per edge (opposite vertex i): whether it is a top or left edge.
    top_left: [bool; 3],
    /// Pixels the triangle's box touches (x0, y0, x1, y1), start inclusive, end exclusive.
    pub bounds: [u32; 4],
    pub front_facing: bool,
    /// Unsnapped screen positions (pixels) and 1 / their doubled area, for the weights.
    exact: Option<([[f64; 2]; 3], f64)>,
}

/// Clips a clip-space triangle and sets up the triangles to scan (none if culled, degenerate,
/// outside, or not finite).
pub fn setup(clip: [Vec4; 3], size: (u32, u32), front: FrontFace, cull: Cull, out: &mut Vec<SetupTriangle>) {
    if clip.iter().any(|c| !c.is_finite()) {
        return;
    }
    // Clipping in f64: huge coordinates would otherwise lose the clipped vertices' accuracy.
    // Most triangles lie inside every plane and skip it.
    let c = clip.map(|v| v.as_dvec4());
    let mut poly = Polygon::default();
    for (i, v) in c.iter().enumerate() {
        let mut bary = [0.0; 3];
        bary[i] = 1.0;
        poly.push((*v, bary));
    }
    const G: f64 = GUARD_BAND as f64;
    let planes: [fn(DVec4) -> f64; 6] = [
        |c| c.z,
        |c| c.w - c.z,
        |c| G * c.w - c.x,
        |c| G * c.w + c.x,
        |c| G * c.w - c.y,
        |c| G * c.w + c.y,
    ];
    for plane in planes {
        if c.iter().all(|v| plane(*v) >= 0.0) {
            continue;
        }
        poly = clip_polygon(&poly, plane);
        if poly.len < 3 {
            return;
        }
    }
    let poly = &poly.items[..poly.len];
    let (w, h) = (size.0 as f32, size.1 as f32);
    // Back to f32 for the projection, as a GPU computes it.
    // Snapped positions decide coverage; the unsnapped ones give the interpolation weights,
    // as lavapipe's triangle setup does (weights from snapped positions would move every
    // interpolated value by up to 1/512 px of vertex position).
    // On the stack, as the polygon is: setting up a triangle allocates nothing.
    let mut screen = [([0i64; 2], 0.0f32, 0.0f32, [0.0f64; 2]); 9];
    for (s, (c, _)) in screen.iter_mut().zip(poly) {
        let c = c.as_vec4();
        let inv_w = 1.0 / c.w;
        let sx = (c.x * inv_w * 0.5 + 0.5) * w;
        let sy = (0.5 - c.y * inv_w * 0.5) * h;
        let snapped = [(sx * ONE as f32).round() as i64, (sy * ONE as f32).round() as i64];
        *s = (snapped, (c.z * inv_w).clamp(0.0, 1.0), inv_w, [sx as f64, sy as f64]);
    }
    for i in 1..poly.len() - 1 {
        let idx = [0, i, i + 1];
        let p = idx.map(|k| screen[k].0);
        // Twice the signed area in y-down screen space; CCW in NDC is negative here.
        let area = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        if area == 0 {
            continue;
        }
        let front_facing = (area < 0) == (front == FrontFace::Ccw);
        if cull == Cull::Back && !front_facing {
            continue;
        }
        // Wind so that the area is positive (clockwise on screen).
        let order = if area > 0 { [0, 1, 2] } else { [0, 2, 1] };
        let p = order.map(|k| p[k]);
        let area = area.abs();
        let z = order.map(|k| screen[idx[k]].1);
        let inv_w = order.map(|k| screen[idx[k]].2);
        let exact = order.map(|k| screen[idx[k]].3);
        let exact_area = cross_f(sub_f(exact[1], exact[0]), sub_f(exact[2], exact[0]));
        let bary = order.map(|k| poly[idx[k]].1.map(|b| b as f32));
        // Edge i runs from vertex i+1 to i+2 (opposite vertex i). Clockwise on a y-down
        // screen: a top edge runs right along the top (dy = 0, dx > 0), a left edge runs up (dy < 0).
        let top_left = [0, 1, 2].map(|i| {
            let d = sub(p[(i + 2) % 3], p[(i + 1) % 3]);
            (d[1] == 0 && d[0] > 0) || d[1] < 0
        });
        let min_x = p.iter().map(|v| v[0]).min().unwrap_or(0);
        let max_x = p.iter().map(|v| v[0]).max().unwrap_or(0);
        let min_y = p.iter().map(|v| v[1]).min().unwrap_or(0);
        let max_y = p.iter().map(|v| v[1]).max().unwrap_or(0);
        // Every pixel whose square the triangle's box touches: a superset of the pixels with a
        // covered centre or sample; the edge functions decide the rest.
        let first = |v: i64| v.div_euclid(ONE).max(0);
        let last = |v: i64, n: u32| (v.div_euclid(ONE) + 1).clamp(0, n as i64);
        let bounds = [first(min_x) as u32, first(min_y) as u32, last(max_x, size.0) as u32, last(max_y, size.1) as u32];
        if bounds[0] >= bounds[2] || bounds[1] >= bounds[3] {
            continue;
        }
        // A sliver can snap to a positive area while its exact area is ~0: fall back to the snapped weights.
        let exact = if exact_area.abs() > 1e-12 { Some((exact, 1.0 / exact_area)) } else { None };
        out.push(SetupTriangle { p, area, z, inv_w, bary, top_left, bounds, front_facing, exact });
    }
}

impl SetupTriangle {
    /// Calls `f` for each covered pixel centre inside the rectangle `[x0, x1) × [y0, y1)`.
    pub fn scan(&self, rect: [u32; 4], mut f: impl FnMut(Fragment)) {
        self.scan_batches::<true>(rect, |y, x, batch, n| {
            for j in 0..n {
                let bary = [batch.bary[0][j], batch.bary[1][j], batch.bary[2][j]];
                f(Fragment { x: x + j as u32, y, depth: batch.depth[j], bary, front_facing: self.front_facing });
            }
        });
    }

    /// [`scan`](Self::scan) for a shader that reads no attribute, a stretch of a row at a time:
    /// `f(x, y, depths)` for the covered pixel centres from `(x, y)` on (at most
    /// [`SPAN_BATCH`] of them), the depths the same bits, no barycentrics computed.
    pub fn scan_depth(&self, rect: [u32; 4], mut f: impl FnMut(u32, u32, &[f32])) {
        self.scan_batches::<false>(rect, |y, x, batch, n| f(x, y, &batch.depth[..n]));
    }

    /// [`scan`](Self::scan) a stretch of a row at a time: `f(x, y, batch, n)` for the `n` covered
    /// pixel centres from `(x, y)` on (at most [`SPAN_BATCH`]), their depths and barycentrics
    /// in lanes `..n` of `batch`.
    pub fn scan_spans(&self, rect: [u32; 4], mut f: impl FnMut(u32, u32, &SpanBatch, usize)) {
        self.scan_batches::<true>(rect, |y, x, batch, n| f(x, y, batch, n));
    }

    /// [`scan_depth`](Self::scan_depth) for a draw whose depth test passes every fragment nearer
    /// than `bound`: `f(x, y, stretch)`, where a row's covered span nearer at both ends is one
    /// [`Stretch::Nearer`] with no depths computed (depth is affine along a row, so the pixels
    /// between are nearer too; the rounding of each is far below the margin of 1e-5), and the
    /// other rows come in batches of depths as `scan_depth` gives them.
    pub fn scan_nearer(&self, rect: [u32; 4], bound: f32, mut f: impl FnMut(u32, u32, Stretch<'_>)) {
        let mut ends = SpanBatch::default();
        self.scan_rows::<false>(rect, |y, span, batch| {
            let nearer = |x: i64, ends: &mut SpanBatch| {
                self.span_batch::<false>(&span.row, x, 1, span.edges_at(x), span.step, span.identity, ends);
                ends.depth[0] < bound - NEARER_MARGIN
            };
            if nearer(span.first, &mut ends) && nearer(span.last, &mut ends) {
                f(span.first as u32, y, Stretch::Nearer((span.last - span.first + 1) as usize));
            } else {
                span.batches(self, batch, |x, batch, n| f(x, y, Stretch::Depths(&batch.depth[..n])));
            }
        });
    }

    /// The covered pixels of each row, a batch at a time: `f(y, x, batch, n)` for the `n`
    /// pixels from `x` on (barycentrics only where `BARY`).
    #[inline(always)]
    fn scan_batches<const BARY: bool>(&self, rect: [u32; 4], mut f: impl FnMut(u32, u32, &SpanBatch, usize)) {
        self.scan_rows::<BARY>(rect, |y, span, batch| span.batches(self, batch, |x, batch, n| f(y, x, batch, n)));
    }

    /// The covered span of each row that has one: `f(y, span, batch)`, with the triangle's one
    /// batch buffer.
    #[inline(always)]
    fn scan_rows<const BARY: bool>(&self, rect: [u32; 4], mut f: impl FnMut(u32, RowSpan<BARY>, &mut SpanBatch)) {
        let x0 = self.bounds[0].max(rect[0]);
        let y0 = self.bounds[1].max(rect[1]);
        let x1 = self.bounds[2].min(rect[2]);
        let y1 = self.bounds[3].min(rect[3]);
        // Edge i: e(p) = cross(b − a, p − a), stepping by −dy per pixel in x and dx per pixel in y.
        let edges = [0, 1, 2].map(|i| {
            let a = self.p[(i + 1) % 3];
            let d = sub(self.p[(i + 2) % 3], a);
            (a, d)
        });
        // The top-left rule: a centre exactly on an edge belongs to top and left edges only,
        // so other edges need e > 0, i.e. e − 1 ≥ 0 in integers.
        let bias = self.top_left.map(|tl| if tl { 0 } else { -1 });
        let step = edges.map(|(_, d)| -d[1] * ONE);
        let identity = self.bary == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        // Once per triangle: each batch writes its `n` pixels before `f` reads them.
        let mut batch = SpanBatch::default();
        for y in y0..y1 {
            let py = ((y as i64) << SUBPIXEL_BITS) + ONE / 2;
            let px0 = ((x0 as i64) << SUBPIXEL_BITS) + ONE / 2;
            let e0 = [0, 1, 2].map(|i| {
                let (a, d) = edges[i];
                cross(d, [px0 - a[0], py - a[1]])
            });
            // The covered span of this row, from each edge function's sign change, in integers:
            // exactly the pixels whose centres pass all three tests.
            let (mut first, mut last) = (x0 as i64, x1 as i64 - 1);
            for i in 0..3 {
                let (e, s) = (e0[i] + bias[i], step[i]);
                match s.cmp(&0) {
                    // ⌈−e / s⌉ = −⌊e / s⌋.
                    std::cmp::Ordering::Greater => first = first.max(x0 as i64 - floor_div(e, s)),
                    std::cmp::Ordering::Less => last = last.min(x0 as i64 + floor_div(e, -s)),
                    std::cmp::Ordering::Equal if e < 0 => last = first - 1,
                    std::cmp::Ordering::Equal => {}
                }
            }
            if first > last {
                continue;
            }
            let row = self.row_weights(y as f64 + 0.5);
            let e_first = [0, 1, 2].map(|i| e0[i] + step[i] * (first - x0 as i64));
            f(y, RowSpan { first, last, e_first, step, bias, row, identity }, &mut batch);
        }
    }

    /// Depth and perspective-correct barycentrics of the `n` pixels of a row from `x` on (edge
    /// values `e` at `x`, changing by `step` per pixel), into `batch`. With AVX2 where the CPU
    /// has it: the same operations on every pixel, so the same bits, more pixels at a time.
    #[inline]
    fn span_batch<const BARY: bool>(&self, row: &Option<RowWeights>, x: i64, n: usize, e: [i64; 3], step: [i64; 3], identity: bool, batch: &mut SpanBatch) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.span_batch_avx2::<BARY>(row, x, n, e, step, identity, batch) };
        }
        self.span_batch_portable::<BARY>(row, x, n, e, step, identity, batch)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn span_batch_avx2<const BARY: bool>(&self, row: &Option<RowWeights>, x: i64, n: usize, e: [i64; 3], step: [i64; 3], identity: bool, batch: &mut SpanBatch) {
        self.span_batch_portable::<BARY>(row, x, n, e, step, identity, batch)
    }

    #[inline(always)]
    fn span_batch_portable<const BARY: bool>(&self, row: &Option<RowWeights>, x: i64, n: usize, e: [i64; 3], step: [i64; 3], identity: bool, batch: &mut SpanBatch) {
        let n = n.min(SPAN_BATCH);
        // Whole groups of lanes: loops of a fixed length vectorise with no scalar tail (short
        // spans are common: a tessellated sphere's triangles cover tens of pixels a row). Lanes
        // past `n` are computed and never read.
        let lanes = n.div_ceil(LANE_GROUP) * LANE_GROUP;
        let mut l = [[0.0f32; SPAN_BATCH]; 3];
        match (row, &self.exact) {
            // `weights` at each pixel centre from the row's constant parts: the same operations
            // in the same order, so the same bits.
            (Some(row), Some((_, inv_area))) => {
                // The pixel centres: x + ½ and the lane offsets are exact in f64, so their sum is
                // (x + j) + ½ exactly, without a 64-bit integer conversion per lane (AVX2 has none).
                let centre = x as f64 + 0.5;
                for (i, l) in l.iter_mut().enumerate() {
                    let (across, dy, ax) = row.along[i];
                    for (l, offsets) in l[..lanes].chunks_exact_mut(LANE_GROUP).zip(LANE_OFFSETS.chunks_exact(LANE_GROUP)) {
                        for (l, lane) in l.iter_mut().zip(offsets) {
                            let px = centre + lane;
                            *l = ((across - dy * (px - ax)) * inv_area) as f32;
                        }
                    }
                }
            }
            _ => {
                for (i, l) in l.iter_mut().enumerate() {
                    for (j, l) in l[..n].iter_mut().enumerate() {
                        *l = ((e[i] + step[i] * j as i64) as f64 / self.area as f64) as f32;
                    }
                }
            }
        }
        let (z, w) = (self.z, self.inv_w);
        for group in (0..lanes).step_by(LANE_GROUP) {
            for j in group..group + LANE_GROUP {
                let l = [l[0][j], l[1][j], l[2][j]];
                batch.depth[j] = l[0] * z[0] + l[1] * z[1] + l[2] * z[2];
                if BARY {
                    let q = [l[0] * w[0], l[1] * w[1], l[2] * w[2]];
                    let norm = 1.0 / (q[0] + q[1] + q[2]);
                    let m = q.map(|v| v * norm);
                    // An unclipped triangle's vertices are its own: the weights are the barycentrics.
                    for k in 0..3 {
                        batch.bary[k][j] = if identity { m[k] + 0.0 } else { m[0] * self.bary[0][k] + m[1] * self.bary[1][k] + m[2] * self.bary[2][k] };
                    }
                }
            }
        }
    }
}

/// The covered pixels `first..=last` of one row of a triangle, and what their weights come from.
struct RowSpan<const BARY: bool> {
    first: i64,
    last: i64,
    /// Edge values at `first`, changing by `step` per pixel; the top-left rule's bias.
    e_first: [i64; 3],
    step: [i64; 3],
    bias: [i64; 3],
    row: Option<RowWeights>,
    identity: bool,
}

impl<const BARY: bool> RowSpan<BARY> {
    fn edges_at(&self, x: i64) -> [i64; 3] {
        [0, 1, 2].map(|i| self.e_first[i] + self.step[i] * (x - self.first))
    }

    /// The span in batches: weights, depth and barycentrics of a batch in loops over arrays,
    /// which vectorise, then `f(x, batch, n)` for its `n` pixels from `x` on.
    #[inline(always)]
    fn batches(&self, triangle: &SetupTriangle, batch: &mut SpanBatch, mut f: impl FnMut(u32, &SpanBatch, usize)) {
        let mut x = self.first;
        while x <= self.last {
            let n = ((self.last - x + 1) as usize).min(SPAN_BATCH);
            let e = self.edges_at(x);
            debug_assert!((0..n as i64).all(|j| (0..3).all(|i| e[i] + self.step[i] * j + self.bias[i] >= 0)), "span pixel outside the triangle");
            triangle.span_batch::<BARY>(&self.row, x, n, e, self.step, self.identity, batch);
            f(x as u32, batch, n);
            x += n as i64;
        }
    }
}

/// Covered pixels from a position on, as [`SetupTriangle::scan_nearer`] hands them over.
pub enum Stretch<'a> {
    /// This many, every one nearer than the bound.
    Nearer(usize),
    /// As many as there are depths, each pixel's.
    Depths(&'a [f32]),
}

/// How much nearer than the bound both ends of a row must be for [`SetupTriangle::scan_nearer`]
/// to take its pixels as nearer without their depths: many times the rounding of a depth.
const NEARER_MARGIN: f32 = 1e-5;

/// Pixels of a span computed together.
pub const SPAN_BATCH: usize = 32;

/// Lanes computed together inside a batch: eight f32s, one AVX register.
const LANE_GROUP: usize = 8;

/// 0, 1, 2, … : the offset of each pixel of a batch from its first.
const LANE_OFFSETS: [f64; SPAN_BATCH] = {
    let mut lanes = [0.0; SPAN_BATCH];
    let mut j = 0;
    while j < SPAN_BATCH {
        lanes[j] = j as f64;
        j += 1;
    }
    lanes
};

/// Depth and barycentrics of up to [`SPAN_BATCH`] pixels of a span, a lane per pixel.
pub struct SpanBatch {
    /// NDC depth in [0, 1].
    pub depth: [f32; SPAN_BATCH],
    /// Perspective-correct barycentric weights of the original triangle's three vertices.
    pub bary: [[f32; SPAN_BATCH]; 3],
}

impl Default for SpanBatch {
    fn default() -> Self {
        SpanBatch { depth: [0.0; SPAN_BATCH], bary: [[0.0; SPAN_BATCH]; 3] }
    }
}

/// Vulkan's standard 4× sample locations, in 1/256 pixel from the pixel's top-left corner:
/// (0.375, 0.125), (0.875, 0.375), (0.125, 0.625), (0.625, 0.875).
pub const STANDARD_4X: [[i64; 2]; 4] = [[96, 32], [224, 96], [32, 160], [160, 224]];

/// One pixel of a multisampled triangle: which samples it covers, the depth at each, and the
/// attributes at the pixel centre (evaluated once per pixel, as MSAA shades).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MultiFragment {
    pub x: u32,
    pub y: u32,
    /// Bit i set: sample i is covered.
    pub mask: u8,
    pub depth: [f32; 4],
    /// Perspective-correct barycentrics at the pixel centre (may lie outside the triangle).
    pub bary: [f32; 3],
    pub front_facing: bool,
}

impl SetupTriangle {
    /// Like `scan` with four samples per pixel at `samples` (see [`STANDARD_4X`]).
    pub fn scan_multisample(&self, rect: [u32; 4], samples: &[[i64; 2]; 4], mut f: impl FnMut(MultiFragment)) {
        let x0 = self.bounds[0].max(rect[0]);
        let y0 = self.bounds[1].max(rect[1]);
        let x1 = self.bounds[2].min(rect[2]);
        let y1 = self.bounds[3].min(rect[3]);
        let bias = self.top_left.map(|tl| if tl { 0 } else { -1 });
        let edge = |i: usize, p: [i64; 2]| {
            let a = self.p[(i + 1) % 3];
            cross(sub(self.p[(i + 2) % 3], a), [p[0] - a[0], p[1] - a[1]])
        };
        for y in y0..y1 {
            for x in x0..x1 {
                let corner = [(x as i64) << SUBPIXEL_BITS, (y as i64) << SUBPIXEL_BITS];
                let (mut mask, mut depth) = (0u8, [1.0f32; 4]);
                for (s, off) in samples.iter().enumerate() {
                    let p = [corner[0] + off[0], corner[1] + off[1]];
                    let e = [edge(0, p), edge(1, p), edge(2, p)];
                    if (0..3).all(|i| e[i] + bias[i] >= 0) {
                        mask |= 1 << s;
                        let l = self.weights([p[0] as f64 / ONE as f64, p[1] as f64 / ONE as f64], e);
                        depth[s] = l[0] * self.z[0] + l[1] * self.z[1] + l[2] * self.z[2];
                    }
                }
                if mask == 0 {
                    continue;
                }
                let c = [corner[0] + ONE / 2, corner[1] + ONE / 2];
                let l = self.weights([x as f64 + 0.5, y as f64 + 0.5], [edge(0, c), edge(1, c), edge(2, c)]);
                let q = [l[0] * self.inv_w[0], l[1] * self.inv_w[1], l[2] * self.inv_w[2]];
                let norm = 1.0 / (q[0] + q[1] + q[2]);
                let m = q.map(|v| v * norm);
                let bary = std::array::from_fn(|k| m[0] * self.bary[0][k] + m[1] * self.bary[1][k] + m[2] * self.bary[2][k]);
                f(MultiFragment { x, y, mask, depth, bary, front_facing: self.front_facing });
            }
        }
    }
}

/// The parts of [`SetupTriangle::weights`] that are constant along a row.
struct RowWeights {
    /// Per edge: (b − a).x · (y − a.y), and (b − a).y and a.x for the x part.
    along: [(f64, f64, f64); 3],
}

impl SetupTriangle {
    fn row_weights(&self, y: f64) -> Option<RowWeights> {
        self.exact.as_ref().map(|(v, _)| RowWeights {
            along: [0, 1, 2].map(|i| {
                let (a, b) = (v[(i + 1) % 3], v[(i + 2) % 3]);
                ((b[0] - a[0]) * (y - a[1]), b[1] - a[1], a[0])
            }),
        })
    }

    /// Screen-space barycentric weights at pixel position `p` (pixels): from the unsnapped
    /// positions, or from the snapped edge values `e` when the exact triangle is degenerate.
    #[inline]
    fn weights(&self, p: [f64; 2], e: [i64; 3]) -> [f32; 3] {
        match &self.exact {
            Some((v, inv_area)) => [0, 1, 2].map(|i| {
                let (a, b) = (v[(i + 1) % 3], v[(i + 2) % 3]);
                (cross_f(sub_f(b, a), sub_f(p, a)) * inv_area) as f32
            }),
            None => e.map(|v| (v as f64 / self.area as f64) as f32),
        }
    }
}

/// ⌊a / b⌋ for b > 0, exactly (as `a.div_euclid(b)`), without a 64-bit integer division: those
/// take tens of cycles, and every row of every triangle needs two or three. For |a|, b < 2^52 the
/// f64 quotient (correctly rounded, so exact where the answer is an integer, and never past the
/// integers either side of it) truncated is the floor or one more, which one integer test
/// corrects (`f64::floor` is a libm call on x86-64's baseline). Edge values reach 2^52 only for
/// triangles reaching far into the guard band of an image over 5,000 pixels wide: those divide.
#[inline]
fn floor_div(a: i64, b: i64) -> i64 {
    const EXACT: u64 = 1 << 52;
    if a.unsigned_abs() >= EXACT || b.unsigned_abs() >= EXACT {
        return a.div_euclid(b);
    }
    let q = (a as f64 / b as f64) as i64;
    if q * b > a { q - 1 } else { q }
}

fn sub_f(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn cross_f(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn sub(a: [i64; 2], b: [i64; 2]) -> [i64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn cross(a: [i64; 2], b: [i64; 2]) -> i64 {
    a[0] * b[1] - a[1] * b[0]
}

/// A clipped triangle: 3 vertices plus at most one more per clipping plane.
#[derive(Clone, Copy)]
struct Polygon {
    items: [(DVec4, [f64; 3]); 9],
    len: usize,
}

impl Default for Polygon {
    fn default() -> Self {
        Polygon { items: [(DVec4::ZERO, [0.0; 3]); 9], len: 0 }
    }
}

impl Polygon {
    fn push(&mut self, v: (DVec4, [f64; 3])) {
        if self.len < self.items.len() {
            self.items[self.len] = v;
            self.len += 1;
        }
    }
}

/// Sutherland–Hodgman against `distance ≥ 0`, interpolating clip position and barycentrics.
fn clip_polygon(poly: &Polygon, distance: fn(DVec4) -> f64) -> Polygon {
    let mut out = Polygon::default();
    let n = poly.len;
    for i in 0..n {
        let (a, b) = (poly.items[i], poly.items[(i + 1) % n]);
        let (da, db) = (distance(a.0), distance(b.0));
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            let t = da / (da - db);
            let bary = std::array::from_fn(|k| a.1[k] + (b.1[k] - a.1[k]) * t);
            out.push((a.0 + (b.0 - a.0) * t, bary));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn covered(clip: [Vec4; 3], size: (u32, u32), cull: Cull) -> Vec<(u32, u32)> {
        let mut tris = Vec::new();
        setup(clip, size, FrontFace::Ccw, cull, &mut tris);
        let mut px = Vec::new();
        for t in &tris {
            t.scan([0, 0, size.0, size.1], |f| px.push((f.x, f.y)));
        }
        px.sort();
        px
    }

    #[test]
    fn floor_div_is_div_euclid() {
        // Exact multiples, one either side, and pseudo-random values up to the edge functions'
        // 2^48, with divisors from 1 to the largest steps (multiples of 256).
        let mut seed = 0x9e3779b97f4a7c15u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for _ in 0..200_000 {
            let b = (next() % (1 << 33)) as i64 + 1;
            let b = if next() % 2 == 0 { b } else { b % 4096 + 1 };
            let a = (next() % (1 << 48)) as i64 - (1 << 47);
            let q = a / b;
            for a in [a, q * b, q * b - 1, q * b + 1] {
                assert_eq!(floor_div(a, b), a.div_euclid(b), "{a} / {b}");
            }
        }
        // Either side of 2^52, where the f64 quotient stops being enough.
        for a in [(1i64 << 52) - 1, 1 << 52, -(1 << 52) + 1, -(1 << 52), i64::MAX / 2, i64::MIN / 2] {
            for b in [1, 3, 255 * 256, (1 << 33) + 1] {
                assert_eq!(floor_div(a, b), a.div_euclid(b), "{a} / {b}");
            }
        }
    }

    fn ndc(x: f32, y: f32) -> Vec4 {
        Vec4::new(x, y, 0.5, 1.0)
    }

    #[test]
    fn two_triangles_sharing_an_edge_cover_each_pixel_once() {
        // A full-screen quad split on its diagonal: every pixel exactly once (top-left rule).
        let (a, b, c, d) = (ndc(-1.0, 1.0), ndc(1.0, 1.0), ndc(1.0, -1.0), ndc(-1.0, -1.0));
        let mut all = covered([a, d, c], (8, 8), Cull::None);
        all.extend(covered([a, c, b], (8, 8), Cull::None));
        all.sort();
        let want: Vec<(u32, u32)> = (0..8).flat_map(|x| (0..8).map(move |y| (x, y))).collect();
        assert_eq!(all, want);
    }

    #[test]
    fn centres_on_edges_follow_the_top_left_rule() {
        // Axis-aligned square from pixel 2.5 to 5.5 in x and y of an 8×8 image: its edges pass
        // through pixel centres. Left and top edges include them; right and bottom do not.
        let to_ndc = |sx: f32, sy: f32| ndc(sx / 4.0 - 1.0, 1.0 - sy / 4.0);
        let (a, b, c, d) = (to_ndc(2.5, 2.5), to_ndc(5.5, 2.5), to_ndc(5.5, 5.5), to_ndc(2.5, 5.5));
        let mut px = covered([a, d, c], (8, 8), Cull::None);
        px.extend(covered([a, c, b], (8, 8), Cull::None));
        px.sort();
        let want: Vec<(u32, u32)> = (2..5).flat_map(|x| (2..5).map(move |y| (x, y))).collect();
        assert_eq!(px, want);
    }

    #[test]
    fn multisampling_covers_partial_pixels_and_agrees_on_full_ones() {
        // A half-plane edge through the middle of column 4 (x = 4.5): column 4 is half covered.
        let to_ndc = |sx: f32, sy: f32| ndc(sx / 4.0 - 1.0, 1.0 - sy / 4.0);
        let (a, b, c, d) = (to_ndc(0.0, 0.0), to_ndc(4.5, 0.0), to_ndc(4.5, 8.0), to_ndc(0.0, 8.0));
        let mut tris = Vec::new();
        setup([a, d, c], (8, 8), FrontFace::Ccw, Cull::None, &mut tris);
        setup([a, c, b], (8, 8), FrontFace::Ccw, Cull::None, &mut tris);
        let mut masks = std::collections::HashMap::new();
        for t in &tris {
            t.scan_multisample([0, 0, 8, 8], &STANDARD_4X, |f| *masks.entry((f.x, f.y)).or_insert(0u8) |= f.mask);
        }
        for y in 0..8 {
            for x in 0..4 {
                assert_eq!(masks.get(&(x, y)), Some(&0b1111), "({x}, {y}) fully covered");
            }
            // Column 4 spans 4.0..5.0: samples at x + 0.375 and x + 0.125 are covered, 0.875 and 0.625 not.
            assert_eq!(masks.get(&(4, y)), Some(&0b0101), "row {y}");
            assert_eq!(masks.get(&(5, y)), None);
        }
    }

    #[test]
    fn span_batches_give_each_pixel_the_bits_of_its_own_weights() {
        // The batched span (AVX2 where the CPU has it) against `weights` evaluated pixel by
        // pixel, as the rasteriser computed them before: depth and barycentrics bit for bit,
        // over triangles of every size, spans longer than a batch, clipped ones among them.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 40) as f32 / (1u64 << 24) as f32
        };
        let size = (97, 53);
        let mut fragments = 0;
        for _ in 0..200 {
            let clip = [0, 1, 2].map(|_| Vec4::new(next() * 3.0 - 1.5, next() * 3.0 - 1.5, next() * 1.4 - 0.2, 0.5 + next()));
            let mut tris = Vec::new();
            setup(clip, size, FrontFace::Ccw, Cull::None, &mut tris);
            for t in &tris {
                t.scan([0, 0, size.0, size.1], |f| {
                    fragments += 1;
                    let p = [((f.x as i64) << SUBPIXEL_BITS) + ONE / 2, ((f.y as i64) << SUBPIXEL_BITS) + ONE / 2];
                    let e = [0, 1, 2].map(|i| {
                        let a = t.p[(i + 1) % 3];
                        cross(sub(t.p[(i + 2) % 3], a), [p[0] - a[0], p[1] - a[1]])
                    });
                    let l = t.weights([f.x as f64 + 0.5, f.y as f64 + 0.5], e);
                    let depth = l[0] * t.z[0] + l[1] * t.z[1] + l[2] * t.z[2];
                    let q = [l[0] * t.inv_w[0], l[1] * t.inv_w[1], l[2] * t.inv_w[2]];
                    let norm = 1.0 / (q[0] + q[1] + q[2]);
                    let m = q.map(|v| v * norm);
                    let bary: [f32; 3] = std::array::from_fn(|k| m[0] * t.bary[0][k] + m[1] * t.bary[1][k] + m[2] * t.bary[2][k]);
                    assert_eq!(f.depth.to_bits(), depth.to_bits(), "depth at ({}, {})", f.x, f.y);
                    // An unclipped triangle's barycentrics are m itself (+0.0 makes −0 into 0).
                    for k in 0..3 {
                        assert!(f.bary[k].to_bits() == bary[k].to_bits() || f.bary[k].to_bits() == (m[k] + 0.0).to_bits(), "barycentric {k} at ({}, {}): {:?} against {bary:?}", f.x, f.y, f.bary);
                    }
                });
                // Depth alone: the same pixels, in the same order, with the same bits.
                let mut full = Vec::new();
                t.scan([0, 0, size.0, size.1], |f| full.push((f.x, f.y, f.depth.to_bits())));
                let mut depth_only = Vec::new();
                t.scan_depth([0, 0, size.0, size.1], |x, y, depths| depth_only.extend(depths.iter().enumerate().map(|(j, d)| (x + j as u32, y, d.to_bits()))));
                assert_eq!(depth_only, full);
            }
        }
        assert!(fragments > 10_000, "{fragments} fragments");
    }

    #[test]
    fn back_faces_are_culled_and_front_faces_kept() {
        let ccw = [ndc(-1.0, -1.0), ndc(1.0, -1.0), ndc(0.0, 1.0)];
        let cw = [ccw[0], ccw[2], ccw[1]];
        assert!(!covered(ccw, (8, 8), Cull::Back).is_empty());
        assert!(covered(cw, (8, 8), Cull::Back).is_empty());
        assert_eq!(covered(cw, (8, 8), Cull::None), covered(ccw, (8, 8), Cull::None));
        // With clockwise front faces (a view through a mirror) the roles swap.
        let facing = |clip, front, cull| {
            let mut tris = Vec::new();
            setup(clip, (8, 8), front, cull, &mut tris);
            tris.iter().map(|t| t.front_facing).collect::<Vec<_>>()
        };
        assert_eq!(facing(cw, FrontFace::Cw, Cull::Back), [true]);
        assert!(facing(ccw, FrontFace::Cw, Cull::Back).is_empty());
        assert_eq!(facing(ccw, FrontFace::Cw, Cull::None), [false]);
        assert_eq!(facing(ccw, FrontFace::Ccw, Cull::None), [true]);
    }

    #[test]
    fn near_plane_clipping_keeps_the_visible_part_and_perspective_weights_sum_to_one() {
        // One vertex behind the near plane (z < 0): the rest still renders, weights stay sane.
        let tri = [Vec4::new(-1.0, -1.0, 0.5, 1.0), Vec4::new(1.0, -1.0, 0.5, 1.0), Vec4::new(0.0, 1.0, -1.0, 0.5)];
        let mut tris = Vec::new();
        setup(tri, (16, 16), FrontFace::Ccw, Cull::None, &mut tris);
        assert!(!tris.is_empty());
        let mut n = 0;
        for t in &tris {
            t.scan([0, 0, 16, 16], |f| {
                n += 1;
                assert!((f.bary.iter().sum::<f32>() - 1.0).abs() < 1e-5);
                assert!(f.bary.iter().all(|b| *b >= -1e-5 && b.is_finite()));
                assert!((0.0..=1.0).contains(&f.depth));
            });
        }
        assert!(n > 0);
    }

    #[test]
    fn degenerate_and_non_finite_triangles_cover_nothing() {
        assert!(covered([ndc(0.0, 0.0), ndc(0.5, 0.5), ndc(1.0, 1.0)], (8, 8), Cull::None).is_empty());
        assert!(covered([ndc(f32::NAN, 0.0), ndc(0.5, 0.5), ndc(1.0, 0.0)], (8, 8), Cull::None).is_empty());
        // Far beyond the viewport: clipped to the guard band, covers the whole image.
        let big = [Vec4::new(-1e6, -1e6, 0.5, 1.0), Vec4::new(1e6, -1e6, 0.5, 1.0), Vec4::new(0.0, 1e6, 0.5, 1.0)];
        assert_eq!(covered(big, (8, 8), Cull::None).len(), 64);
        // Absurd magnitudes: no overflow, no panic, fragments inside the image.
        let absurd = [Vec4::new(-1e30, -1e30, 0.5, 1.0), Vec4::new(1e30, -1e30, 0.5, 1.0), Vec4::new(0.0, 3e38, 0.5, 1e-30)];
        assert!(covered(absurd, (8, 8), Cull::None).iter().all(|&(x, y)| x < 8 && y < 8));
    }

    #[test]
    fn scan_nearer_hands_over_the_pixels_of_scan_depth_and_leaves_out_only_depths_nearer_than_the_bound() {
        let size = (64, 48);
        // Steep in depth (NDC 0.2 to 0.99 across the triangle), so some rows reach past the bound.
        let clips = [
            [Vec4::new(-0.9, -0.8, 0.2, 1.0), Vec4::new(0.95, -0.6, 0.99, 1.0), Vec4::new(0.1, 0.9, 0.6, 1.0)],
            [Vec4::new(-1.2, -0.7, 0.5, 2.0), Vec4::new(1.5, -0.2, 1.9, 2.0), Vec4::new(-0.3, 1.4, 0.4, 1.0)],
        ];
        for clip in clips {
            let mut tris = Vec::new();
            setup(clip, size, FrontFace::Ccw, Cull::None, &mut tris);
            assert!(!tris.is_empty());
            for t in &tris {
                let rect = [0, 0, size.0, size.1];
                let mut every = std::collections::BTreeMap::new();
                t.scan_depth(rect, |x, y, depths| every.extend(depths.iter().enumerate().map(|(j, d)| ((y, x + j as u32), d.to_bits()))));
                for bound in [0.5, 0.8, 1.0] {
                    let (mut seen, mut whole) = (std::collections::BTreeMap::new(), 0);
                    t.scan_nearer(rect, bound, |x, y, stretch| match stretch {
                        Stretch::Nearer(n) => {
                            for j in 0..n as u32 {
                                let d = f32::from_bits(every[&(y, x + j)]);
                                assert!(d < bound, "({}, {y}) at depth {d} handed over as nearer than {bound}", x + j);
                                seen.insert((y, x + j), every[&(y, x + j)]);
                            }
                            whole += 1;
                        }
                        Stretch::Depths(depths) => seen.extend(depths.iter().enumerate().map(|(j, d)| ((y, x + j as u32), d.to_bits()))),
                    });
                    assert_eq!(seen, every, "bound {bound}: the same pixels, and the same depths where computed");
                    if bound == 1.0 {
                        assert!(whole > 0, "some rows are wholly nearer than 1");
                    }
                }
            }
        }
    }
}
