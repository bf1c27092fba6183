//! A WGSL-only node's module: common.wgsl, the node's file, mirage's helpers and the generated
//! declarations (the `Params` block, the input textures, the fragment entry point), parsed and
//! validated by naga once, when the manifest is loaded. Its errors point into the node's file.

use super::manifest::{LoadedManifest, Manifest, ParamValue};
use mirage_graph::{Diagnostic, SourceId, SourceMap, Span};
use naga::valid::{Capabilities, ModuleInfo, ValidationFlags, Validator};
use naga::{Module, TypeInner};

const HELPERS: &str = include_str!("../../../../shaders/wgsl_node.wgsl");
/// The fragment entry point mirage generates for the standalone pass.
pub const FRAGMENT_ENTRY: &str = "mirage_fragment";

/// The validated module and what the backends need of it.
pub struct NodeModule {
    /// The whole module text, as the GPU compiles it.
    pub text: String,
    pub module: Module,
    pub info: ModuleInfo,
    /// The declarations a fused GPU pass includes: the node's file and its `Params` struct (no
    /// bindings, no entry point); empty for a node that is not per-pixel.
    pub library: String,
    /// The size of the `Params` uniform block, a multiple of 16.
    pub uniform_size: u64,
    /// Each parameter's byte offset in the block, in the manifest's order.
    pub offsets: Vec<u32>,
    layout: Layout,
}

impl NodeModule {
    /// A span of the module as a span of the node's file, if it lies in it; else the file's start.
    pub fn located(&self, span: naga::Span) -> Span {
        self.layout.span(span).unwrap_or(Span { source: self.layout.shader, start: 0, end: 0 })
    }
}

/// Where the node's file lies in the module text: the offsets a naga span is mapped back by.
struct Layout {
    start: usize,
    end: usize,
    shader: SourceId,
}

impl Layout {
    /// A naga span as a span of the node's file, if it lies in it.
    fn span(&self, span: naga::Span) -> Option<Span> {
        let range = span.to_range()?;
        (range.start >= self.start && range.start <= self.end).then(|| Span { source: self.shader, start: range.start - self.start, end: range.end.min(self.end) - self.start })
    }
}

/// Assembles and validates the module of `loaded`, whose WGSL text is `shader` (already in
/// `sources`).
pub fn build(loaded: &LoadedManifest, shader: SourceId, sources: &SourceMap) -> Result<NodeModule, Diagnostic> {
    let m = &loaded.manifest;
    let file = sources.text(shader);
    let params = params_struct(m);
    let prefix = format!("{}\n", mirage_gpu::COMMON_WGSL);
    let declarations = format!("{prefix}{file}\n{HELPERS}\n{params}{}", bindings(m));
    let text = format!("{declarations}{}", fragment_entry(m));
    let layout = Layout { start: prefix.len(), end: prefix.len() + file.len(), shader };
    let whole_file = Some(Span { source: shader, start: 0, end: 0 });
    let parse = |text: &str| naga::front::wgsl::parse_str(text).map_err(|e| {
        let span = e.labels().next().and_then(|(s, _)| layout.span(s));
        let detail: Vec<&str> = e.labels().map(|(_, label)| label).filter(|label| !label.is_empty()).collect();
        let message = match span {
            Some(_) => format!("WGSL: {}{}", e.message(), if detail.is_empty() { String::new() } else { format!(" ({})", detail.join("; ")) }),
            None => format!("WGSL: {} — in what mirage generates around the file; a name of the file may clash with mirage's (`params`, `Params`, the input names, `sample_bilinear`, common.wgsl's functions)", e.message()),
        };
        Diagnostic::new(message).at(span.or(whole_file))
    });
    // The file's own declarations first, so that what the generated entry point would trip over
    // (a missing or mistyped entry) is said as such. A missing entry is the manifest's mistake as
    // much as the file's: point at its `entry`.
    let own = parse(&declarations)?;
    let entry_field = super::manifest::find(sources, loaded.source, &m.entry);
    check_entry(m, &own, &layout).map_err(|(message, span)| Diagnostic::new(message).at(span.or(entry_field).or(whole_file)))?;
    check_bindings(&own, &layout, m).map_err(|(message, span)| Diagnostic::new(message).at(span.or(whole_file)))?;
    let module = parse(&text)?;
    let info = Validator::new(ValidationFlags::all(), Capabilities::empty()).validate(&module).map_err(|e| {
        let span = e.spans().find_map(|(s, _)| layout.span(*s));
        let labels: Vec<&str> = e.spans().map(|(_, l)| l.as_str()).filter(|l| !l.is_empty()).collect();
        let mut message = format!("WGSL: {}", e.as_inner());
        let mut source = std::error::Error::source(e.as_inner());
        while let Some(inner) = source {
            message.push_str(&format!(": {inner}"));
            source = inner.source();
        }
        if !labels.is_empty() {
            message.push_str(&format!(" ({})", labels.join("; ")));
        }
        Diagnostic::new(message).at(span.or(whole_file))
    })?;
    let (uniform_size, offsets) = uniform_layout(&module, m);
    let library = if m.per_pixel { format!("{file}\n{params}") } else { String::new() };
    Ok(NodeModule { text, module, info, library, uniform_size, offsets, layout })
}

