//! Exact simplification of a program that is about to run many times (an
//! evaluation runs it once per module, tick and trial: thousands of times).
//!
//! [`fold`] rewrites only what can never change a value or an effect:
//! constant arithmetic and logic computed once (the same IEEE operations the
//! interpreter would do, so the same bits), `If` with a constant condition
//! replaced by the branch it takes, `And` with a constant false first
//! argument by 0.0, arguments of `ProgN` whose values are dropped and that
//! have no effect removed, and macros replaced by their bodies. Nothing with a
//! side effect is dropped or reordered unless it could never be evaluated,
//! and random draws (`RandDir`) count as side effects.
//!
//! The folded program evaluates fewer nodes, so it is used only where the
//! budget could not run out for the original ([`crate::Compiled::within`]
//! checks): past the budget, which nodes are skipped depends on the count.
//! It prints differently; it is for running, not for showing or breeding.

use crate::decode::{boolean, direction, truth};
use crate::primitive::Op;
use crate::tree::{children, Node, Program};

/// The program with every exact simplification applied (see the module doc).
pub fn fold(program: &Program) -> Program {
    if program.is_empty() {
        return program.clone();
    }
    let mut out = Vec::with_capacity(program.len());
    fold_node(program.nodes(), 0, &mut out);
    Program::from_nodes(out, program.macro_names().to_vec()).expect("folding keeps a well-formed tree")
}

/// What a folded subtree is: a constant, or a tree whose evaluation may (or
/// may not) have side effects.
#[derive(Clone, Copy, PartialEq)]
enum Folded {
    Constant(f64),
    Pure,
    Effects,
}

impl Folded {
    fn has_effects(self) -> bool {
        self == Folded::Effects
    }
}

