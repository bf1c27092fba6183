//! The plan verifier against the compiler: thousands of random graphs — chains, diamonds, several
//! and nested accumulations over different context dimensions, multi-output nodes whose outputs
//! nobody reads — each compiled and replayed by the verifier (aliased and unaliased). A graph the
//! compiler rejects must be rejected for the one reason a valid DAG can be: a read from outside
//! the subframe loop that re-runs its producer.

use mirage_core::{ContextDims, PixelFormat};
use mirage_graph::*;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, TestRunner};
use std::path::Path;

fn registry() -> Registry {
    let mut r = Registry::default();
    let fmt = || ParamSpec::pixel_format(PixelFormat::Rgba32Float, &PixelFormat::ALL[..3]);
    let color = || PortPattern::COLOR;
    let out = |s: NodeSpec| s.output("out", PortType::COLOR, OutputFormat::FromParam, "").param(fmt());
    r.register(out(NodeSpec::new("Source", ""))).unwrap();
    // Per pixel, so that chains of it become fused passes.
    r.register(out(NodeSpec::new("Mix", "").input("a", color(), "").input("b", color(), "")).per_pixel()).unwrap();
    for (kind, dims) in [("Jittered", ContextDims::JITTER), ("Timed", ContextDims::TIME), ("Shifted", ContextDims::OFFSET)] {
        r.register(out(NodeSpec::new(kind, "").input("input", color(), "")).reads(dims)).unwrap();
    }
    // A G-buffer-like node: three outputs, of two formats, that graphs read only in part.
    r.register(
        NodeSpec::new("Gbuf", "")
            .input("input", color(), "")
            .output("a", PortType::COLOR, OutputFormat::Fixed(PixelFormat::Rgba32Float), "")
            .output("b", PortType::COLOR, OutputFormat::Fixed(PixelFormat::Rgba32Float), "")
            .output("c", PortType::COLOR, OutputFormat::Fixed(PixelFormat::Rgba16Float), "")
            .reads(ContextDims::JITTER.union(ContextDims::TIME))
            .writes_rows(),
    )
    .unwrap();
    for (kind, dims) in [("AccJ", ContextDims::JITTER), ("AccT", ContextDims::TIME), ("AccJT", ContextDims::JITTER.union(ContextDims::TIME)), ("AccO", ContextDims::OFFSET)] {
        r.register(out(NodeSpec::new(kind, "").input("input", color(), "")).drives(dims).accumulates_per_pixel()).unwrap();
    }
    r
}

const ONE_INPUT: [&str; 8] = ["Jittered", "Timed", "Shifted", "Gbuf", "AccJ", "AccT", "AccJT", "AccO"];

/// A random graph as text: node `i` takes its inputs from nodes before it.
#[derive(Clone, Debug)]
struct RandomGraph {
    /// (kind, inputs as (node, port)).
    nodes: Vec<(String, Vec<(usize, usize)>)>,
    outputs: Vec<(usize, usize)>,
}

impl RandomGraph {
    fn text(&self) -> String {
        let port = |(n, p): (usize, usize)| {
            let gbuf = self.nodes[n].0 == "Gbuf";
            if gbuf { format!("\"n{n}.{}\"", ["a", "b", "c"][p]) } else { format!("\"n{n}\"") }
        };
        let mut t = String::from("Graph(size: (4, 4), nodes: {\n");
        for (i, (kind, inputs)) in self.nodes.iter().enumerate() {
            let fields: Vec<String> = match kind.as_str() {
                "Source" => vec![],
                "Mix" => vec![format!("a: {}", port(inputs[0])), format!("b: {}", port(inputs[1]))],
                _ => vec![format!("input: {}", port(inputs[0]))],
            };
            t.push_str(&format!("  \"n{i}\": {kind}({}),\n", fields.join(", ")));
        }
        t.push_str("}, outputs: {");
        for (k, &o) in self.outputs.iter().enumerate() {
            t.push_str(&format!(" \"o{k}\": {},", port(o)));
        }
        t.push_str(" })");
        t
    }
}

fn random_graph() -> impl Strategy<Value = RandomGraph> {
    (2usize..14)
        .prop_flat_map(|n| {
            let node = |i: usize| {
                let kinds = if i == 0 { vec!["Source"] } else { [&["Source", "Mix", "Mix"][..], &ONE_INPUT[..]].concat() };
                // Inputs mostly from the last few nodes: long chains, so accumulations nest.
                let pick = move || prop_oneof![3 => i.saturating_sub(2)..i.max(1), 1 => 0..i.max(1)];
                (proptest::sample::select(kinds), (pick(), 0usize..3), (pick(), 0usize..3))
            };
            let nodes: Vec<_> = (0..n).map(node).collect();
            (nodes, proptest::collection::vec((0..n, 0usize..3), 1..4))
        })
        .prop_map(|(nodes, outputs)| {
            let kinds: Vec<&str> = nodes.iter().map(|(k, _, _)| *k).collect();
            let fix = |(n, p): (usize, usize)| (n, if kinds[n] == "Gbuf" { p } else { 0 });
            let nodes = nodes
                .iter()
                .map(|&(kind, a, b)| {
                    let inputs = match kind {
                        "Source" => vec![],
                        "Mix" => vec![fix(a), fix(b)],
                        _ => vec![fix(a)],
                    };
                    (kind.to_string(), inputs)
                })
                .collect();
            // Outputs mostly name the last node, so most graphs keep most of their nodes.
            let last = kinds.len() - 1;
            let mut outputs: Vec<(usize, usize)> = outputs.into_iter().map(fix).collect();
            outputs[0] = fix((last, 0));
            RandomGraph { nodes, outputs }
        })
}

