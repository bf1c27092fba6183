//! WGSL-only nodes for a graph: the kinds of the manifests the command line names and of those
//! the graph's own `plugins: [...]` names, added to a registry before the graph is parsed.

use crate::{MirageError, Registry};
use mirage_core::ReadPolicy;
use mirage_graph::{Diagnostic, Limits, SourceMap, Span};
use std::path::{Path, PathBuf};

/// `base` with the WGSL node kinds of `plugins` (manifests or folders of them, read from
/// anywhere: the user named them) and of the graph file's `plugins` (read as `limits` allow,
/// relative to the graph's directory).
pub fn registry_for(graph: &Path, base: &Registry, plugins: &[PathBuf], limits: &Limits) -> Result<Registry, MirageError> {
    let mut sources = SourceMap::default();
    let mut named = user_named(plugins);
    // A graph that cannot be read or parsed has no plugins here; loading it reports why.
    if let Ok(text) = mirage_graph::read_source(graph) {
        let id = sources.add(graph.display().to_string(), text, Some(graph));
        let dir = graph.parent().unwrap_or(Path::new(""));
        named.extend(mirage_graph::document::plugin_paths(id, dir, &sources).into_iter().map(|(p, span)| (p, span, &limits.inputs.read)));
    }
    extended(base, &named, &mut sources).map_err(|d| MirageError::from_diagnostics(&d.into(), &sources))
}

/// `base` with the WGSL node kinds of `plugins` (manifests or folders of them).
pub fn with_plugins(base: &Registry, plugins: &[PathBuf]) -> Result<Registry, MirageError> {
    let mut sources = SourceMap::default();
    extended(base, &user_named(plugins), &mut sources).map_err(|d| MirageError::from_diagnostics(&d.into(), &sources))
}

/// Paths the user named: read from anywhere, no span to point at.
fn user_named(plugins: &[PathBuf]) -> Vec<(PathBuf, Option<Span>, &'static ReadPolicy)> {
    static ANYWHERE: ReadPolicy = ReadPolicy::Anywhere;
    plugins.iter().map(|p| (p.clone(), None, &ANYWHERE)).collect()
}

/// `base` with the kinds of each path, each path read as its policy allows.
fn extended(base: &Registry, paths: &[(PathBuf, Option<Span>, &ReadPolicy)], sources: &mut SourceMap) -> Result<Registry, Diagnostic> {
    if paths.is_empty() {
        return Ok(base.clone());
    }
    let mut registry = base.clone();
    for (path, at, policy) in paths {
        for kind in mirage_nodes::wgsl::load_path(path, policy, *at, sources)? {
            let name = kind.spec.kind;
            registry.register(kind).map_err(|_| Diagnostic::new(format!("WGSL node `{name}` ({}): a node kind of that name exists already", path.display())).at(*at))?;
        }
    }
    Ok(registry)
}
