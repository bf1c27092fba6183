//! Which loads of a variable may read the variable's words in place instead of copying them.
//!
//! `let v = x;` in naga is a `Load` of `x`; copying it costs an instruction, and loops are full
//! of them. A load may alias `x` when no store to `x` can run between the load and any use of
//! the loaded value (or of values aliasing it: swizzles, members, bitcasts…). Uses and stores
//! are placed by the top-level statement of the load's block that contains them; a store
//! strictly before a use, or inside the same compound statement, forbids the alias. A store
//! after the last use is fine even in a loop: the next iteration loads again.

use std::collections::HashMap;

use naga::{Block, Expression, Function, Handle, Statement};

/// The variable a pointer's access chain starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Root {
    Local(u32),
    Private(u32),
}

#[derive(Default)]
struct BlockInfo {
    /// Statement numbers of the block's top-level statements, ascending (a loop body also
    /// lists its continuing block's and its `break if`'s: they run after it, in its scope).
    tops: Vec<u32>,
    /// One past the last statement number inside the block.
    end: u32,
}

impl BlockInfo {
    /// The index in `tops` of the top-level statement containing statement `s`.
    fn top(&self, s: u32) -> usize {
        self.tops.partition_point(|&t| t <= s) - 1
    }
}

struct Walker<'f> {
    function: &'f Function,
    next: u32,
    /// Per expression: (statement number of its Emit, its block).
    emitted_at: Vec<Option<(u32, usize)>>,
    /// Per expression: statement numbers that read it directly.
    statement_uses: Vec<Vec<u32>>,
    stores: HashMap<Root, Vec<u32>>,
    calls: Vec<u32>,
    blocks: Vec<BlockInfo>,
}

/// The expressions `expr` reads.
pub(crate) fn children(expr: &Expression, out: &mut Vec<Handle<Expression>>) {
    use naga::SampleLevel;
    match *expr {
        Expression::Compose { ref components, .. } => out.extend(components),
        Expression::Access { base, index } => out.extend([base, index]),
        Expression::AccessIndex { base, .. } => out.push(base),
        Expression::Splat { value, .. } => out.push(value),
        Expression::Swizzle { vector, .. } => out.push(vector),
        Expression::Load { pointer } => out.push(pointer),
        Expression::ImageSample {
            image,
            sampler,
            coordinate,
            array_index,
            offset,
            level,
            depth_ref,
            ..
        } => {
            out.extend([image, sampler, coordinate]);
            out.extend(array_index.into_iter().chain(offset).chain(depth_ref));
            match level {
                SampleLevel::Exact(e) | SampleLevel::Bias(e) => out.push(e),
                SampleLevel::Gradient { x, y } => out.extend([x, y]),
                SampleLevel::Auto | SampleLevel::Zero => {}
            }
        }
        Expression::ImageLoad {
            image,
            coordinate,
            array_index,
            sample,
            level,
        } => {
            out.extend([image, coordinate]);
            out.extend(array_index.into_iter().chain(sample).chain(level));
        }
        Expression::ImageQuery { image, query } => {
            out.push(image);
            if let naga::ImageQuery::Size { level: Some(level) } = query {
                out.push(level);
            }
        }
        Expression::Unary { expr, .. }
        | Expression::As { expr, .. }
        | Expression::Derivative { expr, .. } => out.push(expr),
        Expression::Binary { left, right, .. } => out.extend([left, right]),
        Expression::Select {
            condition,
            accept,
            reject,
        } => out.extend([condition, accept, reject]),
        Expression::Relational { argument, .. } => out.push(argument),
        Expression::Math {
            arg,
            arg1,
            arg2,
            arg3,
            ..
        } => {
            out.push(arg);
            out.extend(arg1.into_iter().chain(arg2).chain(arg3));
        }
        Expression::ArrayLength(e) => out.push(e),
        _ => {}
    }
}

/// Expressions whose compiled operand may be their operand's words (see `expr.rs`).
fn may_alias_operand(expr: &Expression) -> bool {
    matches!(
        expr,
        Expression::Compose { .. }
            | Expression::Access { .. }
            | Expression::AccessIndex { .. }
            | Expression::Splat { .. }
            | Expression::Swizzle { .. }
            | Expression::As { .. }
            | Expression::Math {
                fun: naga::MathFunction::Abs,
                ..
            }
    )
}

impl<'f> Walker<'f> {
    fn root(&self, mut pointer: Handle<Expression>) -> Option<Root> {
        loop {
            match self.function.expressions[pointer] {
                Expression::Access { base, .. } | Expression::AccessIndex { base, .. } => {
                    pointer = base
                }
                Expression::LocalVariable(l) => return Some(Root::Local(l.index() as u32)),
                Expression::GlobalVariable(g) => return Some(Root::Private(g.index() as u32)),
                _ => return None,
            }
        }
    }