/// Appends the folded subtree at `i` of `n` to `out` (lengths are fixed up by
/// `Program::from_nodes`) and says what it is.
fn fold_node(n: &[Node], i: usize, out: &mut Vec<Node>) -> Folded {
    let node = n[i];
    let start = out.len();
    let constant = |out: &mut Vec<Node>, v: f64| {
        out.truncate(start);
        out.push(Node::constant(v));
        Folded::Constant(v)
    };
    match node.op {
        Op::Const => constant(out, node.value),
        Op::Macro => fold_node(n, i + 1, out),
        Op::If => {
            let mut kids = children(n, i);
            let (c, then, other) = (kids.next().unwrap(), kids.next().unwrap(), kids.next().unwrap());
            out.push(node);
            match fold_node(n, c, out) {
                // Only the taken branch is ever evaluated.
                Folded::Constant(v) => {
                    out.truncate(start);
                    fold_node(n, if truth(v) { then } else { other }, out)
                }
                cond => {
                    let t = fold_node(n, then, out);
                    let e = fold_node(n, other, out);
                    if cond.has_effects() || t.has_effects() || e.has_effects() {
                        Folded::Effects
                    } else {
                        Folded::Pure
                    }
                }
            }
        }
        Op::And => {
            let mut kids = children(n, i);
            let (a, b) = (kids.next().unwrap(), kids.next().unwrap());
            out.push(node);
            let fa = fold_node(n, a, out);
            if let Folded::Constant(v) = fa {
                if !truth(v) {
                    return constant(out, 0.0); // b is never evaluated
                }
            }
            match (fa, fold_node(n, b, out)) {
                (Folded::Constant(_), Folded::Constant(w)) => constant(out, boolean(truth(w))),
                (x, y) if x.has_effects() || y.has_effects() => Folded::Effects,
                _ => Folded::Pure,
            }
        }
        Op::ProgN => {
            // Its value is the last argument's: an earlier one without effects may go.
            out.push(node);
            let arity = node.arity as usize;
            let mut kept = 0u8;
            let mut effects = false;
            let mut last = Folded::Pure;
            for (k, c) in children(n, i).enumerate() {
                let mark = out.len();
                let f = fold_node(n, c, out);
                if k + 1 < arity && !f.has_effects() {
                    out.truncate(mark);
                    continue;
                }
                kept += 1;
                effects |= f.has_effects();
                last = f;
            }
            if kept == 1 {
                // ProgN of one argument is that argument.
                out.remove(start);
                return last;
            }
            out[start].arity = kept;
            if effects {
                Folded::Effects
            } else {
                Folded::Pure
            }
        }
        op => {
            out.push(node);
            let mut args = [0.0f64; 3];
            let mut all_constant = node.arity as usize <= args.len();
            let mut effects = op.info().is_some_and(|p| p.side_effects);
            for (k, c) in children(n, i).enumerate() {
                match fold_node(n, c, out) {
                    Folded::Constant(v) if k < args.len() => args[k] = v,
                    Folded::Constant(_) => {}
                    f => {
                        all_constant = false;
                        effects |= f.has_effects();
                    }
                }
            }
            let value = match op {
                _ if !all_constant => None,
                Op::Add => Some(args[0] + args[1]),
                Op::Sub => Some(args[0] - args[1]),
                Op::LT => Some(boolean(args[0] < args[1])),
                Op::Not => Some(boolean(!truth(args[0]))),
                Op::OppDir => Some(direction(args[0]).opposite().value()),
                _ => None,
            };
            match value {
                Some(v) => constant(out, v),
                None if effects => Folded::Effects,
                None => Folded::Pure,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_any;

    fn folded(src: &str) -> String {
        fold(&parse_any(src).unwrap()).to_string()
    }

    #[test]
    fn constants_branches_and_dropped_values_fold() {
        assert_eq!(folded("(Add 0.0 0.6)"), "0.6");
        assert_eq!(folded("(If 0.1 (NormalizeDensity) (RandDir))"), "(NormalizeDensity)");
        assert_eq!(folded("(If (Not 0.1) (NormalizeDensity) (RandDir))"), "(RandDir)");
        assert_eq!(folded("(And 0.0 (Move 0.2))"), "0.0");
        assert_eq!(folded("(And 0.4 0.0)"), "0.0");
        assert_eq!(folded("(And 0.4 (Move 0.2))"), "(And 0.4 (Move 0.2))");
        assert_eq!(folded("(ProgN 0.8 (Add 0.0 0.6) (LT (GetX) 3.0))"), "(LT (GetX) 3.0)");
        assert_eq!(folded("(ProgN (HasNeighbor 0.1) (Move 0.8) 0.5)"), "(ProgN (Move 0.8) 0.5)");
        assert_eq!(folded("(OppDir 0.0)"), "0.2");
        // Effects and random draws stay, in order, even where their value is dropped.
        assert_eq!(
            folded("(ProgN (RandDir) (SetReg 0.0 1.0) (ReadReg 0.0))"),
            folded("(ProgN (RandDir) (SetReg 0.0 1.0) (ReadReg 0.0))")
        );
        assert_eq!(
            folded("(ProgN (RandDir) (SetReg 0.0 1.0) (ReadReg 0.0))"),
            "(ProgN (RandDir) (SetReg 0.0 1.0) (ReadReg 0.0))"
        );
        assert_eq!(folded("(Sub (Move (RandDir)) 1.0)"), "(Sub (Move (RandDir)) 1.0)");
        // 0.0 and -0.0 stay apart: (Sub 0.0 0.0) is 0.0, (Sub -0.0 0.0) is -0.0.
        assert_eq!(folded("(Sub -0.0 0.0)"), "-0.0");
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]

        /// A folded program and its original agree on every tick: the root's
        /// value (bit for bit), the registers, and every effect in order.
        #[test]
        fn folding_changes_no_value_and_no_effect(seed in proptest::prelude::any::<u64>(), depth in 1usize..8) {
            let program = crate::testing::random_program(seed, depth);
            let folded = fold(&program);
            proptest::prop_assert!(folded.len() <= program.len());
            let (mut a, mut b) = (crate::testing::Logger::new(seed), crate::testing::Logger::new(seed));
            let mut interp = crate::Interpreter::new(10_000);
            for _ in 0..4 {
                let x = interp.run(&program, &mut a).value;
                let y = interp.run(&folded, &mut b).value;
                proptest::prop_assert_eq!(x.to_bits(), y.to_bits(), "{} folded to {}", program, folded);
                proptest::prop_assert_eq!(a.regs.map(f64::to_bits), b.regs.map(f64::to_bits));
                proptest::prop_assert_eq!(&a.log, &b.log, "{} folded to {}", program, folded);
            }
        }
    }
}
