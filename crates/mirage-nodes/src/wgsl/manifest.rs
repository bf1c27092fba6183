//! A WGSL-only node's manifest: a RON file naming the kind, its ports and parameters, and the
//! WGSL file beside it whose one function computes the output pixel.

use mirage_graph::{Diagnostic, SourceId, SourceMap, Span};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// `WgslNode(kind: "Sepia", shader: "sepia.wgsl", entry: "sepia", inputs: [...], params: [...])`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, rename = "WgslNode")]
pub struct Manifest {
    /// The node kind graphs name (`"Sepia"` → `Sepia(input: "x", amount: 0.5)`).
    pub kind: String,
    #[serde(default)]
    pub doc: String,
    /// The WGSL file, relative to the manifest.
    pub shader: String,
    /// The function that computes a pixel (see the README's "Writing a node").
    pub entry: String,
    /// Whether the output pixel depends only on the same pixel of the inputs: then the entry
    /// takes the input values as arguments and the node fuses with its neighbours; otherwise it
    /// takes the pixel and reads the inputs as textures.
    #[serde(default)]
    pub per_pixel: bool,
    #[serde(default)]
    pub inputs: Vec<PortDecl>,
    #[serde(default)]
    pub params: Vec<ParamDecl>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PortDecl {
    pub name: String,
    #[serde(default)]
    pub doc: String,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamDecl {
    pub name: String,
    pub value: ParamValue,
    #[serde(default)]
    pub doc: String,
}

/// A parameter's type, default and range; its WGSL type in the `Params` block.
#[derive(Clone, Debug, Deserialize)]
pub enum ParamValue {
    /// `f32`.
    Float { default: f32, min: f32, max: f32 },
    /// `i32`.
    Int { default: i32, min: i32, max: i32 },
    /// `u32`, 0 or 1 (WGSL has no host-shareable bool).
    Bool { default: bool },
    /// `vec4<f32>`, (r, g, b[, a]).
    Color { default: ColorDefault },
}

/// A colour written (r, g, b) or (r, g, b, a).
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum ColorDefault {
    Rgb(f32, f32, f32),
    Rgba(f32, f32, f32, f32),
}

impl ColorDefault {
    /// RGBA, alpha 1 where not given.
    pub fn rgba(&self) -> [f32; 4] {
        match *self {
            ColorDefault::Rgb(r, g, b) => [r, g, b, 1.0],
            ColorDefault::Rgba(r, g, b, a) => [r, g, b, a],
        }
    }
}

impl ParamValue {
    pub fn wgsl_type(&self) -> &'static str {
        match self {
            ParamValue::Float { .. } => "f32",
            ParamValue::Int { .. } => "i32",
            ParamValue::Bool { .. } => "u32",
            ParamValue::Color { .. } => "vec4<f32>",
        }
    }
}

/// A manifest read and parsed, with where it and its shader live.
pub struct LoadedManifest {
    pub manifest: Manifest,
    pub path: PathBuf,
    pub source: SourceId,
}

impl LoadedManifest {
    /// The shader's path (relative to the manifest's directory).
    pub fn shader_path(&self) -> PathBuf {
        self.path.parent().unwrap_or(Path::new("")).join(&self.manifest.shader)
    }
}

/// Reads and parses a manifest; errors are located in it (`file:line:col`).
pub fn parse(path: &Path, text: String, sources: &mut SourceMap) -> Result<LoadedManifest, Diagnostic> {
    let source = sources.add(path.display().to_string(), text, Some(path));
    let manifest: Manifest = ron::from_str(sources.text(source)).map_err(|e| {
        let at = |p: ron::error::Position| sources.offset(source, p.line, p.col);
        let (start, end) = (at(e.span.start), at(e.span.end));
        Diagnostic::new(format!("WGSL node manifest: {}", e.code)).at(Some(Span { source, start, end: end.max(start) }))
    })?;
    let whole = Some(Span { source, start: 0, end: 0 });
    let named = |what: &str, name: &str| -> Result<(), Diagnostic> {
        let ok = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_') && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if ok { Ok(()) } else { Err(Diagnostic::new(format!("WGSL node manifest: {what} `{name}` is not a WGSL identifier")).at(find(sources, source, name).or(whole))) }
    };
    named("kind", &manifest.kind)?;
    named("entry", &manifest.entry)?;
    let mut seen: Vec<&str> = vec!["format"];
    for name in manifest.inputs.iter().map(|p| &p.name).chain(manifest.params.iter().map(|p| &p.name)) {
        named("port or parameter", name)?;
        if seen.contains(&name.as_str()) || name.starts_with("mirage_") || name == "params" {
            return Err(Diagnostic::new(format!("WGSL node manifest: the name `{name}` is taken (ports and parameters need distinct names; `format`, `params` and `mirage_…` are mirage's)")).at(find(sources, source, name).or(whole)));
        }
        seen.push(name);
    }
    for p in &manifest.params {
        let bad = match &p.value {
            ParamValue::Float { default, min, max } => !(min.is_finite() && max.is_finite() && min <= default && default <= max),
            ParamValue::Int { default, min, max } => !(min <= default && default <= max),
            ParamValue::Bool { .. } => false,
            ParamValue::Color { default } => default.rgba().iter().any(|c| !c.is_finite()),
        };
        if bad {
            return Err(Diagnostic::new(format!("WGSL node manifest: parameter `{}` needs finite min ≤ default ≤ max (a colour: finite numbers)", p.name)).at(find(sources, source, &p.name).or(whole)));
        }
    }
    Ok(LoadedManifest { manifest, path: path.to_path_buf(), source })
}

/// The span of the first `"name"` in the manifest's text, to point at a declaration.
pub(super) fn find(sources: &SourceMap, source: SourceId, name: &str) -> Option<Span> {
    let quoted = format!("\"{name}\"");
    sources.text(source).find(&quoted).map(|at| Span { source, start: at + 1, end: at + 1 + name.len() })
}
