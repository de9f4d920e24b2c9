//! Programs compiled to a flat postfix code with jumps, for the hot path of
//! evaluation: one program run by every module of every tick of every trial.
//!
//! [`Compiled::run`] gives what [`Interpreter::run`](crate::Interpreter::run)
//! gives for a program within its budget (the root's value, every effect in
//! the same order; tested over random programs), without recursion: operands
//! are pushed on a small stack of values, an operation pops its arguments and
//! pushes its value, `If` and `And` jump over the branch they do not take,
//! `ProgN` drops the values it does not return. The program is folded first
//! ([`crate::fold`]).
//!
//! Only programs the budget cannot stop are compiled ([`Compiled::within`]):
//! the code does not count nodes, so it cannot stop where the interpreter
//! would. Nor does it count nodes evaluated (the interpreter's `Outcome`).

use crate::decode::{boolean, direction, index, truth, Dir};
use crate::fold::fold;
use crate::interp::{Interpreter, ModuleContext};
use crate::primitive::Op;
use crate::tree::{children, Node, Program};

/// The deepest stack a compiled program may need; deeper ones are not compiled.
const STACK: usize = 64;
/// Most programs need no more than this: their runs zero a smaller stack.
const SMALL_STACK: usize = 16;

/// What one instruction does: a primitive pops its arguments and pushes its
/// value; the rest is control. One flat list, so one jump table dispatches.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(u8)]
enum Code {
    Push,
    /// Drops the top value (a `ProgN` argument that is not the last).
    Pop,
    /// Pops; unless the value is true, goes on at the target (`If`'s condition).
    JumpUnless,
    Jump,
    /// Pops; unless the value is true, pushes 0.0 and goes on at the target (`And`).
    AndUnless,
    /// Replaces the top value with its truth as a value (`And`'s second argument).
    Truth,
    Add,
    Sub,
    LT,
    Not,
    OppDir,
    RandDir,
    ReadReg,
    SetReg,
    GetX,
    GetY,
    GetZ,
    ExtendArm,
    RetractArm,
    Connect,
    Disconnect,
    SendMessage,
    GetMessage,
    HasNeighbor,
    ReadSensorNeighborDist,
    ReadSensorObjectDist,
    ReadObjectVal,
    ReadSensorShouldPass,
    ReadSensorIsObject,
    Move,
    SendPositiveGradient,
    SendNegativeGradient,
    HandleGradient,
    Drop,
    NormalizeDensity,
}

impl Code {
    /// The instruction of a primitive (control-flow operations have none).
    fn of(op: Op) -> Option<Code> {
        Some(match op {
            Op::Add => Code::Add,
            Op::Sub => Code::Sub,
            Op::LT => Code::LT,
            Op::Not => Code::Not,
            Op::OppDir => Code::OppDir,
            Op::RandDir => Code::RandDir,
            Op::ReadReg => Code::ReadReg,
            Op::SetReg => Code::SetReg,
            Op::GetX => Code::GetX,
            Op::GetY => Code::GetY,
            Op::GetZ => Code::GetZ,
            Op::ExtendArm => Code::ExtendArm,
            Op::RetractArm => Code::RetractArm,
            Op::Connect => Code::Connect,
            Op::Disconnect => Code::Disconnect,
            Op::SendMessage => Code::SendMessage,
            Op::GetMessage => Code::GetMessage,
            Op::HasNeighbor => Code::HasNeighbor,
            Op::ReadSensorNeighborDist => Code::ReadSensorNeighborDist,
            Op::ReadSensorObjectDist => Code::ReadSensorObjectDist,
            Op::ReadObjectVal => Code::ReadObjectVal,
            Op::ReadSensorShouldPass => Code::ReadSensorShouldPass,
            Op::ReadSensorIsObject => Code::ReadSensorIsObject,
            Op::Move => Code::Move,
            Op::SendPositiveGradient => Code::SendPositiveGradient,
            Op::SendNegativeGradient => Code::SendNegativeGradient,
            Op::HandleGradient => Code::HandleGradient,
            Op::Drop => Code::Drop,
            Op::NormalizeDensity => Code::NormalizeDensity,
            Op::Const | Op::Macro | Op::If | Op::And | Op::ProgN => return None,
        })
    }
}

