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
    /// For a member of a bundle (`gbuffer: "ras"` binds every member to the same-named output
    /// port of `ras`), the bundle's field name.
    pub bundle: Option<&'static str>,
}

/// How an output's storage format is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OutputFormat {
    Fixed(PixelFormat),
    /// The node's `format` parameter (declare it with [`ParamSpec::pixel_format`]).
    FromParam,
    /// The node's parameter of this name, for a node with several outputs (declare it with
    /// [`ParamSpec::pixel_format_named`]).
    Param(&'static str),
}

#[derive(Clone, Debug)]
pub struct OutputSpec {
    pub name: &'static str,
    pub ty: PortType,
    pub format: OutputFormat,
    pub doc: &'static str,
    /// Its size from the node's parameters (an environment map's layout and resolution);
    /// `None`: the graph's size.
    pub size: Option<fn(&Params) -> (u32, u32)>,
}

/// How a node takes part in fusion: the compiler merges a run of fusable steps into one pass
/// that a backend may run a band of rows at a time, intermediates never stored as images.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fusion {
    /// Runs as a pass of its own.
    #[default]
    Alone,
    /// Each output pixel depends only on the same pixel of its inputs (and on its parameters,
    /// the pixel's position and the subframe context): a chain of such nodes is one pass.
    PerPixel,
    /// Writes its outputs a band of rows at a time (a rasteriser), and the per-pixel chain that
    /// follows runs on each band as it is finished: forward shading.
    Rows,
    /// Drives subframes and adds each into a buffer pixel by pixel (an accumulation): a fused
    /// pass that computes its input adds each band into the buffer as it goes, and the input is
    /// never stored as an image.
    Accumulates,
}

/// See [`NodeSpec::unread_inputs`].
pub type UnreadInputs = fn(&Params, &dyn Fn(&str) -> bool) -> &'static [&'static str];

