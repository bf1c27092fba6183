//! One execution of each fuzz target, and the loop that runs many.

use crate::corpus::{GraphSeed, graph_seeds, image_seeds, obj_seeds};
use crate::mutate::{Rng, mutate_bytes, mutate_text};
use mirage_graph::{Limits, Plan, Registry, SourceMap, compile, parse_document, resolve};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What one execution did with its input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Parsed, validated and compiled (or decoded).
    Accepted,
    /// Accepted, and its plan small enough to run: run on the CPU backend to its outputs (and
    /// on the GPU backend too, one in `GPU_EVERY`).
    Ran { on_gpu: bool },
    /// Refused with an error, as it should be (a run that fails with an error counts here too).
    Rejected,
}

/// The largest plans the graph target runs (a run must stay far below the time limit): pixels,
/// subframes and scene triangles.
const RUN_SIDE: u32 = 48;
const RUN_PIXELS: u64 = RUN_SIDE as u64 * RUN_SIDE as u64;
const RUN_SUBFRAMES: u64 = 64;
const RUN_TRIANGLES: usize = 20_000;
/// And pixel evaluations a frame (mirage_graph::work): an environment map's bake at a size of
/// its own, with samples² lookups a texel, costs far more than the graph's pixels say.
const RUN_WORK: u64 = 2_000_000;
/// One in this many runs also runs on the GPU backend (its pipelines cost a compile each).
const GPU_EVERY: u64 = 4;

/// An input that did harm: a panic, an execution over the time limit, or a peak allocation
/// over the budget.
#[derive(Debug)]
pub struct Finding {
    pub target: &'static str,
    pub what: String,
    pub input: Vec<u8>,
}

/// The three targets over their seed corpora, driven by one seeded generator.
pub struct Fuzzer {
    registry: Registry,
    /// Runs the accepted graphs whose plans are small.
    cpu: mirage_cpu::CpuBackend,
    /// Runs some of them too, where the machine has an adapter (`None` without one).
    gpu: Option<mirage_gpu::GpuBackend>,
    graphs: Vec<GraphSeed>,
    images: Vec<(&'static str, Vec<u8>)>,
    objs: Vec<Vec<u8>>,
    scratch: tempfile::TempDir,
    rng: Rng,
    pub time_limit: Duration,
    pub alloc_budget: usize,
    pub counts: Counts,
}

#[derive(Debug, Default, Clone, Copy)]
pub struct Counts {
    pub executions: u64,
    pub accepted: u64,
    /// Of the accepted graphs, those run on the CPU backend, and of those, on the GPU backend.
    pub ran: u64,
    pub ran_gpu: u64,
    pub rejected: u64,
}

impl Fuzzer {
    /// Seeds from the repository at `root` (graphs/, tests/graphs/, graphs/assets/plate.png).
    pub fn new(root: &Path, seed: u64) -> std::io::Result<Self> {
        let nodes = mirage_nodes::Registry::with_builtins();
        let cpu = mirage_cpu::CpuBackend::new(nodes.cpu.clone(), None).map_err(|e| std::io::Error::other(e.to_string()))?;
        let gpu = mirage_gpu::GpuBackend::new(nodes.gpu.clone()).ok();
        let registry = nodes.specs;
        let graphs = graph_seeds(&[root.join("graphs"), root.join("tests/graphs")]);
        let scratch = tempfile::tempdir()?;
        let images = image_seeds(scratch.path(), Some(&root.join("graphs/assets/plate.png")));
        Ok(Self {
            registry,
            cpu,
            gpu,
            graphs,
            images,
            objs: obj_seeds(),
            scratch,
            rng: Rng::new(seed),
            time_limit: Duration::from_secs(5),
            // Above the project's budgets (2^24 scene triangles ≈ 0.8 GB, 2^26-pixel images =
            // 1 GiB as f32) with room for a vector's growth.
            alloc_budget: 2 << 30,
            counts: Counts::default(),
        })
    }

    pub fn graph_seed_count(&self) -> usize {
        self.graphs.len()
    }

    /// Runs `n` executions (graphs, images and OBJ files in the ratio 6 : 3 : 1); returns what
    /// did harm. Panics are caught and their default report is silenced while it runs.
    pub fn run(&mut self, n: u64) -> Vec<Finding> {
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let mut findings = Vec::new();
        for _ in 0..n {
            let (target, input, result, elapsed, peak) = match self.rng.below(10) {
                0..=5 => self.graph_once(),
                6..=8 => self.image_once(),
                _ => self.obj_once(),
            };
            self.counts.executions += 1;
            match result {
                Ok(Outcome::Accepted) => self.counts.accepted += 1,
                Ok(Outcome::Ran { on_gpu }) => {
                    self.counts.accepted += 1;
                    self.counts.ran += 1;
                    self.counts.ran_gpu += u64::from(on_gpu);
                }
                Ok(Outcome::Rejected) => self.counts.rejected += 1,
                Err(panic) => findings.push(Finding { target, what: format!("panic: {panic}"), input: input.clone() }),
            }
            if elapsed > self.time_limit {
                findings.push(Finding { target, what: format!("took {elapsed:?}"), input: input.clone() });
            }
            if peak > self.alloc_budget {
                findings.push(Finding { target, what: format!("allocated {peak} bytes at its peak"), input });
            }
        }
        std::panic::set_hook(hook);
        findings
    }

