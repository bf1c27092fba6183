//! Parsing a graph file into a [`Document`]: nodes by id with their kind, inputs and given
//! parameters, each with its source span. Parameters are read through their declared types
//! (serde seeds over the registry), so a wrong kind, field or value type is located by ron.

use crate::diagnostic::{Diagnostic, Diagnostics, SourceId, SourceMap, Span, offset_of_line_col, suggest};
use crate::param::{ParamSpec, ParamType, ParamValue, Params, VariantSpec};
use crate::registry::Registry;
use crate::spec::NodeSpec;
use mirage_core::InputLimits;
use mirage_core::color_space::ColorSpace;
use mirage_core::io::{ExrCompression, ExrPixels, FileFormat};
use serde::Deserialize;
use serde::de::{self, DeserializeSeed, EnumAccess, Error as _, MapAccess, SeqAccess, VariantAccess, Visitor};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A parsed graph file: what it says, before any cross-node validation.
#[derive(Clone, Debug)]
pub struct Document {
    pub source: SourceId,
    /// Directory that relative paths resolve against.
    pub dir: PathBuf,
    /// Span of the graph's first field: where errors about the graph as a whole point.
    pub span: Option<Span>,
    pub size: Option<(SizeDecl, Option<Span>)>,
    pub scene: Option<(SceneSource, Option<Span>)>,
    pub nodes: Vec<NodeDecl>,
    pub outputs: Vec<OutputDecl>,
    /// `plugins: ["nodes/", "sepia.ron"]`: WGSL node manifests, or folders of them, resolved
    /// against `dir` (the registry the graph is parsed with already holds their kinds: see
    /// [`plugin_paths`]).
    pub plugins: Vec<(PathBuf, Option<Span>)>,
}

/// Where a graph's scene comes from.
#[derive(Clone, Debug)]
pub enum SceneSource {
    /// A scene file, resolved against the graph file's directory (loaded by `resolve`).
    File(PathBuf),
    /// `scene: Scene(...)` written in the graph file itself, already checked.
    Inline(Arc<mirage_scene::Scene>),
}

#[derive(Clone, Debug)]
pub struct NodeDecl {
    pub id: String,
    pub id_span: Option<Span>,
    pub spec: Arc<NodeSpec>,
    pub kind_span: Option<Span>,
    pub inputs: Vec<InputDecl>,
    /// Only the parameters the file gives; defaults are filled in by `resolve`.
    pub params: Params,
}

#[derive(Clone, Debug)]
pub struct InputDecl {
    pub port: &'static str,
    /// `"node"` or `"node.port"`.
    pub reference: String,
    pub span: Option<Span>,
}

#[derive(Clone, Debug)]
pub struct OutputDecl {
    pub name: String,
    pub name_span: Option<Span>,
    pub reference: String,
    pub reference_span: Option<Span>,
    pub format: FileFormat,
    /// File name for `mirage run --out`, default `<name>.<ext>`.
    pub file: String,
}

/// Reads and parses a graph file, adding it to `sources`; an inline scene stays within `inputs`.
pub fn parse_file(path: &Path, registry: &Registry, inputs: &InputLimits, sources: &mut SourceMap) -> Result<Document, Diagnostics> {
    let text = crate::read_source(path).map_err(|e| Diagnostic::new(format!("graph file: {e}")))?;
    let id = sources.add(path.display().to_string(), text, Some(path));
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse_document(id, &dir, registry, inputs, sources)
}

/// Parses the source `id` of `sources` as a graph document.
pub fn parse_document(id: SourceId, dir: &Path, registry: &Registry, inputs: &InputLimits, sources: &SourceMap) -> Result<Document, Diagnostics> {
    let text = sources.text(id);
    let seed = DocumentSeed::new(registry, id, text, dir, inputs);
    parse_with(seed, id, sources).map_err(Diagnostics::from)
}

/// Runs any seed over a whole ron text, turning ron's errors into located diagnostics.
pub fn parse_with<'de, S: DeserializeSeed<'de>>(seed: S, id: SourceId, sources: &'de SourceMap) -> Result<S::Value, Diagnostic> {
    let text = sources.text(id);
    let located = |e: ron::error::SpannedError| {
        let start = sources.offset(id, e.span.start.line, e.span.start.col);
        let end = sources.offset(id, e.span.end.line, e.span.end.col).max(start);
        let message = match e.code {
            ron::Error::Message(m) => m,
            other => other.to_string(),
        };
        match unmark(&message) {
            Some((s, e, m)) => Diagnostic::new(m).at(Some(Span { source: id, start: s, end: e })),
            None => Diagnostic::new(message).at(Some(Span { source: id, start, end })),
        }
    };
    // Implicit `Some` lets optional fields be written plainly (`at: (3, 4)`).
    let options = ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let mut de = ron::Deserializer::from_str_with_options(text, &options).map_err(located)?;
    let value = seed.deserialize(&mut de).map_err(|e| located(de.span_error(e)))?;
    de.end().map_err(|e| located(de.span_error(e)))?;
    Ok(value)
}

