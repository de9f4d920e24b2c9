//! The interpreter: runs a program once per tick against a [`ModuleContext`].
//!
//! Evaluation walks the flat prefix tree recursively; children are found from
//! the stored subtree lengths, so `If` and `And` skip untaken branches without
//! touching them. Nothing is allocated per evaluation. Arguments are evaluated
//! left to right, and side effects happen in exactly that order.
//!
//! A per-tick budget bounds the nodes evaluated: once it is spent, nodes not yet
//! started yield 0.0, no further action (move, message, register write, ...)
//! happens, and the outcome says so. Nodes already started finish their pure
//! computation on those 0.0 arguments (so `(Not x)` with x skipped gives 1.0).

use crate::decode::{boolean, direction, index, truth, Dir};
use crate::primitive::Op;
use crate::tree::{Node, Program};

/// What a module offers its program: sensors, actuators, memory and randomness.
/// The world implements it; [`crate::LoneModule`] is a module alone in space.
///
/// Direction arguments arrive decoded. Actions return whether they succeeded.
pub trait ModuleContext {
    /// The module's registers (at least one).
    fn registers(&mut self) -> &mut [f64];
    /// How many message types exist (at least one).
    fn message_types(&self) -> usize;
    /// A uniform random direction from the module's own seeded stream.
    fn random_direction(&mut self) -> Dir;
    /// The module's lattice cell.
    fn position(&self) -> [i32; 3];

    fn extend_arm(&mut self, d: Dir) -> bool;
    fn retract_arm(&mut self, d: Dir) -> bool;
    fn connect(&mut self, d: Dir) -> bool;
    fn disconnect(&mut self, d: Dir) -> bool;
    fn send_message(&mut self, d: Dir, message_type: usize, value: f64) -> bool;
    fn get_message(&mut self, d: Dir, message_type: usize) -> f64;
    fn has_neighbor(&mut self, d: Dir) -> bool;
    /// 1.0 adjacent, 0.5 two cells away, 0.0 nothing in range.
    fn neighbor_nearness(&mut self, d: Dir) -> f64;
    /// 1.0 adjacent, 0.5 two cells away, 0.0 nothing in range.
    fn object_nearness(&mut self, d: Dir) -> f64;
    /// Value attribute of the nearest object sensed along `d`, else 0.0.
    fn object_value(&mut self, d: Dir) -> f64;
    fn is_object(&mut self, d: Dir) -> bool;

    fn slide(&mut self, d: Dir) -> bool;
    fn send_gradient(&mut self, positive: bool) -> bool;
    fn handle_gradient(&mut self) -> bool;
    fn drop_object(&mut self) -> bool;
    fn normalize_density(&mut self) -> bool;
}

/// The result of one evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// The root's value.
    pub value: f64,
    /// Nodes evaluated this tick.
    pub evaluated: u32,
    /// True when the budget ran out before the program finished.
    pub exhausted: bool,
}

/// Runs programs; holds only the per-tick budget, so one per thread is cheap.
#[derive(Clone, Debug)]
pub struct Interpreter {
    budget: u32,
    remaining: u32,
    /// Set when a node had to be skipped because the budget was spent.
    skipped: bool,
    /// Nodes in branches not taken this tick (so `evaluated` needs no per-node count).
    untaken: u32,
    /// Per node: evaluated at least once (filled only by [`Interpreter::run_covered`]).
    visited: Vec<bool>,
}

/// Default per-tick budget: as many node evaluations as the largest default program has nodes.
pub const DEFAULT_BUDGET: u32 = 10_000;

impl Default for Interpreter {
    fn default() -> Self {
        Interpreter::new(DEFAULT_BUDGET)
    }
}

impl Interpreter {
    /// An interpreter that evaluates at most `budget` nodes per tick.
    pub fn new(budget: u32) -> Interpreter {
        Interpreter { budget, remaining: budget, skipped: false, untaken: 0, visited: Vec::new() }
    }

    /// The nodes it evaluates at most per tick.
    pub fn budget(&self) -> u32 {
        self.budget
    }

    /// Evaluates `program` once.
    pub fn run<C: ModuleContext + ?Sized>(&mut self, program: &Program, ctx: &mut C) -> Outcome {
        self.run_nodes(program.nodes(), ctx)
    }

