//! Statements: structured control flow becomes jumps within one function's code.

use naga::{Block, Expression, Function, Handle, Span, Statement, SwitchValue};

use crate::compile::{Builder, FnLayout, HandleBindings, bind_handles, function_span};
use crate::error::CompileError;
use crate::expr::{FnScope, Operand, Scope, Space};
use crate::instr::{Instr, NO_SLOT, Slot, SwitchTable};
use crate::layout;

#[derive(Clone, Copy, PartialEq)]
enum Jump {
    Break,
    Continue,
}

/// The jump a block consists of, when it is nothing else.
fn lone_jump(block: &Block) -> Option<Jump> {
    match block.first() {
        Some(Statement::Break) if block.len() == 1 => Some(Jump::Break),
        Some(Statement::Continue) if block.len() == 1 => Some(Jump::Continue),
        _ => None,
    }
}

/// A construct `break` leaves (and, for loops, `continue` restarts).
struct Breakable {
    is_loop: bool,
    /// Jumps to patch to the construct's end.
    breaks: Vec<usize>,
    /// Jumps to patch to the loop's continuing block.
    continues: Vec<usize>,
}

pub(crate) struct FnCompiler<'a> {
    handle: Handle<Function>,
    function: &'a Function,
    /// The globals this instance binds to the function's handle parameters.
    bindings: HandleBindings,
    scope: Scope<'a>,
    layout: FnLayout,
    locals: Vec<Slot>,
    span: Span,
    is_entry: bool,
    breakables: Vec<Breakable>,
}

fn patch(b: &mut Builder<'_>, at: usize, to: u32) {
    match &mut b.code[at] {
        Instr::Jump(target)
        | Instr::JumpIf { target, .. }
        | Instr::JumpIfNot { target, .. }
        | Instr::Branch { target, .. } => *target = to,
        other => unreachable!("patching {other:?}"),
    }
}

