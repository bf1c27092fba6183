//! Compiling a [`Graph`] into a [`Plan`]: cull, order, allocate, find subframe regions.
//!
//! Named stages, each a function: `live_nodes` (culling from the outputs), `schedule`
//! (topological order, file order among equals), `live_ports` (culling the outputs nothing
//! reads), `regions` (what each accumulating node must re-run per subframe), `check_reads` (no
//! read from outside a subframe loop), `fuse` (runs of per-pixel steps that become one pass),
//! `lifetimes` on the executors' run order and `alias` (the slots resources share).

use crate::diagnostic::{Diagnostic, Diagnostics};
use crate::graph::{Graph, GraphNode, PortRef};
use crate::plan::{FusedPass, MemoryReport, Plan, PlanOutput, Resource, Slot, Step, SubframeRegion};
use crate::spec::Fusion;
use mirage_core::{ContextDims, PixelFormat};
use petgraph::Direction;
use petgraph::graph::NodeIndex;
use std::cmp::Reverse;
use std::collections::{BTreeSet, BinaryHeap, HashMap};

pub fn compile(graph: &Graph) -> Result<Plan, Diagnostics> {
    let live = live_nodes(graph);
    let order = schedule(graph, &live);
    let read = live_ports(graph, &order);

    // One resource per live output port; a culled one gets none (no memory, and the node is told).
    let mut resources = Vec::new();
    let mut resource_of_port = vec![Vec::new(); graph.dag.node_count()];
    let mut culled_outputs = Vec::new();
    for (i, &n) in order.iter().enumerate() {
        let node = &graph.dag[n];
        for (port, out) in node.spec.outputs.iter().enumerate() {
            let name = format!("{}.{}", node.id, out.name);
            if !read[n.index()][port] {
                resource_of_port[n.index()].push(None);
                culled_outputs.push(name);
                continue;
            }
            let format = node.output_formats[port];
            let size = out.size.map_or(graph.size, |size| size(&node.params));
            resource_of_port[n.index()].push(Some(resources.len()));
            resources.push(Resource {
                id: resources.len(),
                name,
                ty: out.ty,
                format,
                size,
                bytes: bytes_of(format, size),
                channels: 0,
                first_use: i,
                last_use: i,
                slot: 0,
            });
        }
    }
    // Every port read is live, so it has a resource.
    let resource_of = |n: NodeIndex, port: usize| resource_of_port[n.index()][port].expect("a read port is live");

    let mut steps: Vec<Step> = order
        .iter()
        .map(|&n| {
            let node = &graph.dag[n];
            Step {
                node: node.id.clone(),
                kind: node.spec.kind,
                spec: node.spec.clone(),
                params: node.params.clone(),
                inputs: read_inputs(node).iter().map(|p| p.map(|p| resource_of(p.node, p.port))).collect(),
                outputs: resource_of_port[n.index()].clone(),
                formats: node.output_formats.clone(),
                varying: ContextDims::NONE,
            }
        })
        .collect();

    live_channels(&steps, &graph.outputs.iter().map(|o| resource_of(o.from.node, o.from.port)).collect::<Vec<_>>(), &mut resources);
    let producer: Vec<usize> = resources.iter().map(|r| r.first_use).collect();
    let regions = regions(&mut steps, &producer);
    let outputs: Vec<PlanOutput> = graph
        .outputs
        .iter()
        .map(|o| PlanOutput { name: o.name.clone(), resource: resource_of(o.from.node, o.from.port), ty: o.ty, format: o.format, file: o.file.clone() })
        .collect();
    let places = Places::new(steps.len(), &regions);
    check_reads(graph, &order, &steps, &producer, &regions, &places, &outputs)?;
    let top_steps: Vec<usize> = (0..steps.len()).filter(|&s| places.runs_in[s] == [Place::Top]).collect();
    let fused = fuse(&steps, &producer, &places, &top_steps, &regions, &outputs);
    let culled = graph.dag.node_indices().filter(|n| !live[n.index()]).map(|n| graph.dag[n].id.clone()).collect();
    let memory = MemoryReport { naive_bytes: 0, aliased_bytes: 0, lower_bound_bytes: 0, fused_bytes: 0 };
    let mut plan = Plan {
        size: graph.size,
        steps,
        top_steps,
        culled,
        culled_outputs,
        resources,
        slots: Vec::new(),
        memory,
        regions,
        fused,
        outputs,
        scene: graph.scene.clone(),
        inputs: graph.inputs.clone(),
    };
    allocate(&mut plan);
    // Every plan of a debug build (and so of every test) is replayed by the independent verifier.
    #[cfg(debug_assertions)]
    crate::verify::verify(&plan).map_err(|e| Diagnostic::new(format!("internal error: the compiled plan fails verification: {e}")))?;
    Ok(plan)
}