/// `struct Params { name: type, … }`, in the manifest's order (a placeholder member if none:
/// WGSL has no empty structs).
fn params_struct(m: &Manifest) -> String {
    let mut s = String::from("struct Params {\n");
    for p in &m.params {
        s.push_str(&format!("    {}: {},\n", p.name, p.value.wgsl_type()));
    }
    if m.params.is_empty() {
        s.push_str("    mirage_unused: u32,\n");
    }
    s.push_str("}\n");
    s
}

/// The uniform and the inputs' textures: a per-pixel node's entry gets the input values at the
/// pixel from the generated entry point, another reads the textures itself (named as its inputs).
fn bindings(m: &Manifest) -> String {
    mirage_gpu::pixel_pass_bindings("Params", &textures(m))
}

/// The inputs' texture names.
fn textures(m: &Manifest) -> Vec<String> {
    m.inputs.iter().enumerate().map(|(i, p)| if m.per_pixel { format!("mirage_input{i}") } else { p.name.clone() }).collect()
}

/// The standalone pass's fragment entry point.
fn fragment_entry(m: &Manifest) -> String {
    let loaded = if m.per_pixel { textures(m) } else { Vec::new() };
    mirage_gpu::pixel_pass_entry(FRAGMENT_ENTRY, &m.entry, &loaded)
}

type Located = (String, Option<Span>);

/// The entry function exists in the node's file with the signature the manifest implies.
fn check_entry(m: &Manifest, module: &Module, layout: &Layout) -> Result<(), Located> {
    let Some((handle, f)) = module.functions.iter().find(|(_, f)| f.name.as_deref() == Some(m.entry.as_str())) else {
        return Err((format!("WGSL: the file has no function `{}` (the manifest's `entry`)", m.entry), None));
    };
    let span = layout.span(module.functions.get_span(handle));
    let vec = |size: naga::VectorSize, kind: naga::ScalarKind, ty: naga::Handle<naga::Type>| matches!(module.types[ty].inner, TypeInner::Vector { size: s, scalar } if s == size && scalar.kind == kind && scalar.width == 4);
    let inputs = if m.per_pixel { m.inputs.len() } else { 0 };
    let wanted = if m.per_pixel {
        let names: String = m.inputs.iter().map(|p| format!(", {}: vec4<f32>", p.name)).collect();
        format!("fn {}(px: vec2<i32>{names}) -> vec4<f32> (a per-pixel node gets the pixel and its inputs' values there)", m.entry)
    } else {
        format!("fn {}(px: vec2<i32>) -> vec4<f32> (a node that is not per-pixel gets the pixel and reads its inputs' textures)", m.entry)
    };
    let args_ok = f.arguments.len() == 1 + inputs
        && vec(naga::VectorSize::Bi, naga::ScalarKind::Sint, f.arguments[0].ty)
        && f.arguments[1..].iter().all(|a| vec(naga::VectorSize::Quad, naga::ScalarKind::Float, a.ty));
    let result_ok = f.result.as_ref().is_some_and(|r| vec(naga::VectorSize::Quad, naga::ScalarKind::Float, r.ty));
    if args_ok && result_ok { Ok(()) } else { Err((format!("WGSL: `{}` must be {wanted}", m.entry), span)) }
}

