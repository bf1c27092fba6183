//! A WGSL-only node kind: its spec from the manifest, its CPU implementation from naga's IR and
//! its GPU implementation from the same module.

use super::manifest::{LoadedManifest, Manifest, ParamValue};
use super::module::{NodeModule, ParamBytes, uniform_bytes};
use crate::NodeKind;
use mirage_graph::{NodeError, NodeSpec, OutputFormat, ParamSpec, PortPattern, PortType, Step};
use crate::intern::intern;
use std::sync::Arc;

/// What both backends share of one loaded kind.
pub struct WgslKind {
    pub manifest: Manifest,
    pub module: NodeModule,
    /// The entry compiled for the CPU.
    pub program: mirage_wgsl::Program,
    /// The manifest's path, for messages.
    pub origin: String,
}

impl WgslKind {
    /// The uniform block of a step's parameters.
    pub fn uniforms(&self, step: &Step) -> Result<Vec<u8>, NodeError> {
        let values = self.manifest.params.iter().map(|p| ParamBytes::of(p, &step.params)).collect::<Result<Vec<_>, _>>().map_err(|e| NodeError::param(&step.node, e))?;
        Ok(uniform_bytes(&self.module, &values))
    }
}

/// The node kind of a loaded manifest.
pub fn node_kind(loaded: &LoadedManifest, module: NodeModule, program: mirage_wgsl::Program) -> NodeKind {
    let m = &loaded.manifest;
    let origin = loaded.path.display().to_string();
    let doc = intern(&format!("{} (WGSL node: {}, `{}` in {})", m.doc, origin, m.entry, m.shader));
    let mut spec = NodeSpec::new(intern(&m.kind), doc);
    for p in &m.inputs {
        spec = spec.input(intern(&p.name), PortPattern::COLOR, intern(&p.doc));
    }
    spec = spec.output("out", PortType::COLOR, OutputFormat::FromParam, "the entry function's value at each pixel");
    for p in &m.params {
        let (name, doc) = (intern(&p.name), intern(&p.doc));
        spec = spec.param(match &p.value {
            ParamValue::Float { default, min, max } => ParamSpec::float(name, f64::from(*default), f64::from(*min), f64::from(*max), doc),
            ParamValue::Int { default, min, max } => ParamSpec::int(name, i64::from(*default), i64::from(*min), i64::from(*max), doc),
            ParamValue::Bool { default } => ParamSpec::bool(name, *default, doc),
            ParamValue::Color { default } => ParamSpec::color(name, default.rgba(), doc),
        });
    }
    spec = spec.param(crate::color_format_param());
    if m.per_pixel {
        spec = spec.per_pixel();
    }
    let kind = Arc::new(WgslKind { manifest: m.clone(), module, program, origin });
    let gpu_kind = kind.clone();
    NodeKind {
        spec,
        cpu: Arc::new(move |step, plan| super::cpu::create(kind.clone(), step, plan)),
        gpu: Arc::new(move |step, plan, gpu| super::gpu::create(gpu_kind.clone(), step, plan, gpu)),
    }
}
