//! Validation: a [`Document`] becomes a [`Graph`] or a list of located diagnostics.

use crate::diagnostic::{Diagnostic, Diagnostics, SourceMap, Span, suggest};
use crate::document::{Document, NodeDecl, SceneSource, SizeDecl};
use crate::graph::{Edge, Graph, GraphNode, GraphOutput, PortRef};
use crate::param::{ParamSpec, ParamType, ParamValue, Params};
use crate::spec::OutputFormat;
use crate::types::PortType;
use petgraph::graph::{DiGraph, NodeIndex};
use mirage_core::InputLimits;
use mirage_core::io::FileFormat;
use std::collections::HashMap;

/// What a graph may ask for, checked before anything is allocated: what the backend that will
/// run it can take, the memory and work a frame may cost, and what the files it names may be.
#[derive(Clone, Debug)]
pub struct Limits {
    /// Largest width or height of an image.
    pub max_dimension: u32,
    /// Largest total of image memory a plan may allocate.
    pub max_bytes: u64,
    /// Largest number of pixel evaluations a frame may take: each step's pixels times the
    /// subframes it runs for (an estimate of the run's time, checked before it starts).
    pub max_work: u64,
    /// What the files the graph, its scene and their parameters name may be (where, how big).
    pub inputs: InputLimits,
}

impl Default for Limits {
    fn default() -> Self {
        // The smallest max 2D texture size of the adapters mirage targets (lavapipe: 16384).
        Self { max_dimension: 16384, max_bytes: 8 << 30, max_work: 1 << 37, inputs: InputLimits::default() }
    }
}

