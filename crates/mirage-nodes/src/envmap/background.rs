//! `EnvBackground`: the environment itself as the camera sees it (a skybox through the
//! camera's rays), in any layout: the plate of a CG object composited into the place a probe
//! was taken, or the sky behind a scene.

use super::reflect::EnvCamera;
use crate::NodeKind;
use mirage_core::RgbaImage;
use mirage_core::envmap::EnvImage;
use mirage_cpu::{CpuNode, CpuPass, par_rows};
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, Plan, PortPattern, PortType, Step};
use std::sync::Arc;

pub fn background_kind() -> NodeKind {
    let spec = NodeSpec::new(
        "EnvBackground",
        "The environment map as the camera sees it: each pixel the map along the camera's ray through its centre (forward + x·right + y·up for NDC (x, y), the frame scaled by the field of view and aspect; a sphere map in eye space), opaque. A perspective view of a light probe, to composite a CG object into.",
    )
    .numbers("finite rays; NaN or ±∞ in the map spread to the pixels that look them up")
    .input("env", PortPattern::Exactly(PortType::EnvMap), "an EnvMap (its shape says its layout)")
    .output("out", PortType::COLOR, OutputFormat::FromParam, "the view, alpha 1")
    .param(ParamSpec::string("camera", Some("main"), "the scene camera to look through"))
    .param(crate::color_format_param())
    .scene_check(crate::raster::check_camera);
    NodeKind { spec, cpu: Arc::new(create), gpu: Arc::new(super::background_gpu::create) }
}

struct EnvBackgroundCpu {
    camera: EnvCamera,
    env: EnvImage,
}

fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    let camera = EnvCamera::new(step, plan, 0)?;
    let env = EnvImage { layout: camera.layout, image: RgbaImage::filled(0, 0, [0.0; 4]) };
    Ok(Box::new(EnvBackgroundCpu { camera, env }))
}

impl CpuNode for EnvBackgroundCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        pass.input(0)?.read_into(&mut self.env.image);
        let (camera, env) = (&self.camera, &self.env);
        par_rows(&mut pass.outputs[0], |y, row| {
            for (x, px) in row.iter_mut().enumerate() {
                *px = camera.background(x as u32, y, env);
            }
        });
        Ok(())
    }
}
