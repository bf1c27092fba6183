//! The subframe context: what varies from one subframe of an accumulation to the next.

use glam::Vec2;

/// Which parts of the subframe context a node reads (a small bit set).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct ContextDims(u8);

impl ContextDims {
    pub const NONE: ContextDims = ContextDims(0);
    /// Sub-pixel jitter (anti-aliasing).
    pub const JITTER: ContextDims = ContextDims(1);
    /// Lens sample (depth of field).
    pub const LENS: ContextDims = ContextDims(2);
    /// Shutter time (motion blur).
    pub const TIME: ContextDims = ContextDims(4);
    /// Image-space offset with a kernel weight (filtering by accumulation).
    pub const OFFSET: ContextDims = ContextDims(8);
    pub const ALL: ContextDims = ContextDims(15);

    pub fn union(self, other: ContextDims) -> ContextDims {
        ContextDims(self.0 | other.0)
    }
    pub fn minus(self, other: ContextDims) -> ContextDims {
        ContextDims(self.0 & !other.0)
    }
    pub fn intersects(self, other: ContextDims) -> bool {
        self.0 & other.0 != 0
    }
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
    pub fn names(self) -> Vec<&'static str> {
        [(Self::JITTER, "jitter"), (Self::LENS, "lens"), (Self::TIME, "time"), (Self::OFFSET, "offset")]
            .into_iter()
            .filter(|(d, _)| self.intersects(*d))
            .map(|(_, n)| n)
            .collect()
    }
}

/// The values of one subframe. The default is the centre sample at time 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubframeContext {
    /// Where in each pixel to sample, in pixels from its centre (y down the image), usually
    /// in [−0.5, 0.5]²: the jitter of 4 subframes at MSAA's sample positions is MSAA's pattern.
    pub jitter: Vec2,
    /// Point on the unit lens disk.
    pub lens: Vec2,
    /// Time within the shutter interval.
    pub time: f32,
    /// Image-space offset in pixels, for filtering.
    pub offset: Vec2,
    /// The subframe's weight in its accumulation.
    pub weight: f32,
}

impl Default for SubframeContext {
    fn default() -> Self {
        Self { jitter: Vec2::ZERO, lens: Vec2::ZERO, time: 0.0, offset: Vec2::ZERO, weight: 1.0 }
    }
}
