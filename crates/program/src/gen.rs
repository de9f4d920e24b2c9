//! Random trees drawn from a primitive set: Koza's "grow" and "full" methods,
//! the building blocks of ramped half-and-half initialisation and subtree mutation.

use crate::primitive::Op;
use crate::primset::PrimitiveSet;
use crate::tree::{Node, Program};
use rand::Rng;
use std::sync::Arc;

/// How to grow a random tree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Every branch reaches the maximum depth.
    Full,
    /// Branches stop at random, up to the maximum depth.
    Grow,
}

/// One terminal a generator can pick: a zero-argument primitive, a constant or a macro.
#[derive(Clone, Copy, Debug)]
enum Choice {
    Terminal(Op),
    Constant(f64),
    Macro(usize),
}

/// Draws random trees from a set. Build once per set; drawing allocates only the output.
#[derive(Clone, Debug)]
pub struct Generator {
    functions: Vec<Op>,
    terminals: Vec<Choice>,
    progn_arity: (u8, u8),
    macros: Vec<(Arc<str>, Program)>,
}

impl Generator {
    pub fn new(set: &PrimitiveSet) -> Generator {
        let mut functions = Vec::new();
        let mut terminals = Vec::new();
        for &op in set.allowed() {
            let info = op.info().expect("registered");
            if info.min_arity == 0 {
                terminals.push(Choice::Terminal(op));
            } else {
                functions.push(op);
            }
        }
        terminals.extend(set.constants.iter().map(|&c| Choice::Constant(c)));
        terminals.extend((0..set.macros().len()).map(Choice::Macro));
        let macros = set.macros().iter().map(|m| (Arc::from(m.name.as_str()), m.body.clone())).collect();
        Generator { functions, terminals, progn_arity: set.progn_arity, macros }
    }

    /// Whether the set has functions at all (a set of only terminals grows only leaves).
    pub fn has_functions(&self) -> bool {
        !self.functions.is_empty()
    }

    /// A random tree of at most `max_depth` levels (at least 1).
    pub fn tree<R: Rng + ?Sized>(&self, rng: &mut R, max_depth: usize, method: Method) -> Program {
        self.tree_capped(rng, max_depth, method, usize::MAX)
    }

    /// Like [`Generator::tree`], but once `max_nodes` nodes exist every further
    /// choice is a leaf, so wide sets and deep limits cannot explode (the result
    /// can still exceed `max_nodes` by the leaves that close open branches).
    pub fn tree_capped<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        max_depth: usize,
        method: Method,
        max_nodes: usize,
    ) -> Program {
        let mut nodes = Vec::new();
        let mut names: Vec<Arc<str>> = Vec::new();
        self.grow(rng, max_depth.max(1), method, max_nodes, &mut nodes, &mut names);
        Program::from_nodes(nodes, names).expect("generated trees are well formed")
    }

    fn grow<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        depth: usize,
        method: Method,
        cap: usize,
        nodes: &mut Vec<Node>,
        names: &mut Vec<Arc<str>>,
    ) {
        let n_f = self.functions.len();
        let n_t = self.terminals.len();
        let pick_function = depth > 1
            && nodes.len() < cap
            && n_f > 0
            && (n_t == 0 || method == Method::Full || rng.random_range(0..n_f + n_t) < n_f);
        if pick_function {
            let op = self.functions[rng.random_range(0..n_f)];
            let info = op.info().expect("registered");
            let arity = if op == Op::ProgN {
                rng.random_range(self.progn_arity.0..=self.progn_arity.1)
            } else {
                info.min_arity
            };
            nodes.push(Node::prim(op, arity));
            for _ in 0..arity {
                self.grow(rng, depth - 1, method, cap, nodes, names);
            }
            return;
        }
        if n_t == 0 {
            // Only functions and no room left: a constant keeps the tree finite.
            nodes.push(Node::constant(0.0));
            return;
        }
        match self.terminals[rng.random_range(0..n_t)] {
            Choice::Terminal(op) => nodes.push(Node::prim(op, 0)),
            Choice::Constant(c) => nodes.push(Node::constant(c)),
            Choice::Macro(m) => {
                let (name, body) = &self.macros[m];
                crate::tree::push_macro(nodes, names, name, body);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn full_trees_reach_the_depth_and_grow_trees_respect_it() {
        let g = Generator::new(&PrimitiveSet::full());
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        for d in 1..7 {
            assert_eq!(g.tree(&mut rng, d, Method::Full).depth(), d);
            assert!(g.tree(&mut rng, d, Method::Grow).depth() <= d);
        }
    }
}