    fn graph_once(&mut self) -> (&'static str, Vec<u8>, Result<Outcome, String>, Duration, usize) {
        let seed = &self.graphs[self.rng.below(self.graphs.len())];
        let text = mutate_text(&seed.text, &mut self.rng);
        // Should it run, the GPU takes every GPU_EVERY-th run.
        let gpu = self.gpu.as_ref().filter(|_| self.counts.ran % GPU_EVERY == 0);
        let (result, elapsed, peak) = measure(|| {
            Ok(match compile_graph(&self.registry, &text, &seed.dir, &seed.name) {
                None => Outcome::Rejected,
                Some(plan) if small(&plan, &self.registry) => run_graph(&self.cpu, gpu, plan),
                Some(_) => Outcome::Accepted,
            })
        });
        ("graph", text.into_bytes(), result, elapsed, peak)
    }

    fn image_once(&mut self) -> (&'static str, Vec<u8>, Result<Outcome, String>, Duration, usize) {
        let (ext, bytes) = &self.images[self.rng.below(self.images.len())];
        let data = mutate_bytes(bytes, &mut self.rng);
        let path = self.scratch.path().join(format!("mutant.{ext}"));
        let written = std::fs::write(&path, &data);
        let (result, elapsed, peak) = measure(|| {
            written.as_ref().map_err(|e| e.to_string())?;
            Ok(if mirage_core::io::load_image(&path).is_ok() { Outcome::Accepted } else { Outcome::Rejected })
        });
        ("image", data, result, elapsed, peak)
    }

    fn obj_once(&mut self) -> (&'static str, Vec<u8>, Result<Outcome, String>, Duration, usize) {
        let seed = &self.objs[self.rng.below(self.objs.len())];
        let data = mutate_bytes(seed, &mut self.rng);
        let path: PathBuf = self.scratch.path().join("mutant.obj");
        let written = std::fs::write(&path, &data);
        let (result, elapsed, peak) = measure(|| {
            written.as_ref().map_err(|e| e.to_string())?;
            Ok(if mirage_scene::Mesh::load_obj(&path).is_ok() { Outcome::Accepted } else { Outcome::Rejected })
        });
        ("obj", data, result, elapsed, peak)
    }
}

/// Parse, validate and compile, as `mirage check` does; `None` when refused. Accepted, the plan
/// to run: the graph again at no more than [`RUN_SIDE`]² pixels, so that every accepted mutant
/// can run (the plan as validated where the smaller one does not compile).
fn compile_graph(registry: &Registry, text: &str, dir: &Path, name: &str) -> Option<Plan> {
    let mut sources = SourceMap::default();
    let id = sources.add(name, text, None);
    let doc = match parse_document(id, dir, registry, &Default::default(), &sources) {
        Ok(doc) => doc,
        Err(d) => {
            // Rendering the diagnostics is part of what a user's run does.
            let _ = d.render(&sources);
            return None;
        }
    };
    let plan = match resolve(&doc, registry, &Limits::default(), &mut sources).and_then(|g| compile(&g)) {
        Ok(plan) => plan,
        Err(d) => {
            let _ = d.render(&sources);
            return None;
        }
    };
    let mut smaller = doc;
    // The plan's size, whether the graph states it or takes it from an image, at most RUN_SIDE.
    if let Some((size, _)) = &mut smaller.size {
        *size = mirage_graph::SizeDecl::Fixed(plan.size.0.min(RUN_SIDE), plan.size.1.min(RUN_SIDE));
    }
    Some(resolve(&smaller, registry, &Limits::default(), &mut sources).and_then(|g| compile(&g)).unwrap_or(plan))
}

/// Whether a plan is small enough to run within the time limit: few pixels, subframes,
/// triangles and pixel evaluations.
fn small(plan: &Plan, registry: &Registry) -> bool {
    let work = mirage_graph::work::frame_work(&mirage_graph::work::step_costs(plan, registry));
    let pixels = plan.size.0 as u64 * plan.size.1 as u64;
    let subframes = plan.steps.iter().filter_map(|s| s.params.int("subframes").ok()).map(|n| n.max(0) as u64).product::<u64>();
    let triangles = plan.scene.as_ref().map_or(0, |s| s.objects.iter().map(|o| o.mesh.triangle_count()).sum());
    pixels <= RUN_PIXELS && subframes <= RUN_SUBFRAMES && triangles <= RUN_TRIANGLES && work <= RUN_WORK
}

/// Runs a validated plan on the CPU backend, and on `gpu` where given, as `mirage run` does
/// (without writing files). An error on either is a refusal; a panic is a finding.
fn run_graph(cpu: &mirage_cpu::CpuBackend, gpu: Option<&mirage_gpu::GpuBackend>, plan: Plan) -> Outcome {
    let plan = std::sync::Arc::new(plan);
    let on_cpu = cpu.prepare(plan.clone()).and_then(|mut e| e.run(&Default::default(), |_, _| {}));
    let on_gpu = gpu.map(|g| g.prepare(plan).and_then(|mut e| e.run(&Default::default(), |_, _| {})));
    match (on_cpu, on_gpu) {
        (Ok(_), None) => Outcome::Ran { on_gpu: false },
        (Ok(_), Some(Ok(_))) => Outcome::Ran { on_gpu: true },
        _ => Outcome::Rejected,
    }
}

/// Runs `f`, catching a panic; with its wall time and its peak allocation.
fn measure(f: impl FnOnce() -> Result<Outcome, String>) -> (Result<Outcome, String>, Duration, usize) {
    let base = crate::alloc::reset_peak();
    let start = Instant::now();
    let result = match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(o)) => Ok(o),
        Ok(Err(e)) => Err(format!("the fuzzer could not write its input: {e}")),
        Err(payload) => Err(payload.downcast_ref::<String>().cloned().or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default()),
    };
    (result, start.elapsed(), crate::alloc::peak_since(base))
}
