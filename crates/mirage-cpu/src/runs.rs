//! Runs of equal pixels in a row of a fused pass: where a raster's outputs are the same across a
//! stretch of a row (the pixels no object covers; an object shaded with constants) and no kernel
//! of the chain reads where a pixel is, the chain computes the stretch's first pixel and copies
//! it to the rest. The kernels are functions of their inputs' bits, so the copies are the bits
//! they would have computed.

use crate::Held;
use mirage_core::Rgba;

/// The shortest stretch computed once: shorter ones cost more to copy around than to compute.
const MIN_RUN: usize = 16;
/// Segments per row at most; the rest of a row past them is one varying segment.
const MAX_SEGMENTS: usize = 64;

/// A stretch `start..end` of a row: `uniform` where every pixel of it has the same inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Segment {
    pub start: usize,
    pub end: usize,
    pub uniform: bool,
}

impl Segment {
    /// The pixels a kernel computes: the first of a uniform stretch, or all of a varying one.
    pub fn computed(&self) -> std::ops::Range<usize> {
        self.start..if self.uniform { self.start + 1 } else { self.end }
    }
}

/// A row's segments, in order, covering it; on the stack (a row allocates nothing).
pub(crate) struct Segments {
    items: [Segment; MAX_SEGMENTS],
    len: usize,
}

impl Segments {
    fn empty() -> Self {
        Segments { items: [Segment::default(); MAX_SEGMENTS], len: 0 }
    }

    /// One varying segment over a row of `len` pixels.
    pub fn whole(len: usize) -> Self {
        let mut s = Self::empty();
        s.push(Segment { start: 0, end: len, uniform: false });
        s
    }

    /// The segments of a row of `len` pixels whose values are `rows[i][x]`: stretches equal bit
    /// for bit in every row are uniform, the rest varying. With `drawn` (columns `[x0, x1)`), the
    /// pixels outside it are known to be equal (a raster's band cleared there and drawn only
    /// inside) and are not compared. Found by comparing pixels [`MIN_RUN`] apart, so that a
    /// varying row costs one comparison per `MIN_RUN` pixels: every stretch of at least
    /// 2·`MIN_RUN` pixels is found (it holds two such pixels), some shorter ones are not (and are
    /// computed pixel by pixel).
    pub fn of(rows: &[&[Rgba]], len: usize, drawn: Option<[usize; 2]>) -> Self {
        if rows.iter().any(|r| r.len() < len) {
            return Self::whole(len);
        }
        let mut s = Self::empty();
        let [from, to] = drawn.map_or([0, len], |[x0, x1]| [x0.min(len), x1.clamp(x0.min(len), len)]);
        if from > 0 {
            s.push(Segment { start: 0, end: from, uniform: true });
        }
        s.scan(rows, from, to);
        if to < len {
            s.push(Segment { start: to, end: len, uniform: true });
        }
        s
    }

    /// The segments of columns `from..to` of the rows (see [`of`](Self::of)).
    fn scan(&mut self, rows: &[&[Rgba]], from: usize, to: usize) {
        let rows = Held::collect(rows.iter().map(|r| bytemuck::cast_slice::<Rgba, [u32; 4]>(&r[..to])));
        let same = |a: usize, b: usize| rows.iter().all(|r| r[a] == r[b]);
        // Where the stretch equal to pixel `x` ends in every row.
        let common_end = |x: usize, limit: usize| rows.iter().fold(limit, |end, r| stretch_end(r, x, end));
        let (mut x, mut varying) = (from, from);
        while x + MIN_RUN < to {
            if !same(x, x + MIN_RUN) {
                x += MIN_RUN;
                continue;
            }
            let end = common_end(x, to);
            if end <= x + MIN_RUN {
                // Something between the two differs.
                x += MIN_RUN;
                continue;
            }
            let mut start = x;
            while start > varying && same(start - 1, x) {
                start -= 1;
            }
            if varying < start {
                self.push(Segment { start: varying, end: start, uniform: false });
            }
            self.push(Segment { start, end, uniform: true });
            varying = end;
            x = end;
        }
        if varying < to {
            self.push(Segment { start: varying, end: to, uniform: false });
        }
    }

    /// Appends `segment`; past the capacity the last segment grows to its end, varying.
    fn push(&mut self, segment: Segment) {
        if self.len == MAX_SEGMENTS {
            let last = &mut self.items[MAX_SEGMENTS - 1];
            last.end = segment.end;
            last.uniform = false;
        } else {
            self.items[self.len] = segment;
            self.len += 1;
        }
    }

    pub fn iter(&self) -> impl Iterator<Item = &Segment> {
        self.items[..self.len].iter()
    }
}

