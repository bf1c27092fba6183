//! What a plan's frame costs, in pixel evaluations: the budget `--limit work=N` holds a graph
//! to before anything runs, and the size by which the fuzzer decides what it can afford to run.

use crate::{Plan, Registry};

/// One step's work in a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepCost {
    /// How often it touches every pixel: once, times the subframes of every driver whose region
    /// re-runs it (a driver takes in each of its subframes too).
    pub runs: u64,
    /// What one run evaluates: the pixels of its largest output (an environment map has a size
    /// of its own), each at the cost its spec states (a bake's samples).
    pub pixels: u64,
}

impl StepCost {
    pub fn total(&self) -> u64 {
        self.runs.saturating_mul(self.pixels)
    }
}

/// Each step's cost, in the plan's order.
pub fn step_costs(plan: &Plan, registry: &Registry) -> Vec<StepCost> {
    let mut runs = vec![1u64; plan.steps.len()];
    for region in &plan.regions {
        let subframes = plan.steps[region.driver].params.int("subframes").map_or(1, |n| n.max(1) as u64);
        for &s in region.varying_steps.iter().chain([&region.driver]) {
            runs[s] = runs[s].saturating_mul(subframes);
        }
    }
    let area = |size: (u32, u32)| size.0 as u64 * size.1 as u64;
    plan.steps
        .iter()
        .zip(runs)
        .map(|(step, runs)| {
            let each = registry.get(step.kind).and_then(|s| s.work_per_pixel).map_or(1, |f| f(&step.params));
            let pixels = step.outputs.iter().flatten().map(|&r| area(plan.resources[r].size)).max().unwrap_or(area(plan.size));
            StepCost { runs, pixels: pixels.saturating_mul(each) }
        })
        .collect()
}

/// The frame's whole work: the sum of the steps' (saturating).
pub fn frame_work(costs: &[StepCost]) -> u64 {
    costs.iter().fold(0u64, |sum, c| sum.saturating_add(c.total()))
}
