//! An accumulating forward pass that shades only the pixels its objects can reach.
//!
//! A fused forward pass that takes its driver's subframes in writes the buffer's next state from
//! the current one at every pixel, the empty ones too: with ping-pong states, a pixel left out
//! would keep the state before last. Where the chain's value of an empty pixel is the same at
//! every pixel (it never reads the pixel it is given, naga's analysis) and the pass writes
//! nothing but the buffer, every pixel no object has ever covered holds one and the same state.
//! So the pass keeps that state in one texel per state ([`BoundedAccumulation::elsewhere`]) and
//! the true buffer only inside `region`: the hull of the pixels the objects could cover in every
//! subframe so far ([`GpuNode::forward_bounds`](crate::GpuNode::forward_bounds)), which only
//! grows. Each subframe the objects' and the background's fragments read the state at their
//! pixel from the texture inside the last region and from the texel outside it
//! (`fused_state_at`); the background is drawn inside the new region only, and the same chain
//! drawn into one texel gives the texel's next state. After the last subframe the texel's state
//! is drawn outside the region, so the buffer the driver reads is whole, in the bits drawing every
//! pixel would have given: the same shader, the same uniforms and state, at every pixel.

use crate::{GpuContext, RenderPipelineDesc, texture_load_entry};
use mirage_core::PixelFormat;
use mirage_graph::NodeError;
use std::num::NonZeroU64;
use std::sync::Mutex;

/// Pixels `[x0, x1) × [y0, y1)` of an image (y down).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PixelRect {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl PixelRect {
    pub const EMPTY: Self = Self { x0: 0, y0: 0, x1: 0, y1: 0 };

    /// Every pixel of a `size` image.
    pub fn all((w, h): (u32, u32)) -> Self {
        Self { x0: 0, y0: 0, x1: w, y1: h }
    }

    pub fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }

    /// The smallest rectangle holding both.
    pub fn hull(self, other: Self) -> Self {
        match (self.is_empty(), other.is_empty()) {
            (true, _) => other,
            (_, true) => self,
            _ => Self { x0: self.x0.min(other.x0), y0: self.y0.min(other.y0), x1: self.x1.max(other.x1), y1: self.y1.max(other.y1) },
        }
    }

    /// The part inside a `size` image.
    pub fn within(self, (w, h): (u32, u32)) -> Self {
        Self { x0: self.x0.min(w), y0: self.y0.min(h), x1: self.x1.min(w), y1: self.y1.min(h) }
    }

    /// The pixels of a `size` image outside this rectangle, as at most four rectangles.
    fn outside(self, size: (u32, u32)) -> Vec<Self> {
        let (w, h) = size;
        let r = self.within(size);
        if r.is_empty() {
            return vec![Self::all(size)];
        }
        [
            Self { x0: 0, y0: 0, x1: w, y1: r.y0 },
            Self { x0: 0, y0: r.y1, x1: w, y1: h },
            Self { x0: 0, y0: r.y0, x1: r.x0, y1: r.y1 },
            Self { x0: r.x1, y0: r.y0, x1: w, y1: r.y1 },
        ]
        .into_iter()
        .filter(|s| !s.is_empty())
        .collect()
    }

    /// As `fused_state_region` holds it.
    fn uniform_bytes(self) -> [u8; 16] {
        bytemuck::cast([self.x0, self.y0, self.x1, self.y1])
    }

    /// Restricts `rpass`'s drawing to this rectangle (not empty).
    pub fn scissor(&self, rpass: &mut wgpu::RenderPass<'_>) {
        rpass.set_scissor_rect(self.x0, self.y0, self.x1 - self.x0, self.y1 - self.y0);
    }
}