/// Errors raised inside seeds carry their exact span in the message (ron would otherwise
/// report wherever its parser stands, often just past the value); `parse_with` strips it.
const SPAN_MARK: char = '\u{1}';

fn located<E: de::Error>(span: Option<Span>, message: impl fmt::Display) -> E {
    match span {
        Some(s) => E::custom(format!("{SPAN_MARK}{}-{}{SPAN_MARK}{message}", s.start, s.end)),
        None => E::custom(message),
    }
}

/// Moves a leaf value's error (wrong type, bad literal) to `span`, with some context.
fn relocate<E: de::Error>(e: E, span: Option<Span>, context: &str) -> E {
    let text = e.to_string();
    if unmark(&text).is_some() {
        return e;
    }
    located(span, format!("{context} ({text})"))
}

fn unmark(message: &str) -> Option<(usize, usize, String)> {
    let rest = message.strip_prefix(SPAN_MARK)?;
    let (range, text) = rest.split_once(SPAN_MARK)?;
    let (a, b) = range.split_once('-')?;
    Some((a.parse().ok()?, b.parse().ok()?, text.to_string()))
}

/// What every seed needs: the registry and the text that borrowed slices point into.
#[derive(Clone, Copy)]
pub struct ParseCtx<'a> {
    pub registry: &'a Registry,
    pub source: SourceId,
    pub text: &'a str,
    pub dir: &'a Path,
    /// What an inline scene may read and build (its textures and meshes).
    pub inputs: &'a InputLimits,
}

impl ParseCtx<'_> {
    fn span(&self, s: &str) -> Option<Span> {
        Span::of_slice(self.source, self.text, s)
    }
}

/// The seed for a whole `Graph(...)` value; usable inside other files (graph tests).
#[derive(Clone, Copy)]
pub struct DocumentSeed<'a> {
    ctx: ParseCtx<'a>,
}

impl<'a> DocumentSeed<'a> {
    pub fn new(registry: &'a Registry, source: SourceId, text: &'a str, dir: &'a Path, inputs: &'a InputLimits) -> Self {
        Self { ctx: ParseCtx { registry, source, text, dir, inputs } }
    }
}

const GRAPH_FIELDS: &[&str] = &["size", "scene", "plugins", "nodes", "outputs"];

impl<'de> DeserializeSeed<'de> for DocumentSeed<'_> {
    type Value = Document;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Document, D::Error> {
        d.deserialize_struct("Graph", GRAPH_FIELDS, self)
    }
}

impl<'de> Visitor<'de> for DocumentSeed<'_> {
    type Value = Document;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a graph: Graph(size: (w, h), nodes: { ... }, outputs: { ... })")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Document, A::Error> {
        let ctx = self.ctx;
        let mut doc = Document {
            source: ctx.source,
            dir: ctx.dir.to_path_buf(),
            span: None,
            size: None,
            scene: None,
            nodes: Vec::new(),
            outputs: Vec::new(),
            plugins: Vec::new(),
        };
        let mut seen: Vec<&str> = Vec::new();
        while let Some((key, key_span)) = map.next_key_seed(KeySeed)? {
            let key_span = key_span.and_then(|s| ctx.span(s));
            if seen.contains(&key) {
                return Err(located(key_span, format!("`{key}` is given twice")));
            }
            seen.push(key);
            doc.span = doc.span.or(key_span);
            match key {
                "size" => {
                    let size = map.next_value_seed(SizeSeed)?;
                    doc.size = Some((size, key_span));
                }
                "scene" => {
                    let (source, slice) = map.next_value_seed(SceneSeed { ctx })?;
                    doc.scene = Some((source, slice.and_then(|s| ctx.span(s)).or(key_span)));
                }
                "plugins" => doc.plugins = map.next_value_seed(PluginsSeed { ctx })?,
                "nodes" => doc.nodes = map.next_value_seed(NodesSeed { ctx })?,
                "outputs" => doc.outputs = map.next_value_seed(OutputsSeed { ctx })?,
                other => {
                    return Err(located(key_span, format!("unknown graph field `{other}`; {}", suggest(other, GRAPH_FIELDS.iter().copied()))));
                }
            }
        }
        Ok(doc)
    }
}

/// A graph's `plugins` field, read before the graph is parsed (its node kinds must be known
/// first): the paths resolved against `dir`, each with its span. A graph that does not parse
/// has none here; parsing it then reports the error.
pub fn plugin_paths(id: SourceId, dir: &Path, sources: &SourceMap) -> Vec<(PathBuf, Option<Span>)> {
    let registry = Registry::default();
    let inputs = InputLimits::default();
    let ctx = ParseCtx { registry: &registry, source: id, text: sources.text(id), dir, inputs: &inputs };
    parse_with(PluginsOnly { ctx }, id, sources).unwrap_or_default()
}

