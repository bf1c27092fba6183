//! Aliasing and fusion never change a result: random graphs of the built-in nodes — rasters with
//! outputs nobody reads, shading, compositing, shifts, several and nested accumulations over
//! jitter, time and offsets — run on the CPU from their aliased, fused plan and from the same plan
//! with every resource in a slot of its own and every step on its own, and must agree bit for bit. (Every plan is also replayed by the plan
//! verifier when it is compiled in a debug build.)

use mirage_core::RgbaImage;
use mirage_graph::{Limits, Plan, compile_text};
use mirage_nodes::Registry;
use proptest::prelude::*;
use proptest::test_runner::Config;
use std::path::Path;
use std::sync::{Arc, OnceLock};

fn registry() -> &'static Registry {
    static REG: OnceLock<Registry> = OnceLock::new();
    REG.get_or_init(Registry::with_builtins)
}

const SCENE: &str = r#"Scene(
    cameras: { "main": (position: (0, 0.5, 4), look_at: (0, 0, 0), fov_y: 35, near: 0.1, far: 20, shutter: (0, 1)) },
    materials: { "m": (base_color: (0.8, 0.3, 0.1)), "f": (base_color: (0.2, 0.5, 0.7), double_sided: true) },
    objects: {
        "ball": (mesh: Sphere(radius: 0.6, segments: 12, rings: 6), material: "m", velocity: (0.4, 0, 0)),
        "ground": (mesh: Plane(size: (6, 6)), material: "f", translate: (0, -0.6, 0)),
    },
    lights: [ Directional(direction: (-0.3, -1, -0.5), intensity: 1.2), Ambient(color: (0.3, 0.3, 0.3), intensity: 0.5) ],
)"#;

#[derive(Clone, Debug)]
enum Node {
    Pattern(u8),
    Raster,
    Shade(usize),
    Albedo(usize),
    Mix(usize, usize),
    Over(usize, usize),
    Shift(usize),
    /// Input, what it drives (bit 0 jitter, bit 1 time, bit 2 offset), subframes.
    Accumulate(usize, u8, u8),
}

#[derive(Clone, Debug)]
struct RandomGraph {
    nodes: Vec<Node>,
    outputs: Vec<usize>,
}

impl RandomGraph {
    /// A colour-producing reference to node `n` (a Raster gives its albedo).
    fn color(&self, n: usize) -> String {
        match self.nodes[n] {
            Node::Raster => format!("\"n{n}.albedo\""),
            _ => format!("\"n{n}\""),
        }
    }

    fn text(&self) -> String {
        let mut t = format!("Graph(size: (16, 12), scene: {SCENE}, nodes: {{\n");
        for (i, node) in self.nodes.iter().enumerate() {
            let body = match *node {
                Node::Pattern(0) => "Pattern(pattern: Gradient(from: (0.1, 0.2, 0.3), to: (0.9, 0.6, 0.3)))".to_string(),
                Node::Pattern(1) => "Pattern(pattern: Checker(cell: 3, a: (1, 1, 1, 0.5), b: (0.1, 0.4, 0.1, 1)))".to_string(),
                Node::Pattern(_) => "Pattern(pattern: Constant(color: (0.25, 0.5, 0.75, 1)), format: Rgba16Float)".to_string(),
                Node::Raster => "Raster".to_string(),
                Node::Shade(g) => format!("Shade(gbuffer: \"n{g}\")"),
                Node::Albedo(g) => format!("Mix(a: \"n{g}.albedo\", b: \"n{g}.albedo\", format: Rgba8Unorm)"),
                Node::Mix(a, b) => format!("Mix(a: {}, b: {}, t: 0.3)", self.color(a), self.color(b)),
                Node::Over(a, b) => format!("Over(src: {}, dst: {})", self.color(a), self.color(b)),
                Node::Shift(a) => format!("Shift(input: {})", self.color(a)),
                Node::Accumulate(a, drives, n) => format!(
                    "Accumulate(input: {}, subframes: {n}, pattern: R2, jitter: {}, time: {}, offset: {})",
                    self.color(a),
                    drives & 1 != 0,
                    drives & 2 != 0,
                    if drives & 4 != 0 { "Box(radius: 1)" } else { "None" }
                ),
            };
            t.push_str(&format!("  \"n{i}\": {body},\n"));
        }
        t.push_str("}, outputs: {");
        for (k, &o) in self.outputs.iter().enumerate() {
            t.push_str(&format!(" \"o{k}\": {},", self.color(o)));
        }
        t.push_str(" })");
        t
    }
}

fn random_graph() -> impl Strategy<Value = RandomGraph> {
    (3usize..12).prop_flat_map(|n| {
        let choices: Vec<_> = (0..n)
            .map(|i| {
                let pick = move || prop_oneof![3 => i.saturating_sub(2)..i.max(1), 1 => 0..i.max(1)];
                (0u8..11, pick(), pick(), 0u8..3, 1u8..8, 2u8..4)
            })
            .collect();
        (choices, proptest::collection::vec(0..n, 0..2)).prop_map(move |(choices, extra)| {
            let mut nodes: Vec<Node> = Vec::new();
            for (i, &(kind, a, b, pattern, drives, subframes)) in choices.iter().enumerate() {
                let raster_at_or_before = |k: usize| (0..=k).rev().find(|&j| matches!(nodes[j], Node::Raster));
                let node = match kind {
                    _ if i == 0 => Node::Raster,
                    0 => Node::Pattern(pattern),
                    1 => Node::Raster,
                    2 => raster_at_or_before(a).map_or(Node::Pattern(pattern), Node::Shade),
                    3 => raster_at_or_before(a).map_or(Node::Pattern(pattern), Node::Albedo),
                    4 => Node::Mix(a, b),
                    5 => Node::Over(a, b),
                    6 => Node::Shift(a),
                    _ => Node::Accumulate(a, drives, subframes),
                };
                nodes.push(node);
            }
            let mut outputs = vec![n - 1];
            outputs.extend(extra);
            RandomGraph { nodes, outputs }
        })
    })
}

fn run(plan: Plan) -> Vec<(String, RgbaImage)> {
    let cpu = mirage_cpu::CpuBackend::new(registry().cpu.clone(), Some(1)).expect("CPU backend");
    cpu.prepare(Arc::new(plan)).and_then(|mut e| e.run(&Default::default(), |_, _| {})).expect("CPU run")
}

proptest! {
    #![proptest_config(Config { cases: 64, failure_persistence: None, ..Config::default() })]

    #[test]
    fn aliased_fused_and_unaliased_unfused_plans_give_identical_bits(g in random_graph()) {
        let text = g.text();
        match compile_text("random.ron", &text, Path::new("."), &registry().specs, &Limits::default()) {
            Ok(plan) => {
                prop_assume!(plan.slots.len() < plan.resources.len() || !plan.fused.is_empty(), "nothing aliased or fused");
                let unaliased = plan.unaliased().unfused();
                for ((name, a), (_, b)) in run(plan).into_iter().zip(run(unaliased)) {
                    let differ = a.pixels().iter().zip(b.pixels()).position(|(p, q)| p.map(f32::to_bits) != q.map(f32::to_bits));
                    prop_assert!(differ.is_none(), "output `{name}` differs at pixel {:?}\n{text}", differ);
                }
            }
            // A read from outside a subframe loop is refused (tested in mirage-graph); any other
            // rejection means the generator wrote an invalid graph.
            Err(e) => prop_assert!(e.contains("re-runs for every subframe"), "{e}\n{text}"),
        }
    }
}
