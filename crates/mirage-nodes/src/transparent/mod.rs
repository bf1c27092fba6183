//! `TransparentPass`: translucent objects blended over a background in the order a GPU's
//! pipeline draws them, or sorted back to front: the lecture's order-dependent blending.

mod cpu;
mod gpu;

#[cfg(test)]
pub(crate) use gpu::{resolve_shader, shader};

use crate::NodeKind;
use crate::composite::{BlendSettings, blend_params};
use crate::raster::{FrameSetup, RasterJob};
use crate::shade::{ShadeSettings, model_param};
use mirage_core::{ContextDims, PixelFormat};
use mirage_graph::param::{ParamError, Variants};
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Params, Plan, PortPattern, PortType, Step, VariantSpec};
use std::sync::Arc;

pub fn kind() -> NodeKind {
    let spec = NodeSpec::new(
        "TransparentPass",
        "Draws translucent objects over a colour and depth background as a GPU's pipeline does with blending on and depth writes off. Each fragment gets Raster's G-buffer values (its albedo premultiplied by base alpha × opacity, so translucency is 1 − opacity) shaded by `model` (Shade's formulas; alpha the albedo's), is depth-tested LESS against `depth` (an opaque Raster's; without it nothing occludes) without writing depth, and is blended onto the target by the blend equation (Blend's factors and operations; the default One, OneMinusSrcAlpha is src-over for premultiplied colour), the target's format rounding after every fragment: on Rgba8Unorm each blend's result is the 8-bit value. `order: Submission` draws the objects in the order `objects` lists them (default: every object whose material's opacity is below 1, in scene order), each mesh's triangles in mesh order, as a GPU draws them; `BackToFront` sorts the objects by the distance from the camera's position to the centre of their world-space bounding box at the subframe's time, farthest first (ties keep the list's order), within each object mesh order. Back faces are culled unless the material is double-sided. Blending is order dependent: a wrong order shows.",
    )
    .numbers("reads the scene (finite by validation) and its inputs: the background's NaN or ±∞ go through the blend equation (Blend's rules); an Rgba8Unorm target clamps to [0, 1] before each blend")
    .input("color", PortPattern::COLOR, "the background: the opaque scene, shaded")
    .optional_input("depth", PortPattern::Exactly(PortType::Depth), "the opaque scene's depth (a Raster's): fragments behind it are not drawn")
    .output("out", PortType::COLOR, OutputFormat::FromParam, "the background with the translucent objects blended in")
    .param(ParamSpec::string("camera", Some("main"), "the scene camera to draw with"))
    .param(ParamSpec::names("objects", "the objects to draw, in submission order; empty: every object whose material's opacity is below 1, in scene order"))
    .param(ParamSpec::choice(
        "order",
        "Submission",
        vec![
            VariantSpec::unit("Submission", "the objects as `objects` lists them, each mesh's triangles in order"),
            VariantSpec::unit("BackToFront", "the objects sorted by their bounding box centre's distance from the camera, farthest first"),
            VariantSpec::with(
                "DepthPeeling",
                "order independent: `layers` passes, each keeping per pixel the nearest fragment behind the one the pass before kept (NDC depth strictly greater, so of fragments at one depth only the first is kept) and in front of `depth`; then the layers blended back to front by the blend equation, rounded after each. With as many layers as the deepest pixel has fragments it is the per-pixel sorted blend; fewer lose the farthest",
                vec![ParamSpec::int("layers", 4, 1, 16, "layers peeled")],
            ),
            VariantSpec::unit(
                "Exact",
                "the reference: every fragment in front of `depth` kept in a per-pixel list, the lists sorted by NDC depth (ties in submission order) and blended back to front by the blend equation, rounded after each. CPU backend only (the GPU backend refuses it: use DepthPeeling with as many layers as the scene is deep)",
            ),
            VariantSpec::unit(
                "WeightedBlended",
                "order independent, approximate (McGuire and Bavoil 2013): every fragment in front of `depth` adds (c·w, α·w) to an accumulation (c its premultiplied colour, α its alpha, w = α · clamp(10 / (1e-5 + (z/5)² + (z/200)⁶), 1e-2, 3e3), their equation (7), z its eye depth) and multiplies a revealage r by 1 − α, in f32; the resolve is rgb = Σc·w / max(Σα·w, 1e-5) · (1 − r) + background.rgb · r, a = (1 − r) + background.a · r. The blend state is not used",
            ),
        ],
        "the order the objects are drawn and blended in, or an order-independent method",
    ))
    .param(model_param())
    .param(ParamSpec::pixel_format(PixelFormat::Rgba32Float, &[PixelFormat::Rgba32Float, PixelFormat::Rgba8Unorm]))
    .reads(ContextDims::JITTER.union(ContextDims::LENS).union(ContextDims::TIME))
    .scene_check(crate::raster::check_scene)
    // Its own f32 images (a layer's colour and depth, the composite's states, the background's
    // copies on the CPU), and a pass over the picture per peeled layer.
    .scratch_images(|p| match method_of(p) {
        Ok(Method::Peeling { layers }) => 2 * u64::from(layers) + 5,
        _ => 4,
    })
    .work_per_pixel(|p| match method_of(p) {
        Ok(Method::Peeling { layers }) => 2 * u64::from(layers) + 2,
        _ => 2,
    });
    NodeKind { spec: blend_params(spec), cpu: Arc::new(cpu::create), gpu: Arc::new(gpu::create) }
}