/// Where a one-direction primitive takes its direction from: popped and
/// decoded, known when compiling (a constant argument), or drawn from the
/// module's random stream (a `RandDir` argument: the same draw at the same
/// point, and decoding a drawn direction's value gives it back).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Arg {
    Stack,
    Fixed(Dir),
    Random,
}

#[derive(Clone, Copy, Debug)]
struct Instr {
    code: Code,
    /// The direction of a one-direction primitive.
    arg: Arg,
    /// The jump target, for jumps.
    target: u32,
    /// The value, for `Push`.
    value: f64,
}

impl Code {
    /// Whether the primitive takes one argument, a direction.
    fn takes_one_direction(self) -> bool {
        matches!(
            self,
            Code::OppDir
                | Code::ExtendArm
                | Code::RetractArm
                | Code::Connect
                | Code::Disconnect
                | Code::HasNeighbor
                | Code::ReadSensorNeighborDist
                | Code::ReadSensorObjectDist
                | Code::ReadObjectVal
                | Code::ReadSensorShouldPass
                | Code::ReadSensorIsObject
                | Code::Move
        )
    }
}

/// A program as flat code; run it with [`Compiled::run`].
#[derive(Clone, Debug)]
pub struct Compiled {
    code: Vec<Instr>,
    /// The most values on the stack at any point.
    deepest: usize,
}

/// A program with its compiled code where a budget allows it
/// ([`Compiled::within`]): what runs one program many times, on many modules,
/// takes this, and runs the same nodes with the same results either way.
#[derive(Clone, Debug)]
pub struct Runnable {
    program: Program,
    budget: u32,
    compiled: Option<Compiled>,
}

impl Runnable {
    /// `program`, compiled if no tick can exhaust `budget` for it.
    pub fn new(program: Program, budget: u32) -> Runnable {
        let compiled = Compiled::within(&program, budget);
        Runnable { program, budget, compiled }
    }

    /// Runs it once for the module `ctx`, compiled where it was and `interp`
    /// has the budget it was compiled for, else by `interp`; whether the
    /// budget ran out.
    pub fn run<C: ModuleContext + ?Sized>(&self, ctx: &mut C, interp: &mut Interpreter) -> bool {
        match &self.compiled {
            Some(code) if interp.budget() == self.budget => {
                code.run(ctx);
                false
            }
            _ => interp.run(&self.program, ctx).exhausted,
        }
    }
}

impl Compiled {
    /// `program` folded and compiled, when no tick can exhaust a `budget` of
    /// node evaluations for it (it has no more nodes than the budget) and its
    /// stack fits; otherwise `None`: run it with an [`Interpreter`](crate::Interpreter).
    pub fn within(program: &Program, budget: u32) -> Option<Compiled> {
        if program.is_empty() || program.len() > budget as usize {
            return None;
        }
        let folded = fold(program);
        let mut c = Compiler { code: Vec::with_capacity(folded.len() * 2), height: 0, deepest: 0 };
        c.emit(folded.nodes(), 0);
        (c.deepest <= STACK).then_some(Compiled { code: c.code, deepest: c.deepest })
    }

    /// Runs the program once for the module `ctx`; returns the root's value.
    pub fn run<C: ModuleContext + ?Sized>(&self, ctx: &mut C) -> f64 {
        if self.deepest <= SMALL_STACK {
            self.run_on::<SMALL_STACK, C>(ctx)
        } else {
            self.run_on::<STACK, C>(ctx)
        }
    }