impl<'a> FnCompiler<'a> {
    /// Prepares instance `instance` of `b.instances`; instance 0 is the entry.
    pub fn new(b: &mut Builder<'a>, instance: usize) -> Result<FnCompiler<'a>, CompileError> {
        let module = b.module;
        let is_entry = instance == 0;
        let handle = b.instances[instance].function;
        let bindings = b.instances[instance].bindings.clone();
        let function = &module.functions[handle];
        let layout = b.instances[instance].layout.clone();
        let mut locals = Vec::new();
        for (l, local) in function.local_variables.iter() {
            let span = function.local_variables.get_span(l);
            let span = if span.is_defined() {
                span
            } else {
                function_span(module, handle)
            };
            let words = layout::words(module, &module.types[local.ty].inner)
                .map_err(|c| CompileError::unsupported(&c, span))?;
            locals.push(b.alloc(words));
        }
        let scope = Scope::function(
            module,
            b.info,
            FnScope {
                handle,
                info: &b.info[handle],
                params: layout
                    .params
                    .iter()
                    .map(|p| p.map_or(NO_SLOT, |p| p.0))
                    .collect(),
                handles: bindings.clone(),
                locals: locals.clone(),
                span: function_span(module, handle),
            },
        );
        let span = function_span(module, handle);
        Ok(FnCompiler {
            handle,
            function,
            bindings,
            scope,
            layout,
            locals,
            span,
            is_entry,
            breakables: Vec::new(),
        })
    }

    pub fn compile(mut self, b: &mut Builder<'a>) -> Result<(), CompileError> {
        let module = b.module;
        // Locals start at their initializer (a constant) or zero on every call.
        for ((_, local), &slot) in self.function.local_variables.iter().zip(&self.locals) {
            let n = layout::words(module, &module.types[local.ty].inner).expect("checked in new");
            match local.init {
                Some(init) => {
                    let src = self.scope.value(b, init)?.0;
                    b.push(Instr::Copy { dst: slot, src, n });
                }
                // Adjacent zeroed locals share one instruction.
                None => match b.code.last_mut() {
                    Some(Instr::Zero { dst, n: zeroed }) if *dst + *zeroed == slot => *zeroed += n,
                    _ => {
                        b.push(Instr::Zero { dst: slot, n });
                    }
                },
            }
        }
        self.block(b, &self.function.body)?;
        // Falling off the end returns (validation ensures value-returning functions don't).
        self.ret(b);
        Ok(())
    }

    fn ret(&self, b: &mut Builder<'a>) {
        b.push(if self.is_entry {
            Instr::Exit
        } else {
            Instr::Ret {
                ret: self.layout.return_address,
            }
        });
    }

    fn block(&mut self, b: &mut Builder<'a>, block: &'a Block) -> Result<(), CompileError> {
        for (statement, span) in block.span_iter() {
            self.scope.statement_span = *span;
            self.statement(b, statement)?;
        }
        Ok(())
    }

    /// The next instruction's index, as a jump target. Jumps may arrive there from elsewhere,
    /// so the instruction before it no longer runs right before what follows: nothing may fold
    /// into it.
    fn label(&mut self, b: &Builder<'a>) -> u32 {
        self.scope.last_computed = None;
        b.here()
    }

    /// Appends a jump (target patched later) taken when `condition` is `when`. A scalar
    /// comparison computed just before, read by nothing else, folds into the jump.
    fn conditional_jump(
        &mut self,
        b: &mut Builder<'a>,
        condition: Handle<Expression>,
        when: bool,
    ) -> Result<usize, CompileError> {
        let cond = self.scope.value(b, condition)?.0;
        if let Some((computed, at)) = self.scope.last_computed
            && computed == condition
            && at + 1 == b.code.len()
            && self.scope.ref_count(condition) == 1
            && let Some((cmp, a, bb)) = b.code[at].as_scalar_comparison()
        {
            b.code[at] = Instr::Branch {
                cmp,
                a,
                b: bb,
                target: 0,
                when,
            };
            self.scope.last_computed = None;
            return Ok(at);
        }
        Ok(b.push(if when {
            Instr::JumpIf { cond, target: 0 }
        } else {
            Instr::JumpIfNot { cond, target: 0 }
        }))
    }

    /// Records the jump at `at` as a `break` or `continue` of the innermost construct.
    fn leave_from(&mut self, at: usize, kind: Jump) -> Result<(), CompileError> {
        let target = match kind {
            Jump::Break => self.breakables.last_mut().map(|c| &mut c.breaks),
            Jump::Continue => self
                .breakables
                .iter_mut()
                .rev()
                .find(|c| c.is_loop)
                .map(|c| &mut c.continues),
        };
        match target {
            Some(list) => list.push(at),
            None => return Err(self.unsupported("`break` or `continue` outside a loop or switch")),
        }
        Ok(())
    }

    /// Appends `jump` (target patched later) as a `break` or `continue` of the innermost construct.
    fn leave(&mut self, b: &mut Builder<'a>, jump: Instr, kind: Jump) -> Result<(), CompileError> {
        let at = b.push(jump);
        self.leave_from(at, kind)
    }

    fn unsupported(&self, construct: &str) -> CompileError {
        let span = self.scope.statement_span;
        let span = if span.is_defined() { span } else { self.span };
        CompileError::unsupported(construct, span)
    }

    fn statement(
        &mut self,
        b: &mut Builder<'a>,
        statement: &'a Statement,
    ) -> Result<(), CompileError> {
        match statement {
            Statement::Emit(range) => {
                for h in range.clone() {
                    self.scope.operand(b, h)?;
                }
            }
            Statement::Block(block) => self.block(b, block)?,
            Statement::If {
                condition,
                accept,
                reject,
            } => {
                let condition = *condition;
                // `if c { break; }` and friends (every `for`/`while` condition) jump straight out.
                match (lone_jump(accept), lone_jump(reject)) {
                    (Some(kind), None) if reject.is_empty() => {
                        let at = self.conditional_jump(b, condition, true)?;
                        self.leave_from(at, kind)?;
                    }
                    (None, Some(kind)) if accept.is_empty() => {
                        let at = self.conditional_jump(b, condition, false)?;
                        self.leave_from(at, kind)?;
                    }
                    _ if accept.is_empty() => {
                        let to_end = self.conditional_jump(b, condition, true)?;
                        self.block(b, reject)?;
                        let here = self.label(b);
                        patch(b, to_end, here);
                    }
                    _ => {
                        let to_reject = self.conditional_jump(b, condition, false)?;
                        self.block(b, accept)?;
                        if reject.is_empty() {
                            let here = self.label(b);
                            patch(b, to_reject, here);
                        } else {
                            let to_end = b.push(Instr::Jump(0));
                            let here = self.label(b);
                            patch(b, to_reject, here);
                            self.block(b, reject)?;
                            let here = self.label(b);
                            patch(b, to_end, here);
                        }
                    }
                }
            }
            Statement::Switch { selector, cases } => {
                let selector = self.scope.value(b, *selector)?.0;
                let table = b.tables.switches.len() as u32;
                b.tables.switches.push(SwitchTable {
                    cases: Vec::new(),
                    default: 0,
                });
                b.push(Instr::Switch { selector, table });
                self.breakables.push(Breakable {
                    is_loop: false,
                    breaks: Vec::new(),
                    continues: Vec::new(),
                });
                let mut targets = Vec::new();
                let mut default = None;
                for case in cases {
                    match case.value {
                        SwitchValue::I32(v) => targets.push((v as u32, self.label(b))),
                        SwitchValue::U32(v) => targets.push((v, self.label(b))),
                        SwitchValue::Default => default = Some(self.label(b)),
                    }
                    self.block(b, &case.body)?;
                    // naga marks `case a, b:` as a fall-through into the next case's body.
                    if !case.fall_through {
                        let jump = b.push(Instr::Jump(0));
                        self.breakables
                            .last_mut()
                            .expect("pushed above")
                            .breaks
                            .push(jump);
                    }
                }
                let end = self.label(b);
                let switch = self.breakables.pop().expect("pushed above");
                for at in switch.breaks {
                    patch(b, at, end);
                }
                b.tables.switches[table as usize] = SwitchTable {
                    cases: targets,
                    default: default.unwrap_or(end),
                };
            }
            Statement::Loop {
                body,
                continuing,
                break_if,
            } => {
                let top = self.label(b);
                self.breakables.push(Breakable {
                    is_loop: true,
                    breaks: Vec::new(),
                    continues: Vec::new(),
                });
                self.block(b, body)?;
                let continuing_start = self.label(b);
                self.block(b, continuing)?;
                let mut exits = Vec::new();
                if let Some(condition) = break_if {
                    exits.push(self.conditional_jump(b, *condition, true)?);
                }
                b.push(Instr::LoopBack(top));
                let end = self.label(b);
                let lp = self.breakables.pop().expect("pushed above");
                for at in lp.breaks.into_iter().chain(exits) {
                    patch(b, at, end);
                }
                for at in lp.continues {
                    patch(b, at, continuing_start);
                }
            }
            Statement::Break => self.leave(b, Instr::Jump(0), Jump::Break)?,
            Statement::Continue => self.leave(b, Instr::Jump(0), Jump::Continue)?,
            Statement::Return { value } => {
                if let (Some(value), Some((dst, n))) = (value, self.layout.result) {
                    let src = self.scope.value(b, *value)?.0;
                    // Nothing reads a function's own result slot: the instruction computing
                    // the value can write there.
                    let folded = self.scope.ref_count(*value) == 1
                        && matches!(self.scope.last_computed, Some((computed, at))
                            if computed == *value && at + 1 == b.code.len()
                                && b.code[at].retarget(dst, true));
                    if !folded {
                        b.push(Instr::Copy { dst, src, n });
                    }
                }
                self.ret(b);
            }
            Statement::Store { pointer, value } => {
                let place = self.scope.place(b, *pointer)?;
                let src = self.scope.value(b, *value)?.0;
                let n = self.scope.words(*value)?;
                // `x = a + b`: the addition can write `x` itself when nothing else reads its result.
                if place.space == Space::Frame
                    && place.dynamic == NO_SLOT
                    && self.scope.ref_count(*value) == 1
                    && let Some((computed, at)) = self.scope.last_computed
                    && computed == *value
                    && at + 1 == b.code.len()
                    && b.code[at].retarget(place.offset, false)
                {
                    return Ok(());
                }
                match place.space {
                    Space::Frame if place.dynamic == NO_SLOT => b.push(Instr::Copy {
                        dst: place.offset,
                        src,
                        n,
                    }),
                    Space::Frame => b.push(Instr::StoreDyn {
                        base: place.offset,
                        addr: place.dynamic,
                        src,
                        n,
                    }),
                    Space::Uniform(_) => return Err(self.unsupported("stores to uniforms")),
                };
            }
            Statement::Call {
                function,
                arguments,
                result,
            } => self.call(b, *function, arguments, *result)?,
            Statement::Kill => return Err(self.unsupported("discard")),
            Statement::ControlBarrier(_) | Statement::MemoryBarrier(_) => {
                return Err(
                    self.unsupported("barriers (workgroupBarrier, storageBarrier, textureBarrier)")
                );
            }
            Statement::ImageStore { .. } => {
                return Err(self.unsupported("textureStore (storage textures)"));
            }
            Statement::Atomic { .. } | Statement::ImageAtomic { .. } => {
                return Err(self.unsupported("atomics"));
            }
            Statement::WorkGroupUniformLoad { .. } => {
                return Err(self.unsupported("workgroupUniformLoad"));
            }
            Statement::RayQuery { .. } | Statement::RayPipelineFunction(_) => {
                return Err(self.unsupported("ray tracing"));
            }
            Statement::SubgroupBallot { .. }
            | Statement::SubgroupGather { .. }
            | Statement::SubgroupCollectiveOperation { .. } => {
                return Err(self.unsupported("subgroup operations"));
            }
            Statement::CooperativeStore { .. } => {
                return Err(self.unsupported("cooperative matrices"));
            }
        }
        Ok(())
    }

    /// Copies the arguments into the callee's parameters, calls it, and copies its result out
    /// (a second call to the same function reuses its result slot). Texture and sampler
    /// arguments pick the callee's instance instead: nothing is passed at run time.
    fn call(
        &mut self,
        b: &mut Builder<'a>,
        callee: Handle<Function>,
        arguments: &[Handle<Expression>],
        result: Option<Handle<Expression>>,
    ) -> Result<(), CompileError> {
        let bindings = bind_handles(b.module, self.handle, &self.bindings, callee, arguments)?;
        let Some(&instance) = b.instance_ids.get(&(callee, bindings)) else {
            return Err(CompileError {
                message: "internal error: a call to an instance never found".into(),
                span: self.scope.statement_span,
            });
        };
        let layout = b.instances[instance].layout.clone();
        for (&arg, param) in arguments.iter().zip(&layout.params) {
            let Some((dst, n)) = *param else { continue };
            let src = self.scope.value(b, arg)?.0;
            b.push(Instr::Copy { dst, src, n });
        }
        let at = b.push(Instr::Call {
            target: 0,
            ret: layout.return_address,
        });
        b.call_patches.push((at, instance));
        if let (Some(result), Some((src, n))) = (result, layout.result) {
            let dst = b.alloc(n);
            b.push(Instr::Copy { dst, src, n });
            self.scope.set(
                result,
                Operand::Value {
                    slot: dst,
                    konst: false,
                },
            );
        }
        Ok(())
    }
}