/// Everything the graph layer knows about a node kind. Backends add the implementations.
#[derive(Clone, Debug)]
pub struct NodeSpec {
    pub kind: &'static str,
    pub doc: &'static str,
    /// What it does with NaN, ±∞, negative and huge values (the same on every backend; `mirage
    /// nodes` prints it). Empty where not stated.
    pub numbers: &'static str,
    pub inputs: Vec<InputSpec>,
    /// The first output is the default one (what `"node"` refers to).
    pub outputs: Vec<OutputSpec>,
    pub params: Vec<ParamSpec>,
    /// The parts of the subframe context this node reads.
    pub reads_context: ContextDims,
    /// The parts of the subframe context this node drives over its upstream (accumulation).
    pub drives_context: ContextDims,
    /// Whether and how it fuses with its neighbours.
    pub fusion: Fusion,
    /// The inputs that these parameters and connections leave unread (an unlit shade reads no
    /// normals; a reflection at per-vertex coordinates reads no positions), given whether an
    /// input, by name, is connected: the compiler treats them as unconnected, so what only they
    /// would read is never computed.
    pub unread_inputs: Option<UnreadInputs>,
    /// The channels of an input that these parameters read (bit i: channel i), for inputs not
    /// read whole: fog reads eye z and coverage of a four-channel depth texel. The compiler
    /// gives each resource the union over its readers ([`Resource::channels`](crate::Resource)).
    pub reads_channels: Option<fn(&Params, &str) -> u8>,
    /// When what it drives depends on its parameters: replaces `drives_context`.
    pub drives_from: Option<fn(&Params) -> ContextDims>,
    /// Extra validation across parameters (e.g. start < end); errors name a parameter.
    pub check: Option<fn(&Params) -> Result<(), (&'static str, String)>>,
    /// Validation against the graph's scene (camera and object names); errors name a parameter.
    pub scene_check: Option<fn(&Params, Option<&mirage_scene::Scene>) -> Result<(), (&'static str, String)>>,
    /// Evaluations per output pixel, for the work budget (a bake's samples per texel); `None`: 1.
    pub work_per_pixel: Option<fn(&Params) -> u64>,
    /// Validation of parameters against which optional inputs the graph connects (given whether
    /// an input, by name, is connected); errors name a parameter.
    pub connection_check: Option<fn(&Params, &dyn Fn(&str) -> bool) -> Result<(), (&'static str, String)>>,
    /// How many Rgba32Float images of the plan's size the node holds of its own (depth peeling's
    /// layers), for the memory budget; `None`: none.
    pub scratch_images: Option<fn(&Params) -> u64>,
    /// The size of what it reads (an image file's), which a graph may take as its own
    /// (`size: "node"`); an error says why there is none.
    pub natural_size: Option<fn(&Params) -> Result<(u32, u32), String>>,
    /// A warning about valid parameters at the graph's size that may not do what was meant (an
    /// image resampled without a `fit`); it names a parameter.
    pub size_warning: Option<fn(&Params, (u32, u32)) -> Option<(&'static str, String)>>,
}

impl NodeSpec {
    pub fn new(kind: &'static str, doc: &'static str) -> Self {
        Self {
            kind,
            doc,
            numbers: "",
            inputs: Vec::new(),
            outputs: Vec::new(),
            params: Vec::new(),
            reads_context: ContextDims::NONE,
            drives_context: ContextDims::NONE,
            fusion: Fusion::Alone,
            unread_inputs: None,
            reads_channels: None,
            drives_from: None,
            check: None,
            scene_check: None,
            connection_check: None,
            scratch_images: None,
            work_per_pixel: None,
            natural_size: None,
            size_warning: None,
        }
    }
    /// See [`NodeSpec::natural_size`].
    pub fn natural_size(mut self, f: fn(&Params) -> Result<(u32, u32), String>) -> Self {
        self.natural_size = Some(f);
        self
    }
    /// See [`NodeSpec::size_warning`].
    pub fn size_warning(mut self, f: fn(&Params, (u32, u32)) -> Option<(&'static str, String)>) -> Self {
        self.size_warning = Some(f);
        self
    }
    pub fn input(mut self, name: &'static str, accepts: PortPattern, doc: &'static str) -> Self {
        self.inputs.push(InputSpec { name, accepts, required: true, doc, bundle: None });
        self
    }
    pub fn optional_input(mut self, name: &'static str, accepts: PortPattern, doc: &'static str) -> Self {
        self.inputs.push(InputSpec { name, accepts, required: false, doc, bundle: None });
        self
    }
    /// A required bundle of inputs, bound in one field to the same-named ports of one node.
    pub fn bundle(mut self, name: &'static str, members: &[(&'static str, PortPattern)], doc: &'static str) -> Self {
        for &(member, accepts) in members {
            self.inputs.push(InputSpec { name: member, accepts, required: true, doc, bundle: Some(name) });
        }
        self
    }
    pub fn output(mut self, name: &'static str, ty: PortType, format: OutputFormat, doc: &'static str) -> Self {
        self.outputs.push(OutputSpec { name, ty, format, doc, size: None });
        self
    }
    /// An output whose size its parameters give, not the graph's (see [`OutputSpec::size`]).
    pub fn output_sized(mut self, name: &'static str, ty: PortType, format: OutputFormat, size: fn(&Params) -> (u32, u32), doc: &'static str) -> Self {
        self.outputs.push(OutputSpec { name, ty, format, doc, size: Some(size) });
        self
    }
    /// States what the node does with NaN, ±∞, negative and huge values.
    pub fn numbers(mut self, doc: &'static str) -> Self {
        self.numbers = doc;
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
    /// Each output pixel depends only on the same pixel of the inputs: the node fuses into chains.
    pub fn per_pixel(mut self) -> Self {
        self.fusion = Fusion::PerPixel;
        self
    }
    /// The node writes its outputs in bands of rows and hosts the per-pixel chain after it.
    pub fn writes_rows(mut self) -> Self {
        self.fusion = Fusion::Rows;
        self
    }
    /// The inputs a node with given parameters does not read (see [`NodeSpec::unread_inputs`]).
    pub fn unread_inputs_by(mut self, f: UnreadInputs) -> Self {
        self.unread_inputs = Some(f);
        self
    }
    /// The node drives subframes and accumulates them pixel by pixel: the fused pass feeding it
    /// adds into its buffer band by band.
    pub fn accumulates_per_pixel(mut self) -> Self {
        self.fusion = Fusion::Accumulates;
        self
    }
    /// The channels of each input a node with given parameters reads (see
    /// [`NodeSpec::reads_channels`]).
    pub fn reads_channels_by(mut self, f: fn(&Params, &str) -> u8) -> Self {
        self.reads_channels = Some(f);
        self
    }
    /// What the node drives, from its parameters (an accumulation that may jitter, blur in time…).
    pub fn drives_by(mut self, f: fn(&Params) -> ContextDims) -> Self {
        self.drives_from = Some(f);
        self
    }
    /// What a node with these parameters drives.
    pub fn driven(&self, params: &Params) -> ContextDims {
        self.drives_from.map_or(self.drives_context, |f| f(params))
    }
    pub fn check(mut self, f: fn(&Params) -> Result<(), (&'static str, String)>) -> Self {
        self.check = Some(f);
        self
    }
    pub fn scene_check(mut self, f: fn(&Params, Option<&mirage_scene::Scene>) -> Result<(), (&'static str, String)>) -> Self {
        self.scene_check = Some(f);
        self
    }
    /// The node's own full-size f32 images (see [`NodeSpec::scratch_images`]).
    pub fn scratch_images(mut self, f: fn(&Params) -> u64) -> Self {
        self.scratch_images = Some(f);
        self
    }
    pub fn connection_check(mut self, f: fn(&Params, &dyn Fn(&str) -> bool) -> Result<(), (&'static str, String)>) -> Self {
        self.connection_check = Some(f);
        self
    }
    /// What one output pixel costs the work budget (see [`NodeSpec::work_per_pixel`]).
    pub fn work_per_pixel(mut self, f: fn(&Params) -> u64) -> Self {
        self.work_per_pixel = Some(f);
        self
    }

    /// A plain (non-bundle) input by name.
    pub fn find_input(&self, name: &str) -> Option<&InputSpec> {
        self.inputs.iter().find(|i| i.name == name && i.bundle.is_none())
    }
    /// An input by name, a bundle's member included (a graph may bind a member on its own,
    /// over its bundle's binding).
    pub fn find_input_or_member(&self, name: &str) -> Option<&InputSpec> {
        self.inputs.iter().find(|i| i.name == name)
    }
    /// The members of the bundle `name` (empty if there is none).
    pub fn bundle_members(&self, name: &str) -> impl Iterator<Item = &InputSpec> {
        self.inputs.iter().filter(move |i| i.bundle == Some(name))
    }
    pub fn find_param(&self, name: &str) -> Option<&ParamSpec> {
        self.params.iter().find(|p| p.name == name)
    }
    pub fn find_output(&self, name: &str) -> Option<(usize, &OutputSpec)> {
        self.outputs.iter().enumerate().find(|(_, o)| o.name == name)
    }
    /// Names usable as fields in a graph file: plain inputs, bundles, then parameters.
    pub fn field_names(&self) -> impl Iterator<Item = &str> + Clone {
        let inputs = self.inputs.iter().enumerate().filter_map(|(i, input)| match input.bundle {
            None => Some(input.name),
            // A bundle is named once, at its first member.
            Some(b) => (!self.inputs[..i].iter().any(|x| x.bundle == Some(b))).then_some(b),
        });
        inputs.chain(self.params.iter().map(|p| p.name))
    }
}