    /// The run on a stack of `N` values (a power of two at least `deepest`:
    /// indices are masked, so they need no bounds check and cannot go past it).
    #[inline(never)]
    fn run_on<const N: usize, C: ModuleContext + ?Sized>(&self, ctx: &mut C) -> f64 {
        let mut stack = [0.0f64; N];
        let mut sp = 0usize;
        let code = &self.code[..];
        let mut pc = 0usize;
        macro_rules! pop {
            () => {{
                sp = sp.wrapping_sub(1);
                stack[sp & (N - 1)]
            }};
        }
        macro_rules! push {
            ($v:expr) => {{
                let v = $v;
                stack[sp & (N - 1)] = v;
                sp += 1;
            }};
        }
        macro_rules! dir {
            ($ins:expr) => {
                match $ins.arg {
                    Arg::Stack => direction(pop!()),
                    Arg::Fixed(d) => d,
                    Arg::Random => ctx.random_direction(),
                }
            };
        }
        // A one-direction primitive: its direction first (it may draw from the
        // module's stream), then the call.
        macro_rules! act {
            ($ins:expr, $method:ident) => {{
                let d = dir!($ins);
                boolean(ctx.$method(d))
            }};
        }
        macro_rules! sense {
            ($ins:expr, $method:ident) => {{
                let d = dir!($ins);
                ctx.$method(d)
            }};
        }
        while let Some(ins) = code.get(pc) {
            pc += 1;
            let v = match ins.code {
                Code::Push => ins.value,
                Code::Pop => {
                    sp = sp.wrapping_sub(1);
                    continue;
                }
                Code::JumpUnless => {
                    if !truth(pop!()) {
                        pc = ins.target as usize;
                    }
                    continue;
                }
                Code::Jump => {
                    pc = ins.target as usize;
                    continue;
                }
                Code::AndUnless => {
                    if truth(pop!()) {
                        continue;
                    }
                    pc = ins.target as usize;
                    0.0
                }
                Code::Truth => boolean(truth(pop!())),
                Code::Add => {
                    let b = pop!();
                    pop!() + b
                }
                Code::Sub => {
                    let b = pop!();
                    pop!() - b
                }
                Code::LT => {
                    let b = pop!();
                    boolean(pop!() < b)
                }
                Code::Not => boolean(!truth(pop!())),
                Code::OppDir => dir!(ins).opposite().value(),
                Code::RandDir => ctx.random_direction().value(),
                Code::ReadReg => {
                    let r = pop!();
                    let regs = ctx.registers();
                    regs[index(r, regs.len())]
                }
                Code::SetReg => {
                    let v = pop!();
                    let r = pop!();
                    let regs = ctx.registers();
                    regs[index(r, regs.len())] = v;
                    v
                }
                Code::GetX => ctx.position()[0] as f64,
                Code::GetY => ctx.position()[1] as f64,
                Code::GetZ => ctx.position()[2] as f64,
                Code::ExtendArm => act!(ins, extend_arm),
                Code::RetractArm => act!(ins, retract_arm),
                Code::Connect => act!(ins, connect),
                Code::Disconnect => act!(ins, disconnect),
                Code::SendMessage => {
                    let v = pop!();
                    let t = pop!();
                    let d = direction(pop!());
                    let t = index(t, ctx.message_types());
                    boolean(ctx.send_message(d, t, v))
                }
                Code::GetMessage => {
                    let t = pop!();
                    let d = direction(pop!());
                    let t = index(t, ctx.message_types());
                    ctx.get_message(d, t)
                }
                Code::HasNeighbor => act!(ins, has_neighbor),
                Code::ReadSensorNeighborDist => sense!(ins, neighbor_nearness),
                Code::ReadSensorObjectDist => sense!(ins, object_nearness),
                Code::ReadObjectVal => sense!(ins, object_value),
                Code::ReadSensorShouldPass => {
                    let d = dir!(ins);
                    boolean(ctx.object_nearness(d) > 0.0 && ctx.object_value(d) > 0.5)
                }
                Code::ReadSensorIsObject => act!(ins, is_object),
                Code::Move => act!(ins, slide),
                Code::SendPositiveGradient => boolean(ctx.send_gradient(true)),
                Code::SendNegativeGradient => boolean(ctx.send_gradient(false)),
                Code::HandleGradient => boolean(ctx.handle_gradient()),
                Code::Drop => boolean(ctx.drop_object()),
                Code::NormalizeDensity => boolean(ctx.normalize_density()),
            };
            push!(v);
        }
        if sp == 0 {
            0.0
        } else {
            stack[0]
        }
    }
}

struct Compiler {
    code: Vec<Instr>,
    /// Values on the stack at this point of the code, and the most at any point.
    height: usize,
    deepest: usize,
}

impl Compiler {
    fn push(&mut self, code: Code, value: f64) -> usize {
        self.code.push(Instr { code, arg: Arg::Stack, target: 0, value });
        self.code.len() - 1
    }

    fn grow(&mut self, by: isize) {
        self.height = self.height.saturating_add_signed(by);
        self.deepest = self.deepest.max(self.height);
    }

