//! The compiled plan: plain data that a backend executes and a person can print.

use crate::param::Params;
use crate::spec::NodeSpec;
use crate::types::PortType;
use mirage_core::io::FileFormat;
use mirage_core::{ContextDims, PixelFormat};
use serde::Serialize;
use std::fmt;
use std::sync::Arc;

pub type ResourceId = usize;

/// One node to run, in order.
#[derive(Clone, Debug, Serialize)]
pub struct Step {
    pub node: String,
    pub kind: &'static str,
    #[serde(skip)]
    pub spec: Arc<NodeSpec>,
    #[serde(serialize_with = "serialize_params")]
    pub params: Params,
    /// One per declared input; `None` for an unconnected optional input.
    pub inputs: Vec<Option<ResourceId>>,
    /// One per declared output; `None` for an output nothing reads, which is culled: it has no
    /// resource and the node need not compute it (see [`Step::is_live`]).
    pub outputs: Vec<Option<ResourceId>>,
    /// The storage format of each declared output.
    #[serde(serialize_with = "serialize_formats")]
    pub formats: Vec<PixelFormat>,
    /// The parts of the subframe context this step's results depend on.
    #[serde(serialize_with = "serialize_dims")]
    pub varying: ContextDims,
}

impl Step {
    /// Whether output `port` is read by anything: a node computes only its live outputs.
    pub fn is_live(&self, port: usize) -> bool {
        self.outputs.get(port).is_some_and(Option::is_some)
    }
    /// The resources of the live outputs.
    pub fn live_outputs(&self) -> impl Iterator<Item = ResourceId> + '_ {
        self.outputs.iter().flatten().copied()
    }
}

/// A logical image: written once by its producer, read until `last_use`.
#[derive(Clone, Debug, Serialize)]
pub struct Resource {
    pub id: ResourceId,
    /// `node.port` of the producer.
    pub name: String,
    #[serde(serialize_with = "serialize_port_type")]
    pub ty: PortType,
    #[serde(serialize_with = "serialize_format")]
    pub format: PixelFormat,
    pub size: (u32, u32),
    pub bytes: u64,
    /// The channels something reads (bit i: channel i; a graph output reads all four). Its
    /// producer may leave the others unspecified.
    pub channels: u8,
    /// Where its lifetime starts, as a step index in the order the executors run the top-level
    /// steps: a resource written or read inside a subframe region lives for the whole span of
    /// the region's outermost driver.
    pub first_use: usize,
    /// Where it ends: its last reader in that order (`steps.len()` when a graph output keeps it
    /// to the end).
    pub last_use: usize,
    /// The physical slot it lives in (resources with disjoint lifetimes share slots).
    pub slot: usize,
}