/// Where the stretch of texels equal to `row[x]` (bit for bit) ends, looking no further than
/// `limit`: compared a block at a time against a block of copies (a `memcmp`), then one by one.
fn stretch_end(row: &[[u32; 4]], x: usize, limit: usize) -> usize {
    const BLOCK: usize = 32;
    let one_by_one = |mut end: usize, limit: usize| {
        while end < limit && row[end] == row[x] {
            end += 1;
        }
        end
    };
    // Most stretches that are not a row's background end soon: no block for those.
    let end = one_by_one(x + 1, limit.min(x + MIN_RUN));
    if end < x + MIN_RUN {
        return end;
    }
    let copies = [row[x]; BLOCK];
    let mut end = end;
    while end + BLOCK <= limit && row[end..end + BLOCK] == copies {
        end += BLOCK;
    }
    one_by_one(end, limit)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn segments(rows: &[&[Rgba]], len: usize) -> Vec<(usize, usize, bool)> {
        Segments::of(rows, len, None).iter().map(|s| (s.start, s.end, s.uniform)).collect()
    }

    fn segments_drawn(rows: &[&[Rgba]], len: usize, drawn: [usize; 2]) -> Vec<(usize, usize, bool)> {
        Segments::of(rows, len, Some(drawn)).iter().map(|s| (s.start, s.end, s.uniform)).collect()
    }

    #[test]
    fn long_stretches_equal_in_every_row_are_uniform() {
        let (a, b) = ([0.0, 0.0, 0.0, 1.0], [0.5, 0.0, 0.0, 1.0]);
        // 20 of a, 5 varying, 30 of b, 3 of a.
        let mut row: Vec<Rgba> = vec![a; 20];
        row.extend((0..5).map(|i| [i as f32, 1.0, 0.0, 0.0]));
        row.extend(vec![b; 30]);
        row.extend(vec![a; 3]);
        assert_eq!(segments(&[&row], row.len()), [(0, 20, true), (20, 25, false), (25, 55, true), (55, 58, false)]);
        // A second row that differs inside the first stretch splits it.
        let mut other = vec![a; row.len()];
        other[10] = b;
        // Too short either side of it: with the varying pixels after, one varying segment.
        assert_eq!(segments(&[&row, &other], row.len()), [(0, 25, false), (25, 55, true), (55, 58, false)]);
    }

    #[test]
    fn columns_outside_the_drawn_ones_are_uniform_unseen() {
        // Outside [10, 50) the values differ, but the caller vouches that they do not: only the
        // drawn columns are compared.
        let row: Vec<Rgba> = (0..60).map(|x| if (10..50).contains(&x) { [1.0; 4] } else { [x as f32; 4] }).collect();
        assert_eq!(segments_drawn(&[&row], 60, [10, 50]), [(0, 10, true), (10, 50, true), (50, 60, true)]);
        // Nothing drawn: one uniform stretch; drawn past the row: clamped to it.
        assert_eq!(segments_drawn(&[&row], 60, [60, 0]), [(0, 60, true)]);
        assert_eq!(segments_drawn(&[&row], 60, [0, 100]), segments(&[&row], 60));
    }

    #[test]
    fn bits_decide_not_values() {
        // −0 and +0 are equal values but different bits; a NaN equals itself bit for bit.
        let mut row: Vec<Rgba> = vec![[f32::NAN; 4]; 40];
        row[20..].fill([-0.0; 4]);
        row[30..].fill([0.0; 4]);
        assert_eq!(segments(&[&row], 40), [(0, 20, true), (20, 40, false)]);
    }

    #[test]
    fn segments_cover_the_row_in_order_past_the_capacity() {
        // Alternating stretches of 2·MIN_RUN (each found): more than the capacity.
        let row: Vec<Rgba> = (0..MIN_RUN * 200).map(|x| [(x / (2 * MIN_RUN) % 2) as f32; 4]).collect();
        let s: Vec<Segment> = Segments::of(&[&row], row.len(), None).iter().copied().collect();
        assert_eq!(s.len(), MAX_SEGMENTS);
        assert_eq!(s[0].start, 0);
        assert_eq!(s.last().map(|l| (l.end, l.uniform)), Some((row.len(), false)));
        assert!(s.windows(2).all(|w| w[0].end == w[1].start));
        assert!(s[..MAX_SEGMENTS - 1].iter().enumerate().all(|(i, s)| s.uniform && s.start == i * 2 * MIN_RUN), "{s:?}");
        // Rows too short for the length: one varying segment.
        assert_eq!(segments(&[&row[..10]], 20), [(0, 20, false)]);
    }
}
