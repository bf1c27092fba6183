//! From a graph file (plus `--set` overrides) to a validated graph and its plan.

use crate::MirageError;
use mirage_graph::diagnostic::suggest;
use mirage_graph::document::{DocumentSeed, parse_param_value, parse_with};
use crate::Registry;
use mirage_graph::{Diagnostic, Document, Graph, Limits, Plan, SourceId, SourceMap, compile, resolve};
use std::path::Path;
use std::sync::Arc;

/// `NODE.PARAM=VALUE`, the value in RON syntax (`0.5`, `Exp2(density: 0.1)`, `"file.png"`).
#[derive(Clone, Debug)]
pub struct Override {
    pub node: String,
    pub param: String,
    pub value: String,
}

impl std::str::FromStr for Override {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (target, value) = s.split_once('=').ok_or_else(|| format!("`{s}`: expected NODE.PARAM=VALUE"))?;
        let (node, param) = target.split_once('.').ok_or_else(|| format!("`{target}`: expected NODE.PARAM"))?;
        if node.is_empty() || param.is_empty() {
            return Err(format!("`{target}`: expected NODE.PARAM"));
        }
        Ok(Override { node: node.into(), param: param.into(), value: value.into() })
    }
}

/// A graph ready to run, with the sources its diagnostics point into.
pub struct Loaded {
    pub sources: SourceMap,
    pub graph: Graph,
    pub plan: Arc<Plan>,
}

impl Loaded {
    /// What validation found valid but perhaps not meant (an image resampled to the graph's
    /// size without a `fit`), located and rendered as errors are; `None` where there is nothing.
    pub fn warnings(&self) -> Option<crate::GraphError> {
        let w = &self.graph.warnings;
        (!w.is_empty()).then(|| crate::GraphError::new(&mirage_graph::Diagnostics(w.clone()), &self.sources))
    }
}

/// Loads a graph file, applies overrides, validates against `limits` and compiles.
pub fn load_graph(path: impl AsRef<Path>, registry: &Registry, overrides: &[Override], limits: &Limits) -> Result<Loaded, MirageError> {
    let path = path.as_ref();
    let text = mirage_graph::read_source(path).map_err(|e| MirageError::User(format!("graph file: {e}")))?;
    let mut sources = SourceMap::default();
    let id = sources.add(path.display().to_string(), text, Some(path));
    load_source(sources, id, path.parent().unwrap_or(Path::new("")), registry, overrides, limits)
}

/// [`load_graph`] with the parsed document changed by `edit` before the overrides apply (how
/// `mirage run --partial` and `mirage merge` derive graphs from the user's).
pub fn load_graph_edited(path: &Path, registry: &Registry, overrides: &[Override], limits: &Limits, edit: impl FnOnce(&mut Document) -> Result<(), MirageError>) -> Result<Loaded, MirageError> {
    let text = mirage_graph::read_source(path).map_err(|e| MirageError::User(format!("graph file: {e}")))?;
    let mut sources = SourceMap::default();
    let id = sources.add(path.display().to_string(), text, Some(path));
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut doc = parse_with(DocumentSeed::new(&registry.specs, id, sources.text(id), dir, &limits.inputs), id, &sources)
        .map_err(|d| MirageError::from_diagnostics(&d.into(), &sources))?;
    edit(&mut doc)?;
    finish(doc, &mut sources, dir, registry, overrides, limits).map(|(graph, plan)| Loaded { sources, graph, plan })
}

/// Loads a graph from its text: `name` is what errors call it, paths in it are relative to the
/// working directory, and the limits are the defaults.
pub fn load_text(name: impl Into<String>, text: impl Into<String>, registry: &Registry) -> Result<Loaded, MirageError> {
    let mut sources = SourceMap::default();
    let id = sources.add(name, text, None);
    load_source(sources, id, Path::new("."), registry, &[], &Limits::default())
}

/// Like [`load_graph`] for a text already in `sources`.
pub fn load_source(mut sources: SourceMap, id: SourceId, dir: &Path, registry: &Registry, overrides: &[Override], limits: &Limits) -> Result<Loaded, MirageError> {
    let doc = parse_with(DocumentSeed::new(&registry.specs, id, sources.text(id), dir, &limits.inputs), id, &sources)
        .map_err(|d| MirageError::from_diagnostics(&d.into(), &sources))?;
    finish(doc, &mut sources, dir, registry, overrides, limits).map(|(graph, plan)| Loaded { sources, graph, plan })
}

/// Overrides, validation and compilation of a parsed document.
pub fn finish(mut doc: Document, sources: &mut SourceMap, dir: &Path, registry: &Registry, overrides: &[Override], limits: &Limits) -> Result<(Graph, Arc<Plan>), MirageError> {
    for o in overrides {
        apply_override(&mut doc, o, sources, dir, registry).map_err(|d| MirageError::from_diagnostics(&d.into(), sources))?;
    }
    let graph = resolve(&doc, &registry.specs, limits, sources).map_err(|d| MirageError::from_diagnostics(&d, sources))?;
    let plan = compile(&graph).map_err(|d| MirageError::from_diagnostics(&d, sources))?;
    check_memory(&plan, &doc, &registry.specs, limits).map_err(|d| MirageError::from_diagnostics(&d.into(), sources))?;
    check_work(&plan, &doc, &registry.specs, limits).map_err(|d| MirageError::from_diagnostics(&d.into(), sources))?;
    Ok((graph, Arc::new(plan)))
}