/// A `Graph(...)` of which only `plugins` is read (or a `GraphTest(...)`'s graph's).
struct PluginsOnly<'a> {
    ctx: ParseCtx<'a>,
}
impl<'de> DeserializeSeed<'de> for PluginsOnly<'_> {
    type Value = Vec<(PathBuf, Option<Span>)>;
    // Any struct name: `Graph(...)` or `GraphTest(...)`.
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}
impl<'de> Visitor<'de> for PluginsOnly<'_> {
    type Value = Vec<(PathBuf, Option<Span>)>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a graph")
    }
    /// A graph test's graph given by path: its plugins are that file's business.
    fn visit_str<E: de::Error>(self, _: &str) -> Result<Self::Value, E> {
        Ok(Vec::new())
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut plugins = Vec::new();
        while let Some((key, _)) = map.next_key_seed(KeySeed)? {
            if key == "plugins" {
                plugins = map.next_value_seed(PluginsSeed { ctx: self.ctx })?;
            } else if key == "graph" {
                // A graph test's graph.
                plugins = map.next_value_seed(PluginsOnly { ctx: self.ctx })?;
            } else {
                map.next_value::<de::IgnoredAny>()?;
            }
        }
        Ok(plugins)
    }
}

/// `plugins: ["path", ...]`, each resolved against the graph's directory.
struct PluginsSeed<'a> {
    ctx: ParseCtx<'a>,
}
impl<'de> DeserializeSeed<'de> for PluginsSeed<'_> {
    type Value = Vec<(PathBuf, Option<Span>)>;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_seq(self)
    }
}
impl<'de> Visitor<'de> for PluginsSeed<'_> {
    type Value = Vec<(PathBuf, Option<Span>)>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a list of WGSL node manifests or folders of them [\"nodes/\", \"sepia.ron\"]")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut v = Vec::new();
        while let Some((path, slice)) = seq.next_element_seed(StrSeed)? {
            v.push((self.ctx.dir.join(path), slice.and_then(|s| self.ctx.span(s))));
        }
        Ok(v)
    }
}

/// `scene: "file.ron"` or an inline `Scene(...)`.
struct SceneSeed<'a> {
    ctx: ParseCtx<'a>,
}
impl<'de> DeserializeSeed<'de> for SceneSeed<'_> {
    type Value = (SceneSource, Option<&'de str>);
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}
impl<'de> Visitor<'de> for SceneSeed<'_> {
    type Value = (SceneSource, Option<&'de str>);
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a scene file path or an inline Scene(...)")
    }
    fn visit_borrowed_str<E: de::Error>(self, v: &'de str) -> Result<Self::Value, E> {
        Ok((SceneSource::File(self.ctx.dir.join(v)), Some(v)))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        Ok((SceneSource::File(self.ctx.dir.join(v)), None))
    }
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        let desc = mirage_scene::SceneDesc::deserialize(de::value::MapAccessDeserializer::new(map))?;
        let scene = mirage_scene::Scene::from_desc(desc, self.ctx.text, "", self.ctx.dir, self.ctx.inputs).map_err(|e| {
            let at = (e.line > 0).then(|| offset_of_line_col(self.ctx.text, e.line, e.col));
            located::<A::Error>(at.map(|o| Span { source: self.ctx.source, start: o, end: o }), e.message)
        })?;
        Ok((SceneSource::Inline(Arc::new(scene)), None))
    }
}

/// A struct field name or identifier, with the borrowed slice for its span.
struct KeySeed;
impl<'de> DeserializeSeed<'de> for KeySeed {
    type Value = (&'de str, Option<&'de str>);
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_identifier(BorrowedStr("an identifier"))
    }
}

/// A string value; the slice is `None` when ron had to unescape it.
struct StrSeed;
impl<'de> DeserializeSeed<'de> for StrSeed {
    type Value = (String, Option<&'de str>);
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_str(OwnedStr)
    }
}

struct BorrowedStr(&'static str);
impl<'de> Visitor<'de> for BorrowedStr {
    type Value = (&'de str, Option<&'de str>);
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.0)
    }
    fn visit_borrowed_str<E: de::Error>(self, v: &'de str) -> Result<Self::Value, E> {
        Ok((v, Some(v)))
    }
}

struct OwnedStr;
impl<'de> Visitor<'de> for OwnedStr {
    type Value = (String, Option<&'de str>);
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a string")
    }
    fn visit_borrowed_str<E: de::Error>(self, v: &'de str) -> Result<Self::Value, E> {
        Ok((v.to_string(), Some(v)))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        Ok((v.to_string(), None))
    }
}

/// The graph's size as a file writes it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SizeDecl {
    /// `size: (width, height)` in pixels.
    Fixed(u32, u32),
    /// `size: "node"`: the size of what the node reads (an `ImageFile`'s image).
    Of(String),
}

struct SizeSeed;
impl<'de> DeserializeSeed<'de> for SizeSeed {
    type Value = SizeDecl;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}
