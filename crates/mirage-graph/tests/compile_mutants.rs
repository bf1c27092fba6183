//! The compiler's decisions on small graphs worked out by hand: which nodes run and in what
//! order, each resource's lifetime on the executors' run order, which slot it gets, the memory
//! report, the subframe regions (nested included), the reads from outside a loop it rejects, the
//! plan's own accessors, and the verifier's verdict on plans broken on purpose. Written to kill
//! the mutants `cargo xtask mutants -p mirage-graph` finds (README: "Mutation testing"): every
//! comparison is exercised at its boundary (a slot freed at step k is not reused at step k, but
//! is at k + 1; an output lives to the end; a read one loop out is rejected, one loop in is not).

use mirage_core::{ContextDims, PixelFormat};
use mirage_graph::*;
use std::path::Path;

fn registry() -> Registry {
    let mut r = Registry::default();
    let fmt = || ParamSpec::pixel_format(PixelFormat::Rgba32Float, &PixelFormat::ALL[..3]);
    let f32 = || OutputFormat::Fixed(PixelFormat::Rgba32Float);
    let kinds = [
        NodeSpec::new("Source", "a constant").output("out", PortType::COLOR, OutputFormat::FromParam, "").param(fmt()),
        NodeSpec::new("Mix", "two inputs")
            .input("a", PortPattern::COLOR, "")
            .input("b", PortPattern::COLOR, "")
            .output("out", PortType::COLOR, OutputFormat::FromParam, "")
            .param(fmt()),
        NodeSpec::new("PMix", "two inputs, per pixel")
            .input("a", PortPattern::COLOR, "")
            .input("b", PortPattern::COLOR, "")
            .output("out", PortType::COLOR, f32(), "")
            .per_pixel(),
        NodeSpec::new("Jit", "reads the jitter").input("input", PortPattern::COLOR, "").output("out", PortType::COLOR, f32(), "").reads(ContextDims::JITTER),
        NodeSpec::new("Lensed", "reads the lens").input("input", PortPattern::COLOR, "").output("out", PortType::COLOR, f32(), "").reads(ContextDims::LENS),
        NodeSpec::new("TwoJ", "two outputs, reads the jitter")
            .output("a", PortType::COLOR, f32(), "")
            .output("b", PortType::COLOR, f32(), "")
            .reads(ContextDims::JITTER),
        NodeSpec::new("AccJ", "drives the jitter").input("input", PortPattern::COLOR, "").output("out", PortType::COLOR, f32(), "").drives(ContextDims::JITTER),
        NodeSpec::new("AccL", "drives the lens").input("input", PortPattern::COLOR, "").output("out", PortType::COLOR, f32(), "").drives(ContextDims::LENS),
    ];
    for k in kinds {
        r.register(k).unwrap();
    }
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

fn graph(size: (u32, u32), nodes: &str, outputs: &str) -> Plan {
    let text = format!("Graph(size: ({}, {}), nodes: {{ {nodes} }}, outputs: {{ {outputs} }})", size.0, size.1);
    plan_of(&text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn error(nodes: &str, outputs: &str) -> String {
    plan_of(&format!("Graph(size: (4, 4), nodes: {{ {nodes} }}, outputs: {{ {outputs} }})")).expect_err("the graph should be rejected")
}

fn names(plan: &Plan, steps: &[usize]) -> Vec<String> {
    steps.iter().map(|&s| plan.steps[s].node.clone()).collect()
}

fn resource<'a>(plan: &'a Plan, name: &str) -> &'a Resource {
    plan.resources.iter().find(|r| r.name == name).unwrap_or_else(|| panic!("no resource {name}"))
}

/// (first_use, last_use, slot) of every resource, by name.
fn lifetimes(plan: &Plan) -> Vec<(String, usize, usize, usize)> {
    plan.resources.iter().map(|r| (r.name.clone(), r.first_use, r.last_use, r.slot)).collect()
}

fn row(name: &str, first: usize, last: usize, slot: usize) -> (String, usize, usize, usize) {
    (name.to_string(), first, last, slot)
}

/// 16 bytes a pixel (Rgba32Float) at 4 × 4.
const F32_4X4: u64 = 16 * 4 * 4;

#[test]
fn culling_and_order_follow_the_outputs_and_the_file() {
    // "m" is declared first but needs "b" and "a"; among ready nodes the one declared first
    // runs first; "z" (a source) and "y" (reading a live node) feed no output.
    let plan = graph(
        (4, 4),
        r#""m": Mix(a: "b", b: "a"), "y": Mix(a: "a", b: "a"), "b": Source, "a": Source, "z": Source, "n": Mix(a: "m", b: "a")"#,
        r#""out": "n""#,
    );
    assert_eq!(names(&plan, &(0..plan.steps.len()).collect::<Vec<_>>()), ["b", "a", "m", "n"]);
    assert_eq!(plan.culled, ["y", "z"], "file order");
    assert_eq!(plan.top_steps, [0, 1, 2, 3]);
    assert!(plan.regions.is_empty());
    // Inputs name their producers' resources.
    let m = plan.step("m").unwrap();
    assert_eq!(m.inputs, [Some(resource(&plan, "b.out").id), Some(resource(&plan, "a.out").id)]);
    assert_eq!(m.outputs, [Some(resource(&plan, "m.out").id)]);
    // Two outputs of one node.
    let plan = graph((4, 4), r#""a": Source, "b": Source"#, r#""x": "b", "y": "a""#);
    assert_eq!(names(&plan, &[0, 1]), ["a", "b"]);
    assert!(plan.culled.is_empty());
}

#[test]
fn a_chain_reuses_slots_only_after_their_last_read() {
    // a(0) b(1) m1(2) m2(3) m3(4): a and b die at step 2 where m1 is born, so m1 cannot take
    // their slots (a step never reads and writes one slot); m2 at 3 takes a's (released first,
    // lowest slot), m3 at 4 takes b's. The output lives to the end (step 5 = steps.len()).
    let plan = graph((4, 4), r#""a": Source, "b": Source, "m1": Mix(a: "a", b: "b"), "m2": Mix(a: "m1", b: "m1"), "m3": Mix(a: "m2", b: "m2")"#, r#""out": "m3""#);
    assert_eq!(
        lifetimes(&plan),
        [row("a.out", 0, 2, 0), row("b.out", 1, 2, 1), row("m1.out", 2, 3, 2), row("m2.out", 3, 4, 0), row("m3.out", 4, 5, 1)]
    );
    assert_eq!(plan.slots.len(), 3);
    assert_eq!(plan.slots[0].resources, [resource(&plan, "a.out").id, resource(&plan, "m2.out").id]);
    assert_eq!(plan.slots[1].resources, [resource(&plan, "b.out").id, resource(&plan, "m3.out").id]);
    assert_eq!(plan.slots[2].resources, [resource(&plan, "m1.out").id]);
    assert!(plan.slots.iter().all(|s| s.format == PixelFormat::Rgba32Float && s.size == (4, 4) && s.bytes == F32_4X4));
    // Alive together: a, b, m1 at step 2 (and m1, m2 at 3; m2, m3 at 4).
    assert_eq!(plan.memory, MemoryReport { naive_bytes: 5 * F32_4X4, aliased_bytes: 3 * F32_4X4, lower_bound_bytes: 3 * F32_4X4, fused_bytes: 0 });
    assert!(verify(&plan).is_ok());
    assert!(verify(&plan.unaliased()).is_ok());
}

#[test]
fn formats_and_sizes_keep_to_their_own_slots() {
    // a (8-bit) dies at step 1 where m is born; c (f32) is born at 2: it may not take a's slot,
    // but d (8-bit, born at 3) takes it. 8 × 2 pixels: 64 bytes at 8 bits, 256 at f32.
    let plan = graph(
        (8, 2),
        r#""a": Source(format: Rgba8Unorm), "m": Mix(a: "a", b: "a", format: Rgba16Float), "c": Mix(a: "m", b: "m"), "d": Mix(a: "c", b: "c", format: Rgba8Unorm)"#,
        r#""out": "d""#,
    );
    let (b8, b16, b32) = (4 * 16, 8 * 16, 16 * 16);
    assert_eq!(resource(&plan, "a.out").bytes, b8);
    assert_eq!(resource(&plan, "m.out").bytes, b16);
    assert_eq!(resource(&plan, "c.out").bytes, b32);
    assert_eq!(lifetimes(&plan), [row("a.out", 0, 1, 0), row("m.out", 1, 2, 1), row("c.out", 2, 3, 2), row("d.out", 3, 4, 0)]);
    assert_eq!(plan.slots.len(), 3);
    assert_eq!((plan.slots[0].format, plan.slots[1].format, plan.slots[2].format), (PixelFormat::Rgba8Unorm, PixelFormat::Rgba16Float, PixelFormat::Rgba32Float));
    // Peak: m and c together at step 2 (b16 + b32) beats a and m at 1 (b8 + b16).
    assert_eq!(plan.memory, MemoryReport { naive_bytes: 2 * b8 + b16 + b32, aliased_bytes: b8 + b16 + b32, lower_bound_bytes: b16 + b32, fused_bytes: 0 });
    assert_eq!(plan.output_format(plan.step("m").unwrap(), 0), PixelFormat::Rgba16Float);
    assert_eq!(plan.input_type(plan.step("m").unwrap(), 0), Some(PortType::COLOR));
}

#[test]
fn one_region_and_what_runs_once() {
    // bg(0) → j(1, jitter) → acc(2, drives jitter) → after(3, also reads bg).
    let plan = graph((4, 4), r#""bg": Source, "j": Jit(input: "bg"), "acc": AccJ(input: "j"), "after": Mix(a: "acc", b: "bg")"#, r#""out": "after""#);
    assert_eq!(plan.regions.len(), 1);
    let r = &plan.regions[0];
    assert_eq!((r.driver, r.driven), (2, ContextDims::JITTER));
    assert_eq!((names(&plan, &r.varying_steps), names(&plan, &r.invariant_steps), names(&plan, &r.direct_steps)), (vec!["j".to_string()], vec!["bg".to_string()], vec!["j".to_string()]));
    assert_eq!(plan.region_of(2).map(|r| r.driver), Some(2));
    assert!(plan.region_of(1).is_none());
    assert_eq!(plan.top_steps, [0, 2, 3]);
    let varying: Vec<ContextDims> = plan.steps.iter().map(|s| s.varying).collect();
    assert_eq!(varying, [ContextDims::NONE, ContextDims::JITTER, ContextDims::NONE, ContextDims::NONE]);
    // j runs inside acc's span (step 2): its output lives there. bg lives from 0 to after.
    assert_eq!(lifetimes(&plan), [row("bg.out", 0, 3, 0), row("j.out", 2, 2, 1), row("acc.out", 2, 3, 2), row("after.out", 3, 4, 1)]);
    assert_eq!(plan.memory.lower_bound_bytes, 3 * F32_4X4);
    // A step that reads the jitter with no accumulation around it runs once, at the top.
    let plain = graph((4, 4), r#""bg": Source, "j": Jit(input: "bg")"#, r#""out": "j""#);
    assert!(plain.regions.is_empty());
    assert_eq!(plain.top_steps, [0, 1]);
    assert_eq!(plain.step("j").unwrap().varying, ContextDims::JITTER);
}

#[test]
fn an_unread_output_of_a_region_step_is_culled_and_the_rest_live_for_the_whole_region() {
    // g re-runs every subframe. Nobody reads g.b: it is culled (no resource, no slot, and g is
    // told). g.a, written in every subframe, lives for acc's whole span (step 2); bg, written
    // once before the loop (step 1) and read after it, does not share its slot.
    let plan = graph((4, 4), r#""g": TwoJ, "bg": Source, "acc": AccJ(input: "g.a"), "out": Mix(a: "acc", b: "bg")"#, r#""out": "out""#);
    assert_eq!(names(&plan, &plan.top_steps), ["bg", "acc", "out"]);
    assert_eq!(plan.culled_outputs, ["g.b"]);
    assert!(plan.resources.iter().all(|r| r.name != "g.b"));
    let g = plan.step("g").unwrap();
    assert!(g.is_live(0) && !g.is_live(1));
    let (ga, bg) = (resource(&plan, "g.a"), resource(&plan, "bg.out"));
    assert_eq!((ga.first_use, ga.last_use), (2, 2));
    assert_eq!((bg.first_use, bg.last_use), (1, 3));
    assert_ne!(ga.slot, bg.slot);
    assert!(verify(&plan).is_ok());
}

#[test]
fn nested_regions_by_hand() {
    // bg(0) → l(1, lens) → j(2, lens + jitter) → accj(3, drives jitter) → accl(4, drives lens).
    let plan = graph((4, 4), r#""bg": Source, "l": Lensed(input: "bg"), "j": Jit(input: "l"), "accj": AccJ(input: "j"), "accl": AccL(input: "accj")"#, r#""out": "accl""#);
    let varying: Vec<ContextDims> = plan.steps.iter().map(|s| s.varying).collect();
    let lj = ContextDims::LENS.union(ContextDims::JITTER);
    assert_eq!(varying, [ContextDims::NONE, ContextDims::LENS, lj, ContextDims::LENS, ContextDims::NONE]);
    assert_eq!(plan.regions.len(), 2);
    let (inner, outer) = (plan.region_of(3).unwrap(), plan.region_of(4).unwrap());
    // The inner loop re-runs only j: l does not vary with the jitter.
    assert_eq!(names(&plan, &inner.varying_steps), ["j"]);
    assert_eq!(names(&plan, &inner.invariant_steps), ["bg", "l"]);
    assert_eq!(names(&plan, &inner.direct_steps), ["j"]);
    // The outer loop re-runs l, j and accj; it runs l and accj itself, accj runs j.
    assert_eq!(names(&plan, &outer.varying_steps), ["l", "j", "accj"]);
    assert_eq!(names(&plan, &outer.invariant_steps), ["bg"]);
    assert_eq!(names(&plan, &outer.direct_steps), ["l", "accj"]);
    assert_eq!(plan.top_steps, [0, 4]);
    // Everything inside runs in accl's span, step 4.
    assert_eq!(
        lifetimes(&plan),
        [row("bg.out", 0, 4, 0), row("l.out", 4, 4, 1), row("j.out", 4, 4, 2), row("accj.out", 4, 4, 3), row("accl.out", 4, 5, 4)]
    );
    assert_eq!(plan.memory, MemoryReport { naive_bytes: 5 * F32_4X4, aliased_bytes: 5 * F32_4X4, lower_bound_bytes: 5 * F32_4X4, fused_bytes: 0 });
    assert!(verify(&plan).is_ok());
}

#[test]
fn reads_from_outside_a_loop_are_rejected_with_the_reason() {
    // A top-level step reading a region step.
    let e = error(r#""bg": Source, "j": Jit(input: "bg"), "acc": AccJ(input: "j"), "bad": Mix(a: "j", b: "acc")"#, r#""out": "bad""#);
    assert!(e.contains("reads `j.out`, which `acc` re-runs for every subframe (it varies with jitter)"), "{e}");
    assert!(e.starts_with("test.ron:1:"), "located: {e}");
    // The second output of a region step is named as such.
    let e = error(r#""g": TwoJ, "acc": AccJ(input: "g.a"), "bad": Mix(a: "acc", b: "g.b")"#, r#""out": "bad""#);
    assert!(e.contains("reads `g.b`, which `acc` re-runs for every subframe (it varies with jitter)"), "{e}");
    // A graph output naming a region step.
    let e = error(r#""bg": Source, "j": Jit(input: "bg"), "acc": AccJ(input: "j")"#, r#""a": "acc", "o": "j""#);
    assert!(e.contains("output `o` names `j.out`, which `acc` re-runs for every subframe (it varies with jitter)"), "{e}");
    // A step of the outer loop reading a step of the inner one: j varies with lens and jitter,
    // but what accj re-runs it for is the jitter.
    let e = error(
        r#""bg": Source, "l": Lensed(input: "bg"), "j": Jit(input: "l"), "accj": AccJ(input: "j"), "x": Mix(a: "j", b: "accj"), "accl": AccL(input: "x")"#,
        r#""out": "accl""#,
    );
    assert!(e.contains("reads `j.out`, which `accj` re-runs for every subframe (it varies with jitter)"), "{e}");
    // One loop in is fine: the inner loop's step reads the outer loop's (l), the outer loop's
    // step reads the top level's (bg), the top level reads the drivers' results.
    let ok = graph(
        (4, 4),
        r#""bg": Source, "l": Lensed(input: "bg"), "j": Jit(input: "l"), "accj": AccJ(input: "j"), "x": Mix(a: "l", b: "accj"), "accl": AccL(input: "x"), "top": Mix(a: "accl", b: "bg")"#,
        r#""out": "top""#,
    );
    assert_eq!(names(&ok, &ok.top_steps), ["bg", "accl", "top"]);
    assert_eq!(names(&ok, &ok.region_of(5).unwrap().direct_steps), ["l", "accj", "x"]);
    assert!(verify(&ok).is_ok());
}

#[test]
fn the_plan_prints_what_it_holds() {
    // 256 × 256 f32: 1 MiB a resource.
    let plan = graph((256, 256), r#""bg": Source, "j": Jit(input: "bg"), "acc": AccJ(input: "j"), "unused": Source"#, r#""out": "acc""#);
    let text = plan.to_string();
    assert!(text.contains("size 256×256"), "{text}");
    assert!(text.contains("culled: unused"), "{text}");
    assert!(text.contains("varies with jitter"), "{text}");
    assert!(text.contains("memory: naive 3.00 MiB, aliased 3.00 MiB in 3 slots, lower bound 3.00 MiB"), "{text}");
    assert!(!text.contains("subframe regions: none"), "{text}");
    let json: serde_json::Value = serde_json::from_str(&plan.to_json()).expect("JSON");
    assert_eq!(json["steps"].as_array().map(Vec::len), Some(3));
    assert_eq!(json["memory"]["naive_bytes"].as_u64(), Some(3 << 20));
    assert_eq!(json["regions"][0]["driven"][0].as_str(), Some("jitter"));
    let flat = graph((4, 4), r#""a": Source"#, r#""out": "a""#).to_string();
    assert!(flat.contains("culled: none") && flat.contains("subframe regions: none"), "{flat}");
    assert!(!flat.contains("culled outputs"), "{flat}");
    let two = graph((4, 4), r#""g": TwoJ, "m": Mix(a: "g.a", b: "g.a")"#, r#""out": "m""#).to_string();
    assert!(two.contains("culled outputs (never computed or allocated): g.b"), "{two}");
    // Unaliased: one slot per resource, as many bytes as the naive plan.
    let chain = graph((4, 4), r#""a": Source, "b": Mix(a: "a", b: "a"), "c": Mix(a: "b", b: "b")"#, r#""out": "c""#);
    let u = chain.unaliased();
    assert_eq!(u.slots.len(), 3);
    assert!(u.resources.iter().all(|r| r.slot == r.id && u.slots[r.slot].resources == [r.id]));
    assert_eq!(u.memory.aliased_bytes, u.memory.naive_bytes);
    assert!(chain.slots.len() < 3, "the aliased plan shares a slot");
}

// ---- the verifier on plans broken on purpose ----

fn chain() -> Plan {
    graph((4, 4), r#""a": Source, "b": Source, "m1": Mix(a: "a", b: "b"), "m2": Mix(a: "m1", b: "m1"), "m3": Mix(a: "m2", b: "m2")"#, r#""out": "m3""#)
}

fn region() -> Plan {
    graph((4, 4), r#""bg": Source, "j": Jit(input: "bg"), "acc": AccJ(input: "j"), "after": Mix(a: "acc", b: "bg")"#, r#""out": "after""#)
}

#[track_caller]
fn rejects(plan: &Plan, needle: &str) {
    let e = verify(plan).expect_err("the verifier should reject this plan");
    assert!(e.contains(needle), "{e}");
}

/// Moves resource `r` into slot `s` (keeping the slots' lists consistent).
fn move_to(plan: &mut Plan, r: usize, s: usize) {
    let old = plan.resources[r].slot;
    plan.slots[old].resources.retain(|&x| x != r);
    plan.slots[s].resources.push(r);
    plan.resources[r].slot = s;
}

#[test]
fn the_verifier_rejects_overlapping_slots() {
    // m1 into a's slot: m1 reads a and writes its slot at once.
    let mut p = chain();
    move_to(&mut p, 2, 0);
    rejects(&p, "step `m1` would read and write slot 0 at once");
    // b into a's slot: m1 reads a, which b overwrote.
    let mut p = chain();
    move_to(&mut p, 1, 0);
    rejects(&p, "step `m1` in the frame reads `a.out` from slot 0, which holds `b.out`");
    // m3 into m1's slot is fine (m1 is dead by then); into m2's is not.
    let mut p = chain();
    move_to(&mut p, 4, 2);
    assert!(verify(&p).is_ok());
    let mut p = chain();
    move_to(&mut p, 4, 0);
    rejects(&p, "would read and write slot 0");
    // The graph output must survive to the end of the frame.
    let mut p = graph((4, 4), r#""a": Source, "b": Mix(a: "a", b: "a")"#, r#""x": "a", "y": "b""#);
    let s = p.resources[1].slot;
    move_to(&mut p, 0, s);
    assert!(verify(&p).is_err());
}

#[test]
fn the_verifier_checks_the_plans_structure() {
    let mut p = chain();
    p.resources[0].slot = 99;
    rejects(&p, "`a.out` names slot 99, which does not exist");
    let mut p = chain();
    p.slots[0].format = PixelFormat::Rgba16Float;
    rejects(&p, "`a.out` (Rgba32Float (4, 4)) is placed in slot 0 (Rgba16Float (4, 4))");
    let mut p = chain();
    p.slots[1].size = (4, 2);
    rejects(&p, "is placed in slot 1");
    let mut p = chain();
    p.slots[0].resources.clear();
    rejects(&p, "is placed in slot 0");
    let mut p = chain();
    p.steps[1].outputs = vec![Some(0)];
    rejects(&p, "`a.out` is written by two steps");
    let mut p = chain();
    p.steps.swap(0, 2);
    rejects(&p, "before any earlier step writes it");
    // Two outputs of one step in one slot.
    let mut p = graph((4, 4), r#""g": TwoJ, "m": Mix(a: "g.a", b: "g.b")"#, r#""out": "m""#);
    let (a, b) = (resource(&p, "g.a").id, resource(&p, "g.b").id);
    let s = p.resources[a].slot;
    move_to(&mut p, b, s);
    rejects(&p, &format!("step `g` would read and write slot {s} at once"));
    let mut p = chain();
    p.steps[4].outputs.clear();
    rejects(&p, "no step writes `m3.out`");
}

#[test]
fn the_verifier_follows_the_subframe_loops() {
    assert!(verify(&region()).is_ok());
    // j taken out of the loop: run once at the top, acc would read the frame's value in every
    // subframe.
    let mut p = region();
    p.regions[0].direct_steps.clear();
    p.top_steps = vec![0, 1, 2, 3];
    rejects(&p, "`acc` in a subframe of `acc` reads `j.out` from slot");
    rejects(&p, "which holds it from another subframe");
    // j never run at all.
    let mut p = region();
    p.regions[0].direct_steps.clear();
    rejects(&p, "which holds nothing yet");
    // A top-level step reading what the loop left in j's slot.
    let mut p = region();
    let j = p.step("j").unwrap().outputs[0].unwrap();
    p.steps[3].inputs[1] = Some(j);
    rejects(&p, "step `after`");
    // Two loops over one step: each must run it in its own subframes. Taken out of the second
    // loop, the second accumulation would read what the first one's last subframe left.
    let two = graph((4, 4), r#""bg": Source, "j": Jit(input: "bg"), "acc1": AccJ(input: "j"), "acc2": AccJ(input: "j"), "out": Mix(a: "acc1", b: "acc2")"#, r#""out": "out""#);
    assert!(verify(&two).is_ok());
    assert_eq!(names(&two, &two.region_of(3).unwrap().direct_steps), ["j"]);
    let mut p = two.clone();
    p.regions.iter_mut().find(|r| r.driver == 3).unwrap().direct_steps.clear();
    rejects(&p, "`acc2` in a subframe of `acc2` reads `j.out` from slot");
    // The accumulation's result occupies its slot while the loop runs: nothing else may live there.
    let mut p = region();
    let (acc, bg) = (p.step("acc").unwrap().outputs[0].unwrap(), p.step("bg").unwrap().outputs[0].unwrap());
    let s = p.resources[acc].slot;
    move_to(&mut p, bg, s);
    assert!(verify(&p).is_err());
}

#[test]
fn a_node_declared_between_two_steps_of_a_chain_does_not_cut_it() {
    // Declared in the order a, p1, c, p2: run in it, `c` would split p1 → p2 into two runs of one.
    let p = graph((4, 4), r#""a": Source, "p1": PMix(a: "a", b: "a"), "c": Source, "p2": PMix(a: "p1", b: "p1"), "out": Mix(a: "p2", b: "c")"#, r#""out": "out""#);
    assert_eq!(names(&p, &p.top_steps), ["a", "p1", "p2", "c", "out"]);
    let [pass] = &p.fused[..] else { panic!("one fused pass: {p}") };
    assert_eq!(names(&p, &pass.steps), ["p1", "p2"]);
    // Otherwise the declared order stands: a node that starts no run is not moved ahead of one declared before it.
    let p = graph((4, 4), r#""a": Source, "b": Source, "p1": PMix(a: "a", b: "a"), "out": Mix(a: "p1", b: "b")"#, r#""out": "out""#);
    assert_eq!(names(&p, &p.top_steps), ["a", "b", "p1", "out"]);
}

#[test]
fn a_fused_pass_keeps_what_it_reads_and_writes_apart() {
    // Step by step, `a` is dead after p1, so p2 could take its slot; fused, p1 reads `a` band by
    // band while p2 writes, so they must not share one.
    let p = graph((4, 4), r#""a": Source, "b": Source, "p1": PMix(a: "a", b: "a"), "p2": PMix(a: "p1", b: "b")"#, r#""out": "p2""#);
    let [pass] = &p.fused[..] else { panic!("one fused pass: {p}") };
    assert_eq!(names(&p, &pass.steps), ["p1", "p2"]);
    assert_eq!(pass.internal, [resource(&p, "p1.out").id]);
    let (a, p2) = (resource(&p, "a.out").id, resource(&p, "p2.out").id);
    assert_ne!(p.resources[a].slot, p.resources[p2].slot);
    assert!(p.slots[resource(&p, "p1.out").slot].fused);
    assert_eq!(p.memory.fused_bytes, F32_4X4);
    let mut broken = p.clone();
    let slot = broken.resources[a].slot;
    move_to(&mut broken, p2, slot);
    rejects(&broken, "the fused pass at `p1` uses `a.out` and `p2.out` at once");
    // Unfused, the same move is sound: the step-by-step replay accepts it.
    let mut unfused = p.unfused();
    let slot = unfused.resources[a].slot;
    move_to(&mut unfused, p2, slot);
    assert!(verify(&unfused).is_ok(), "{:?}", verify(&unfused));
    // An internal resource out of the fused slots is refused too.
    let mut broken = p.clone();
    let internal = resource(&broken, "p1.out").slot;
    broken.slots[internal].fused = false;
    rejects(&broken, "`p1.out` is internal to a fused pass but in a non-fused slot");
}