/// The accumulation's group's bindings 2 and 3 in a bounded pass's WGSL (in `group`), and
/// `fused_state_at`: the state at a pixel, from the texture inside the region, from the texel
/// outside it.
pub(crate) fn state_at_wgsl(group: u32) -> String {
    format!(
        "@group({group}) @binding(2) var<uniform> fused_state_region: vec4<u32>;\n\
         @group({group}) @binding(3) var fused_state_elsewhere: texture_2d<f32>;\n\
         fn fused_state_at(px: vec2<i32>) -> vec4<f32> {{\n\
         \x20   let p = vec2<u32>(px);\n\
         \x20   if all(p >= fused_state_region.xy) && all(p < fused_state_region.zw) {{\n\
         \x20       return textureLoad(fused_accumulation_state, px, 0);\n\
         \x20   }}\n\
         \x20   return textureLoad(fused_state_elsewhere, vec2<i32>(0, 0), 0);\n\
         }}\n"
    )
}

pub(crate) fn state_at_entries() -> [wgpu::BindGroupLayoutEntry; 2] {
    [
        wgpu::BindGroupLayoutEntry {
            binding: 2,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: NonZeroU64::new(16) },
            count: None,
        },
        texture_load_entry(3),
    ]
}

const FILL_WGSL: &str = "@group(0) @binding(0) var fill_texel: texture_2d<f32>;\n\
@fragment\nfn fs_fill_elsewhere() -> @location(0) vec4<f32> {\n    return textureLoad(fill_texel, vec2<i32>(0, 0), 0);\n}\n";

/// The background chain of a bounded pass drawn into one texel: its pipeline, its chain's group
/// and, per state written, its accumulation group (reading the other texel, an empty region).
pub(crate) struct TexelPass {
    pub pipeline: wgpu::RenderPipeline,
    pub chain: wgpu::BindGroup,
    pub groups: [wgpu::BindGroup; 2],
}

/// The state of a bounded pass (see the module docs) beside its pipelines.
pub(crate) struct BoundedAccumulation {
    size: (u32, u32),
    /// The pixels where the state written last holds the buffer; everywhere else it holds the
    /// state of `elsewhere` written last. It only grows (over frames too).
    region: Mutex<PixelRect>,
    /// The region the pass's pipelines read the state inside (the last one); an empty one for
    /// the texel pipeline.
    region_uniform: wgpu::Buffer,
    nowhere: wgpu::Buffer,
    /// Per state, the state of every pixel outside the region, in one texel.
    elsewhere: [wgpu::TextureView; 2],
    /// Draws a texel of `elsewhere` at every pixel of a state outside the region.
    fill: wgpu::RenderPipeline,
    fill_groups: [wgpu::BindGroup; 2],
}