fn apply_override(doc: &mut Document, o: &Override, sources: &mut SourceMap, dir: &Path, registry: &Registry) -> Result<(), Diagnostic> {
    let Some(node) = doc.nodes.iter_mut().find(|n| n.id == o.node) else {
        let ids: Vec<&str> = doc.nodes.iter().map(|n| n.id.as_str()).collect();
        return Err(Diagnostic::new(format!("--set {}.{}: the graph has no node `{}`", o.node, o.param, o.node)).help(suggest(&o.node, ids)));
    };
    let Some(spec) = node.spec.find_param(&o.param) else {
        let names: Vec<&str> = node.spec.params.iter().map(|p| p.name).collect();
        return Err(Diagnostic::new(format!("--set {}.{}: `{}` has no parameter `{}`", o.node, o.param, node.spec.kind, o.param))
            .help(suggest(&o.param, names)));
    };
    let id = sources.add(format!("--set {}.{}", o.node, o.param), o.value.clone(), None);
    let (value, span) = parse_param_value(spec, &node.id, id, dir, &registry.specs, sources)?;
    node.params.set(spec.name, value, span.or(Some(mirage_graph::Span { source: id, start: 0, end: o.value.len() })));
    Ok(())
}

/// Refuses plans whose frame would take absurdly long, before anything runs: the pixels each
/// step computes, times the subframes it runs for, against `limits.max_work`.
fn check_work(plan: &Plan, doc: &Document, registry: &mirage_graph::Registry, limits: &Limits) -> Result<(), Diagnostic> {
    let costs = mirage_graph::work::step_costs(plan, registry);
    let work = mirage_graph::work::frame_work(&costs);
    if work <= limits.max_work {
        return Ok(());
    }
    // The step that costs most (the first of equals), to say where the work is.
    let (i, cost) = costs.iter().enumerate().rev().max_by_key(|(_, c)| c.total()).map_or((0, Default::default()), |(i, c)| (i, *c));
    let step = &plan.steps[i];
    let span = doc.size.as_ref().and_then(|(_, s)| *s);
    Err(Diagnostic::new(format!(
        "{} steps at {}×{} are {:.3e} pixel evaluations a frame, more than the limit of {:.3e} (most in `{}`: {} runs of {:.3e})",
        plan.steps.len(),
        plan.size.0,
        plan.size.1,
        work as f64,
        limits.max_work as f64,
        step.node,
        cost.runs,
        cost.pixels as f64
    ))
    .at(span)
    .help("use fewer subframes, samples or a smaller size, or raise the limit with `--limit work=N`"))
}

/// Refuses plans whose images would not fit in memory, before anything is allocated. A run holds
/// the plan's slots and, for each output, a copy handed back and one more buffer on its way out
/// (the GPU's staging buffer, or the encoded file's bytes).
/// Fused intermediates count too: a backend that runs fused passes step by step allocates them;
/// so do the full-size f32 images a node holds of its own (`NodeSpec::scratch_images`).
fn check_memory(plan: &Plan, doc: &Document, registry: &mirage_graph::Registry, limits: &Limits) -> Result<(), Diagnostic> {
    let bytes = |b: u64| match b {
        b if b >= 1 << 30 => format!("{:.1} GiB", b as f64 / (1u64 << 30) as f64),
        b if b >= 1 << 20 => format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64),
        b if b >= 1 << 10 => format!("{:.1} KiB", b as f64 / (1u64 << 10) as f64),
        b => format!("{b} bytes"),
    };
    let outputs: u64 = plan.outputs.iter().map(|o| plan.resources[o.resource].bytes).sum();
    let scratch: u64 = plan.steps.iter().filter_map(|s| registry.get(s.kind).and_then(|spec| spec.scratch_images).map(|f| f(&s.params))).sum();
    let scratch = scratch.saturating_mul(u64::from(plan.size.0) * u64::from(plan.size.1) * 16);
    let images = plan.memory.aliased_bytes.saturating_add(plan.memory.fused_bytes).saturating_add(scratch);
    let needed = images.saturating_add(outputs.saturating_mul(2));
    if needed > limits.max_bytes {
        let span = doc.size.as_ref().and_then(|(_, s)| *s);
        return Err(Diagnostic::new(format!(
            "image size {}×{} needs {} ({} of images, {} of them the nodes' own, {} of output copies), more than the limit of {}",
            plan.size.0,
            plan.size.1,
            bytes(needed),
            bytes(images),
            bytes(scratch),
            bytes(2 * outputs),
            bytes(limits.max_bytes)
        ))
        .at(span)
        .help("use a smaller size or cheaper formats, or raise the limit with `--limit memory=BYTES`"));
    }
    Ok(())
}
