//! Compiling a [`Graph`] into a [`Plan`]: cull, order, allocate, find subframe regions.
//!
//! Named stages, each a function: `live_nodes` (culling from the outputs), `schedule`
//! (topological order, file order among equals), `lifetimes` and `alias` (resources and the
//! slots they share), `regions` (what each accumulating node must re-run per subframe).

use crate::graph::Graph;
use crate::plan::{MemoryReport, Plan, PlanOutput, Resource, Slot, Step, SubframeRegion};
use mirage_core::{ContextDims, PixelFormat};
use petgraph::Direction;
use petgraph::graph::NodeIndex;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

pub fn compile(graph: &Graph) -> Plan {
    let live = live_nodes(graph);
    let order = schedule(graph, &live);
    let mut step_of = vec![usize::MAX; graph.dag.node_count()];
    for (i, n) in order.iter().enumerate() {
        step_of[n.index()] = i;
    }

    // One resource per output port of every scheduled node.
    let mut resources = Vec::new();
    let mut first_resource = vec![0; order.len()];
    for (i, &n) in order.iter().enumerate() {
        let node = &graph.dag[n];
        first_resource[i] = resources.len();
        for (port, out) in node.spec.outputs.iter().enumerate() {
            let format = node.output_formats[port];
            resources.push(Resource {
                id: resources.len(),
                name: format!("{}.{}", node.id, out.name),
                ty: out.ty,
                format,
                size: graph.size,
                bytes: bytes_of(format, graph.size),
                first_use: i,
                last_use: i,
                slot: 0,
            });
        }
    }
    let resource_of = |n: NodeIndex, port: usize| first_resource[step_of[n.index()]] + port;

    let mut steps: Vec<Step> = order
        .iter()
        .enumerate()
        .map(|(i, &n)| {
            let node = &graph.dag[n];
            Step {
                node: node.id.clone(),
                kind: node.spec.kind,
                spec: node.spec.clone(),
                params: node.params.clone(),
                inputs: node.inputs.iter().map(|p| p.map(|p| resource_of(p.node, p.port))).collect(),
                outputs: (0..node.spec.outputs.len()).map(|p| first_resource[i] + p).collect(),
                varying: ContextDims::NONE,
            }
        })
        .collect();

    let regions = regions(&mut steps, &resources);
    let outputs: Vec<PlanOutput> = graph
        .outputs
        .iter()
        .map(|o| PlanOutput { name: o.name.clone(), resource: resource_of(o.from.node, o.from.port), ty: o.ty, format: o.format, file: o.file.clone() })
        .collect();
    lifetimes(&steps, &regions, &outputs, &mut resources);
    let slots = alias(&mut resources);
    let memory = memory_report(&resources, &slots, steps.len());
    let top_steps = top_level(steps.len(), &regions);
    let culled = graph.dag.node_indices().filter(|n| !live[n.index()]).map(|n| graph.dag[n].id.clone()).collect();
    Plan { size: graph.size, steps, top_steps, culled, resources, slots, memory, regions, outputs, scene: graph.scene.clone() }
}

fn bytes_of(format: PixelFormat, (w, h): (u32, u32)) -> u64 {
    format.bytes_per_pixel() * w as u64 * h as u64
}

/// Nodes some output needs, found by walking inputs back from the outputs.
fn live_nodes(graph: &Graph) -> Vec<bool> {
    let mut live = vec![false; graph.dag.node_count()];
    let mut stack: Vec<NodeIndex> = graph.outputs.iter().map(|o| o.from.node).collect();
    while let Some(n) = stack.pop() {
        if !std::mem::replace(&mut live[n.index()], true) {
            stack.extend(graph.dag.neighbors_directed(n, Direction::Incoming));
        }
    }
    live
}

/// Kahn's algorithm over live nodes; among ready nodes the one declared first runs first.
fn schedule(graph: &Graph, live: &[bool]) -> Vec<NodeIndex> {
    let mut pending = vec![0usize; graph.dag.node_count()];
    for e in graph.dag.edge_indices() {
        let (_, to) = graph.dag.edge_endpoints(e).expect("edge exists");
        pending[to.index()] += 1;
    }
    let mut ready: BinaryHeap<Reverse<NodeIndex>> =
        graph.dag.node_indices().filter(|n| live[n.index()] && pending[n.index()] == 0).map(Reverse).collect();
    let mut order = Vec::with_capacity(live.iter().filter(|l| **l).count());
    while let Some(Reverse(n)) = ready.pop() {
        order.push(n);
        for next in graph.dag.neighbors_directed(n, Direction::Outgoing) {
            pending[next.index()] -= 1;
            if pending[next.index()] == 0 && live[next.index()] {
                ready.push(Reverse(next));
            }
        }
    }
    order
}