/// Resource lifetimes, slots and the memory report of a plan whose steps, regions and fused
/// passes are set: the last stages of [`compile`], run again when a plan is unfused.
pub(crate) fn allocate(plan: &mut Plan) {
    let mut producer = vec![0; plan.resources.len()];
    for (s, step) in plan.steps.iter().enumerate() {
        for &r in step.outputs.iter().flatten() {
            producer[r] = s;
        }
    }
    let places = Places::new(plan.steps.len(), &plan.regions);
    lifetimes(&plan.steps, &producer, &places, &plan.outputs, &plan.fused, &mut plan.resources);
    let internal: Vec<usize> = plan.fused.iter().flat_map(|p| p.internal.iter().copied()).collect();
    plan.slots = alias(&mut plan.resources, &internal);
    plan.memory = MemoryReport::of(&plan.resources, &plan.slots, plan.steps.len(), &internal);
}

fn bytes_of(format: PixelFormat, (w, h): (u32, u32)) -> u64 {
    format.bytes_per_pixel() * w as u64 * h as u64
}

/// Each resource's channels: the union of what its readers read of it, all four for a graph output.
fn live_channels(steps: &[Step], outputs: &[usize], resources: &mut [Resource]) {
    for step in steps {
        for (input, r) in step.spec.inputs.iter().zip(&step.inputs) {
            if let Some(r) = *r {
                resources[r].channels |= step.spec.reads_channels.map_or(crate::plan::ALL_CHANNELS, |f| f(&step.params, input.name));
            }
        }
    }
    for &r in outputs {
        resources[r].channels = crate::plan::ALL_CHANNELS;
    }
}

/// A node's inputs as its parameters read them: one they leave unread is unconnected.
fn read_inputs(node: &GraphNode) -> Vec<Option<PortRef>> {
    let connected = |name: &str| node.spec.inputs.iter().zip(&node.inputs).any(|(spec, p)| spec.name == name && p.is_some());
    let unread = node.spec.unread_inputs.map_or(&[][..], |f| f(&node.params, &connected));
    node.inputs.iter().zip(&node.spec.inputs).map(|(p, spec)| if unread.contains(&spec.name) { None } else { *p }).collect()
}

/// For each node, which of its output ports a scheduled step or a graph output reads.
fn live_ports(graph: &Graph, order: &[NodeIndex]) -> Vec<Vec<bool>> {
    let mut read: Vec<Vec<bool>> = graph.dag.node_indices().map(|n| vec![false; graph.dag[n].spec.outputs.len()]).collect();
    for &n in order {
        for p in read_inputs(&graph.dag[n]).iter().flatten() {
            read[p.node.index()][p.port] = true;
        }
    }
    for o in &graph.outputs {
        read[o.from.node.index()][o.from.port] = true;
    }
    read
}

/// Nodes some output needs, found by walking the inputs they read back from the outputs.
fn live_nodes(graph: &Graph) -> Vec<bool> {
    let mut live = vec![false; graph.dag.node_count()];
    let mut stack: Vec<NodeIndex> = graph.outputs.iter().map(|o| o.from.node).collect();
    while let Some(n) = stack.pop() {
        if !std::mem::replace(&mut live[n.index()], true) {
            stack.extend(read_inputs(&graph.dag[n]).iter().flatten().map(|p| p.node));
        }
    }
    live
}