impl<'de> Visitor<'de> for SizeSeed {
    type Value = SizeDecl;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an image size (width, height) in pixels, or the name of a node whose image sets it")
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        Ok(SizeDecl::Of(v.to_string()))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut dims = Vec::new();
        while let Some(v) = seq.next_element_seed(NumberSeed)? {
            dims.push(v);
        }
        match dims[..] {
            [Number::Int(w), Number::Int(h)] => {
                let fit = |v: i128| u32::try_from(v).map_err(|_| A::Error::custom(format!("image size {v} is not a valid pixel count")));
                Ok(SizeDecl::Fixed(fit(w)?, fit(h)?))
            }
            _ => Err(A::Error::custom("expected an image size (width, height) of two whole numbers")),
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum Number {
    Int(i128),
    Float(f64),
}

struct NumberSeed;
impl<'de> DeserializeSeed<'de> for NumberSeed {
    type Value = Number;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Number, D::Error> {
        d.deserialize_any(self)
    }
}
impl<'de> Visitor<'de> for NumberSeed {
    type Value = Number;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number")
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Number, E> {
        Ok(Number::Int(v as i128))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Number, E> {
        Ok(Number::Int(v as i128))
    }
    fn visit_i128<E: de::Error>(self, v: i128) -> Result<Number, E> {
        Ok(Number::Int(v))
    }
    fn visit_u128<E: de::Error>(self, v: u128) -> Result<Number, E> {
        Ok(Number::Int(v.min(i128::MAX as u128) as i128))
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Number, E> {
        Ok(Number::Float(v))
    }
}

struct NodesSeed<'a> {
    ctx: ParseCtx<'a>,
}
impl<'de> DeserializeSeed<'de> for NodesSeed<'_> {
    type Value = Vec<NodeDecl>;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_map(self)
    }
}
impl<'de> Visitor<'de> for NodesSeed<'_> {
    type Value = Vec<NodeDecl>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a map of node ids to nodes: { \"id\": Kind(...), ... }")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut nodes = Vec::new();
        while let Some((id, id_slice)) = map.next_key_seed(StrSeed)? {
            let id_span = id_slice.and_then(|s| self.ctx.span(s));
            let node = map.next_value_seed(NodeSeed { ctx: self.ctx, id: &id })?;
            nodes.push(NodeDecl { id, id_span, ..node });
        }
        Ok(nodes)
    }
}

/// One node value: `Kind(field: value, ...)`.
struct NodeSeed<'a, 'b> {
    ctx: ParseCtx<'a>,
    id: &'b str,
}
impl<'de> DeserializeSeed<'de> for NodeSeed<'_, '_> {
    type Value = NodeDecl;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<NodeDecl, D::Error> {
        d.deserialize_enum("node", &[], self)
    }
}
impl<'de> Visitor<'de> for NodeSeed<'_, '_> {
    type Value = NodeDecl;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a node: Kind(field: value, ...)")
    }
    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<NodeDecl, A::Error> {
        let ((kind, kind_slice), variant) = data.variant_seed(KeySeed)?;
        let Some(spec) = self.ctx.registry.get(kind) else {
            let span = kind_slice.and_then(|s| self.ctx.span(s));
            return Err(located(span, format!("node `{}`: unknown node kind `{kind}`; {}", self.id, suggest(kind, self.ctx.registry.kinds()))));
        };
        let fields = FieldsSeed { ctx: self.ctx, owner: self.id, kind: spec.kind, inputs: Some(spec), params: &spec.params };
        let (inputs, params) = struct_or_unit(variant, kind_slice, fields)?;
        Ok(NodeDecl {
            id: String::new(),
            id_span: None,
            spec: spec.clone(),
            kind_span: kind_slice.and_then(|s| self.ctx.span(s)),
            inputs,
            params,
        })
    }
}

/// `Name(fields...)` or a bare `Name` meaning "all defaults", told apart by looking past the
/// name (`name`, a slice of the source text) for a `(`, so an error inside the parentheses is
/// reported as itself rather than taken for a bare name.
fn struct_or_unit<'de, A: VariantAccess<'de>>(variant: A, name: Option<&str>, fields: FieldsSeed<'_, '_>) -> Result<(Vec<InputDecl>, Params), A::Error> {
    let rest = name.and_then(|n| fields.ctx.text.get(Span::of_slice(fields.ctx.source, fields.ctx.text, n)?.end..));
    match rest {
        Some(rest) if !opens_paren(rest) => variant.unit_variant().map(|()| (Vec::new(), Params::default())),
        _ => variant.struct_variant(&[], fields),
    }
}

/// Whether the next token of `rest` is `(`, skipping whitespace and comments as ron does.
fn opens_paren(mut rest: &str) -> bool {
    loop {
        rest = rest.trim_start();
        if let Some(r) = rest.strip_prefix("//") {
            rest = r.split_once('\n').map_or("", |(_, after)| after);
        } else if let Some(r) = rest.strip_prefix("/*") {
            rest = block_comment_end(r);
        } else {
            return rest.starts_with('(');
        }
    }
}

/// What follows a block comment whose `/*` has been read (ron's block comments nest).
fn block_comment_end(mut rest: &str) -> &str {
    let mut depth = 1;
    while depth > 0 {
        let (Some(close), open) = (rest.find("*/"), rest.find("/*")) else { return "" };
        match open {
            Some(o) if o < close => (depth, rest) = (depth + 1, &rest[o + 2..]),
            _ => (depth, rest) = (depth - 1, &rest[close + 2..]),
        }
    }
    rest
}