pub fn resolve(doc: &Document, _registry: &crate::Registry, limits: &Limits, sources: &mut SourceMap) -> Result<Graph, Diagnostics> {
    let mut errors = Vec::new();
    let size = check_size(doc, limits, &mut errors);
    let scene = match &doc.scene {
        None => None,
        Some((SceneSource::Inline(scene), _)) => Some(scene.clone()),
        Some((SceneSource::File(path), span)) => match load_scene(path, *span, &limits.inputs, sources) {
            Ok(scene) => Some(scene),
            Err(d) => {
                errors.push(d);
                None
            }
        },
    };

    // Node ids: unique, then instances with defaults and checked parameters.
    let mut dag: DiGraph<GraphNode, Edge> = DiGraph::with_capacity(doc.nodes.len(), doc.nodes.len());
    let mut by_id: HashMap<&str, NodeIndex> = HashMap::with_capacity(doc.nodes.len());
    let mut params_failed = Vec::new();
    for decl in &doc.nodes {
        if by_id.contains_key(decl.id.as_str()) {
            errors.push(Diagnostic::new(format!("duplicate node id `{}`", decl.id)).at(decl.id_span).node(&decl.id).help("node ids must be unique"));
            continue;
        }
        let before = errors.len();
        let params = check_params(decl, scene.as_deref(), doc.scene.is_some(), &limits.inputs, &mut errors);
        let params_ok = errors.len() == before;
        let output_formats = decl
            .spec
            .outputs
            .iter()
            .map(|o| match o.format {
                OutputFormat::Fixed(f) => f,
                // A kind whose format parameter is missing or names no pixel format is a bug in
                // the kind: reported, not replaced by f32. (Formats are unused once a graph fails.)
                OutputFormat::FromParam | OutputFormat::Param(_) => {
                    let name = if let OutputFormat::Param(name) = o.format { name } else { "format" };
                    params.pixel_format_named(name).unwrap_or_else(|e| {
                        if params_ok {
                            errors.push(Diagnostic::new(e.to_string()).at(decl.kind_span).node(&decl.id));
                        }
                        mirage_core::PixelFormat::Rgba32Float
                    })
                }
            })
            .collect();
        let node = GraphNode {
            id: decl.id.clone(),
            spec: decl.spec.clone(),
            params,
            inputs: vec![None; decl.spec.inputs.len()],
            input_spans: vec![None; decl.spec.inputs.len()],
            output_formats,
            span: decl.kind_span.or(decl.id_span),
        };
        let index = dag.add_node(node);
        by_id.insert(&decl.id, index);
        if !params_ok {
            params_failed.push(index);
        }
    }
    // `size: "node"`: the size of what that node reads, once its parameters are checked (a node
    // whose parameters failed has its errors reported already, and no size).
    let size = match (&doc.size, size) {
        (Some((SizeDecl::Of(id), _)), _) if by_id.get(id.as_str()).is_some_and(|n| params_failed.contains(n)) => None,
        (Some((SizeDecl::Of(id), span)), _) => size_of_node(id, *span, &dag, &by_id, limits, &mut errors),
        (_, size) => size,
    };
    // Warnings at the graph's size (an image that will be resampled without being told how).
    let mut warnings = Vec::new();
    if let Some(size) = size {
        for (decl, &node) in doc.nodes.iter().filter_map(|d| by_id.get(d.id.as_str()).map(|n| (d, n))) {
            let n = &dag[node];
            if let Some(warn) = n.spec.size_warning
                && n.id == decl.id
                && let Some((param, message)) = warn(&n.params, size)
            {
                warnings.push(Diagnostic::warning(message).at(decl.params.span(param).or(decl.kind_span)).node(&decl.id));
            }
        }
    }

    // Edges: every reference names an existing node and port of an accepted type.
    let mut edge_spans: HashMap<(NodeIndex, NodeIndex), Option<Span>> = HashMap::new();
    for decl in &doc.nodes {
        let Some(&to) = by_id.get(decl.id.as_str()) else { continue };
        if dag[to].id != decl.id || dag[to].span != decl.kind_span.or(decl.id_span) {
            continue; // a duplicate, already reported
        }
        let mut missing_bundles: Vec<&str> = Vec::new();
        for (i, input) in decl.spec.inputs.iter().enumerate() {
            let Some(given) = decl.inputs.iter().find(|g| g.port == input.name) else {
                match input.bundle {
                    Some(b) if input.required && !missing_bundles.contains(&b) => {
                        missing_bundles.push(b);
                        errors.push(
                            Diagnostic::new(format!("missing required input `{b}` of `{}`", decl.spec.kind))
                                .at(decl.kind_span)
                                .node(&decl.id)
                                .help(format!("add `{b}: \"node\"` naming a node with outputs {}", bundle_ports(&decl.spec, b))),
                        );
                    }
                    None if input.required => errors.push(
                        Diagnostic::new(format!("missing required input `{}` of `{}`", input.name, decl.spec.kind))
                            .at(decl.kind_span)
                            .node(&decl.id)
                            .help(format!("add `{}: \"node\"` (accepts {})", input.name, input.accepts)),
                    ),
                    _ => {}
                }
                continue;
            };
            let Some(from) = lookup(&given.reference, given.span, &decl.id, &dag, &by_id, &mut errors) else { continue };
            let found = dag[from.node].output_type(from.port);
            if !input.accepts.accepts(found) {
                errors.push(
                    Diagnostic::new(format!(
                        "input `{}` expects {}, but `{}` gives {found}",
                        input.name, input.accepts, given.reference
                    ))
                    .at(given.span)
                    .node(&decl.id),
                );
                continue;
            }
            // Data ports (depth, G-buffer, scalars) carry a value in every channel they have: a
            // format that drops one that is read would hand the reader 0 or 1 in its place.
            let kept = dag[from.node].output_formats[from.port];
            let read = decl.spec.reads_channels.map_or(crate::plan::ALL_CHANNELS, |f| f(&dag[to].params, input.name));
            let kept_mask = (1u8 << kept.channels()) - 1;
            if !matches!(found, PortType::Color { .. }) && read & !kept_mask != 0 {
                let names = |mask: u8| "rgba".chars().enumerate().filter(|&(c, _)| mask & (1 << c) != 0).map(|(_, c)| c).collect::<String>();
                errors.push(
                    Diagnostic::new(format!(
                        "input `{}` reads channels .{} of `{}`, which is stored as {} (it keeps only .{})",
                        input.name,
                        names(read),
                        given.reference,
                        kept.name(),
                        names(kept_mask)
                    ))
                    .at(given.span)
                    .node(&decl.id)
                    .help("give that output a format with every channel read (Rgba32Float keeps all four)"),
                );
                continue;
            }
            dag[to].inputs[i] = Some(from);
            dag[to].input_spans[i] = given.span;
            dag.add_edge(from.node, to, Edge { from_port: from.port, to_input: i });
            edge_spans.entry((from.node, to)).or_insert(given.span);
        }
    }

    // Outputs: unique names, each naming a real port.
    let mut outputs = Vec::new();
    for out in &doc.outputs {
        if outputs.iter().any(|o: &GraphOutput| o.name == out.name) {
            errors.push(Diagnostic::new(format!("duplicate output name `{}`", out.name)).at(out.name_span));
            continue;
        }
        // Outputs that name one file are the layers of one multi-layer EXR, written alike.
        if let Some(other) = doc.outputs.iter().take_while(|o| !std::ptr::eq(*o, out)).find(|o| o.file == out.file) {
            let problem = match (other.format, out.format) {
                (FileFormat::Exr(a), FileFormat::Exr(b)) if a != b => Some(format!("output `{}` shares `{}` with `{}`, as a layer of one EXR file, but not its encoding ({} against {}): give both the same `pixels`, `compression` and `color_space`", out.name, out.file, other.name, out.format, other.format)),
                (FileFormat::Exr(_), FileFormat::Exr(_)) => None,
                _ => Some(format!("outputs `{}` and `{}` both write `{}`: only an EXR file holds several outputs (as layers)", other.name, out.name, out.file)),
            };
            if let Some(problem) = problem {
                errors.push(Diagnostic::new(problem).at(out.name_span));
                continue;
            }
        }
        let span = out.reference_span.or(out.name_span);
        let Some(from) = lookup(&out.reference, span, &format!("output {}", out.name), &dag, &by_id, &mut errors) else { continue };
        // Every port is an image: an environment map is written in its layout.
        let ty = dag[from.node].output_type(from.port);
        outputs.push(GraphOutput { name: out.name.clone(), from, ty, format: out.format, file: out.file.clone(), span });
    }
    if doc.outputs.is_empty() {
        errors.push(Diagnostic::new("the graph has no outputs").at(doc.span).help("add `outputs: { \"name\": \"node\" }`"));
    }

    if let Some(cycle) = find_cycle(&dag) {
        let names: Vec<&str> = cycle.iter().map(|&n| dag[n].id.as_str()).collect();
        // Point at the first node's reference to its predecessor on the cycle.
        let closing = (cycle[cycle.len() - 1], cycle[0]);
        let span = edge_spans.get(&closing).copied().flatten().or(dag[cycle[0]].span);
        errors.push(Diagnostic::new(format!("the graph has a cycle: {} → {}", names.join(" → "), names[0])).at(span).node(names[0]));
    }

    if !errors.is_empty() {
        return Err(Diagnostics(errors));
    }
    Ok(Graph { source: doc.source, size: size.unwrap_or((1, 1)), scene, inputs: limits.inputs.clone(), dag, outputs, warnings })
}