/// Marks each step with the context it varies with and finds each driver's region.
fn regions(steps: &mut [Step], resources: &[Resource]) -> Vec<SubframeRegion> {
    let producer = |r: usize| resources[r].first_use;
    for i in 0..steps.len() {
        let upstream = steps[i].inputs.iter().flatten().fold(ContextDims::NONE, |d, &r| d.union(steps[producer(r)].varying));
        let own = upstream.union(steps[i].spec.reads_context);
        steps[i].varying = own.minus(steps[i].spec.driven(&steps[i].params));
    }
    let mut regions = Vec::new();
    for d in 0..steps.len() {
        let driven = steps[d].spec.driven(&steps[d].params);
        if driven.is_empty() {
            continue;
        }
        let mut seen = vec![false; steps.len()];
        let mut stack: Vec<usize> = steps[d].inputs.iter().flatten().map(|&r| producer(r)).collect();
        while let Some(s) = stack.pop() {
            if !std::mem::replace(&mut seen[s], true) {
                stack.extend(steps[s].inputs.iter().flatten().map(|&r| producer(r)));
            }
        }
        let (varying_steps, invariant_steps) = (0..d).filter(|&s| seen[s]).partition(|&s| steps[s].varying.intersects(driven));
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

/// Steps the top level runs once: every step no subframe region re-runs.
fn top_level(steps: usize, regions: &[SubframeRegion]) -> Vec<usize> {
    (0..steps).filter(|s| !regions.iter().any(|r| r.varying_steps.contains(s))).collect()
}

/// Last use of each resource: its last reader, the end for graph outputs, and the driver for
/// anything a region re-reads each subframe (it must survive until the last subframe).
fn lifetimes(steps: &[Step], regions: &[SubframeRegion], outputs: &[PlanOutput], resources: &mut [Resource]) {
    for (i, s) in steps.iter().enumerate() {
        for &r in s.inputs.iter().flatten() {
            resources[r].last_use = resources[r].last_use.max(i);
        }
    }
    for region in regions {
        for &s in &region.varying_steps {
            for &r in steps[s].inputs.iter().flatten() {
                resources[r].last_use = resources[r].last_use.max(region.driver);
            }
        }
    }
    for o in outputs {
        resources[o.resource].last_use = steps.len();
    }
}

/// Greedy interval allocation: a resource takes the free slot of its format and size that
/// was released earliest, or a new one. A step's inputs and outputs never share a slot.
fn alias(resources: &mut [Resource]) -> Vec<Slot> {
    let mut slots: Vec<Slot> = Vec::new();
    let mut free_at: HashMap<(PixelFormat, (u32, u32)), BinaryHeap<Reverse<(usize, usize)>>> = HashMap::new();
    for r in resources.iter_mut() {
        let heap = free_at.entry((r.format, r.size)).or_default();
        let slot = match heap.peek() {
            Some(&Reverse((busy_until, slot))) if busy_until < r.first_use => {
                heap.pop();
                slot
            }
            _ => {
                slots.push(Slot { format: r.format, size: r.size, bytes: r.bytes, resources: Vec::new() });
                slots.len() - 1
            }
        };
        slots[slot].resources.push(r.id);
        r.slot = slot;
        heap.push(Reverse((r.last_use, slot)));
    }
    slots
}

fn memory_report(resources: &[Resource], slots: &[Slot], steps: usize) -> MemoryReport {
    let mut delta = vec![0i128; steps + 2];
    for r in resources {
        delta[r.first_use] += r.bytes as i128;
        delta[r.last_use + 1] -= r.bytes as i128;
    }
    let (mut live, mut peak) = (0i128, 0i128);
    for d in delta {
        live += d;
        peak = peak.max(live);
    }
    MemoryReport {
        naive_bytes: resources.iter().map(|r| r.bytes).sum(),
        aliased_bytes: slots.iter().map(|s| s.bytes).sum(),
        lower_bound_bytes: peak as u64,
    }
}
