//! Document → graph → plan, on a registry of test node kinds (no backend involved).

use mirage_core::{ContextDims, PixelFormat};
use mirage_graph::*;
use std::path::Path;

fn registry() -> Registry {
    let mut r = Registry::default();
    let fmt = || ParamSpec::pixel_format(PixelFormat::Rgba32Float, &PixelFormat::ALL[..3]);
    r.register(
        NodeSpec::new("Source", "a constant")
            .output("out", PortType::COLOR, OutputFormat::FromParam, "")
            .param(ParamSpec::color("color", [0.0, 0.0, 0.0, 1.0], ""))
            .param(ParamSpec::float("gain", 1.0, 0.0, 10.0, ""))
            .param(ParamSpec::choice(
                "mode",
                "Linear",
                vec![
                    VariantSpec::unit("Linear", ""),
                    VariantSpec::with("Exp2", "", vec![ParamSpec::float("density", 0.5, 0.0, f64::INFINITY, "")]),
                ],
                "",
            ))
            .param(fmt()),
    )
    .unwrap();
    r.register(
        NodeSpec::new("Mix", "two inputs")
            .input("a", PortPattern::COLOR, "")
            .input("b", PortPattern::COLOR, "")
            .output("out", PortType::COLOR, OutputFormat::FromParam, "")
            .param(fmt()),
    )
    .unwrap();
    r.register(
        NodeSpec::new("Jittered", "reads the jitter")
            .input("input", PortPattern::COLOR, "")
            .output("out", PortType::COLOR, OutputFormat::Fixed(PixelFormat::Rgba32Float), "")
            .reads(ContextDims::JITTER),
    )
    .unwrap();
    r.register(
        NodeSpec::new("Accum", "drives the jitter")
            .input("input", PortPattern::COLOR, "")
            .output("out", PortType::COLOR, OutputFormat::Fixed(PixelFormat::Rgba32Float), "")
            .drives(ContextDims::JITTER),
    )
    .unwrap();
    r.register(NodeSpec::new("Depth", "depth").output("depth", PortType::Depth, OutputFormat::Fixed(PixelFormat::R32Float), "")).unwrap();
    r
}

fn plan_of(text: &str) -> Result<Plan, String> {
    let reg = registry();
    let mut sources = SourceMap::default();
    let id = sources.add("test.ron", text, None);
    let doc = parse_document(id, Path::new("."), &reg, &Default::default(), &sources).map_err(|d| d.first().headline(&sources))?;
    let graph = resolve(&doc, &reg, &Limits::default(), &mut sources).map_err(|d| d.first().headline(&sources))?;
    compile(&graph).map_err(|d| d.first().headline(&sources))
}

fn error_of(text: &str) -> String {
    plan_of(text).expect_err("the graph should be rejected")
}

#[test]
fn parses_defaults_enums_and_bare_nodes() {
    let plan = plan_of(
        r#"Graph(
            size: (8, 4),
            nodes: {
                "a": Source(color: (1, 0.5, 0.25), mode: Exp2(density: 2)),
                "b": Source,
                "c": Source(mode: Exp2),
                "m": Mix(a: "a", b: "b.out", format: Rgba16Float),
            },
            outputs: { "beauty": "m" },
        )"#,
    )
    .unwrap();
    let a = plan.step("a").unwrap();
    assert_eq!(a.params.color("color").unwrap(), [1.0, 0.5, 0.25, 1.0]);
    assert_eq!(a.params.float("gain").unwrap(), 1.0);
    let (variant, fields) = a.params.variant("mode").unwrap();
    assert_eq!((variant, fields.float("density").unwrap()), ("Exp2", 2.0));
    assert_eq!(plan.step("b").unwrap().params.variant("mode").unwrap().0, "Linear");
    assert_eq!(plan.culled, vec!["c".to_string()]);
    assert_eq!(plan.resources[plan.outputs[0].resource].format, PixelFormat::Rgba16Float);
}

#[test]
fn culls_unused_branches_and_aliases_disjoint_lifetimes() {
    // A chain a → m1 → m2 → m3: a's and m1's slots can be reused by m2/m3.
    let plan = plan_of(
        r#"Graph(size: (16, 16), nodes: {
            "a": Source, "b": Source,
            "m1": Mix(a: "a", b: "b"), "m2": Mix(a: "m1", b: "m1"), "m3": Mix(a: "m2", b: "m2"),
            "unused": Mix(a: "a", b: "m3"),
        }, outputs: { "out": "m3" })"#,
    )
    .unwrap();
    assert_eq!(plan.culled, vec!["unused".to_string()]);
    assert_eq!(plan.steps.len(), 5);
    let m = plan.memory;
    assert_eq!(m.naive_bytes, 5 * 16 * 16 * 16);
    assert!(m.aliased_bytes < m.naive_bytes, "{m:?}");
    assert!(m.aliased_bytes >= m.lower_bound_bytes, "{m:?}");
    assert_eq!(m.lower_bound_bytes, 3 * 16 * 16 * 16, "a, b and m1 are live together");
    // No step reads and writes the same slot.
    for s in &plan.steps {
        for &i in s.inputs.iter().flatten() {
            for o in s.live_outputs() {
                assert_ne!(plan.resources[i].slot, plan.resources[o].slot, "step {}", s.node);
            }
        }
    }
    // Different formats never share a slot.
    for slot in &plan.slots {
        assert!(slot.resources.iter().all(|&r| plan.resources[r].format == slot.format));
    }
}