/// Kahn's algorithm over live nodes. Where the node just scheduled can start or continue a fused
/// run (it writes rows or is per-pixel), a ready per-pixel node that reads it runs next, so that
/// an unrelated node does not cut the chain (passes fuse runs of consecutive steps: `fuse`);
/// otherwise, among ready nodes the one declared first runs first.
fn schedule(graph: &Graph, live: &[bool]) -> Vec<NodeIndex> {
    let mut pending = vec![0usize; graph.dag.node_count()];
    for e in graph.dag.edge_indices() {
        // Only live producers hold a node back: one read only through an input that the
        // node's parameters leave unread is culled and never runs.
        let (from, to) = graph.dag.edge_endpoints(e).expect("edge exists");
        if live[from.index()] {
            pending[to.index()] += 1;
        }
    }
    let mut ready: BTreeSet<NodeIndex> = graph.dag.node_indices().filter(|n| live[n.index()] && pending[n.index()] == 0).collect();
    let mut order: Vec<NodeIndex> = Vec::with_capacity(live.iter().filter(|l| **l).count());
    let continues = |last: NodeIndex, n: NodeIndex| {
        matches!(graph.dag[last].spec.fusion, Fusion::PerPixel | Fusion::Rows)
            && graph.dag[n].spec.fusion == Fusion::PerPixel
            && graph.dag.neighbors_directed(n, Direction::Incoming).any(|p| p == last)
    };
    while let Some(n) = order.last().and_then(|&last| ready.iter().copied().find(|&n| continues(last, n))).or_else(|| ready.first().copied()) {
        ready.remove(&n);
        order.push(n);
        for next in graph.dag.neighbors_directed(n, Direction::Outgoing) {
            pending[next.index()] -= 1;
            if pending[next.index()] == 0 && live[next.index()] {
                ready.insert(next);
            }
        }
    }
    order
}

/// Marks each step with the context it varies with and finds each driver's region: the steps
/// upstream of the driver along paths that vary with what it drives (a step reached only through
/// a step that does not vary with it runs once, outside the region).
fn regions(steps: &mut [Step], producer: &[usize]) -> Vec<SubframeRegion> {
    for i in 0..steps.len() {
        let upstream = steps[i].inputs.iter().flatten().fold(ContextDims::NONE, |d, &r| d.union(steps[producer[r]].varying));
        let own = upstream.union(steps[i].spec.reads_context);
        steps[i].varying = own.minus(steps[i].spec.driven(&steps[i].params));
    }
    let mut regions = Vec::new();
    for d in 0..steps.len() {
        let driven = steps[d].spec.driven(&steps[d].params);
        if driven.is_empty() {
            continue;
        }
        let inputs = |s: usize| steps[s].inputs.iter().flatten().map(|&r| producer[r]).collect::<Vec<_>>();
        let upstream = reachable(inputs(d), |_| true, &inputs, steps.len());
        let varying = reachable(inputs(d), |s| steps[s].varying.intersects(driven), &inputs, steps.len());
        let varying_steps = (0..d).filter(|&s| varying[s]).collect();
        let invariant_steps = (0..d).filter(|&s| upstream[s] && !varying[s]).collect();
        regions.push(SubframeRegion { driver: d, driven, varying_steps, invariant_steps, direct_steps: Vec::new() });
    }
    // What each driver runs itself per subframe: its varying steps, less those a nested
    // driver among them runs (that driver runs its own loop inside each outer subframe).
    for r in 0..regions.len() {
        let nested: Vec<usize> = regions.iter().filter(|n| regions[r].varying_steps.contains(&n.driver)).flat_map(|n| n.varying_steps.clone()).collect();
        regions[r].direct_steps = regions[r].varying_steps.iter().copied().filter(|s| !nested.contains(s)).collect();
    }
    regions
}

