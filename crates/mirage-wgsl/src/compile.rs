//! The compiler's driver: finds the functions the entry reaches, gives each a fixed frame region,
//! compiles them one after another into one instruction list, and evaluates constants on the way.
//!
//! Texture and sampler parameters are resolved at compile time: WGSL only lets a call pass a
//! handle global or the caller's own handle parameter, so every handle parameter is bound to
//! one global. A function is compiled once per distinct binding of its handle parameters (an
//! [`Instance`]), and inside that copy the parameter is the global itself.

use std::collections::HashMap;

use naga::{
    AddressSpace, Expression, Function, GlobalVariable, Handle, Module, Span, Statement, TypeInner,
};

use crate::env::Env;
use crate::error::CompileError;
use crate::exec;
use crate::expr::{Operand, Scope};
use crate::instr::{Instr, Plan, Slot, Tables};
use crate::layout;
use crate::stmt::FnCompiler;
use crate::value::{Shape, ValueType};

/// The frame region of a function: WGSL has no recursion, so one per function suffices.
#[derive(Clone, Debug)]
pub(crate) struct FnLayout {
    /// (first word, words) of each parameter; `None` for a texture or sampler parameter, which
    /// has no words (it is bound at compile time).
    pub params: Vec<Option<(Slot, u32)>>,
    pub result: Option<(Slot, u32)>,
    /// Where a call stores the instruction to return to.
    pub return_address: Slot,
}

/// Per parameter of a function: the texture or sampler global a handle parameter is bound to,
/// `None` for a value parameter.
pub(crate) type HandleBindings = Vec<Option<Handle<GlobalVariable>>>;

/// What identifies an instance: the function and the globals bound to its handle parameters.
pub(crate) type InstanceKey = (Handle<Function>, HandleBindings);

/// One compiled copy of a function: the function with its handle parameters bound to globals.
pub(crate) struct Instance {
    pub function: Handle<Function>,
    pub bindings: HandleBindings,
    pub layout: FnLayout,
}

/// State shared by everything being compiled.
pub(crate) struct Builder<'m> {
    pub module: &'m Module,
    pub info: &'m naga::valid::ModuleInfo,
    pub code: Vec<Instr>,
    /// The frame as every call starts it: constants are evaluated into it while compiling.
    pub frame: Vec<u32>,
    pub tables: Tables,
    /// Compiled `module.global_expressions` (constants, override defaults, initializers).
    pub global_memo: Vec<Option<Operand>>,
    /// Every instance the entry reaches, the entry (instance 0) first.
    pub instances: Vec<Instance>,
    /// The instance of each (function, bindings of its handle parameters).
    pub instance_ids: HashMap<InstanceKey, usize>,
    /// Call instructions whose target (an instance) is patched once every instance has a start.
    pub call_patches: Vec<(usize, usize)>,
    pub private_slots: HashMap<Handle<naga::GlobalVariable>, Slot>,
    binding_ids: HashMap<(u8, (u32, u32)), u32>,
}

pub(crate) enum BindingKind {
    Uniform = 0,
    Texture = 1,
    Sampler = 2,
}

impl<'m> Builder<'m> {
    pub fn alloc(&mut self, words: u32) -> Slot {
        let slot = self.frame.len() as Slot;
        self.frame.resize(self.frame.len() + words as usize, 0);
        slot
    }

    /// Appends `instr` to the code, or, when all its operands are constants, runs it now so that
    /// its result becomes a constant of the initial frame.
    pub fn emit(&mut self, konst: bool, instr: Instr) {
        if konst {
            if let Err(e) = exec::run(
                &[instr, Instr::Exit],
                &mut self.frame,
                &Env::EMPTY,
                &self.tables,
            ) {
                unreachable!("a constant instruction failed: {e}");
            }
        } else {
            self.code.push(instr);
        }
    }

    pub fn push(&mut self, instr: Instr) -> usize {
        self.code.push(instr);
        self.code.len() - 1
    }

    pub fn here(&self) -> u32 {
        self.code.len() as u32
    }