    fn land(&mut self, jump: usize) {
        self.code[jump].target = self.code.len() as u32;
    }

    /// Code for the subtree at `i`: when it has run, its value is on the stack.
    fn emit(&mut self, n: &[Node], i: usize) {
        let node = n[i];
        let kids: Vec<usize> = children(n, i).collect();
        match node.op {
            Op::Const => {
                self.push(Code::Push, node.value);
                self.grow(1);
            }
            Op::Macro => self.emit(n, kids[0]),
            Op::If => {
                self.emit(n, kids[0]);
                let unless = self.push(Code::JumpUnless, 0.0);
                self.grow(-1);
                self.emit(n, kids[1]);
                let over = self.push(Code::Jump, 0.0);
                self.land(unless);
                self.grow(-1); // the taken branch's value, counted once
                self.emit(n, kids[2]);
                self.land(over);
            }
            Op::And => {
                self.emit(n, kids[0]);
                let unless = self.push(Code::AndUnless, 0.0);
                self.grow(-1);
                self.emit(n, kids[1]);
                self.push(Code::Truth, 0.0);
                self.land(unless);
            }
            Op::ProgN => {
                for (k, &c) in kids.iter().enumerate() {
                    self.emit(n, c);
                    if k + 1 < kids.len() {
                        self.push(Code::Pop, 0.0);
                        self.grow(-1);
                    }
                }
            }
            op => {
                let code = Code::of(op).expect("every primitive has an instruction");
                if code.takes_one_direction() && kids.len() == 1 {
                    let arg = match n[kids[0]] {
                        k if k.op == Op::Const => Some(Arg::Fixed(direction(k.value))),
                        k if k.op == Op::RandDir => Some(Arg::Random),
                        _ => None,
                    };
                    if let Some(arg) = arg {
                        self.code.push(Instr { code, arg, target: 0, value: 0.0 });
                        self.grow(1);
                        return;
                    }
                }
                for &c in &kids {
                    self.emit(n, c);
                }
                self.push(code, 0.0);
                self.grow(1 - kids.len() as isize);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{random_program, Logger};
    use crate::{parse_any, Interpreter};

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(3000))]

        /// Compiled code and the interpreter agree on every tick: the root's
        /// value (bit for bit), the registers, and every effect in order.
        #[test]
        fn compiled_code_runs_as_the_interpreter(seed in proptest::prelude::any::<u64>(), depth in 1usize..9) {
            let program = random_program(seed, depth);
            let compiled = Compiled::within(&program, 10_000).expect("within the budget");
            let (mut a, mut b) = (Logger::new(seed), Logger::new(seed));
            let mut interp = Interpreter::new(10_000);
            for _ in 0..4 {
                let x = interp.run(&program, &mut a).value;
                let y = compiled.run(&mut b);
                proptest::prop_assert_eq!(x.to_bits(), y.to_bits(), "{}", program);
                proptest::prop_assert_eq!(a.regs.map(f64::to_bits), b.regs.map(f64::to_bits));
                proptest::prop_assert_eq!(&a.log, &b.log, "{}", program);
            }
        }
    }

    #[test]
    fn what_is_not_compiled() {
        let p = parse_any("(ProgN 0.1 0.2 0.3)").unwrap();
        assert!(Compiled::within(&p, 3).is_none(), "the budget could stop it");
        assert!(Compiled::within(&p, 4).is_some());
        // A stack deeper than 64 values: an Add chain leaning right.
        let deep = (0..70).fold("(GetX)".to_string(), |acc, _| format!("(Add (GetY) {acc})"));
        let p = crate::parse(&deep, &crate::PrimitiveSet::full(), crate::ParseLimits::TOOLS).unwrap();
        assert!(Compiled::within(&p, 10_000).is_none());
        let shallow = (0..30).fold("(GetX)".to_string(), |acc, _| format!("(Add (GetY) {acc})"));
        let p = crate::parse(&shallow, &crate::PrimitiveSet::full(), crate::ParseLimits::TOOLS).unwrap();
        let mut m = crate::LoneModule::new(vec![0.0], [1, 2, 3], 1);
        assert_eq!(Compiled::within(&p, 10_000).unwrap().run(&mut m), 1.0 + 2.0 * 30.0);
    }
}
