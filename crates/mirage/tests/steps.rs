//! `mirage bench --steps` on the CPU backend: a fused pass is one unit, timed once per time it
//! runs, and a timed run gives the outputs a plain run gives.

use mirage::backend::Backend;
use mirage::{Registry, load_graph};
use mirage_graph::Limits;
use std::path::Path;

fn timed(graph: &str) -> (mirage_graph::Plan, Vec<mirage_graph::StepTime>) {
    let registry = Registry::with_builtins();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(graph);
    let plan = load_graph(&path, &registry, &[], &Limits::default()).expect("loads").plan;
    let mut exec = Backend::cpu(&registry, None).expect("cpu").prepare(plan.clone()).expect("prepares");
    let plain = exec.run(&Default::default(), |_, _| {}).expect("runs");
    let (outputs, times) = exec.run_timed(&Default::default()).expect("timed run");
    assert_eq!(outputs, plain, "{graph}: a timed run gives what a plain run gives");
    assert!(times.iter().all(|t| t.seconds.is_finite() && t.seconds >= 0.0));
    ((*plan).clone(), times)
}

#[test]
fn a_fused_pass_is_one_unit() {
    let (plan, times) = timed("graphs/fog_exp2.ron");
    let units: Vec<(Vec<&str>, usize)> = times.iter().map(|t| (t.steps.iter().map(|&s| plan.steps[s].node.as_str()).collect(), t.runs)).collect();
    assert_eq!(units, [(vec!["gbuf", "lit", "fogged", "display"], 1)]);
    let report = mirage::steps::report(&plan, &[times], 1e-3, 16);
    assert!(report.contains("gbuf → lit → fogged → display (fused)"), "{report}");
}

#[test]
fn a_pass_that_accumulates_runs_once_per_subframe_and_the_driver_returns_once() {
    let (plan, times) = timed("graphs/accum_antialias.ron");
    let units: Vec<(Vec<&str>, usize)> = times.iter().map(|t| (t.steps.iter().map(|&s| plan.steps[s].node.as_str()).collect(), t.runs)).collect();
    assert_eq!(units, [(vec!["gbuf", "lit"], 16), (vec!["aa"], 1), (vec!["display"], 1)]);
}