/// The file declares no resource bindings of its own: mirage binds the inputs and `params`.
fn check_bindings(module: &Module, layout: &Layout, m: &Manifest) -> Result<(), Located> {
    for (handle, g) in module.global_variables.iter() {
        let span = layout.span(module.global_variables.get_span(handle));
        if g.binding.is_some() && span.is_some() {
            let name = g.name.as_deref().unwrap_or("?");
            let inputs: Vec<&str> = m.inputs.iter().map(|p| p.name.as_str()).collect();
            return Err((
                format!("WGSL: `{name}` declares a binding; a WGSL node declares none: mirage binds `params` (the manifest's parameters) and, for a node that is not per-pixel, its inputs as textures named {inputs:?}"),
                span,
            ));
        }
    }
    Ok(())
}

/// The `Params` block's size (rounded up to 16 bytes) and each parameter's offset, from naga's
/// layout of the struct: the one layout both backends read the bytes with.
fn uniform_layout(module: &Module, m: &Manifest) -> (u64, Vec<u32>) {
    let params = module.types.iter().find(|(_, t)| t.name.as_deref() == Some("Params"));
    match params.map(|(_, t)| &t.inner) {
        Some(TypeInner::Struct { members, span }) => {
            let offsets = m.params.iter().map(|p| members.iter().find(|mem| mem.name.as_deref() == Some(p.name.as_str())).map_or(0, |mem| mem.offset)).collect();
            (u64::from(*span).div_ceil(16) * 16, offsets)
        }
        _ => (16, Vec::new()),
    }
}

/// The uniform block's bytes for parameter values `values` (in the manifest's order).
pub fn uniform_bytes(module: &NodeModule, values: &[ParamBytes]) -> Vec<u8> {
    let mut bytes = vec![0u8; module.uniform_size as usize];
    for (value, offset) in values.iter().zip(&module.offsets) {
        let at = *offset as usize;
        let words: Vec<u8> = match value {
            ParamBytes::F32(v) => v.to_le_bytes().to_vec(),
            ParamBytes::I32(v) => v.to_le_bytes().to_vec(),
            ParamBytes::U32(v) => v.to_le_bytes().to_vec(),
            ParamBytes::Vec4(v) => v.iter().flat_map(|c| c.to_le_bytes()).collect(),
        };
        if let Some(slot) = bytes.get_mut(at..at + words.len()) {
            slot.copy_from_slice(&words);
        }
    }
    bytes
}

/// One parameter's value as the block holds it.
#[derive(Clone, Copy, Debug)]
pub enum ParamBytes {
    F32(f32),
    I32(i32),
    U32(u32),
    Vec4([f32; 4]),
}

impl ParamBytes {
    /// The value of parameter `decl` in `params` (validated by the graph layer).
    pub fn of(decl: &super::manifest::ParamDecl, params: &mirage_graph::Params) -> Result<Self, mirage_graph::param::ParamError> {
        Ok(match decl.value {
            ParamValue::Float { .. } => ParamBytes::F32(params.float(&decl.name)?),
            ParamValue::Int { .. } => ParamBytes::I32(params.int(&decl.name)? as i32),
            ParamValue::Bool { .. } => ParamBytes::U32(u32::from(params.bool(&decl.name)?)),
            ParamValue::Color { .. } => ParamBytes::Vec4(params.color(&decl.name)?),
        })
    }
}