/// The fields of a node (inputs and parameters) or of an enum variant (parameters only).
#[derive(Clone, Copy)]
struct FieldsSeed<'a, 'b> {
    ctx: ParseCtx<'a>,
    owner: &'b str,
    kind: &'b str,
    inputs: Option<&'b NodeSpec>,
    params: &'b [ParamSpec],
}
impl<'de> Visitor<'de> for FieldsSeed<'_, '_> {
    type Value = (Vec<InputDecl>, Params);
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "the fields of `{}`", self.kind)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut inputs: Vec<InputDecl> = Vec::new();
        // The bundles given, and the inputs given by name: a member named on its own wins over
        // its bundle's (`Shade(gbuffer: "gbuf", normal: "bump.normal")`), in either order.
        let mut bundles: Vec<&str> = Vec::new();
        let mut named: Vec<&str> = Vec::new();
        let mut params = Params::default();
        while let Some((name, slice)) = map.next_key_seed(KeySeed)? {
            let key_span = slice.and_then(|s| self.ctx.span(s));
            if bundles.contains(&name) || named.contains(&name) || params.get(name).is_some() {
                return Err(located(key_span, format!("node `{}`: field `{name}` is given twice", self.owner)));
            }
            if let Some(spec) = self.inputs
                && spec.bundle_members(name).next().is_some()
            {
                let (node, slice) = map.next_value_seed(StrSeed).map_err(|e| {
                    relocate(e, key_span, &format!("node `{}`: bundle `{name}` takes a node id, \"node\"", self.owner))
                })?;
                let span = slice.and_then(|s| self.ctx.span(s)).or(key_span);
                bundles.extend(spec.bundle_members(name).next().and_then(|m| m.bundle));
                for member in spec.bundle_members(name).filter(|m| !named.contains(&m.name)) {
                    inputs.push(InputDecl { port: member.name, reference: format!("{node}.{}", member.name), span });
                }
            } else if let Some(input) = self.inputs.and_then(|s| s.find_input_or_member(name)) {
                let (reference, ref_slice) = map.next_value_seed(StrSeed).map_err(|e| {
                    relocate(e, key_span, &format!("node `{}`: input `{name}` takes a reference, \"node\" or \"node.port\"", self.owner))
                })?;
                let span = ref_slice.and_then(|s| self.ctx.span(s)).or(key_span);
                inputs.retain(|i| i.port != input.name);
                named.push(input.name);
                inputs.push(InputDecl { port: input.name, reference, span });
            } else if let Some(p) = self.params.iter().find(|p| p.name == name) {
                let (value, value_span) = map.next_value_seed(ValueSeed { ctx: self.ctx, owner: self.owner, spec: p, key_span })?;
                params.set(p.name, value, value_span.or(key_span));
            } else {
                let valid: Vec<&str> = match self.inputs {
                    Some(spec) => spec.field_names().collect(),
                    None => self.params.iter().map(|p| p.name).collect(),
                };
                let help = if valid.is_empty() { format!("`{}` takes no fields", self.kind) } else { suggest(name, valid.iter().copied()) };
                return Err(located(key_span, format!("node `{}`: `{}` has no field `{name}`; {help}", self.owner, self.kind)));
            }
        }
        Ok((inputs, params))
    }
}

/// One parameter value, read through its declared type.
struct ValueSeed<'a, 'b> {
    ctx: ParseCtx<'a>,
    owner: &'b str,
    spec: &'b ParamSpec,
    /// Where leaf errors point when the value itself has no span (numbers, tuples).
    key_span: Option<Span>,
}
impl<'de> DeserializeSeed<'de> for ValueSeed<'_, '_> {
    type Value = (ParamValue, Option<Span>);
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        let context = format!("node `{}`: `{}` expects {}", self.owner, self.spec.name, self.spec.ty);
        let wrong = |what: &str| located::<D::Error>(self.key_span, format!("{context}, found {what}"));
        let leaf = |e: D::Error| relocate(e, self.key_span, &context);
        match &self.spec.ty {
            ParamType::Float { .. } => match NumberSeed.deserialize(d).map_err(leaf)? {
                Number::Int(v) => Ok((ParamValue::Float(v as f64), None)),
                Number::Float(v) => Ok((ParamValue::Float(v), None)),
            },
            ParamType::Int { .. } => match NumberSeed.deserialize(d).map_err(leaf)? {
                Number::Int(v) => Ok((ParamValue::Int(v.clamp(i64::MIN as i128, i64::MAX as i128) as i64), None)),
                Number::Float(v) => Err(wrong(&format!("the fraction {v}"))),
            },
            ParamType::Bool => Ok((ParamValue::Bool(<bool as serde::Deserialize>::deserialize(d).map_err(leaf)?), None)),
            ParamType::Str => {
                let (s, slice) = StrSeed.deserialize(d).map_err(leaf)?;
                Ok((ParamValue::Str(s), slice.and_then(|s| self.ctx.span(s))))
            }
            ParamType::Path => {
                let (s, slice) = StrSeed.deserialize(d).map_err(leaf)?;
                Ok((ParamValue::Path(self.ctx.dir.join(s)), slice.and_then(|s| self.ctx.span(s))))
            }
            ParamType::Color => {
                let v = d.deserialize_tuple(4, FloatTuple).map_err(leaf)?;
                match v[..] {
                    [r, g, b] => Ok((ParamValue::Color([r, g, b, 1.0]), None)),
                    [r, g, b, a] => Ok((ParamValue::Color([r, g, b, a]), None)),
                    _ => Err(wrong(&format!("{} numbers", v.len()))),
                }
            }
            ParamType::Vec2 => {
                let v = d.deserialize_tuple(2, FloatTuple).map_err(leaf)?;
                match v[..] {
                    [x, y] => Ok((ParamValue::Vec2([x, y]), None)),
                    _ => Err(wrong(&format!("{} numbers", v.len()))),
                }
            }
            ParamType::Enum(variants) => d.deserialize_enum("", &[], EnumSeed { ctx: self.ctx, owner: self.owner, spec: self.spec, variants }),
            ParamType::Names => Ok((ParamValue::Names(d.deserialize_seq(NameList).map_err(leaf)?), None)),
            ParamType::Points => Ok((ParamValue::Points(d.deserialize_seq(PointList).map_err(leaf)?), None)),
        }
    }
}