    pub fn binding_id(&mut self, kind: BindingKind, binding: (u32, u32)) -> u32 {
        let table = match kind {
            BindingKind::Uniform => &mut self.tables.uniforms,
            BindingKind::Texture => &mut self.tables.textures,
            BindingKind::Sampler => &mut self.tables.samplers,
        };
        *self
            .binding_ids
            .entry((kind as u8, binding))
            .or_insert_with(|| {
                table.push(binding);
                table.len() as u32 - 1
            })
    }

    /// A plan decoding a value of type `inner` from uniform bytes.
    pub fn uniform_plan(&mut self, inner: &TypeInner) -> Result<u32, String> {
        let start = self.tables.runs.len();
        let mut runs = Vec::new();
        layout::uniform_runs(self.module, inner, 0, 0, &mut runs)?;
        let extent = runs.iter().map(|r| r.byte + 4 * r.count).max().unwrap_or(0);
        self.tables.runs.extend_from_slice(&runs);
        self.tables.plans.push(Plan {
            start: start as u32,
            len: runs.len() as u32,
            extent,
        });
        Ok(self.tables.plans.len() as u32 - 1)
    }

    /// The word count of a plan that is one run from its start (no padding to skip).
    pub fn single_run(&self, plan: u32) -> Option<u32> {
        let plan = self.tables.plans[plan as usize];
        let run = self.tables.runs[plan.start as usize];
        (plan.len == 1 && run.byte == 0 && run.word == 0).then_some(run.count)
    }

    /// The operand of a global expression, compiled on first use.
    pub fn global(&mut self, h: Handle<Expression>) -> Result<Operand, CompileError> {
        let mut scope = Scope::global(
            self.module,
            self.info,
            std::mem::take(&mut self.global_memo),
        );
        let result = scope.operand(self, h);
        self.global_memo = scope.into_memo();
        result
    }
}

/// The compiled entry, ready to become a `Program`.
pub(crate) struct Compiled {
    pub code: Vec<Instr>,
    pub frame: Vec<u32>,
    pub tables: Tables,
    pub params: Vec<(Slot, Shape)>,
    pub param_types: Vec<ValueType>,
    pub result: Option<(Slot, Shape, ValueType)>,
}

pub(crate) fn function_span(module: &Module, f: Handle<Function>) -> Span {
    module.functions.get_span(f)
}

/// The span of argument `index`'s expression, else the function's.
fn argument_span(module: &Module, f: Handle<Function>, index: u32) -> Span {
    let function = &module.functions[f];
    function
        .expressions
        .iter()
        .find(|(_, e)| matches!(e, Expression::FunctionArgument(i) if *i == index))
        .map(|(h, _)| function.expressions.get_span(h))
        .filter(Span::is_defined)
        .unwrap_or_else(|| function_span(module, f))
}

fn find_entry(module: &Module, entry: &str) -> Result<Handle<Function>, CompileError> {
    if let Some((h, _)) = module
        .functions
        .iter()
        .find(|(_, f)| f.name.as_deref() == Some(entry))
    {
        return Ok(h);
    }
    let message = if module.entry_points.iter().any(|ep| ep.name == entry) {
        format!(
            "`{entry}` is an entry point; the CPU runs regular functions (drop its stage attribute)"
        )
    } else {
        format!("the module has no function named `{entry}`")
    };
    Err(CompileError {
        message,
        span: Span::UNDEFINED,
    })
}

fn collect_calls<'m>(
    block: &'m naga::Block,
    out: &mut Vec<(Handle<Function>, &'m [Handle<Expression>])>,
) {
    for statement in block.iter() {
        match statement {
            Statement::Call {
                function,
                arguments,
                ..
            } => out.push((*function, arguments)),
            Statement::Block(b) => collect_calls(b, out),
            Statement::If { accept, reject, .. } => {
                collect_calls(accept, out);
                collect_calls(reject, out);
            }
            Statement::Switch { cases, .. } => {
                cases.iter().for_each(|c| collect_calls(&c.body, out))
            }
            Statement::Loop {
                body, continuing, ..
            } => {
                collect_calls(body, out);
                collect_calls(continuing, out);
            }
            _ => {}
        }
    }
}

