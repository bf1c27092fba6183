//! WGSL-only nodes: a RON manifest beside a WGSL file is a node kind on both backends — the GPU
//! compiles the file, the CPU runs the same function from naga's IR (mirage-wgsl). Loaded from a
//! manifest's path or a folder of manifests (`--plugins`, a graph's `plugins: [...]`).

mod cpu;
mod gpu;
mod kind;
mod manifest;
mod module;

pub use manifest::{Manifest, ParamDecl, ParamValue, PortDecl};
pub use module::FRAGMENT_ENTRY;

use crate::NodeKind;
use mirage_core::ReadPolicy;
use mirage_graph::{Diagnostic, SourceMap, Span};
use std::path::Path;

/// The node kinds of `path`: one manifest (`*.ron`), or every `*.ron` file of a folder (in name
/// order). The files are read as `policy` allows; errors are located in the manifest or the
/// WGSL file (added to `sources`), or at `at` (where the path was named) when a file cannot
/// be read.
pub fn load_path(path: &Path, policy: &ReadPolicy, at: Option<Span>, sources: &mut SourceMap) -> Result<Vec<NodeKind>, Diagnostic> {
    let files = if path.is_dir() {
        let entries = std::fs::read_dir(path).map_err(|e| Diagnostic::new(format!("cannot list the plugin folder `{}`: {e}", path.display())).at(at))?;
        let mut files: Vec<_> = entries.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "ron")).collect();
        files.sort();
        files
    } else {
        vec![path.to_path_buf()]
    };
    files.iter().map(|f| load_manifest(f, policy, at, sources)).collect()
}

/// One manifest and its WGSL file: parsed, validated by naga, compiled for the CPU.
pub fn load_manifest(path: &Path, policy: &ReadPolicy, at: Option<Span>, sources: &mut SourceMap) -> Result<NodeKind, Diagnostic> {
    let read = |path: &Path, what: &str, at: Option<Span>| -> Result<String, Diagnostic> {
        if let Some(problem) = policy.problem(path) {
            return Err(Diagnostic::new(format!("{what} `{}` {problem}", path.display())).at(at));
        }
        mirage_graph::read_source(path).map_err(|e| Diagnostic::new(format!("{what}: {e}")).at(at))
    };
    let text = read(path, "WGSL node manifest", at)?;
    let loaded = manifest::parse(path, text, sources)?;
    let shader_at = sources.text(loaded.source).find(&format!("\"{}\"", loaded.manifest.shader)).map(|i| Span { source: loaded.source, start: i, end: i + loaded.manifest.shader.len() + 2 });
    let shader_path = loaded.shader_path();
    let wgsl = read(&shader_path, "WGSL file", shader_at)?;
    let shader = sources.add(shader_path.display().to_string(), wgsl, Some(&shader_path));
    let module = module::build(&loaded, shader, sources)?;
    let program = mirage_wgsl::Program::new(&module.module, &module.info, &loaded.manifest.entry)
        .map_err(|e| Diagnostic::new(format!("WGSL: the CPU backend cannot run this: {}", e.message)).at(Some(module.located(e.span))))?;
    Ok(kind::node_kind(&loaded, module, program))
}