/// The size of what node `id` reads, for `size: "id"`, within the backend's limit.
fn size_of_node(id: &str, span: Option<Span>, dag: &DiGraph<GraphNode, Edge>, by_id: &HashMap<&str, NodeIndex>, limits: &Limits, errors: &mut Vec<Diagnostic>) -> Option<(u32, u32)> {
    let Some(&node) = by_id.get(id) else {
        errors.push(Diagnostic::new(format!("`size: \"{id}\"` names no node")).at(span).help(suggest(id, by_id.keys().copied())));
        return None;
    };
    let n = &dag[node];
    let Some(natural) = n.spec.natural_size else {
        errors.push(Diagnostic::new(format!("`size: \"{id}\"`: a `{}` has no size of its own", n.spec.kind)).at(span).help("name an `ImageFile`, or write `size: (width, height)`"));
        return None;
    };
    match natural(&n.params) {
        Err(e) => {
            errors.push(Diagnostic::new(format!("`size: \"{id}\"`: {e}")).at(span));
            None
        }
        Ok((w, h)) => check_dimensions(w, h, span, limits, errors),
    }
}

fn bundle_ports(spec: &crate::NodeSpec, bundle: &str) -> String {
    spec.bundle_members(bundle).map(|m| format!("`{}`", m.name)).collect::<Vec<_>>().join(", ")
}

/// Reads and checks a scene file; its errors point into it (it joins `sources`).
fn load_scene(path: &std::path::Path, span: Option<Span>, inputs: &InputLimits, sources: &mut SourceMap) -> Result<std::sync::Arc<mirage_scene::Scene>, Diagnostic> {
    if let Some(why) = inputs.read.problem(path) {
        return Err(Diagnostic::new(format!("scene file `{}` {why}", path.display())).at(span));
    }
    let text = crate::read_source(path).map_err(|e| Diagnostic::new(format!("scene file: {e}")).at(span))?;
    let id = sources.add(path.display().to_string(), text, Some(path));
    let dir = path.parent().unwrap_or(std::path::Path::new(""));
    mirage_scene::parse_scene(sources.text(id), "", dir, inputs).map(std::sync::Arc::new).map_err(|e| {
        let at = (e.line > 0).then(|| sources.offset(id, e.line, e.col));
        Diagnostic::new(e.message).at(at.map(|o| Span { source: id, start: o, end: o }).or(span))
    })
}