/// Whether a parameter of this type is a handle (a texture or a sampler), bound at compile time.
pub(crate) fn is_handle(inner: &TypeInner) -> bool {
    matches!(inner, TypeInner::Image { .. } | TypeInner::Sampler { .. })
}

/// The globals a call from `caller` (its own handle parameters bound as `caller_bindings`)
/// binds to `callee`'s handle parameters: each handle argument is a global or one of the
/// caller's handle parameters, which WGSL requires.
pub(crate) fn bind_handles(
    module: &Module,
    caller: Handle<Function>,
    caller_bindings: &[Option<Handle<GlobalVariable>>],
    callee: Handle<Function>,
    arguments: &[Handle<Expression>],
) -> Result<HandleBindings, CompileError> {
    let caller_fn = &module.functions[caller];
    let mut bindings = Vec::with_capacity(arguments.len());
    for (param, &arg) in module.functions[callee].arguments.iter().zip(arguments) {
        if !is_handle(&module.types[param.ty].inner) {
            bindings.push(None);
            continue;
        }
        let global = match caller_fn.expressions[arg] {
            Expression::GlobalVariable(g) => Some(g),
            Expression::FunctionArgument(i) => caller_bindings.get(i as usize).copied().flatten(),
            _ => None,
        };
        match global {
            Some(g) => bindings.push(Some(g)),
            None => {
                let span = caller_fn.expressions.get_span(arg);
                let span = if span.is_defined() {
                    span
                } else {
                    function_span(module, caller)
                };
                return Err(CompileError::unsupported(
                    "a texture or sampler argument that is not a global or a parameter",
                    span,
                ));
            }
        }
    }
    Ok(bindings)
}

/// Every instance the entry reaches, directly or not, entry first, each with the instances
/// it calls found after it; and the instance of each (function, handle bindings).
fn instances(
    module: &Module,
    entry: Handle<Function>,
) -> Result<(Vec<InstanceKey>, HashMap<InstanceKey, usize>), CompileError> {
    let entry_key = (entry, vec![None; module.functions[entry].arguments.len()]);
    let mut order = vec![entry_key.clone()];
    let mut ids = HashMap::from([(entry_key, 0)]);
    let mut next = 0;
    while next < order.len() {
        let (caller, caller_bindings) = order[next].clone();
        let mut calls = Vec::new();
        collect_calls(&module.functions[caller].body, &mut calls);
        for (callee, arguments) in calls {
            let bindings = bind_handles(module, caller, &caller_bindings, callee, arguments)?;
            let key = (callee, bindings);
            if !ids.contains_key(&key) {
                ids.insert(key.clone(), order.len());
                order.push(key);
            }
        }
        next += 1;
    }
    Ok((order, ids))
}

/// The entry is called with values: it may not take a texture or sampler.
fn check_entry_parameters(module: &Module, entry: Handle<Function>) -> Result<(), CompileError> {
    for (i, arg) in module.functions[entry].arguments.iter().enumerate() {
        if is_handle(&module.types[arg.ty].inner) {
            return Err(CompileError::unsupported(
                "texture and sampler parameters of the called function (a call passes values; \
                 use the globals directly, or pass them to a helper function)",
                argument_span(module, entry, i as u32),
            ));
        }
    }
    Ok(())
}

fn make_layout(b: &mut Builder<'_>, f: Handle<Function>) -> Result<FnLayout, CompileError> {
    let module = b.module;
    let function = &module.functions[f];
    let mut params = Vec::new();
    for (i, arg) in function.arguments.iter().enumerate() {
        let span = argument_span(module, f, i as u32);
        let inner = &module.types[arg.ty].inner;
        let words = match inner {
            TypeInner::Pointer { .. } | TypeInner::ValuePointer { .. } => {
                return Err(CompileError::unsupported("pointer arguments", span));
            }
            // Bound to a global at compile time: no words.
            _ if is_handle(inner) => {
                params.push(None);
                continue;
            }
            _ => layout::words(module, inner).map_err(|c| CompileError::unsupported(&c, span))?,
        };
        params.push(Some((b.alloc(words), words)));
    }
    let result = match &function.result {
        Some(r) => {
            let words = layout::words(module, &module.types[r.ty].inner)
                .map_err(|c| CompileError::unsupported(&c, function_span(module, f)))?;
            Some((b.alloc(words), words))
        }
        None => None,
    };
    Ok(FnLayout {
        params,
        result,
        return_address: b.alloc(1),
    })
}