/// A physical allocation shared by resources of one format and size.
#[derive(Clone, Debug, Serialize)]
pub struct Slot {
    #[serde(serialize_with = "serialize_format")]
    pub format: PixelFormat,
    pub size: (u32, u32),
    pub bytes: u64,
    pub resources: Vec<ResourceId>,
    /// It holds only intermediates of fused passes ([`FusedPass::internal`]): a backend that
    /// runs those passes fused never allocates it; one that runs them step by step does.
    pub fused: bool,
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub struct MemoryReport {
    /// Every resource in its own allocation.
    pub naive_bytes: u64,
    /// The slots the aliasing plan allocates (all live for the whole execution), less the
    /// fused ones.
    pub aliased_bytes: u64,
    /// The largest total of resources alive at one step, fused intermediates left out: no plan
    /// can do better.
    pub lower_bound_bytes: u64,
    /// The slots of fused intermediates: allocated only where a fused pass runs step by step.
    pub fused_bytes: u64,
}

impl MemoryReport {
    /// The report of `resources` in `slots` over `steps` steps; `internal` resources (fused
    /// intermediates) take no memory when their passes run fused.
    pub fn of(resources: &[Resource], slots: &[Slot], steps: usize, internal: &[ResourceId]) -> Self {
        let mut delta = vec![0i128; steps + 2];
        let is_internal = membership(internal, resources.len());
        for r in resources.iter().filter(|r| !is_internal[r.id]) {
            delta[r.first_use] += r.bytes as i128;
            delta[r.last_use + 1] -= r.bytes as i128;
        }
        let (mut live, mut peak) = (0i128, 0i128);
        for d in delta {
            live += d;
            peak = peak.max(live);
        }
        let slot_bytes = |fused: bool| slots.iter().filter(|s| s.fused == fused).map(|s| s.bytes).sum();
        MemoryReport {
            naive_bytes: resources.iter().map(|r| r.bytes).sum(),
            aliased_bytes: slot_bytes(false),
            lower_bound_bytes: peak as u64,
            fused_bytes: slot_bytes(true),
        }
    }
}

/// Every channel of an RGBA texel, as a [`Resource::channels`] mask.
pub const ALL_CHANNELS: u8 = 0b1111;

/// `ids` as a membership table over `0..n` (lookups in constant time: plans have 10,000 steps).
pub(crate) fn membership(ids: &[ResourceId], n: usize) -> Vec<bool> {
    let mut table = vec![false; n];
    for &id in ids {
        if let Some(t) = table.get_mut(id) {
            *t = true;
        }
    }
    table
}

/// Consecutive steps that run as one pass, a band of rows at a time: a chain of per-pixel
/// steps, possibly behind a step that writes rows (a raster: forward shading). Fusing changes
/// no result: every intermediate is still rounded to its declared format.
#[derive(Clone, Debug, Serialize)]
pub struct FusedPass {
    /// The steps in the order they run, all in one place (the top level or one subframe loop).
    pub steps: Vec<usize>,
    /// Whether the first step writes rows ([`Fusion::Rows`](crate::Fusion::Rows)) and the rest
    /// run on each of its bands.
    pub rows_head: bool,
    /// What lives only inside the pass: written and read by its steps and by nothing else, so
    /// a backend that fuses keeps it in band buffers and never stores it as an image.
    pub internal: Vec<ResourceId>,
    /// The driver whose loop runs the pass and whose input the pass computes, when that driver
    /// accumulates pixel by pixel ([`Fusion::Accumulates`](crate::Fusion::Accumulates)): each
    /// band is added into its buffer inside the pass, in place of its per-subframe step.
    pub accumulates: Option<usize>,
}

/// The steps an accumulating node re-runs per subframe; everything else upstream runs once.
#[derive(Clone, Debug, Serialize)]
pub struct SubframeRegion {
    /// Step index of the node that drives the subframes.
    pub driver: usize,
    #[serde(serialize_with = "serialize_dims")]
    pub driven: ContextDims,
    /// Steps re-run per subframe, in order.
    pub varying_steps: Vec<usize>,
    /// Upstream steps of the driver that do not depend on what it drives: run once.
    pub invariant_steps: Vec<usize>,
    /// The steps the driver itself runs per subframe, in order: `varying_steps` less those a
    /// nested driver among them runs in its own loop.
    pub direct_steps: Vec<usize>,
}

#[derive(Clone, Debug, Serialize)]
pub struct PlanOutput {
    pub name: String,
    pub resource: ResourceId,
    #[serde(serialize_with = "serialize_port_type")]
    pub ty: PortType,
    #[serde(serialize_with = "serialize_display")]
    pub format: FileFormat,
    pub file: String,
}

#[derive(Clone, Debug, Serialize)]
pub struct Plan {
    pub size: (u32, u32),
    pub steps: Vec<Step>,
    /// The steps run once per frame, in order (drivers run their regions from here).
    pub top_steps: Vec<usize>,
    /// Ids of nodes no output needs, in file order: never run.
    pub culled: Vec<String>,
    /// `node.port` of the outputs of scheduled steps that nothing reads: never allocated.
    pub culled_outputs: Vec<String>,
    pub resources: Vec<Resource>,
    pub slots: Vec<Slot>,
    pub memory: MemoryReport,
    pub regions: Vec<SubframeRegion>,
    /// Runs of steps fused into one pass each (none in an [`unfused`](Plan::unfused) plan).
    pub fused: Vec<FusedPass>,
    pub outputs: Vec<PlanOutput>,
    /// The scene the graph names, shared by the nodes that draw it.
    #[serde(skip)]
    pub scene: Option<Arc<mirage_scene::Scene>>,
    /// The limits the graph was validated against: what its nodes read when they are created
    /// (image files) stays within them too.
    #[serde(skip)]
    pub inputs: mirage_core::InputLimits,
}

impl Plan {
    /// How many times a run reports progress: each top-level step once, and each subframe of a
    /// top-level driver once more.
    pub fn progress_ticks(&self) -> u64 {
        let subframes: u64 = self
            .regions
            .iter()
            .filter(|r| self.top_steps.contains(&r.driver))
            .map(|r| self.steps[r.driver].params.int("subframes").map_or(1, |n| n.max(1) as u64))
            .sum();
        self.top_steps.len() as u64 + subframes
    }