struct NameList;
impl<'de> Visitor<'de> for NameList {
    type Value = Vec<String>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a list of names [\"a\", ...]")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<String>, A::Error> {
        let mut v = Vec::new();
        while let Some((name, _)) = seq.next_element_seed(StrSeed)? {
            v.push(name);
        }
        Ok(v)
    }
}

struct PointList;
impl<'de> Visitor<'de> for PointList {
    type Value = Vec<[f32; 3]>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a list of number triples [(x, y, z), ...] (a pair (x, y) is (x, y, 1))")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<[f32; 3]>, A::Error> {
        let mut v = Vec::new();
        while let Some(p) = seq.next_element_seed(TupleSeed)? {
            match p[..] {
                [x, y] => v.push([x, y, 1.0]),
                [x, y, w] => v.push([x, y, w]),
                _ => return Err(A::Error::custom(format!("a point is (x, y) or (x, y, weight), not {} numbers", p.len()))),
            }
        }
        Ok(v)
    }
}

struct TupleSeed;
impl<'de> DeserializeSeed<'de> for TupleSeed {
    type Value = Vec<f32>;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Vec<f32>, D::Error> {
        d.deserialize_tuple(3, FloatTuple)
    }
}

struct FloatTuple;
impl<'de> Visitor<'de> for FloatTuple {
    type Value = Vec<f32>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a tuple of numbers")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<f32>, A::Error> {
        let mut v = Vec::new();
        while let Some(n) = seq.next_element_seed(NumberSeed)? {
            v.push(match n {
                Number::Int(i) => i as f32,
                Number::Float(f) => f as f32,
            });
        }
        Ok(v)
    }
}

struct EnumSeed<'a, 'b> {
    ctx: ParseCtx<'a>,
    owner: &'b str,
    spec: &'b ParamSpec,
    variants: &'b [VariantSpec],
}
impl<'de> Visitor<'de> for EnumSeed<'_, '_> {
    type Value = (ParamValue, Option<Span>);
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{}", self.spec.ty)
    }
    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<Self::Value, A::Error> {
        let ((name, slice), variant) = data.variant_seed(KeySeed)?;
        let span = slice.and_then(|s| self.ctx.span(s));
        let Some(v) = self.variants.iter().find(|v| v.name == name) else {
            return Err(located(span, format!(
                "node `{}`: `{}` has no variant `{name}`; {}",
                self.owner,
                self.spec.name,
                suggest(name, self.variants.iter().map(|v| v.name))
            )));
        };
        let fields = FieldsSeed { ctx: self.ctx, owner: self.owner, kind: v.name, inputs: None, params: &v.fields };
        let (_, fields) = struct_or_unit(variant, slice, fields)?;
        Ok((ParamValue::Enum { variant: v.name.to_string(), fields }, span))
    }
}

struct OutputsSeed<'a> {
    ctx: ParseCtx<'a>,
}
impl<'de> DeserializeSeed<'de> for OutputsSeed<'_> {
    type Value = Vec<OutputDecl>;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_map(self)
    }
}
impl<'de> Visitor<'de> for OutputsSeed<'_> {
    type Value = Vec<OutputDecl>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a map of output names to \"node\" or (from: \"node\", format: Exr | Png8 | Png16, file: \"name\")")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut outputs = Vec::new();
        while let Some((name, slice)) = map.next_key_seed(StrSeed)? {
            let name_span = slice.and_then(|s| self.ctx.span(s));
            // The name becomes the file name: it may not lead out of the output directory.
            // (An escaped name has no span of its own: ron then places the error itself.)
            if !is_plain_file_name(&name) {
                return Err(located(name_span, format!("output name `{}` is not a plain file name inside the output directory; {PLAIN_FILE_NAME}", name.escape_debug())));
            }
            let mut out = map.next_value_seed(OutputSeed { ctx: self.ctx })?;
            out.name_span = name_span;
            if out.file.is_empty() {
                out.file = format!("{name}.{}", out.format.extension());
            }
            out.name = name;
            outputs.push(out);
        }
        Ok(outputs)
    }
}