enum Outcome {
    Verified,
    RejectedOutsideRead,
}

fn check(reg: &Registry, g: &RandomGraph) -> Result<Outcome, String> {
    let text = g.text();
    let mut sources = SourceMap::default();
    let id = sources.add("random.ron", text.as_str(), None);
    let doc = parse_document(id, Path::new("."), reg, &Default::default(), &sources).map_err(|d| format!("{}\n{text}", d.render(&sources)))?;
    let graph = resolve(&doc, reg, &Limits::default(), &mut sources).map_err(|d| format!("{}\n{text}", d.render(&sources)))?;
    match compile(&graph) {
        Ok(plan) => {
            verify(&plan).map_err(|e| format!("aliased: {e}\n{text}"))?;
            verify(&plan.unaliased()).map_err(|e| format!("unaliased: {e}\n{text}"))?;
            Ok(Outcome::Verified)
        }
        Err(d) if d.0.iter().all(|d| d.message.contains("re-runs for every subframe") && d.span.is_some()) => Ok(Outcome::RejectedOutsideRead),
        Err(d) => Err(format!("unexpected rejection: {}\n{text}", d.render(&sources))),
    }
}

proptest! {
    #![proptest_config(Config { cases: 3000, failure_persistence: None, ..Config::default() })]

    #[test]
    fn every_compiled_plan_verifies(g in random_graph()) {
        let reg = registry();
        if let Err(e) = check(&reg, &g) {
            return Err(TestCaseError::fail(e));
        }
    }
}

/// The property above is only as strong as the graphs it sees: most must compile (and be
/// replayed), some must hit the outside-read rejection, many must hold nested subframe regions
/// and fused passes (some accumulating into their driver).
#[test]
fn random_graphs_cover_regions_and_rejections() {
    let reg = registry();
    let mut runner = TestRunner::deterministic();
    let strategy = random_graph();
    let (mut verified, mut rejected, mut nested, mut fused, mut accumulating) = (0, 0, 0, 0, 0);
    for _ in 0..2000 {
        let g = strategy.new_tree(&mut runner).expect("a graph").current();
        match check(&reg, &g) {
            Ok(Outcome::Verified) => verified += 1,
            Ok(Outcome::RejectedOutsideRead) => rejected += 1,
            Err(e) => panic!("{e}"),
        }
        let text = g.text();
        let mut sources = SourceMap::default();
        let id = sources.add("random.ron", text.as_str(), None);
        let doc = parse_document(id, Path::new("."), &reg, &Default::default(), &sources).unwrap();
        let graph = resolve(&doc, &reg, &Limits::default(), &mut sources).unwrap();
        if let Ok(plan) = compile(&graph) {
            nested += usize::from(plan.regions.iter().any(|r| plan.regions.iter().any(|o| o.varying_steps.contains(&r.driver))));
            fused += usize::from(!plan.fused.is_empty());
            accumulating += usize::from(plan.fused.iter().any(|p| p.accumulates.is_some()));
        }
    }
    assert!(
        verified > 1000 && rejected > 100 && nested > 50 && fused > 200 && accumulating > 50,
        "verified {verified}, rejected {rejected}, nested {nested}, fused {fused}, accumulating {accumulating}"
    );
}

fn compile_str(reg: &Registry, text: &str) -> Result<Plan, String> {
    let mut sources = SourceMap::default();
    let id = sources.add("t.ron", text, None);
    let doc = parse_document(id, Path::new("."), reg, &Default::default(), &sources).map_err(|d| d.first().headline(&sources))?;
    let graph = resolve(&doc, reg, &Limits::default(), &mut sources).map_err(|d| d.first().headline(&sources))?;
    compile(&graph).map_err(|d| d.first().headline(&sources))
}

