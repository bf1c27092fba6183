//! An independent check of a compiled plan. It replays the executors' run order — the top-level
//! steps once per frame, each driver's direct steps once per subframe, nested loops inside — over
//! the plan's physical slots, and proves that every read finds the value its producer computed in
//! the reader's own subframe context, and that no slot is overwritten between a write and its
//! last read.
//!
//! It shares nothing with the compiler's decisions: what each step varies with is recomputed from
//! the node specs, and of the plan it trusts only what the executors themselves read (the step
//! list, `top_steps`, each region's `direct_steps`, the slots).

use crate::plan::{Plan, ResourceId};
use mirage_core::ContextDims;

/// The context dimensions, in the order of a [`Context`]'s tags.
const DIMS: [ContextDims; 4] = [ContextDims::JITTER, ContextDims::LENS, ContextDims::TIME, ContextDims::OFFSET];

/// Subframes simulated per loop: two are enough for a value of one subframe to reach another.
const SUBFRAMES: usize = 2;

/// A subframe context as the verifier sees it: one tag per dimension, 0 for the frame's own
/// value, a fresh number for each subframe that sets it.
type Context = [u32; 4];

/// What a slot holds: a resource as computed in a context (limited to the dimensions its
/// producer varies with), or a driver's running accumulation, which no other step may read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Value {
    Computed { resource: ResourceId, context: Context },
    Accumulating { resource: ResourceId },
}

/// Checks `plan`; the error says which read would see what.
pub fn verify(plan: &Plan) -> Result<(), String> {
    let producer = check_structure(plan)?;
    let mut varying = vec![ContextDims::NONE; plan.steps.len()];
    for (i, s) in plan.steps.iter().enumerate() {
        let upstream = s.inputs.iter().flatten().fold(ContextDims::NONE, |d, &r| d.union(varying[producer[r]]));
        varying[i] = upstream.union(s.spec.reads_context).minus(s.spec.driven(&s.params));
    }
    let mut sim = Simulation { plan, producer, varying, slots: vec![None; plan.slots.len()], next_tag: 1 };
    sim.run(&plan.top_steps, [0; 4], "the frame")?;
    for o in &plan.outputs {
        sim.expect(o.resource, [0; 4], &format!("graph output `{}` at the end of the frame", o.name))?;
    }
    Ok(())
}

/// Producers, slot formats and the executors' no-shared-slot rule. Returns each resource's producer.
fn check_structure(plan: &Plan) -> Result<Vec<usize>, String> {
    let mut producer = vec![usize::MAX; plan.resources.len()];
    for (i, s) in plan.steps.iter().enumerate() {
        for r in s.live_outputs() {
            if producer[r] != usize::MAX {
                return Err(format!("`{}` is written by two steps", plan.resources[r].name));
            }
            producer[r] = i;
        }
        for &r in s.inputs.iter().flatten() {
            if producer[r] >= i {
                return Err(format!("step `{}` reads `{}` before any earlier step writes it", s.node, plan.resources[r].name));
            }
        }
        let slot = |r: usize| plan.resources[r].slot;
        let outputs: Vec<usize> = s.live_outputs().collect();
        for (k, &o) in outputs.iter().enumerate() {
            if s.inputs.iter().flatten().any(|&r| slot(r) == slot(o)) || outputs[..k].iter().any(|&p| slot(p) == slot(o)) {
                return Err(format!("step `{}` would read and write slot {} at once", s.node, slot(o)));
            }
        }
    }
    for r in &plan.resources {
        let Some(slot) = plan.slots.get(r.slot) else { return Err(format!("`{}` names slot {}, which does not exist", r.name, r.slot)) };
        if slot.format != r.format || slot.size != r.size || !slot.resources.contains(&r.id) {
            return Err(format!("`{}` ({} {:?}) is placed in slot {} ({} {:?})", r.name, r.format.name(), r.size, r.slot, slot.format.name(), slot.size));
        }
    }
    if let Some(r) = producer.iter().position(|&p| p == usize::MAX) {
        return Err(format!("no step writes `{}`", plan.resources[r].name));
    }
    check_fused(plan)?;
    Ok(producer)
}