impl BoundedAccumulation {
    /// The texels, uniforms and fill of a bounded pass over `size` whose buffer is of `format`.
    pub fn new(gpu: &GpuContext, label: &str, size: (u32, u32), format: PixelFormat) -> Result<Self, NodeError> {
        // Textures start as zeros, as the buffer's states do: each pixel's state is the texel's.
        let elsewhere = [0, 1].map(|i| gpu.render_texture(&format!("{label} state elsewhere {i}"), (1, 1), format));
        let uniform_usage = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
        let region_uniform = gpu.upload_buffer(&format!("{label} state region"), uniform_usage, &PixelRect::EMPTY.uniform_bytes());
        let nowhere = gpu.upload_buffer(&format!("{label} no region"), wgpu::BufferUsages::UNIFORM, &PixelRect::EMPTY.uniform_bytes());
        let fill = gpu
            .pipelines()
            .render(
                &gpu.device,
                &format!("{label} state elsewhere"),
                &format!("{}\n{FILL_WGSL}", crate::COMMON_WGSL),
                &RenderPipelineDesc {
                    vertex_entry: "vs_fullscreen".into(),
                    fragment_entry: "fs_fill_elsewhere".into(),
                    vertex_buffers: Vec::new(),
                    bind_groups: vec![vec![texture_load_entry(0)]],
                    targets: vec![Some(format)],
                    blends: Vec::new(),
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil: None,
                    overrides: Default::default(),
                },
            )
            .map_err(|e| NodeError::internal(label, format!("cannot build the pipeline that fills the buffer: {e}")))?;
        let fill_groups = [0, 1].map(|i| {
            gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &fill.bind_group_layouts[0],
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&elsewhere[i]) }],
            })
        });
        Ok(Self { size, region: Mutex::new(PixelRect::EMPTY), region_uniform, nowhere, elsewhere, fill: fill.pipeline, fill_groups })
    }

    /// Bindings 2 and 3 of the accumulation group that writes state `written`, in the pass's
    /// pipelines or (`texel`) in its texel pipeline.
    pub fn entries(&self, written: usize, texel: bool) -> [wgpu::BindGroupEntry<'_>; 2] {
        let region = if texel { &self.nowhere } else { &self.region_uniform };
        [
            wgpu::BindGroupEntry { binding: 2, resource: region.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&self.elsewhere[1 - written]) },
        ]
    }

    /// The texel the texel pipeline reads as its state where it writes `written` (its region is
    /// empty, so it reads only binding 3; binding 1 must hold a texture too).
    pub fn texel_state(&self, written: usize) -> &wgpu::TextureView {
        &self.elsewhere[1 - written]
    }

    fn region(&self) -> PixelRect {
        *self.region.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Before the pass of a subframe whose objects can cover `bounds` (`None`: any pixel): sets
    /// the region the pass reads inside and returns the one it draws its background inside.
    pub fn begin_subframe(&self, queue: &wgpu::Queue, bounds: Option<PixelRect>) -> PixelRect {
        let last = self.region();
        queue.write_buffer(&self.region_uniform, 0, &last.uniform_bytes());
        last.hull(bounds.unwrap_or(PixelRect::all(self.size)).within(self.size))
    }

    /// After the pass: the texel's next state (`written`), and the region grown to `drawn`.
    pub fn end_subframe(&self, encoder: &mut wgpu::CommandEncoder, texel: &TexelPass, written: usize, drawn: PixelRect) {
        crate::draw_fullscreen(encoder, "mirage bounded accumulation texel", &texel.pipeline, &[&texel.chain, &texel.groups[written]], &[&self.elsewhere[written]]);
        *self.region.lock().unwrap_or_else(|e| e.into_inner()) = drawn;
    }

    /// After the last subframe: the texel's state at every pixel of `state` (the one written
    /// last, `written`) outside the region.
    pub fn fill_outside(&self, encoder: &mut wgpu::CommandEncoder, written: usize, state: &wgpu::TextureView) {
        let strips = self.region().outside(self.size);
        if strips.is_empty() {
            return;
        }
        let mut rpass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("mirage bounded accumulation fill"),
            // Inside the region the state is kept.
            color_attachments: &crate::overwritten_attachments(&[state]),
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        rpass.set_pipeline(&self.fill);
        rpass.set_bind_group(0, &self.fill_groups[written], &[]);
        for strip in strips {
            strip.scissor(&mut rpass);
            rpass.draw(0..3, 0..1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::PixelRect;

    #[test]
    fn the_strips_outside_a_rect_cover_every_other_pixel_once() {
        let size = (7, 5);
        for r in [PixelRect { x0: 2, y0: 1, x1: 5, y1: 4 }, PixelRect { x0: 0, y0: 0, x1: 7, y1: 2 }, PixelRect::EMPTY, PixelRect::all(size), PixelRect { x0: 3, y0: 2, x1: 9, y1: 9 }] {
            let strips = r.outside(size);
            for y in 0..size.1 {
                for x in 0..size.0 {
                    let inside = |s: &PixelRect| x >= s.x0 && x < s.x1 && y >= s.y0 && y < s.y1;
                    let count = strips.iter().filter(|s| inside(s)).count();
                    assert_eq!(count, usize::from(!inside(&r)), "pixel ({x}, {y}) outside {r:?}: {strips:?}");
                }
            }
        }
    }

    #[test]
    fn a_hull_holds_both_and_ignores_empty_rects() {
        let a = PixelRect { x0: 1, y0: 2, x1: 3, y1: 4 };
        let b = PixelRect { x0: 5, y0: 0, x1: 6, y1: 3 };
        assert_eq!(a.hull(b), PixelRect { x0: 1, y0: 0, x1: 6, y1: 4 });
        assert_eq!(PixelRect::EMPTY.hull(b), b);
        assert_eq!(a.hull(PixelRect { x0: 9, y0: 9, x1: 9, y1: 12 }), a);
    }
}