    /// The subframe region a step drives, if it drives one.
    pub fn region_of(&self, driver: usize) -> Option<&SubframeRegion> {
        self.regions.iter().find(|r| r.driver == driver)
    }
    /// The index in `fused` of the pass whose first step is `step`, if one starts there.
    pub fn fused_pass_at(&self, step: usize) -> Option<usize> {
        self.fused.iter().position(|p| p.steps[0] == step)
    }
    pub fn step(&self, node: &str) -> Option<&Step> {
        self.steps.iter().find(|s| s.node == node)
    }
    /// Storage format of a step's output port (culled or not).
    pub fn output_format(&self, step: &Step, port: usize) -> PixelFormat {
        step.formats[port]
    }
    /// Type of whatever feeds a step's input, if connected.
    pub fn input_type(&self, step: &Step, input: usize) -> Option<PortType> {
        step.inputs[input].map(|r| self.resources[r].ty)
    }
    /// The same plan with every resource in a slot of its own: running it must give bit for bit
    /// what the aliased plan gives.
    pub fn unaliased(&self) -> Plan {
        let mut plan = self.clone();
        let internal = self.internal_resources();
        let is_internal = membership(&internal, self.resources.len());
        plan.slots = plan.resources.iter().map(|r| Slot { format: r.format, size: r.size, bytes: r.bytes, resources: vec![r.id], fused: is_internal[r.id] }).collect();
        for r in &mut plan.resources {
            r.slot = r.id;
        }
        plan.memory = MemoryReport::of(&plan.resources, &plan.slots, plan.steps.len(), &internal);
        plan
    }
    /// The same plan with no fused pass: every step runs on its own and every intermediate is an
    /// image, with lifetimes and slots for that order. Running it must give bit for bit what the
    /// fused plan gives.
    pub fn unfused(&self) -> Plan {
        self.with_fused(Vec::new())
    }
    /// The same plan with these fused passes instead of its own (a backend that fuses less than
    /// the compiler, or differently), lifetimes and slots allocated again.
    pub fn with_fused(&self, fused: Vec<FusedPass>) -> Plan {
        let mut plan = self.clone();
        plan.fused = fused;
        crate::compile::allocate(&mut plan);
        plan
    }
    /// Every fused pass's internal resources.
    pub fn internal_resources(&self) -> Vec<ResourceId> {
        self.fused.iter().flat_map(|p| p.internal.iter().copied()).collect()
    }
    /// The plan as JSON, its layout versioned by `schema_version` ([`PLAN_JSON_SCHEMA`]):
    /// parameters typed (numbers, booleans, strings, arrays, enums as `{"variant", "fields"}`),
    /// port types as objects (`{"kind": "Color", "alpha", "transfer"}`), formats by name.
    pub fn to_json(&self) -> String {
        let mut value = serde_json::to_value(self).expect("plans serialise");
        if let serde_json::Value::Object(map) = &mut value {
            map.insert("schema_version".into(), PLAN_JSON_SCHEMA.into());
        }
        serde_json::to_string_pretty(&value).expect("plans serialise")
    }
}

fn serialize_params<S: serde::Serializer>(p: &Params, s: S) -> Result<S::Ok, S::Error> {
    params_json(p).serialize(s)
}

/// Parameters as typed JSON: numbers, booleans and strings as themselves, colours and vectors
/// as arrays, an enum as `{"variant": NAME, "fields": {…}}`.
fn params_json(p: &Params) -> serde_json::Value {
    serde_json::Value::Object(p.iter().map(|(k, v)| (k.to_string(), param_json(v))).collect())
}

fn param_json(v: &crate::ParamValue) -> serde_json::Value {
    use crate::ParamValue as V;
    use serde_json::json;
    match v {
        V::Float(x) => json!(x),
        V::Int(x) => json!(x),
        V::Bool(x) => json!(x),
        V::Str(x) => json!(x),
        V::Path(x) => json!(x.display().to_string()),
        V::Color(c) => json!(c),
        V::Vec2(c) => json!(c),
        V::Enum { variant, fields } => json!({ "variant": variant, "fields": params_json(fields) }),
        V::Names(n) => json!(n),
        V::Points(p) => json!(p),
    }
}

/// A port type as JSON: `{"kind": "Color", "alpha": "premultiplied", "transfer": "linear"}`,
/// `{"kind": "GBuffer", "attribute": "normal"}`, or `{"kind": "Depth"}` and the like.
fn serialize_port_type<S: serde::Serializer>(t: &PortType, s: S) -> Result<S::Ok, S::Error> {
    use serde_json::json;
    let v = match t {
        PortType::Color { alpha, transfer } => json!({
            "kind": "Color",
            "alpha": if *alpha == mirage_core::color::Alpha::Premultiplied { "premultiplied" } else { "straight" },
            "transfer": if *transfer == mirage_core::color::Transfer::Linear { "linear" } else { "srgb" },
        }),
        PortType::GBuffer(attribute) => json!({ "kind": "GBuffer", "attribute": attribute }),
        PortType::Depth => json!({ "kind": "Depth" }),
        PortType::Scalar => json!({ "kind": "Scalar" }),
        PortType::EnvMap => json!({ "kind": "EnvMap" }),
    };
    v.serialize(s)
}
fn serialize_dims<S: serde::Serializer>(d: &ContextDims, s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(d.names())
}
fn serialize_formats<S: serde::Serializer>(f: &[PixelFormat], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(f.iter().map(|f| f.name()))
}
fn serialize_format<S: serde::Serializer>(f: &PixelFormat, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(f.name())
}
fn serialize_display<S: serde::Serializer, T: fmt::Display>(t: &T, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&t.to_string())
}


