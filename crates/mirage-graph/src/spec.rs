//! Node specs: what a node kind declares about itself (ports, parameters, context use).

use crate::param::{ParamSpec, Params};
use crate::types::{PortPattern, PortType};
use mirage_core::{ContextDims, PixelFormat};

/// An input port; inputs are named like parameters in the graph file: `over: "bg"`.
#[derive(Clone, Debug, PartialEq)]
pub struct InputSpec {
    pub name: &'static str,
    pub accepts: PortPattern,
    pub required: bool,
    pub doc: &'static str,
}

/// How an output's storage format is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OutputFormat {
    Fixed(PixelFormat),
    /// The node's `format` parameter (declare it with [`ParamSpec::pixel_format`]).
    FromParam,
}

#[derive(Clone, Debug, PartialEq)]
pub struct OutputSpec {
    pub name: &'static str,
    pub ty: PortType,
    pub format: OutputFormat,
    pub doc: &'static str,
}

/// Everything the graph layer knows about a node kind. Backends add the implementations.
#[derive(Clone, Debug)]
pub struct NodeSpec {
    pub kind: &'static str,
    pub doc: &'static str,
    pub inputs: Vec<InputSpec>,
    /// The first output is the default one (what `"node"` refers to).
    pub outputs: Vec<OutputSpec>,
    pub params: Vec<ParamSpec>,
    /// The parts of the subframe context this node reads.
    pub reads_context: ContextDims,
    /// The parts of the subframe context this node drives over its upstream (accumulation).
    pub drives_context: ContextDims,
    /// Extra validation across parameters (e.g. start < end); errors name a parameter.
    pub check: Option<fn(&Params) -> Result<(), (&'static str, String)>>,
}

impl NodeSpec {
    pub fn new(kind: &'static str, doc: &'static str) -> Self {
        Self {
            kind,
            doc,
            inputs: Vec::new(),
            outputs: Vec::new(),
            params: Vec::new(),
            reads_context: ContextDims::NONE,
            drives_context: ContextDims::NONE,
            check: None,
        }
    }
    pub fn input(mut self, name: &'static str, accepts: PortPattern, doc: &'static str) -> Self {
        self.inputs.push(InputSpec { name, accepts, required: true, doc });
        self
    }
    pub fn optional_input(mut self, name: &'static str, accepts: PortPattern, doc: &'static str) -> Self {
        self.inputs.push(InputSpec { name, accepts, required: false, doc });
        self
    }
    pub fn output(mut self, name: &'static str, ty: PortType, format: OutputFormat, doc: &'static str) -> Self {
        self.outputs.push(OutputSpec { name, ty, format, doc });
        self
    }
    pub fn param(mut self, p: ParamSpec) -> Self {
        self.params.push(p);
        self
    }
    pub fn reads(mut self, dims: ContextDims) -> Self {
        self.reads_context = self.reads_context.union(dims);
        self
    }
    pub fn drives(mut self, dims: ContextDims) -> Self {
        self.drives_context = self.drives_context.union(dims);
        self
    }
    pub fn check(mut self, f: fn(&Params) -> Result<(), (&'static str, String)>) -> Self {
        self.check = Some(f);
        self
    }

    pub fn find_input(&self, name: &str) -> Option<&InputSpec> {
        self.inputs.iter().find(|i| i.name == name)
    }
    pub fn find_param(&self, name: &str) -> Option<&ParamSpec> {
        self.params.iter().find(|p| p.name == name)
    }
    pub fn find_output(&self, name: &str) -> Option<(usize, &OutputSpec)> {
        self.outputs.iter().enumerate().find(|(_, o)| o.name == name)
    }
    /// Names usable as fields in a graph file: inputs then parameters.
    pub fn field_names(&self) -> impl Iterator<Item = &str> + Clone {
        self.inputs.iter().map(|i| i.name).chain(self.params.iter().map(|p| p.name))
    }
}