    /// Evaluates a well-formed prefix slice (as held by a [`Program`], which
    /// guarantees it: hence private) once.
    fn run_nodes<C: ModuleContext + ?Sized>(&mut self, nodes: &[Node], ctx: &mut C) -> Outcome {
        self.remaining = self.budget;
        self.skipped = false;
        self.untaken = 0;
        // No program evaluates a node twice per tick, so one no longer than the budget
        // cannot exhaust it: run those without the per-node check.
        if nodes.is_empty() {
            return Outcome { value: 0.0, evaluated: 0, exhausted: false };
        }
        if nodes.len() <= self.budget as usize {
            let value = self.eval::<false, false, C>(nodes, 0, ctx);
            return Outcome { value, evaluated: nodes.len() as u32 - self.untaken, exhausted: false };
        }
        let value = self.eval::<true, false, C>(nodes, 0, ctx);
        let exhausted = std::mem::take(&mut self.skipped);
        Outcome { value, evaluated: self.budget - self.remaining, exhausted }
    }

    /// Like [`Interpreter::run`], and marks in `visited` (one flag per node of
    /// `program`, kept across calls) every node evaluated. For dead-code analysis.
    pub fn run_covered<C: ModuleContext + ?Sized>(
        &mut self,
        program: &Program,
        ctx: &mut C,
        visited: &mut Vec<bool>,
    ) -> Outcome {
        let nodes = program.nodes();
        visited.resize(nodes.len(), false);
        std::mem::swap(&mut self.visited, visited);
        self.remaining = self.budget;
        self.skipped = false;
        self.untaken = 0;
        let value = if nodes.is_empty() { 0.0 } else { self.eval::<true, true, C>(nodes, 0, ctx) };
        std::mem::swap(&mut self.visited, visited);
        let exhausted = std::mem::take(&mut self.skipped);
        Outcome { value, evaluated: self.budget - self.remaining, exhausted }
    }
}

impl Interpreter {
    #[inline]
    fn next(nodes: &[Node], i: usize) -> usize {
        i + nodes[i].len as usize
    }

    /// Evaluates a child: constants (about half of all nodes) without a call.
    #[inline(always)]
    fn arg<const CHECKED: bool, const COVER: bool, C: ModuleContext + ?Sized>(
        &mut self,
        n: &[Node],
        i: usize,
        ctx: &mut C,
    ) -> f64 {
        let node = &n[i];
        if !COVER && node.op == Op::Const && (!CHECKED || self.remaining > 0) {
            if CHECKED {
                self.remaining -= 1;
            }
            return node.value;
        }
        self.eval::<CHECKED, COVER, C>(n, i, ctx)
    }

    /// A one-direction action: its direction argument, then the action, unless
    /// the budget ran out meanwhile (then nothing happens and it yields 0.0).
    #[inline(always)]
    fn act<const CHECKED: bool, const COVER: bool, C: ModuleContext + ?Sized>(
        &mut self,
        n: &[Node],
        a: usize,
        ctx: &mut C,
        action: fn(&mut C, Dir) -> bool,
    ) -> f64 {
        let d = direction(self.arg::<CHECKED, COVER, C>(n, a, ctx));
        if CHECKED && self.skipped {
            return 0.0;
        }
        boolean(action(ctx, d))
    }