/// Gives every private global the reachable functions use a slot, and resets it at call start.
fn init_private_globals(
    b: &mut Builder<'_>,
    functions: &[Handle<Function>],
) -> Result<(), CompileError> {
    let module = b.module;
    for (g, var) in module.global_variables.iter() {
        if var.space != AddressSpace::Private || functions.iter().all(|&f| b.info[f][g].is_empty())
        {
            continue;
        }
        let span = module.global_variables.get_span(g);
        let words = layout::words(module, &module.types[var.ty].inner)
            .map_err(|c| CompileError::unsupported(&c, span))?;
        let slot = b.alloc(words);
        b.private_slots.insert(g, slot);
        match var.init {
            Some(init) => {
                let src = b.global(init)?.expect_value(span)?.0;
                b.push(Instr::Copy {
                    dst: slot,
                    src,
                    n: words,
                });
            }
            None => {
                b.push(Instr::Zero {
                    dst: slot,
                    n: words,
                });
            }
        }
    }
    Ok(())
}

pub(crate) fn compile(
    module: &Module,
    info: &naga::valid::ModuleInfo,
    entry: &str,
) -> Result<Compiled, CompileError> {
    let entry = find_entry(module, entry)?;
    check_entry_parameters(module, entry)?;
    let (keys, instance_ids) = instances(module, entry)?;
    let mut functions: Vec<Handle<Function>> = Vec::new();
    for &(f, _) in &keys {
        if !functions.contains(&f) {
            functions.push(f);
        }
    }
    let mut b = Builder {
        module,
        info,
        code: Vec::new(),
        frame: Vec::new(),
        tables: Tables::default(),
        global_memo: vec![None; module.global_expressions.len()],
        instances: Vec::new(),
        instance_ids,
        call_patches: Vec::new(),
        private_slots: HashMap::new(),
        binding_ids: HashMap::new(),
    };
    for (function, bindings) in keys {
        let layout = make_layout(&mut b, function)?;
        b.instances.push(Instance {
            function,
            bindings,
            layout,
        });
    }
    // The entry runs from instruction 0: private globals first, then its body.
    init_private_globals(&mut b, &functions)?;
    let mut starts = Vec::with_capacity(b.instances.len());
    for instance in 0..b.instances.len() {
        starts.push(if instance == 0 { 0 } else { b.here() });
        FnCompiler::new(&mut b, instance)?.compile(&mut b)?;
    }
    for (at, callee) in std::mem::take(&mut b.call_patches) {
        if let Instr::Call { target, .. } = &mut b.code[at] {
            *target = starts[callee];
        }
    }

    let function = &module.functions[entry];
    let entry_layout = &b.instances[0].layout;
    let span = function_span(module, entry);
    let unsupported = |c: String| CompileError::unsupported(&c, span);
    let mut params = Vec::new();
    let mut param_types = Vec::new();
    // Every parameter of the entry has words (`check_entry_parameters`).
    for (arg, &(slot, _)) in function
        .arguments
        .iter()
        .zip(entry_layout.params.iter().flatten())
    {
        params.push((
            slot,
            layout::shape(module, &module.types[arg.ty].inner).map_err(unsupported)?,
        ));
        param_types.push(layout::value_type(module, arg.ty).map_err(unsupported)?);
    }
    let result = match (&function.result, entry_layout.result) {
        (Some(r), Some((slot, _))) => Some((
            slot,
            layout::shape(module, &module.types[r.ty].inner).map_err(unsupported)?,
            layout::value_type(module, r.ty).map_err(unsupported)?,
        )),
        _ => None,
    };
    Ok(Compiled {
        code: b.code,
        frame: b.frame,
        tables: b.tables,
        params,
        param_types,
        result,
    })
}
