//! A node kind is its spec plus one implementation per backend.

use mirage_cpu::{CpuFactory, CpuNodes};
use mirage_gpu::{GpuFactory, GpuNodes};
use mirage_graph::NodeSpec;
use mirage_graph::registry::DuplicateKind;

pub struct NodeKind {
    pub spec: NodeSpec,
    pub cpu: CpuFactory,
    pub gpu: GpuFactory,
}

/// Everything mirage knows about node kinds: specs for the graph layer, implementations for
/// each backend.
#[derive(Clone, Default)]
pub struct Registry {
    pub specs: mirage_graph::Registry,
    pub cpu: CpuNodes,
    pub gpu: GpuNodes,
}

impl Registry {
    /// The built-in nodes.
    pub fn with_builtins() -> Self {
        let mut r = Self::default();
        crate::register_builtins(&mut r).expect("built-in kinds are distinct");
        r
    }

    pub fn register(&mut self, kind: NodeKind) -> Result<(), DuplicateKind> {
        let name = kind.spec.kind;
        self.specs.register(kind.spec)?;
        self.cpu.insert(name, kind.cpu);
        self.gpu.insert(name, kind.gpu);
        Ok(())
    }
}