    fn eval<const CHECKED: bool, const COVER: bool, C: ModuleContext + ?Sized>(
        &mut self,
        n: &[Node],
        i: usize,
        ctx: &mut C,
    ) -> f64 {
        if CHECKED {
            if self.remaining == 0 {
                self.skipped = true;
                return 0.0;
            }
            self.remaining -= 1;
        }
        if COVER {
            self.visited[i] = true;
        }
        let node = &n[i];
        let a = i + 1;
        match node.op {
            Op::Const => node.value,
            Op::Macro => self.arg::<CHECKED, COVER, C>(n, a, ctx),
            Op::Add => {
                let x = self.arg::<CHECKED, COVER, C>(n, a, ctx);
                x + self.arg::<CHECKED, COVER, C>(n, Self::next(n, a), ctx)
            }
            Op::Sub => {
                let x = self.arg::<CHECKED, COVER, C>(n, a, ctx);
                x - self.arg::<CHECKED, COVER, C>(n, Self::next(n, a), ctx)
            }
            Op::If => {
                let then = Self::next(n, a);
                let other = Self::next(n, then);
                if truth(self.arg::<CHECKED, COVER, C>(n, a, ctx)) {
                    self.untaken += n[other].len;
                    self.arg::<CHECKED, COVER, C>(n, then, ctx)
                } else {
                    self.untaken += n[then].len;
                    self.arg::<CHECKED, COVER, C>(n, other, ctx)
                }
            }
            Op::ProgN => {
                let mut c = a;
                let mut v = 0.0;
                for _ in 0..node.arity {
                    v = self.arg::<CHECKED, COVER, C>(n, c, ctx);
                    c = Self::next(n, c);
                }
                v
            }
            Op::LT => {
                let x = self.arg::<CHECKED, COVER, C>(n, a, ctx);
                boolean(x < self.arg::<CHECKED, COVER, C>(n, Self::next(n, a), ctx))
            }
            Op::And => {
                let b = Self::next(n, a);
                if truth(self.arg::<CHECKED, COVER, C>(n, a, ctx)) {
                    boolean(truth(self.arg::<CHECKED, COVER, C>(n, b, ctx)))
                } else {
                    self.untaken += n[b].len;
                    0.0
                }
            }
            Op::Not => boolean(!truth(self.arg::<CHECKED, COVER, C>(n, a, ctx))),
            Op::OppDir => direction(self.arg::<CHECKED, COVER, C>(n, a, ctx)).opposite().value(),
            Op::RandDir => ctx.random_direction().value(),
            Op::ReadReg => {
                let v = self.arg::<CHECKED, COVER, C>(n, a, ctx);
                let regs = ctx.registers();
                regs[index(v, regs.len())]
            }
            Op::SetReg => {
                let r = self.arg::<CHECKED, COVER, C>(n, a, ctx);
                let v = self.arg::<CHECKED, COVER, C>(n, Self::next(n, a), ctx);
                if CHECKED && self.skipped {
                    return 0.0;
                }
                let regs = ctx.registers();
                regs[index(r, regs.len())] = v;
                v
            }
            Op::GetX => ctx.position()[0] as f64,
            Op::GetY => ctx.position()[1] as f64,
            Op::GetZ => ctx.position()[2] as f64,
            Op::ExtendArm => self.act::<CHECKED, COVER, C>(n, a, ctx, C::extend_arm),
            Op::RetractArm => self.act::<CHECKED, COVER, C>(n, a, ctx, C::retract_arm),
            Op::Connect => self.act::<CHECKED, COVER, C>(n, a, ctx, C::connect),
            Op::Disconnect => self.act::<CHECKED, COVER, C>(n, a, ctx, C::disconnect),
            Op::SendMessage => {
                let d = direction(self.arg::<CHECKED, COVER, C>(n, a, ctx));
                let b = Self::next(n, a);
                let t = index(self.arg::<CHECKED, COVER, C>(n, b, ctx), ctx.message_types());
                let v = self.arg::<CHECKED, COVER, C>(n, Self::next(n, b), ctx);
                if CHECKED && self.skipped {
                    return 0.0;
                }
                boolean(ctx.send_message(d, t, v))
            }
            Op::GetMessage => {
                let d = direction(self.arg::<CHECKED, COVER, C>(n, a, ctx));
                let t = index(self.arg::<CHECKED, COVER, C>(n, Self::next(n, a), ctx), ctx.message_types());
                ctx.get_message(d, t)
            }
            Op::HasNeighbor => {
                let d = direction(self.arg::<CHECKED, COVER, C>(n, a, ctx));
                boolean(ctx.has_neighbor(d))
            }
            Op::ReadSensorNeighborDist => {
                let d = direction(self.arg::<CHECKED, COVER, C>(n, a, ctx));
                ctx.neighbor_nearness(d)
            }
            Op::ReadSensorObjectDist => {
                let d = direction(self.arg::<CHECKED, COVER, C>(n, a, ctx));
                ctx.object_nearness(d)
            }
            Op::ReadObjectVal => {
                let d = direction(self.arg::<CHECKED, COVER, C>(n, a, ctx));
                ctx.object_value(d)
            }
            Op::ReadSensorShouldPass => {
                let d = direction(self.arg::<CHECKED, COVER, C>(n, a, ctx));
                boolean(ctx.object_nearness(d) > 0.0 && ctx.object_value(d) > 0.5)
            }
            Op::ReadSensorIsObject => {
                let d = direction(self.arg::<CHECKED, COVER, C>(n, a, ctx));
                boolean(ctx.is_object(d))
            }
            Op::Move => self.act::<CHECKED, COVER, C>(n, a, ctx, C::slide),
            Op::SendPositiveGradient => boolean(ctx.send_gradient(true)),
            Op::SendNegativeGradient => boolean(ctx.send_gradient(false)),
            Op::HandleGradient => boolean(ctx.handle_gradient()),
            Op::Drop => boolean(ctx.drop_object()),
            Op::NormalizeDensity => boolean(ctx.normalize_density()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{parse_any, LoneModule};

    /// A module that records every action in order and answers from fixed values.
    #[derive(Default)]
    struct Recorder {
        regs: [f64; 4],
        log: Vec<String>,
        succeed: bool,
    }

    impl ModuleContext for Recorder {
        fn registers(&mut self) -> &mut [f64] {
            &mut self.regs
        }
        fn message_types(&self) -> usize {
            2
        }
        fn random_direction(&mut self) -> Dir {
            Dir::NX
        }
        fn position(&self) -> [i32; 3] {
            [3, 4, 5]
        }
        fn extend_arm(&mut self, d: Dir) -> bool {
            self.log.push(format!("extend {}", d.label()));
            self.succeed
        }
        fn retract_arm(&mut self, d: Dir) -> bool {
            self.log.push(format!("retract {}", d.label()));
            self.succeed
        }
        fn connect(&mut self, d: Dir) -> bool {
            self.log.push(format!("connect {}", d.label()));
            self.succeed
        }
        fn disconnect(&mut self, d: Dir) -> bool {
            self.log.push(format!("disconnect {}", d.label()));
            self.succeed
        }
        fn send_message(&mut self, d: Dir, t: usize, v: f64) -> bool {
            self.log.push(format!("send {} {t} {v}", d.label()));
            self.succeed
        }
        fn get_message(&mut self, _: Dir, t: usize) -> f64 {
            t as f64 + 0.25
        }
        fn has_neighbor(&mut self, _: Dir) -> bool {
            self.succeed
        }
        fn neighbor_nearness(&mut self, _: Dir) -> f64 {
            0.5
        }
        fn object_nearness(&mut self, _: Dir) -> f64 {
            1.0
        }
        fn object_value(&mut self, d: Dir) -> f64 {
            if d == Dir::PZ {
                0.7
            } else {
                0.3
            }
        }
        fn is_object(&mut self, _: Dir) -> bool {
            true
        }
        fn slide(&mut self, d: Dir) -> bool {
            self.log.push(format!("move {}", d.label()));
            self.succeed
        }
        fn send_gradient(&mut self, positive: bool) -> bool {
            self.log.push(format!("gradient {positive}"));
            true
        }
        fn handle_gradient(&mut self) -> bool {
            self.log.push("handle".into());
            self.succeed
        }
        fn drop_object(&mut self) -> bool {
            self.log.push("drop".into());
            self.succeed
        }
        fn normalize_density(&mut self) -> bool {
            self.log.push("normalize".into());
            self.succeed
        }
    }

    fn run(src: &str, ctx: &mut Recorder) -> f64 {
        Interpreter::default().run(&parse_any(src).unwrap(), ctx).value
    }

    fn value(src: &str) -> f64 {
        run(src, &mut Recorder::default())
    }

    #[test]
    fn arithmetic_and_logic_follow_the_contract() {
        assert_eq!(value("(Add 0.25 (Sub 1.0 0.5))"), 0.75);
        assert_eq!(value("(LT 0.1 0.2)"), 1.0);
        assert_eq!(value("(LT 0.2 0.2)"), 0.0);
        // A value is true when it is greater than 0.
        assert_eq!(value("(Not 0.0)"), 1.0);
        assert_eq!(value("(Not (Sub 0.0 0.1))"), 1.0);
        assert_eq!(value("(Not 0.1)"), 0.0);
        assert_eq!(value("(Not 0.49)"), 0.0);
        assert_eq!(value("(And 0.5 0.7)"), 1.0);
        assert_eq!(value("(And 0.1 0.2)"), 1.0);
        assert_eq!(value("(And 0.2 0.0)"), 0.0);
        assert_eq!(value("(And (Sub 0.1 0.2) 1.0)"), 0.0);
        assert_eq!(value("(If 0.1 0.6 0.8)"), 0.6);
        assert_eq!(value("(If 0.0 0.6 0.8)"), 0.8);
        assert_eq!(value("(If (Sub 0.0 1.0) 0.6 0.8)"), 0.8);
        // NaN is false: (Sub inf inf) is NaN; 1e308 + 1e308 is inf.
        assert_eq!(value("(If (Sub (Add 1e308 1e308) (Add 1e308 1e308)) 0.6 0.8)"), 0.8);
        // A sensed value is true whenever something is sensed: the Recorder's
        // object value is 0.7 up and 0.3 elsewhere, both true; only a comparison
        // tells them apart (the paper's acceptance subtree).
        assert_eq!(value("(If (ReadObjectVal 0.2) 0.6 0.8)"), 0.6);
        assert_eq!(value("(If (LT (Add 0.4 0.1) (ReadObjectVal 0.2)) 0.6 0.8)"), 0.8);
        assert_eq!(value("(If (LT (Add 0.4 0.1) (ReadObjectVal 0.0)) 0.6 0.8)"), 0.6);
        assert_eq!(value("(ProgN 0.1 0.2 0.3)"), 0.3);
        assert_eq!(value("(OppDir 0.0)"), 0.2);
        assert_eq!(value("(OppDir 0.5)"), 0.4);
        assert_eq!(value("(OppDir 1.0)"), 0.8);
        assert_eq!(value("(RandDir)"), 1.0);
        assert_eq!(value("(Add (GetX) (Add (GetY) (GetZ)))"), 12.0);
    }

    #[test]
    fn registers_decode_and_persist() {
        let mut ctx = Recorder::default();
        assert_eq!(run("(SetReg 0.6 0.9)", &mut ctx), 0.9);
        assert_eq!(ctx.regs, [0.0, 0.0, 0.9, 0.0]);
        assert_eq!(run("(ReadReg 0.74)", &mut ctx), 0.9);
        assert_eq!(run("(SetReg 7 0.1)", &mut ctx), 0.1);
        assert_eq!(ctx.regs[3], 0.1);
    }

    #[test]
    fn if_and_and_skip_untaken_branches() {
        let mut ctx = Recorder::default();
        run("(If (LT 0.0 1.0) (Move 0.0) (Move 0.2))", &mut ctx);
        assert_eq!(ctx.log, vec!["move +Z"]);
        ctx.log.clear();
        run("(And (Move 0.4) (Move 0.6))", &mut ctx);
        assert_eq!(ctx.log, vec!["move +Y"], "b must not run when a is false");
        ctx.succeed = true;
        ctx.log.clear();
        assert_eq!(run("(And (Move 0.4) (Move 0.6))", &mut ctx), 1.0);
        assert_eq!(ctx.log, vec!["move +Y", "move -Y"]);
    }

    #[test]
    fn side_effects_run_left_to_right() {
        let mut ctx = Recorder { succeed: true, ..Default::default() };
        run(
            "(ProgN (ExtendArm 0.8) (Add (Connect 0.0) (Disconnect 0.2)) (SendMessage (RetractArm 1.0) 0.9 (SetReg 0 0.5)) (HandleGradient))",
            &mut ctx,
        );
        assert_eq!(
            ctx.log,
            vec!["extend +X", "connect +Z", "disconnect -Z", "retract -X", "send -X 1 0.5", "handle"]
        );
    }

    #[test]
    fn sensors_and_should_pass() {
        assert_eq!(value("(ReadSensorShouldPass 0.0)"), 1.0);
        assert_eq!(value("(ReadSensorShouldPass 0.2)"), 0.0);
        assert_eq!(value("(GetMessage 0.0 0.9)"), 1.25);
        assert_eq!(value("(ReadSensorNeighborDist 0.0)"), 0.5);
    }

    #[test]
    fn budget_stops_evaluation_without_side_effects() {
        let p = parse_any("(ProgN (Move 0.0) (Move 0.2) (Move 0.4))").unwrap();
        let mut ctx = Recorder { succeed: true, ..Default::default() };
        let out = Interpreter::new(4).run(&p, &mut ctx);
        assert!(out.exhausted);
        assert_eq!(out.evaluated, 4);
        assert_eq!(ctx.log, vec!["move +Z"]);
        let full = Interpreter::new(7).run(&p, &mut ctx);
        assert!(!full.exhausted);
        assert_eq!(full.evaluated, 7);
    }

    #[test]
    fn lone_module_cannot_move_but_keeps_memory() {
        let p = parse_any("(ProgN (SetReg 0 (Add (ReadReg 0) 1.0)) (Move 0.8))").unwrap();
        let mut m = LoneModule::new(vec![0.0; 2], [0, 0, 0], 1);
        let mut it = Interpreter::default();
        assert_eq!(it.run(&p, &mut m).value, 0.0);
        it.run(&p, &mut m);
        assert_eq!(m.registers, vec![2.0, 0.0]);
    }
}