/// A fixed `size`, checked; `None` for none, a bad one, or one taken from a node (see
/// [`size_of_node`]).
fn check_size(doc: &Document, limits: &Limits, errors: &mut Vec<Diagnostic>) -> Option<(u32, u32)> {
    match &doc.size {
        None => {
            errors.push(Diagnostic::new("the graph has no `size`").at(doc.span).help("add `size: (width, height)`, or `size: \"node\"` to take an ImageFile's"));
            None
        }
        Some((SizeDecl::Fixed(w, h), span)) => check_dimensions(*w, *h, *span, limits, errors),
        Some((SizeDecl::Of(_), _)) => None,
    }
}

fn check_dimensions(w: u32, h: u32, span: Option<Span>, limits: &Limits, errors: &mut Vec<Diagnostic>) -> Option<(u32, u32)> {
    if w == 0 || h == 0 {
        errors.push(Diagnostic::new(format!("image size {w}×{h} has a zero dimension")).at(span).help("width and height must be at least 1"));
        return None;
    }
    if w > limits.max_dimension || h > limits.max_dimension {
        errors.push(
            Diagnostic::new(format!("image size {w}×{h} exceeds the backend's limit of {0}×{0}", limits.max_dimension)).at(span),
        );
        return None;
    }
    Some((w, h))
}

/// Resolves `"node"` or `"node.port"` to a port.
fn lookup(
    reference: &str,
    span: Option<Span>,
    owner: &str,
    dag: &DiGraph<GraphNode, Edge>,
    by_id: &HashMap<&str, NodeIndex>,
    errors: &mut Vec<Diagnostic>,
) -> Option<PortRef> {
    let (id, port) = match by_id.get(reference) {
        Some(_) => (reference, None),
        None => match reference.rsplit_once('.') {
            Some((id, port)) if by_id.contains_key(id) => (id, Some(port)),
            _ => (reference, None),
        },
    };
    let Some(&node) = by_id.get(id) else {
        errors.push(
            Diagnostic::new(format!("`{reference}` names no node"))
                .at(span)
                .node(owner)
                .help(suggest(id, by_id.keys().copied())),
        );
        return None;
    };
    let spec = &dag[node].spec;
    let port = match port {
        None if spec.outputs.is_empty() => {
            errors.push(Diagnostic::new(format!("node `{id}` (`{}`) has no outputs", spec.kind)).at(span).node(owner));
            return None;
        }
        None => 0,
        Some(p) => match spec.find_output(p) {
            Some((i, _)) => i,
            None => {
                errors.push(
                    Diagnostic::new(format!("`{}` has no output port `{p}`", spec.kind))
                        .at(span)
                        .node(owner)
                        .help(suggest(p, spec.outputs.iter().map(|o| o.name))),
                );
                return None;
            }
        },
    };
    Some(PortRef { node, port })
}

/// Fills defaults and checks each parameter against its declared type and range.
fn check_params(decl: &NodeDecl, scene: Option<&mirage_scene::Scene>, scene_named: bool, inputs: &InputLimits, errors: &mut Vec<Diagnostic>) -> Params {
    let mut params = Params::default();
    let before = errors.len();
    fill(&decl.spec.params, &decl.params, &mut params, decl, decl.kind_span, inputs, errors);
    if errors.len() > before {
        return params;
    }
    let locate = |(param, message): (&str, String)| Diagnostic::new(message).at(decl.params.span(param).or(decl.kind_span)).node(&decl.id);
    if let Some(check) = decl.spec.check
        && let Err(e) = check(&params)
    {
        errors.push(locate(e));
    }
    if let Some(check) = decl.spec.connection_check
        && let Err(e) = check(&params, &|name| decl.inputs.iter().any(|i| i.port == name))
    {
        errors.push(locate(e));
    }
    // A scene that failed to load is reported once, not again by every node that needs it.
    if let Some(check) = decl.spec.scene_check
        && (scene.is_some() || !scene_named)
        && let Err(e) = check(&params, scene)
    {
        errors.push(locate(e));
    }
    params
}