/// The version of [`Plan::to_json`]'s layout: raised whenever a field changes meaning or goes.
pub const PLAN_JSON_SCHEMA: u32 = 3;

fn mib(bytes: u64) -> String {
    format!("{:.2} MiB", bytes as f64 / (1024.0 * 1024.0))
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "size {}×{}", self.size.0, self.size.1)?;
        writeln!(f, "steps:")?;
        for (i, s) in self.steps.iter().enumerate() {
            let ins: Vec<String> = s.inputs.iter().map(|r| r.map_or("-".into(), |r| format!("r{r}"))).collect();
            let outs: Vec<String> = s.outputs.iter().map(|r| r.map_or("-".into(), |r| format!("r{r}"))).collect();
            let varying = if s.varying.is_empty() { String::new() } else { format!("  varies with {}", s.varying.names().join("+")) };
            writeln!(f, "  {i:>3} {:<16} {:<12} [{}] -> [{}]{varying}", s.node, s.kind, ins.join(", "), outs.join(", "))?;
        }
        if self.culled.is_empty() {
            writeln!(f, "culled: none")?;
        } else {
            writeln!(f, "culled: {}", self.culled.join(", "))?;
        }
        if !self.culled_outputs.is_empty() {
            writeln!(f, "culled outputs (never computed or allocated): {}", self.culled_outputs.join(", "))?;
        }
        writeln!(f, "resources:")?;
        for r in &self.resources {
            let channels: String = "rgba".chars().enumerate().filter(|&(i, _)| r.channels & (1 << i) != 0).map(|(_, c)| c).collect();
            let read = if r.channels == ALL_CHANNELS { String::new() } else { format!("  reads .{channels}") };
            writeln!(
                f,
                "  r{:<3} {:<22} {:<12} {}×{}  steps {}..={}  slot {}{read}",
                r.id,
                r.name,
                r.format.name(),
                r.size.0,
                r.size.1,
                r.first_use,
                r.last_use,
                r.slot
            )?;
        }
        for p in &self.fused {
            let names: Vec<&str> = p.steps.iter().map(|&s| self.steps[s].node.as_str()).collect();
            let internal: Vec<String> = p.internal.iter().map(|&r| format!("r{r}")).collect();
            writeln!(
                f,
                "fused pass [{}]{}{}: {} kept in band buffers",
                names.join(" → "),
                if p.rows_head { " in the rows of its first step" } else { "" },
                p.accumulates.map_or(String::new(), |d| format!(", accumulated into `{}` band by band", self.steps[d].node)),
                if internal.is_empty() { "nothing".to_string() } else { internal.join(", ") }
            )?;
        }
        let m = &self.memory;
        let unfused = if m.fused_bytes > 0 { format!(" (+ {} of fused intermediates when run unfused)", mib(m.fused_bytes)) } else { String::new() };
        writeln!(
            f,
            "memory: naive {}, aliased {} in {} slots, lower bound {}{unfused}",
            mib(m.naive_bytes),
            mib(m.aliased_bytes),
            self.slots.iter().filter(|s| !s.fused).count(),
            mib(m.lower_bound_bytes)
        )?;
        if self.regions.is_empty() {
            writeln!(f, "subframe regions: none")?;
        }
        for r in &self.regions {
            let names = |v: &[usize]| v.iter().map(|&i| self.steps[i].node.clone()).collect::<Vec<_>>().join(", ");
            writeln!(
                f,
                "subframe region of `{}` over {}: per subframe [{}], once [{}]",
                self.steps[r.driver].node,
                r.driven.names().join("+"),
                names(&r.varying_steps),
                names(&r.invariant_steps)
            )?;
        }
        for o in &self.outputs {
            writeln!(f, "output {} <- r{} as {} ({})", o.name, o.resource, o.file, o.format)?;
        }
        Ok(())
    }
}