/// How the translucent fragments are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Method {
    Submission,
    BackToFront,
    Peeling { layers: u32 },
    Exact,
    Weighted,
}

/// The `order` parameter.
const ORDERS: &Variants<Method> = &[
    ("Submission", |_| Ok(Method::Submission)),
    ("BackToFront", |_| Ok(Method::BackToFront)),
    ("DepthPeeling", |f| Ok(Method::Peeling { layers: f.int("layers")? as u32 })),
    ("Exact", |_| Ok(Method::Exact)),
    ("WeightedBlended", |_| Ok(Method::Weighted)),
];

pub(crate) fn method_of(params: &Params) -> Result<Method, ParamError> {
    params.decode("order", ORDERS)
}

/// What a TransparentPass step draws and how, for both backends.
pub(crate) struct TransparentSettings {
    pub job: RasterJob,
    pub shade: ShadeSettings,
    pub blend: BlendSettings,
    pub format: PixelFormat,
    pub method: Method,
}

impl TransparentSettings {
    pub fn new(step: &Step, plan: &Plan) -> Result<Self, NodeError> {
        let param = |e| NodeError::param(&step.node, e);
        Ok(Self {
            job: RasterJob::translucent(step, plan)?,
            shade: ShadeSettings::with_background(&step.params, plan.scene.as_deref(), [0.0; 4]).map_err(param)?,
            blend: BlendSettings::new(&step.params).map_err(param)?,
            format: step.params.pixel_format().map_err(param)?,
            method: method_of(&step.params).map_err(param)?,
        })
    }

    /// The order to draw this subframe's objects in (indices into `frame.objects`).
    pub fn order(&self, frame: &FrameSetup) -> Vec<usize> {
        let mut order: Vec<usize> = (0..frame.objects.len()).collect();
        if self.method == Method::BackToFront {
            let eye = self.job.scene.cameras[self.job.camera].position;
            let distance: Vec<f32> = frame
                .objects
                .iter()
                .map(|o| {
                    let centre = self.job.scene.objects[o.object].mesh.bounds().map_or(glam::Vec3::ZERO, |(lo, hi)| (lo + hi) * 0.5);
                    o.world.transform_point3(centre).distance(eye)
                })
                .collect();
            // Stable: equal distances keep the list's order.
            order.sort_by(|&a, &b| distance[b].total_cmp(&distance[a]));
        }
        order
    }
}