/// Issue 8, bug 1: "bg" is declared after the G-buffer, but the G-buffer runs inside the loop,
/// after "bg". Its unread outputs are culled (they were the ones that took bg's slot); what the
/// loop writes lives for the driver's whole span. Both declaration orders give plans that verify.
#[test]
fn region_steps_live_in_their_drivers_span() {
    let reg = registry();
    for nodes in [
        r#""src": Source, "gbuf": Gbuf(input: "src"), "bg": Source, "lit": Mix(a: "gbuf.a", b: "gbuf.a"), "comp": Mix(a: "lit", b: "bg"), "acc": AccJ(input: "comp")"#,
        r#""src": Source, "bg": Source, "gbuf": Gbuf(input: "src"), "lit": Mix(a: "gbuf.a", b: "gbuf.a"), "comp": Mix(a: "lit", b: "bg"), "acc": AccJ(input: "comp")"#,
    ] {
        let plan = compile_str(&reg, &format!("Graph(size: (4, 4), nodes: {{ {nodes} }}, outputs: {{ \"o\": \"acc\" }})")).unwrap();
        verify(&plan).unwrap();
        assert_eq!(plan.culled_outputs, ["gbuf.b", "gbuf.c"]);
        let acc = plan.steps.iter().position(|s| s.node == "acc").unwrap();
        for name in ["gbuf.a", "lit.out", "comp.out"] {
            let r = plan.resources.iter().find(|r| r.name == name).unwrap();
            assert_eq!((r.first_use, r.last_use), (acc, acc), "{name}");
        }
    }
}

/// Issue 8, bug 2: a step outside the loop that reads a region step's output is rejected, at the
/// reference, naming the driver and what varies; so is a graph output naming it.
#[test]
fn reads_from_outside_a_region_are_rejected() {
    let reg = registry();
    let e = compile_str(
        &reg,
        "Graph(size: (4, 4), nodes: {\n \"src\": Source, \"gbuf\": Gbuf(input: \"src\"),\n \"show\": Mix(a: \"gbuf.b\", b: \"src\"),\n \"acc\": AccJ(input: \"gbuf.a\"),\n}, outputs: { \"o\": \"acc\", \"p\": \"show\" })",
    )
    .unwrap_err();
    assert!(e.starts_with("t.ron:3:18: node `show`: reads `gbuf.b`, which `acc` re-runs for every subframe (it varies with jitter)"), "{e}");
    let e = compile_str(&reg, "Graph(size: (4, 4), nodes: {\"src\": Source, \"j\": Jittered(input: \"src\"), \"acc\": AccJ(input: \"j\")}, outputs: { \"o\": \"acc\", \"p\": \"j\" })")
        .unwrap_err();
    assert!(e.contains("output `p` names `j.out`, which `acc` re-runs for every subframe"), "{e}");
    // A nested loop re-runs its steps between the outer loop's: the outer loop may not read them.
    let e = compile_str(
        &reg,
        "Graph(size: (4, 4), nodes: {\"src\": Source, \"g\": Gbuf(input: \"src\"), \"inner\": AccJ(input: \"g.a\"), \"m\": Mix(a: \"inner\", b: \"g.a\"), \"outer\": AccT(input: \"m\")}, outputs: { \"o\": \"outer\" })",
    )
    .unwrap_err();
    assert!(e.contains("node `m`: reads `g.a`, which `inner` re-runs for every subframe"), "{e}");
    // Two sibling loops over one producer each read it in their own loop: valid.
    let plan = compile_str(
        &reg,
        "Graph(size: (4, 4), nodes: {\"src\": Source, \"j\": Jittered(input: \"src\"), \"a\": AccJ(input: \"j\"), \"b\": AccJ(input: \"j\"), \"m\": Mix(a: \"a\", b: \"b\")}, outputs: { \"o\": \"m\" })",
    )
    .unwrap();
    verify(&plan).unwrap();
}

#[test]
fn a_read_after_a_nested_loop_that_re_runs_its_producer_is_rejected() {
    // Found by `every_compiled_plan_verifies`: `n8` runs in each subframe of `n9` (offset) and
    // reads `n1` (time), which runs once per subframe of `n11` (time) but also inside `n5`'s time
    // loop, nested in `n9`'s and run before `n8`: its slot then holds `n5`'s last time, not
    // `n11`'s. The compiler accepted it and its own verifier caught the stale read.
    let text = r#"Graph(size: (4, 4), nodes: {
  "n0": Source(), "n1": Timed(input: "n0"), "n3": Mix(a: "n1", b: "n1"), "n4": Shifted(input: "n3"),
  "n5": AccT(input: "n4"), "n7": Mix(a: "n5", b: "n5"), "n8": Mix(a: "n7", b: "n1"), "n9": AccO(input: "n8"),
  "n10": Source(), "n11": AccT(input: "n9"), "n12": Mix(a: "n10", b: "n11"),
}, outputs: { "o0": "n12" })"#;
    let reg = registry();
    let mut sources = SourceMap::default();
    let id = sources.add("nested.ron", text, None);
    let doc = parse_document(id, Path::new("."), &reg, &Default::default(), &sources).expect("parses");
    let graph = resolve(&doc, &reg, &Limits::default(), &mut sources).expect("resolves");
    let Err(d) = compile(&graph) else { panic!("compiled a plan whose `n8` reads another subframe's `n1`") };
    let message = d.render(&sources);
    assert!(message.contains("node `n8`: reads `n1.out`, which `n5` re-runs for every subframe"), "{message}");
    assert!(d.0.iter().all(|d| d.span.is_some()), "{message}");
}