    fn uses(&mut self, h: Handle<Expression>, at: u32) {
        self.statement_uses[h.index()].push(at);
    }

    fn take_number(&mut self) -> u32 {
        self.next += 1;
        self.next - 1
    }

    /// Numbers `block`'s statements in order (nested ones right after their parent).
    fn block(&mut self, block: &Block) -> usize {
        let id = self.blocks.len();
        self.blocks.push(BlockInfo::default());
        let mut tops = Vec::with_capacity(block.len());
        for statement in block.iter() {
            let at = self.take_number();
            tops.push(at);
            self.statement(statement, at, id);
        }
        self.blocks[id] = BlockInfo {
            tops,
            end: self.next,
        };
        id
    }

    fn statement(&mut self, statement: &Statement, at: u32, block: usize) {
        let mut reads = Vec::new();
        match *statement {
            Statement::Emit(ref range) => {
                for h in range.clone() {
                    self.emitted_at[h.index()] = Some((at, block));
                }
            }
            Statement::Block(ref b) => {
                self.block(b);
            }
            Statement::If {
                condition,
                ref accept,
                ref reject,
            } => {
                self.uses(condition, at);
                self.block(accept);
                self.block(reject);
            }
            Statement::Switch {
                selector,
                ref cases,
            } => {
                self.uses(selector, at);
                for case in cases {
                    self.block(&case.body);
                }
            }
            Statement::Loop {
                ref body,
                ref continuing,
                break_if,
            } => {
                let body = self.block(body);
                let continuing = self.block(continuing);
                let break_if_at = self.take_number();
                if let Some(condition) = break_if {
                    self.uses(condition, break_if_at);
                }
                let mut tail = self.blocks[continuing].tops.clone();
                tail.push(break_if_at);
                self.blocks[body].tops.extend(tail);
                self.blocks[continuing].tops.push(break_if_at);
                self.blocks[body].end = self.next;
                self.blocks[continuing].end = self.next;
            }
            Statement::Return { value } => reads.extend(value),
            Statement::Store { pointer, value } => {
                reads.extend([pointer, value]);
                if let Some(root) = self.root(pointer) {
                    self.stores.entry(root).or_default().push(at);
                }
            }
            Statement::Call { ref arguments, .. } => {
                reads.extend(arguments);
                self.calls.push(at);
            }
            _ => {}
        }
        for h in reads {
            self.uses(h, at);
        }
    }

    /// Statement numbers reading `h` or a value that may alias it.
    fn alias_uses(
        &self,
        h: Handle<Expression>,
        users: &[Vec<Handle<Expression>>],
        out: &mut Vec<u32>,
    ) {
        out.extend(&self.statement_uses[h.index()]);
        for &user in &users[h.index()] {
            if let Some((at, _)) = self.emitted_at[user.index()] {
                out.push(at);
            }
            if may_alias_operand(&self.function.expressions[user]) {
                self.alias_uses(user, users, out);
            }
        }
    }
}

/// For every expression of `function`: true for a `Load` that may read its variable in place.
pub(crate) fn aliasable_loads(function: &Function) -> Vec<bool> {
    let count = function.expressions.len();
    let mut w = Walker {
        function,
        next: 0,
        emitted_at: vec![None; count],
        statement_uses: vec![Vec::new(); count],
        stores: HashMap::new(),
        calls: Vec::new(),
        blocks: Vec::new(),
    };
    w.block(&function.body);

    let mut users = vec![Vec::new(); count];
    let mut operands = Vec::new();
    for (h, expr) in function.expressions.iter() {
        operands.clear();
        children(expr, &mut operands);
        for &operand in &operands {
            users[operand.index()].push(h);
        }
    }

    let mut result = vec![false; count];
    let mut uses = Vec::new();
    for (h, expr) in function.expressions.iter() {
        let Expression::Load { pointer } = *expr else {
            continue;
        };
        let (Some(root), Some((load_at, block))) = (w.root(pointer), w.emitted_at[h.index()])
        else {
            continue;
        };
        let block = &w.blocks[block];
        uses.clear();
        w.alias_uses(h, &users, &mut uses);
        if uses.iter().any(|&u| u < load_at || u >= block.end) {
            continue; // Outside the block's numbering: give up rather than guess.
        }
        let calls = if matches!(root, Root::Private(_)) {
            &w.calls[..]
        } else {
            &[]
        };
        let stores = w.stores.get(&root).map_or(&[][..], Vec::as_slice);
        result[h.index()] = stores
            .iter()
            .chain(calls)
            .filter(|&&s| s > load_at && s < block.end)
            .all(|&s| {
                let k = block.top(s);
                uses.iter().all(|&u| {
                    let m = block.top(u);
                    // A top-level store or call reads its operands before writing.
                    k > m || (k == m && block.tops[k] == s)
                })
            });
    }
    result
}