/// Steps reached from `start` by walking inputs back, entering only steps that pass `enter`.
fn reachable(start: Vec<usize>, enter: impl Fn(usize) -> bool, inputs: &dyn Fn(usize) -> Vec<usize>, n: usize) -> Vec<bool> {
    let mut seen = vec![false; n];
    let mut stack = start;
    while let Some(s) = stack.pop() {
        if enter(s) && !std::mem::replace(&mut seen[s], true) {
            stack.extend(inputs(s));
        }
    }
    seen
}

/// Where a step runs: once per frame at the top level, or in the subframe loop of a driver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Place {
    Top,
    Region { driver: usize },
}

/// The places every step runs in, as the executors run them: the top level runs the steps no
/// region re-runs; a driver's loop runs its direct steps.
struct Places {
    runs_in: Vec<Vec<Place>>,
}

impl Places {
    fn new(steps: usize, regions: &[SubframeRegion]) -> Self {
        let mut runs_in = vec![Vec::new(); steps];
        for r in regions {
            for &s in &r.direct_steps {
                runs_in[s].push(Place::Region { driver: r.driver });
            }
        }
        for (s, places) in runs_in.iter_mut().enumerate() {
            if places.is_empty() && !regions.iter().any(|r| r.varying_steps.contains(&s)) {
                places.push(Place::Top);
            }
        }
        Self { runs_in }
    }

    /// Whether a read of `p`'s outputs at `place` sees the value `p` computed in the reader's own
    /// context: `p` runs in that place (earlier in the same loop), or in every place that
    /// encloses it (before the loop started, and not again inside it).
    /// A loop nested in `place` that re-runs `p` leaves `p`'s slot holding one of its own
    /// subframes' values, so a read at `place` sees `p` only where no such loop exists.
    fn sees(&self, p: usize, place: Place) -> bool {
        let rerun_inside = self.runs_in[p].iter().any(|&q| self.nested_in(q, place));
        !rerun_inside
            && (self.runs_in[p].contains(&place)
                || match place {
                    Place::Top => false,
                    Place::Region { driver } => !self.runs_in[driver].is_empty() && self.runs_in[driver].iter().all(|&q| self.sees(p, q)),
                })
    }

    /// Whether `inner` is a loop that runs within `outer`: its driver runs in `outer`, or in a
    /// loop that does.
    fn nested_in(&self, inner: Place, outer: Place) -> bool {
        match inner {
            Place::Top => false,
            Place::Region { driver } => self.runs_in[driver].iter().any(|&q| q == outer || self.nested_in(q, outer)),
        }
    }

    /// The top-level positions (step indices) in whose span step `s` runs: its own for a
    /// top-level step, its outermost driver's for a step in a region.
    fn times(&self, s: usize) -> Vec<usize> {
        self.runs_in[s]
            .iter()
            .flat_map(|&p| match p {
                Place::Top => vec![s],
                Place::Region { driver } => self.times(driver),
            })
            .collect()
    }
}