#[test]
fn subframe_regions_separate_varying_from_invariant() {
    let plan = plan_of(
        r#"Graph(size: (4, 4), nodes: {
            "bg": Source, "fg": Source,
            "expensive": Mix(a: "bg", b: "fg"),
            "j": Jittered(input: "fg"),
            "both": Mix(a: "expensive", b: "j"),
            "acc": Accum(input: "both"),
            "after": Mix(a: "acc", b: "bg"),
        }, outputs: { "out": "after" })"#,
    )
    .unwrap();
    assert_eq!(plan.regions.len(), 1);
    let r = &plan.regions[0];
    let names = |v: &[usize]| v.iter().map(|&i| plan.steps[i].node.as_str()).collect::<Vec<_>>();
    assert_eq!(names(&r.varying_steps), ["j", "both"]);
    assert_eq!(names(&r.invariant_steps), ["bg", "fg", "expensive"]);
    assert!(plan.step("acc").unwrap().varying.is_empty(), "the accumulation's result does not vary");
    assert!(plan.step("after").unwrap().varying.is_empty());
    // `expensive` is read every subframe: it must outlive the region.
    let expensive = plan.step("expensive").unwrap().outputs[0].unwrap();
    assert!(plan.resources[expensive].last_use >= r.driver);
}

#[test]
fn errors_are_located() {
    let e = error_of("Graph(size: (4, 4), nodes: {\n  \"a\": Frog(),\n}, outputs: {\"o\": \"a\"})");
    assert!(e.starts_with("test.ron:2:8:") && e.contains("unknown node kind `Frog`"), "{e}");
    let e = error_of("Graph(size: (4, 4), nodes: {\n  \"a\": Source(gian: 1),\n}, outputs: {\"o\": \"a\"})");
    assert!(e.starts_with("test.ron:2:") && e.contains("did you mean `gain`"), "{e}");
    let e = error_of("Graph(size: (4, 4), nodes: {\n  \"a\": Source(gain: 11),\n}, outputs: {\"o\": \"a\"})");
    assert!(e.starts_with("test.ron:2:15:") && e.contains("out of range"), "{e}");
    let e = error_of("Graph(size: (4, 4), nodes: {\n  \"a\": Source(mode: Exp3),\n}, outputs: {\"o\": \"a\"})");
    assert!(e.contains("no variant `Exp3`") && e.contains("Exp2"), "{e}");
    let e = error_of("Graph(size: (4, 4), nodes: {\"a\": Mix(a: \"b\", b: \"c\"), \"b\": Mix(a: \"a\", b: \"a\"), \"c\": Source}, outputs: {\"o\": \"a\"})");
    assert!(e.contains("cycle: a → b → a") || e.contains("cycle: b → a → b"), "{e}");
    let e = error_of("Graph(size: (4, 4), nodes: {\"d\": Depth, \"m\": Mix(a: \"d\", b: \"d\")}, outputs: {\"o\": \"m\"})");
    assert!(e.contains("expects Color(linear, premultiplied)") && e.contains("gives Depth"), "{e}");
    let e = error_of("Graph(size: (0, 4), nodes: {\"a\": Source}, outputs: {\"o\": \"a\"})");
    assert!(e.starts_with("test.ron:1:7:") && e.contains("zero"), "{e}");
    let e = error_of("Graph(size: (4, 4), nodes: {\"a\": Source}, outputs: {\"o\": \"x\"})");
    assert!(e.contains("`x` names no node"), "{e}");
    let e = error_of("Graph(size: (4, 4), nodes: {\"a\": Source, \"a\": Source}, outputs: {\"o\": \"a\"})");
    assert!(e.starts_with("test.ron:1:43:") && e.contains("duplicate node id"), "{e}");
    let e = error_of("Graph(size: (4, 4), nodes: {\"a\": Source(gain: NaN)}, outputs: {\"o\": \"a\"})");
    assert!(e.contains("finite"), "{e}");
    let e = error_of("Graph(size: (4, 4), nodes: {\"m\": Mix(a: \"n\")}, outputs: {\"o\": \"m\"})");
    assert!(e.contains("`n` names no node") || e.contains("missing required input `b`"), "{e}");
    let e = error_of("Graph(size: (4, 4), nodes: {\"a\": Source}, outputs: {\"o\": \"a.bogus\"})");
    assert!(e.contains("no output port `bogus`"), "{e}");
    let e = error_of("Graph(size: (4, 4), nodes: {\"a\": Source(gain: 1}, outputs: {\"o\": \"a\"})");
    assert!(e.starts_with("test.ron:1:"), "malformed RON is located: {e}");
}

#[test]
fn compiles_ten_thousand_nodes() {
    let mut text = String::from("Graph(size: (4, 4), nodes: { \"n0\": Source,");
    for i in 1..10_000 {
        text.push_str(&format!("\"n{i}\": Mix(a: \"n{}\", b: \"n{}\"),", i - 1, i / 2));
    }
    text.push_str("}, outputs: { \"o\": \"n9999\" })");
    let plan = plan_of(&text).unwrap();
    assert_eq!(plan.steps.len(), 10_000);
    assert!(plan.memory.aliased_bytes >= plan.memory.lower_bound_bytes);
}