fn fill(specs: &[ParamSpec], given: &Params, out: &mut Params, decl: &NodeDecl, owner_span: Option<Span>, inputs: &InputLimits, errors: &mut Vec<Diagnostic>) {
    for spec in specs {
        let (value, span) = match (given.get(spec.name), &spec.default) {
            (Some(v), _) => (v.clone(), given.span(spec.name)),
            (None, Some(d)) => (d.clone(), None),
            (None, None) => {
                errors.push(
                    Diagnostic::new(format!("missing required parameter `{}` ({})", spec.name, spec.ty)).at(owner_span).node(&decl.id),
                );
                continue;
            }
        };
        let value = match value {
            ParamValue::Enum { variant, fields } => {
                let ParamType::Enum(variants) = &spec.ty else { unreachable!("enum values come from enum types") };
                let vspec = variants.iter().find(|v| v.name == variant).expect("parsed variants are declared");
                let mut filled = Params::default();
                fill(&vspec.fields, &fields, &mut filled, decl, span.or(owner_span), inputs, errors);
                ParamValue::Enum { variant, fields: filled }
            }
            other => {
                if let Some(problem) = check_value(spec, &other, inputs) {
                    errors.push(Diagnostic::new(problem).at(span.or(owner_span)).node(&decl.id));
                }
                other
            }
        };
        out.set(spec.name, value, span);
    }
}

fn check_value(spec: &ParamSpec, value: &ParamValue, inputs: &InputLimits) -> Option<String> {
    let name = spec.name;
    match (&spec.ty, value) {
        (ParamType::Float { min, max }, ParamValue::Float(v)) => {
            if !v.is_finite() {
                Some(format!("`{name}` must be finite, found {v}"))
            } else if !(*v as f32).is_finite() {
                // Nodes compute in f32 on both backends: a value finite only in f64 would be ±inf there.
                Some(format!("`{name}` = {v} is beyond what a 32-bit float holds (|x| ≤ {:e})", f32::MAX))
            } else if v < min || v > max {
                Some(format!("`{name}` = {v} is out of range: expected {}", spec.ty))
            } else {
                None
            }
        }
        (ParamType::Int { min, max }, ParamValue::Int(v)) => {
            (v < min || v > max).then(|| format!("`{name}` = {v} is out of range: expected {}", spec.ty))
        }
        (ParamType::Color, ParamValue::Color(c)) => {
            if c.iter().any(|x| !x.is_finite()) {
                Some(format!("`{name}` must be finite, found {value}"))
            } else if !(0.0..=1.0).contains(&c[3]) {
                // Colour channels may be HDR or negative; alpha is a coverage in [0, 1].
                Some(format!("`{name}` has alpha {}, outside [0, 1]", c[3]))
            } else {
                None
            }
        }
        (ParamType::Vec2, ParamValue::Vec2(c)) => {
            c.iter().any(|x| !x.is_finite()).then(|| format!("`{name}` must be finite, found {value}"))
        }
        (ParamType::Points, ParamValue::Points(points)) => {
            points.iter().flatten().any(|x| !x.is_finite()).then(|| format!("`{name}` must be finite, found {value}"))
        }
        // A path names an image file: readable, and its header within the budget.
        (ParamType::Path, ParamValue::Path(p)) => match inputs.read.problem(p) {
            Some(why) => Some(format!("file `{}` {why}", p.display())),
            None => mirage_core::io::probe_image(p, inputs.image_pixels).err().map(|e| e.to_string()),
        },
        _ => None,
    }
}

/// The nodes along one cycle, in edge order, if the graph has any.
fn find_cycle(dag: &DiGraph<GraphNode, Edge>) -> Option<Vec<NodeIndex>> {
    if !petgraph::algo::is_cyclic_directed(dag) {
        return None;
    }
    let scc = petgraph::algo::tarjan_scc(dag).into_iter().find(|c| c.len() > 1 || dag.contains_edge(c[0], c[0]))?;
    let start = *scc.iter().min()?;
    // Shortest path start → … → start inside the component (breadth first).
    let mut parent: HashMap<NodeIndex, NodeIndex> = HashMap::new();
    let mut queue = std::collections::VecDeque::from([start]);
    while let Some(n) = queue.pop_front() {
        for next in dag.neighbors(n) {
            if next == start {
                let mut path = vec![n];
                while let Some(&p) = parent.get(path.last()?) {
                    path.push(p);
                }
                if *path.last()? != start {
                    path.push(start);
                }
                path.reverse();
                path.dedup();
                return Some(path);
            }
            if scc.contains(&next) && next != start && !parent.contains_key(&next) {
                parent.insert(next, n);
                queue.push_back(next);
            }
        }
    }
    Some(scc)
}