/// Rejects a read that would see a value from another subframe: a step (or graph output) that
/// reads what a region re-runs, from outside that region.
fn check_reads(
    graph: &Graph,
    order: &[NodeIndex],
    steps: &[Step],
    producer: &[usize],
    regions: &[SubframeRegion],
    places: &Places,
    outputs: &[PlanOutput],
) -> Result<(), Diagnostics> {
    // The driver whose loop re-runs `p`, and what of it `p` varies with.
    let rerun_by = |p: usize| {
        let region = regions.iter().find(|r| r.varying_steps.contains(&p));
        let dims = region.map_or(steps[p].varying, |r| steps[p].varying.minus(steps[p].varying.minus(r.driven)));
        (region.map_or(steps[p].node.as_str(), |r| steps[r.driver].node.as_str()), dims.names().join("+"))
    };
    let resource_name = |r: usize| {
        let step = &steps[producer[r]];
        let port = step.outputs.iter().position(|&o| o == Some(r)).unwrap_or(0);
        format!("{}.{}", step.node, step.spec.outputs[port].name)
    };
    let mut errors = Vec::new();
    for (c, step) in steps.iter().enumerate() {
        // A driver reads its inputs in its own loop; any other step wherever it runs.
        let read_places = if regions.iter().any(|r| r.driver == c) { vec![Place::Region { driver: c }] } else { places.runs_in[c].clone() };
        for (i, &r) in step.inputs.iter().enumerate().filter_map(|(i, r)| r.as_ref().map(|r| (i, r))) {
            let p = producer[r];
            if read_places.iter().all(|&place| places.sees(p, place)) {
                continue;
            }
            let (driver, dims) = rerun_by(p);
            errors.push(
                Diagnostic::new(format!(
                    "reads `{}`, which `{driver}` re-runs for every subframe (it varies with {dims}): outside that loop it would hold another subframe's value",
                    resource_name(r)
                ))
                .at(graph.dag[order[c]].input_spans[i].or(graph.dag[order[c]].span))
                .node(&step.node)
                .help(format!("read the result of `{driver}`, or give `{}` its own `{}` node", step.node, steps[p].node)),
            );
        }
    }
    for (o, go) in outputs.iter().zip(&graph.outputs) {
        let p = producer[o.resource];
        if !places.sees(p, Place::Top) {
            let (driver, dims) = rerun_by(p);
            errors.push(
                Diagnostic::new(format!(
                    "output `{}` names `{}`, which `{driver}` re-runs for every subframe (it varies with {dims}): it would hold the last subframe's value",
                    o.name,
                    resource_name(o.resource)
                ))
                .at(go.span)
                .help(format!("output the result of `{driver}`, or add a `{}` node of its own", steps[p].node)),
            );
        }
    }
    if errors.is_empty() { Ok(()) } else { Err(Diagnostics(errors)) }
}

/// Runs of steps that become one pass: in each list of steps that run one after another (the top
/// level, each driver's loop), a step that writes rows or is per-pixel starts a run, and each
/// next per-pixel step that reads something the run wrote joins it. Drivers never join (they run
/// a loop), nor steps that run in more than one place. A run of one is no fusion, unless its
/// loop's driver accumulates per pixel what the run computes: then the pass adds into its buffer.
fn fuse(steps: &[Step], producer: &[usize], places: &Places, top: &[usize], regions: &[SubframeRegion], outputs: &[PlanOutput]) -> Vec<FusedPass> {
    let mut drives = vec![false; steps.len()];
    regions.iter().for_each(|r| drives[r.driver] = true);
    let fusable = |s: usize| !drives[s] && places.runs_in[s].len() == 1;
    // Who reads each resource, and whether a graph output names it: linear in the graph.
    let mut readers = vec![Vec::new(); producer.len()];
    for (c, step) in steps.iter().enumerate() {
        for &r in step.inputs.iter().flatten() {
            readers[r].push(c);
        }
    }
    let mut is_output = vec![false; producer.len()];
    outputs.iter().for_each(|o| is_output[o.resource] = true);
    // The members of the run being built.
    let mut in_run = vec![false; steps.len()];
    let mut passes = Vec::new();
    let mut finish = |run: &mut Vec<usize>, in_run: &mut [bool], driver: Option<usize>| {
        let members = std::mem::take(run);
        // The loop's driver takes its input from the run and adds it in pixel by pixel.
        let accumulates = driver.filter(|&d| {
            steps[d].spec.fusion == Fusion::Accumulates && steps[d].inputs.first().copied().flatten().is_some_and(|r| in_run[producer[r]])
        });
        if members.len() >= 2 || accumulates.is_some() {
            // Internal: every reader is in the run (or is the driver it accumulates into) and no
            // graph output names it.
            let internal = members
                .iter()
                .flat_map(|&s| steps[s].outputs.iter().flatten().copied())
                .filter(|&r| !is_output[r] && readers[r].iter().all(|&c| in_run[c] || accumulates == Some(c)))
                .collect();
            passes.push(FusedPass { rows_head: steps[members[0]].spec.fusion == Fusion::Rows, steps: members.clone(), internal, accumulates });
        }
        members.iter().for_each(|&s| in_run[s] = false);
    };
    let lists = std::iter::once((top, None)).chain(regions.iter().map(|r| (r.direct_steps.as_slice(), Some(r.driver))));
    for (list, driver) in lists {
        let mut run: Vec<usize> = Vec::new();
        for &s in list {
            let fusion = steps[s].spec.fusion;
            let reads_run = steps[s].inputs.iter().flatten().any(|&r| in_run[producer[r]]);
            if !run.is_empty() && fusion == Fusion::PerPixel && fusable(s) && reads_run {
                run.push(s);
                in_run[s] = true;
                continue;
            }
            finish(&mut run, &mut in_run, driver);
            if matches!(fusion, Fusion::PerPixel | Fusion::Rows) && fusable(s) {
                run.push(s);
                in_run[s] = true;
            }
        }
        finish(&mut run, &mut in_run, driver);
    }
    passes
}

