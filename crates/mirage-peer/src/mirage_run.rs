//! mirage's side, timed as `mirage bench` times a graph: load and compile once, prepare the
//! backend once, one run to warm up, then the median of `execution.run` (which returns the
//! outputs as linear f32 images in host memory).

use mirage::backend::{Backend, BackendChoice};
use mirage::core::RgbaImage;
use mirage::graph::document::{DocumentSeed, parse_with};
use mirage::graph::{Limits, SourceMap};
use mirage::{MirageError, Plan, Registry};
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// The graph at `path`, compiled at `size` (its own `size` replaced).
pub fn load(registry: &Registry, path: &Path, size: (u32, u32)) -> Result<Arc<Plan>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read graph file `{}`: {e}", path.display()))?;
    let mut sources = SourceMap::default();
    let id = sources.add(path.display().to_string(), text, Some(path));
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut doc = parse_with(DocumentSeed::new(&registry.specs, id, sources.text(id), dir, &Default::default()), id, &sources)
        .map_err(|d| MirageError::from_diagnostics(&d.into(), &sources).to_string())?;
    doc.size = Some((mirage::graph::SizeDecl::Fixed(size.0, size.1), None));
    let (_, plan) = mirage::load::finish(doc, &mut sources, dir, &registry, &[], &Limits::default()).map_err(|e| e.to_string())?;
    Ok(plan)
}

/// What one backend measured: every timed run (ms, in order), its description, and the image of
/// the last run.
pub struct Measured {
    pub times: Vec<f64>,
    pub backend: String,
    pub image: RgbaImage,
}

pub fn measure(backend: &Backend, plan: &Arc<Plan>, runs: usize) -> Result<Measured, String> {
    let size = plan.size;
    let limit = backend.limits().max_dimension;
    if size.0 > limit || size.1 > limit {
        return Err(format!("{}×{} is larger than the {} allows ({limit})", size.0, size.1, backend.description()));
    }
    let mut execution = backend.prepare(plan.clone()).map_err(|e| e.to_string())?;
    // The steady state, as the hand-written programs run: the outputs of the warm-up run are
    // overwritten by every later run, as glReadPixels fills the same buffer.
    let mut outputs = Vec::new();
    execution.run_into(&Default::default(), |_, _| {}, &mut outputs).map_err(|e| e.to_string())?;
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t = Instant::now();
        execution.run_into(&Default::default(), |_, _| {}, &mut outputs).map_err(|e| e.to_string())?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let image = outputs.into_iter().next().map(|(_, image)| image.to_rgba()).ok_or_else(|| "the graph has no output".to_string())?;
    Ok(Measured { times, backend: backend.description(), image })
}

/// The CPU or GPU backend, as `mirage bench --backend` opens it.
pub fn backend(registry: &Registry, choice: BackendChoice) -> Result<Backend, String> {
    Backend::select(choice, registry).map(|(b, _)| b).map_err(|e| e.to_string())
}