const PLAIN_FILE_NAME: &str = "names may not be empty, contain `/`, `\\` or control characters, or be `.` or `..`";

/// A name that, joined to the output directory, stays a file directly inside it.
fn is_plain_file_name(name: &str) -> bool {
    !name.is_empty() && name != "." && name != ".." && !name.chars().any(|c| c == '/' || c == '\\' || c.is_control())
}

struct OutputSeed<'a> {
    ctx: ParseCtx<'a>,
}
impl<'de> DeserializeSeed<'de> for OutputSeed<'_> {
    type Value = OutputDecl;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<OutputDecl, D::Error> {
        d.deserialize_any(self)
    }
}
impl OutputSeed<'_> {
    fn decl(&self, reference: String, slice: Option<&str>) -> OutputDecl {
        OutputDecl {
            name: String::new(),
            name_span: None,
            reference,
            reference_span: slice.and_then(|s| self.ctx.span(s)),
            format: FileFormat::EXR,
            file: String::new(),
        }
    }
}
const OUTPUT_FIELDS: &[&str] = &["from", "format", "file", "pixels", "compression", "color_space"];
impl<'de> Visitor<'de> for OutputSeed<'_> {
    type Value = OutputDecl;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("\"node\", \"node.port\" or (from: \"node\", format: Exr | Png8 | Png16, file: \"name.ext\")")
    }
    fn visit_borrowed_str<E: de::Error>(self, v: &'de str) -> Result<OutputDecl, E> {
        Ok(self.decl(v.to_string(), Some(v)))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<OutputDecl, E> {
        Ok(self.decl(v.to_string(), None))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<OutputDecl, A::Error> {
        let mut out = self.decl(String::new(), None);
        let mut has_from = false;
        let (mut format_given, mut file_span) = (false, None);
        // EXR's own fields, applied once the format is known: the value and where it is written.
        let (mut pixels, mut compression, mut color_space) = (None, None, None);
        while let Some((key, slice_span)) = map.next_key_seed(KeySeed)? {
            match key {
                "color_space" => {
                    let (c, slice) = map.next_value_seed(KeySeed)?;
                    let span = slice.and_then(|s| self.ctx.span(s));
                    let names = ColorSpace::ALL.map(ColorSpace::name);
                    let c = ColorSpace::from_name(c).ok_or_else(|| located(span, format!("unknown colour space `{c}`; {}", suggest(c, names))))?;
                    color_space = Some((c, span));
                }
                "pixels" => {
                    let (p, slice) = map.next_value_seed(KeySeed)?;
                    let span = slice.and_then(|s| self.ctx.span(s));
                    let p = ExrPixels::from_name(p).ok_or_else(|| located(span, format!("unknown EXR pixel type `{p}`; {}", suggest(p, ExrPixels::NAMES))))?;
                    pixels = Some((p, span));
                }
                "compression" => {
                    let (c, slice) = map.next_value_seed(KeySeed)?;
                    let span = slice.and_then(|s| self.ctx.span(s));
                    let c = ExrCompression::from_name(c).ok_or_else(|| located(span, format!("unknown EXR compression `{c}`; {}", suggest(c, ExrCompression::NAMES))))?;
                    compression = Some((c, span));
                }
                "from" => {
                    let (r, slice) = map.next_value_seed(StrSeed)?;
                    out.reference = r;
                    out.reference_span = slice.and_then(|s| self.ctx.span(s));
                    has_from = true;
                }
                "format" => {
                    let (f, slice) = map.next_value_seed(KeySeed)?;
                    format_given = true;
                    out.format = match f {
                        "Exr" => FileFormat::EXR,
                        "Png8" => FileFormat::Png8,
                        "Png16" => FileFormat::Png16,
                        other => {
                            let span = slice.and_then(|s| self.ctx.span(s));
                            return Err(located(span, format!("unknown output format `{other}`; {}", suggest(other, ["Exr", "Png8", "Png16"]))));
                        }
                    };
                }
                "file" => {
                    let (f, slice) = map.next_value_seed(StrSeed)?;
                    if !is_plain_file_name(&f) {
                        let span = slice.and_then(|s| self.ctx.span(s));
                        return Err(located(span, format!("output file `{}` must be a plain file name inside the output directory; {PLAIN_FILE_NAME}", f.escape_debug())));
                    }
                    file_span = slice.and_then(|s| self.ctx.span(s));
                    out.file = f;
                }
                other => {
                    let span = slice_span.and_then(|s| self.ctx.span(s));
                    return Err(located(span, format!("unknown output field `{other}`; {}", suggest(other, OUTPUT_FIELDS.iter().copied()))));
                }
            }
        }
        if !has_from {
            return Err(A::Error::custom("an output needs `from: \"node\"`"));
        }
        // The file's extension and the format agree: the format follows the extension, and a
        // format the extension contradicts is an error (PNG bytes under an .exr name, say).
        if !out.file.is_empty() {
            let ext = out.file.rsplit_once('.').map(|(_, e)| e.to_ascii_lowercase());
            let of_ext = match ext.as_deref() {
                Some("exr") => Some(FileFormat::EXR),
                Some("png") => Some(if out.format == FileFormat::Png16 { FileFormat::Png16 } else { FileFormat::Png8 }),
                _ => None,
            };
            match of_ext {
                None => return Err(located(file_span, format!("output file `{}` needs the extension of its format: `.exr` or `.png`", out.file))),
                Some(f) if format_given && f != out.format => {
                    let stem = out.file.rsplit_once('.').map_or(out.file.as_str(), |(s, _)| s);
                    return Err(located(file_span, format!("output file `{}` is named as {} but its format is {}: name it `{stem}.{}`, or leave `format` out to follow the name", out.file, f.name(), out.format.name(), out.format.extension())));
                }
                Some(f) => out.format = f,
            }
        }
        match &mut out.format {
            FileFormat::Exr(encoding) => {
                encoding.pixels = pixels.map_or(encoding.pixels, |(p, _)| p);
                encoding.compression = compression.map_or(encoding.compression, |(c, _)| c);
                if let Some((c, span)) = color_space {
                    if !c.is_linear() {
                        return Err(located(span, "an EXR output holds linear light: LinearRec709, AcesCg or Aces2065 (Srgb is for PNG)".to_string()));
                    }
                    encoding.color_space = c;
                }
            }
            png => {
                if let Some((field, span)) = pixels.map(|(_, s)| ("pixels", s)).or(compression.map(|(_, s)| ("compression", s))) {
                    return Err(located(span, format!("`{field}` is an EXR setting, and this output is {}", png.name())));
                }
                if let Some((c, span)) = color_space.filter(|(c, _)| *c != ColorSpace::Srgb) {
                    return Err(located(span, format!("a PNG output is sRGB, not {}: write an EXR for a linear space", c.name())));
                }
            }
        }
        Ok(out)
    }
}

/// Parses a `--set NODE.PARAM=VALUE` value through the parameter's declared type.
pub fn parse_param_value(spec: &ParamSpec, owner: &str, id: SourceId, dir: &Path, registry: &Registry, sources: &SourceMap) -> Result<(ParamValue, Option<Span>), Diagnostic> {
    // A value set on the command line names no inline scene: it reads nothing while parsed.
    let ctx = ParseCtx { registry, source: id, text: sources.text(id), dir, inputs: &mirage_core::inputs::DEFAULT_INPUTS };
    parse_with(ValueSeed { ctx, owner, spec, key_span: None }, id, sources)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ParamSpec;

    fn parse(nodes: &str) -> Result<Document, (String, (usize, usize))> {
        let mut registry = Registry::default();
        let constant = VariantSpec::with("Constant", "", vec![ParamSpec::color("color", [0.5; 4], "")]);
        let pattern = ParamSpec::choice("pattern", "Constant", vec![constant, VariantSpec::unit("Checker", "")], "");
        registry.register(NodeSpec::new("Pattern", "").param(pattern)).unwrap();
        let mut sources = SourceMap::default();
        let id = sources.add("t.ron", format!("Graph(nodes: {{ {nodes} }})"), None);
        parse_document(id, Path::new(""), &registry, &Default::default(), &sources).map_err(|d| (d.first().message.clone(), d.first().line_col(&sources).unwrap()))
    }

    fn pattern_of(doc: &Document) -> Option<String> {
        doc.nodes[0].params.get("pattern").map(|v| v.to_string())
    }

    #[test]
    fn a_bare_name_is_told_from_fields_by_what_follows_it() {
        assert_eq!(pattern_of(&parse(r#""b": Pattern"#).unwrap()), None);
        assert_eq!(pattern_of(&parse(r#""b": Pattern /* ( */ , "c": Pattern"#).unwrap()), None);
        assert_eq!(pattern_of(&parse(r#""b": Pattern(pattern: Checker)"#).unwrap()).as_deref(), Some("Checker"));
        let commented = "\"b\": Pattern // (\n /* a /* nested */ comment */ (pattern: Constant (color: (1, 0, 0)))";
        assert_eq!(pattern_of(&parse(commented).unwrap()).as_deref(), Some("Constant(color: (1, 0, 0, 1))"));
    }

    #[test]
    fn an_error_inside_the_parentheses_is_reported_as_itself() {
        // Once taken for a bare `Constant` by its error text: ron then stopped at `0.5`.
        let (message, at) = parse(r#""c": Pattern(pattern: Constant(color: 0.5))"#).unwrap_err();
        assert!(message.starts_with("node `c`: `color` expects colour (r, g, b[, a])"), "{message}");
        assert_eq!(at, (1, 47), "at `color`");
        let (message, _) = parse(r#""c": Pattern(pattern: Checker(color: 0.5))"#).unwrap_err();
        assert!(message.contains("`Checker` takes no fields"), "{message}");
    }

    #[test]
    fn comments_are_skipped_as_ron_skips_them() {
        assert!(opens_paren(" \n\t("));
        assert!(opens_paren("// x\n("));
        assert!(opens_paren("/* a /* b */ c */ ("));
        assert!(!opens_paren("/* a /* b */ ( */ ,"));
        assert!(!opens_paren(", Pattern(x: 1)"));
        assert!(!opens_paren("/* unclosed ("));
        assert!(!opens_paren(""));
    }
}
