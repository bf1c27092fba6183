//! The registry of node kinds known to the graph layer. Built-ins and plugins use the same call.

use crate::spec::NodeSpec;
use std::collections::BTreeMap;
use std::sync::Arc;

#[derive(Default, Clone, Debug)]
pub struct Registry {
    specs: BTreeMap<&'static str, Arc<NodeSpec>>,
}

#[derive(Debug, thiserror::Error)]
#[error("node kind `{0}` is registered twice")]
pub struct DuplicateKind(pub &'static str);

impl Registry {
    pub fn register(&mut self, spec: NodeSpec) -> Result<(), DuplicateKind> {
        if self.specs.contains_key(spec.kind) {
            return Err(DuplicateKind(spec.kind));
        }
        self.specs.insert(spec.kind, Arc::new(spec));
        Ok(())
    }
    pub fn get(&self, kind: &str) -> Option<&Arc<NodeSpec>> {
        self.specs.get(kind)
    }
    /// All kinds, sorted by name.
    pub fn specs(&self) -> impl Iterator<Item = &NodeSpec> + Clone {
        self.specs.values().map(|s| &**s)
    }
    pub fn kinds(&self) -> impl Iterator<Item = &str> + Clone {
        self.specs.keys().copied()
    }
}