/// A fused pass runs its steps band by band, interleaved: everything it reads or writes as an
/// image is in use for the whole pass, so no two of them may share a slot; and only its internal
/// resources may live in the slots a fusing backend leaves out.
fn check_fused(plan: &Plan) -> Result<(), String> {
    let internal = crate::plan::membership(&plan.internal_resources(), plan.resources.len());
    for r in &plan.resources {
        if plan.slots[r.slot].fused != internal[r.id] {
            return Err(format!("`{}` is {}internal to a fused pass but in a {}fused slot", r.name, if internal[r.id] { "" } else { "not " }, if plan.slots[r.slot].fused { "" } else { "non-" }));
        }
    }
    for pass in &plan.fused {
        let mut holder: std::collections::HashMap<usize, ResourceId> = std::collections::HashMap::new();
        for &s in &pass.steps {
            let step = &plan.steps[s];
            for &r in step.inputs.iter().flatten().chain(step.outputs.iter().flatten()) {
                if internal[r] {
                    continue;
                }
                let slot = plan.resources[r].slot;
                match holder.insert(slot, r) {
                    Some(other) if other != r => {
                        return Err(format!(
                            "the fused pass at `{}` uses `{}` and `{}` at once, both in slot {slot}",
                            plan.steps[pass.steps[0]].node, plan.resources[other].name, plan.resources[r].name
                        ));
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(())
}

struct Simulation<'a> {
    plan: &'a Plan,
    producer: Vec<usize>,
    varying: Vec<ContextDims>,
    slots: Vec<Option<Value>>,
    next_tag: u32,
}

impl Simulation<'_> {
    /// Runs `steps` in `context` as the executors' `run_steps` does.
    fn run(&mut self, steps: &[usize], context: Context, place: &str) -> Result<(), String> {
        for &s in steps {
            let step = &self.plan.steps[s];
            if let Some(region) = self.plan.region_of(s) {
                let driven = step.spec.driven(&step.params);
                for _ in 0..SUBFRAMES {
                    let mut sub = context;
                    for (tag, dim) in sub.iter_mut().zip(DIMS) {
                        if driven.intersects(dim) {
                            *tag = self.next_tag;
                            self.next_tag += 1;
                        }
                    }
                    let inner = format!("a subframe of `{}`", step.node);
                    self.run(&region.direct_steps, sub, &inner)?;
                    self.read_inputs(s, sub, &inner)?;
                    for r in step.live_outputs() {
                        self.slots[self.plan.resources[r].slot] = Some(Value::Accumulating { resource: r });
                    }
                }
                // The result comes from the accumulation; the inputs are still bound to the pass.
                for &r in step.inputs.iter().flatten() {
                    let held = self.slots[self.plan.resources[r].slot];
                    if !matches!(held, Some(Value::Computed { resource, .. }) if resource == r) {
                        return Err(self.mismatch(r, held, &format!("`{}` finishing its accumulation in {place}", step.node)));
                    }
                }
            } else {
                self.read_inputs(s, context, place)?;
            }
            for r in step.live_outputs() {
                let context = self.restrict(context, self.varying[s]);
                self.slots[self.plan.resources[r].slot] = Some(Value::Computed { resource: r, context });
            }
        }
        Ok(())
    }

    fn read_inputs(&self, s: usize, context: Context, place: &str) -> Result<(), String> {
        let step = &self.plan.steps[s];
        for &r in step.inputs.iter().flatten() {
            self.expect(r, context, &format!("step `{}` in {place}", step.node))?;
        }
        Ok(())
    }

    /// The slot of `r` must hold `r` as its producer computed it in `context`.
    fn expect(&self, r: ResourceId, context: Context, reader: &str) -> Result<(), String> {
        let want = Value::Computed { resource: r, context: self.restrict(context, self.varying[self.producer[r]]) };
        let held = self.slots[self.plan.resources[r].slot];
        if held == Some(want) { Ok(()) } else { Err(self.mismatch(r, held, reader)) }
    }

    fn restrict(&self, mut context: Context, dims: ContextDims) -> Context {
        for (tag, dim) in context.iter_mut().zip(DIMS) {
            if !dims.intersects(dim) {
                *tag = 0;
            }
        }
        context
    }

    fn mismatch(&self, r: ResourceId, held: Option<Value>, reader: &str) -> String {
        let resources = &self.plan.resources;
        let what = match held {
            None => "nothing yet".to_string(),
            Some(Value::Computed { resource, .. }) if resource == r => "it from another subframe".to_string(),
            Some(Value::Computed { resource, .. }) => format!("`{}`", resources[resource].name),
            Some(Value::Accumulating { resource }) => format!("the running accumulation of `{}`", resources[resource].name),
        };
        format!("{reader} reads `{}` from slot {}, which holds {what}", resources[r].name, resources[r].slot)
    }
}
