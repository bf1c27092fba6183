//! Choosing and driving a backend. Both execute the same plan; only this file knows both.

use crate::MirageError;
use crate::rendered::Output;
use mirage_core::{RgbaImage, StoredImage, SubframeContext};
use mirage_cpu::{CpuBackend, CpuExecution};
use mirage_gpu::{GpuBackend, GpuExecution};
use mirage_graph::{Limits, Plan};
use mirage_nodes::Registry;
use std::sync::Arc;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum BackendChoice {
    Cpu,
    Gpu,
    /// The GPU where wgpu finds a hardware adapter, else the CPU backend.
    Auto,
}

/// A CPU implementation of Vulkan (lavapipe, SwiftShader): slower than the CPU backend.
fn is_software(gpu: &GpuBackend) -> bool {
    gpu.context().adapter_info().device_type == mirage_gpu::wgpu::DeviceType::Cpu
}

pub enum Backend {
    Cpu(CpuBackend),
    Gpu(GpuBackend),
}

impl Backend {
    pub fn cpu(registry: &Registry, threads: Option<usize>) -> Result<Backend, MirageError> {
        Ok(Backend::Cpu(CpuBackend::new(registry.cpu.clone(), threads)?))
    }

    pub fn gpu(registry: &Registry) -> Result<Backend, MirageError> {
        Ok(Backend::Gpu(GpuBackend::new(registry.gpu.clone())?))
    }

    /// The backend for `choice`, and a note to show the user when `Auto` fell back.
    pub fn select(choice: BackendChoice, registry: &Registry) -> Result<(Backend, Option<String>), MirageError> {
        match choice {
            BackendChoice::Cpu => Ok((Self::cpu(registry, None)?, None)),
            BackendChoice::Gpu => Ok((Self::gpu(registry)?, None)),
            BackendChoice::Auto => match GpuBackend::new(registry.gpu.clone()) {
                Ok(gpu) if !is_software(&gpu) => Ok((Backend::Gpu(gpu), None)),
                Ok(gpu) => Ok((
                    Self::cpu(registry, None)?,
                    Some(format!("only a software adapter ({}) is available; using the CPU backend (--backend gpu to use it)", gpu.adapter_name())),
                )),
                Err(e) => Ok((Self::cpu(registry, None)?, Some(format!("no GPU adapter ({}); using the CPU backend", e.message)))),
            },
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Backend::Cpu(_) => "cpu",
            Backend::Gpu(_) => "gpu",
        }
    }

    /// What it runs on, for the user.
    pub fn description(&self) -> String {
        match self {
            Backend::Cpu(c) => format!("CPU backend, {} threads", c.threads()),
            Backend::Gpu(g) => format!("GPU backend on {}", g.adapter_name()),
        }
    }

    pub fn limits(&self) -> Limits {
        match self {
            Backend::Cpu(_) => Limits::default(),
            Backend::Gpu(g) => Limits { max_dimension: g.max_dimension(), ..Limits::default() },
        }
    }

    pub fn prepare(&self, plan: Arc<Plan>) -> Result<Execution, MirageError> {
        Ok(match self {
            Backend::Cpu(c) => Execution::Cpu(c.prepare(plan)?),
            Backend::Gpu(g) => Execution::Gpu(g.prepare(plan)?),
        })
    }
}

pub enum Execution {
    Cpu(CpuExecution),
    Gpu(GpuExecution),
}

impl Execution {
    /// Runs the plan once (every subframe of its accumulations): the graph's outputs, typed.
    pub fn render(&mut self, subframe: &SubframeContext) -> Result<Vec<Output>, MirageError> {
        self.render_with_progress(subframe, |_, _| {})
    }

    /// [`render`](Self::render), calling `progress(tick, what)` as it goes: once before each
    /// top-level step and once per subframe of a top-level accumulation
    /// ([`Plan::progress_ticks`] in all).
    pub fn render_with_progress(&mut self, subframe: &SubframeContext, progress: impl FnMut(usize, &str)) -> Result<Vec<Output>, MirageError> {
        let images = self.run(subframe, progress)?;
        crate::rendered::typed(self.plan(), images)
    }

    /// Runs the plan once, the images in each output's own encoding (see [`Output`] for them
    /// typed); `progress(step, node)` is called before each step.
    pub fn run(&mut self, subframe: &SubframeContext, progress: impl FnMut(usize, &str)) -> Result<Vec<(String, RgbaImage)>, MirageError> {
        Ok(match self {
            Execution::Cpu(e) => e.run(subframe, progress)?,
            Execution::Gpu(e) => e.run(subframe, progress)?,
        })
    }

    /// How `run_timed` measures steps: wall time on the CPU; on the GPU, timestamp queries where
    /// the adapter has them, else per submission.
    pub fn timing_method(&self) -> &'static str {
        match self {
            Execution::Cpu(_) => "wall time",
            Execution::Gpu(e) => e.timing_method(),
        }
    }

    /// The plan as this backend runs it (the GPU backend's holds the fused passes it can run).
    pub fn plan(&self) -> &mirage_graph::Plan {
        match self {
            Execution::Cpu(e) => e.plan(),
            Execution::Gpu(e) => e.plan(),
        }
    }

    /// Like [`run`](Self::run), into the outputs a previous run left, each in its resource's
    /// format: a repeated run allocates no image memory (the steady state).
    pub fn run_into(&mut self, subframe: &SubframeContext, progress: impl FnMut(usize, &str), outputs: &mut Vec<(String, StoredImage)>) -> Result<(), MirageError> {
        match self {
            Execution::Cpu(e) => e.run_into(subframe, progress, outputs)?,
            Execution::Gpu(e) => e.run_into(subframe, progress, outputs)?,
        }
        Ok(())
    }

    /// Runs the plan once and times each step or fused pass (see `mirage bench --steps`).
    pub fn run_timed(&mut self, subframe: &SubframeContext) -> Result<(Vec<(String, RgbaImage)>, Vec<mirage_graph::StepTime>), MirageError> {
        Ok(match self {
            Execution::Cpu(e) => e.run_timed(subframe)?,
            Execution::Gpu(e) => e.run_timed(subframe)?,
        })
    }
}

/// Both backends, created on first use and kept (a GPU device is slow to create).
pub struct Backends {
    registry: Registry,
    cpu: Option<Backend>,
    gpu: Option<Result<Backend, String>>,
}

impl Backends {
    pub fn new(registry: Registry) -> Self {
        Self { registry, cpu: None, gpu: None }
    }
    pub fn registry(&self) -> &Registry {
        &self.registry
    }
    pub fn cpu(&mut self) -> Result<&Backend, MirageError> {
        if self.cpu.is_none() {
            self.cpu = Some(Backend::cpu(&self.registry, None)?);
        }
        Ok(self.cpu.as_ref().expect("just set"))
    }
    /// Why the GPU backend could not be opened, if it was asked for and could not.
    pub fn gpu_failure(&self) -> Option<&str> {
        match &self.gpu {
            Some(Err(e)) => Some(e),
            _ => None,
        }
    }
    /// The GPU backend; a missing adapter is an error, every time it is asked for.
    pub fn gpu(&mut self) -> Result<&Backend, MirageError> {
        if self.gpu.is_none() {
            self.gpu = Some(Backend::gpu(&self.registry).map_err(|e| e.to_string()));
        }
        match self.gpu.as_ref().expect("just set") {
            Ok(b) => Ok(b),
            Err(e) => Err(MirageError::Environment(e.clone())),
        }
    }
}
