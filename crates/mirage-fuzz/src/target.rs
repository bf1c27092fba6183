//! One execution of each fuzz target, and the loop that runs many.

use crate::corpus::{GraphSeed, graph_seeds, image_seeds, obj_seeds};
use crate::mutate::{Rng, mutate_bytes, mutate_text};
use mirage_graph::{Limits, Registry, SourceMap, compile, parse_document, resolve};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What one execution did with its input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Parsed, validated and compiled (or decoded).
    Accepted,
    /// Refused with an error, as it should be.
    Rejected,
}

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
    pub rejected: u64,
}

impl Fuzzer {
    /// Seeds from the repository at `root` (graphs/, tests/graphs/, graphs/assets/plate.png).
    pub fn new(root: &Path, seed: u64) -> std::io::Result<Self> {
        let registry = mirage_nodes::Registry::with_builtins().specs;
        let graphs = graph_seeds(&[root.join("graphs"), root.join("tests/graphs")]);
        let scratch = tempfile::tempdir()?;
        let images = image_seeds(scratch.path(), Some(&root.join("graphs/assets/plate.png")));
        Ok(Self {
            registry,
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
        let (result, elapsed, peak) = measure(|| compile_graph(&self.registry, &text, &seed.dir, &seed.name));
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

/// Parse, validate and compile, as `mirage check` does.
fn compile_graph(registry: &Registry, text: &str, dir: &Path, name: &str) -> Result<Outcome, String> {
    let mut sources = SourceMap::default();
    let id = sources.add(name, text, None);
    let plan = parse_document(id, dir, registry, &Default::default(), &sources).and_then(|doc| resolve(&doc, registry, &Limits::default(), &mut sources)).and_then(|g| compile(&g));
    Ok(match plan {
        Ok(_) => Outcome::Accepted,
        Err(d) => {
            // Rendering the diagnostics is part of what a user's run does.
            let _ = d.render(&sources);
            Outcome::Rejected
        }
    })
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