/// Lifetimes on the order the executors really run steps: a top-level step runs at its own
/// position, a step in a subframe region during its outermost driver's whole span (every
/// resource written or read inside a region is live for all of it). A resource lives from the
/// first to the last of those positions among its producer and readers; a graph output to the end.
/// A fused pass runs its steps band by band, all at once: whatever any of them reads or writes
/// lives for the whole pass.
fn lifetimes(steps: &[Step], producer: &[usize], places: &Places, outputs: &[PlanOutput], fused: &[FusedPass], resources: &mut [Resource]) {
    for r in resources.iter_mut() {
        let times = places.times(producer[r.id]);
        r.first_use = times.iter().copied().min().unwrap_or(producer[r.id]);
        r.last_use = times.iter().copied().max().unwrap_or(producer[r.id]);
    }
    for (c, s) in steps.iter().enumerate() {
        let times = places.times(c);
        for &r in s.inputs.iter().flatten() {
            for &t in &times {
                resources[r].first_use = resources[r].first_use.min(t);
                resources[r].last_use = resources[r].last_use.max(t);
            }
        }
    }
    for pass in fused {
        let times: Vec<usize> = pass.steps.iter().flat_map(|&s| places.times(s)).collect();
        let (start, end) = (times.iter().copied().min().unwrap_or(0), times.iter().copied().max().unwrap_or(0));
        for &s in &pass.steps {
            for &r in steps[s].inputs.iter().flatten().chain(steps[s].outputs.iter().flatten()) {
                resources[r].first_use = resources[r].first_use.min(start);
                resources[r].last_use = resources[r].last_use.max(end);
            }
        }
    }
    for o in outputs {
        resources[o.resource].last_use = steps.len();
    }
}

/// Greedy interval allocation: a resource takes the free slot of its format and size that
/// was released earliest, or a new one. A step's inputs and outputs never share a slot. Fused
/// intermediates (`internal`) share slots only among themselves, so that a backend that fuses
/// can leave those slots out.
fn alias(resources: &mut [Resource], internal: &[usize]) -> Vec<Slot> {
    let is_internal = crate::plan::membership(internal, resources.len());
    let mut slots: Vec<Slot> = Vec::new();
    let mut free_at: HashMap<(PixelFormat, (u32, u32), bool), BinaryHeap<Reverse<(usize, usize)>>> = HashMap::new();
    let mut by_start: Vec<usize> = (0..resources.len()).collect();
    by_start.sort_by_key(|&r| (resources[r].first_use, r));
    for r in by_start {
        let fused = is_internal[r];
        let r = &mut resources[r];
        let heap = free_at.entry((r.format, r.size, fused)).or_default();
        let slot = match heap.peek() {
            Some(&Reverse((busy_until, slot))) if busy_until < r.first_use => {
                heap.pop();
                slot
            }
            _ => {
                slots.push(Slot { format: r.format, size: r.size, bytes: r.bytes, resources: Vec::new(), fused });
                slots.len() - 1
            }
        };
        slots[slot].resources.push(r.id);
        r.slot = slot;
        heap.push(Reverse((r.last_use, slot)));
    }
    slots
}
