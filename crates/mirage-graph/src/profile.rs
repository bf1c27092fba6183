//! Per-step timings of a run, as `mirage bench --steps` prints them: each backend measures its
//! own, in the units it runs (a fused pass is one unit).

use crate::plan::Plan;

/// The time one unit of a plan took in a run: a step, or a fused pass (steps that ran as one).
#[derive(Clone, Debug, PartialEq)]
pub struct StepTime {
    /// Indices into [`Plan::steps`]: one step, or the steps of a fused pass.
    pub steps: Vec<usize>,
    /// Seconds, summed over every time the unit ran in the run (each subframe of a loop).
    pub seconds: f64,
    /// How many times it ran.
    pub runs: usize,
}

/// Adds one run of `steps` taking `seconds` to `times` (to its entry, if it has one).
pub fn record(times: &mut Vec<StepTime>, steps: &[usize], seconds: f64) {
    match times.iter_mut().find(|t| t.steps == steps) {
        Some(t) => {
            t.seconds += seconds;
            t.runs += 1;
        }
        None => times.push(StepTime { steps: steps.to_vec(), seconds, runs: 1 }),
    }
}

/// The image bytes one run of a unit reads and writes: the resources its steps read and write,
/// each once, less what fused passes keep in band buffers (never an image). A node's own state,
/// such as an accumulation buffer, is not counted.
pub fn bytes_moved(plan: &Plan, steps: &[usize]) -> u64 {
    let internal = crate::plan::membership(&plan.internal_resources(), plan.resources.len());
    let mut touched: Vec<usize> = steps.iter().flat_map(|&s| plan.steps[s].inputs.iter().chain(&plan.steps[s].outputs).flatten().copied()).collect();
    touched.sort_unstable();
    touched.dedup();
    touched.iter().filter(|&&r| !internal[r]).map(|&r| plan.resources[r].bytes).sum()
}
