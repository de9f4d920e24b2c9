//! Variation and selection over flat trees: ramped half-and-half initialisation,
//! tournament selection (optionally lexicographic on size), subtree crossover,
//! subtree and point mutation. Every operator respects the depth and size limits:
//! an offspring that would break them is retried, then replaced by its parent.

use crate::config::{GpConfig, Parsimony};
use rand::Rng;
use telecube_program::{Generator, Method, Node, Op, PrimitiveSet, Program};

/// Operators bound to one primitive set and one configuration.
pub struct Operators<'a> {
    config: &'a GpConfig,
    generator: Generator,
    /// Allowed fixed-arity primitives by arity (index = arity).
    by_arity: Vec<Vec<Op>>,
    /// Single-node terminals: zero-argument primitives and constants.
    leaves: Vec<Node>,
}

/// Tries before an operator gives up and returns the parent unchanged.
const TRIES: usize = 8;

impl<'a> Operators<'a> {
    pub fn new(set: &PrimitiveSet, config: &'a GpConfig) -> Operators<'a> {
        let mut by_arity: Vec<Vec<Op>> = vec![Vec::new(); 4];
        let mut leaves = Vec::new();
        for &op in set.allowed() {
            let info = op.info().expect("registered");
            if info.is_variadic() {
                continue;
            }
            if info.min_arity == 0 {
                leaves.push(Node::prim(op, 0));
            }
            by_arity[info.min_arity as usize].push(op);
        }
        leaves.extend(set.constants.iter().map(|&c| Node::constant(c)));
        Operators { config, generator: Generator::new(set), by_arity, leaves }
    }

    fn fits(&self, p: &Program) -> bool {
        p.depth() <= self.config.max_depth && p.len() <= self.config.max_nodes
    }

    /// Ramped half-and-half: depths spread over `init_depth`, half grown, half full,
    /// avoiding duplicates where a few retries can.
    pub fn initial_population<R: Rng>(&self, rng: &mut R) -> Vec<Program> {
        let [lo, hi] = self.config.init_depth;
        let n = self.config.population;
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let depth = lo + i % (hi - lo + 1);
            let method = if (i / (hi - lo + 1)) % 2 == 0 { Method::Grow } else { Method::Full };
            let mut p = self.generator.tree_capped(rng, depth, method, self.config.max_nodes);
            for _ in 0..TRIES {
                if self.fits(&p) && !seen.contains(&p.to_string()) {
                    break;
                }
                p = self.generator.tree_capped(rng, depth, Method::Grow, self.config.max_nodes);
            }
            if !self.fits(&p) {
                p = self.generator.tree(rng, 1, Method::Grow);
            }
            seen.insert(p.to_string());
            out.push(p);
        }
        out
    }

    /// Index of the tournament winner among `k` random entrants.
    pub fn tournament<R: Rng>(&self, rng: &mut R, costs: &[f64], sizes: &[usize]) -> usize {
        let mut best = rng.random_range(0..costs.len());
        for _ in 1..self.config.tournament {
            let c = rng.random_range(0..costs.len());
            if better(self.config.parsimony, (costs[c], sizes[c]), (costs[best], sizes[best])) {
                best = c;
            }
        }
        best
    }

    /// A crossover or mutation point: internal nodes with probability
    /// `internal_point_bias` when the tree has any (Koza), never inside a macro.
    fn point<R: Rng>(&self, rng: &mut R, p: &Program) -> usize {
        let points: Vec<usize> = p.visible_points().collect();
        let internal: Vec<usize> = points
            .iter()
            .copied()
            .filter(|&i| p.nodes()[i].arity > 0 && p.nodes()[i].op != Op::Macro)
            .collect();
        let pool = if !internal.is_empty() && rng.random_bool(self.config.internal_point_bias) {
            &internal
        } else {
            &points
        };
        pool[rng.random_range(0..pool.len())]
    }

    /// Subtree crossover: a random subtree of `b` replaces a random subtree of `a`.
    pub fn crossover<R: Rng>(&self, rng: &mut R, a: &Program, b: &Program) -> Program {
        for _ in 0..TRIES {
            let child = a.splice(self.point(rng, a), b, self.point(rng, b));
            if self.fits(&child) {
                return child;
            }
        }
        a.clone()
    }

    /// Subtree mutation: a random subtree is replaced by a freshly grown one.
    pub fn subtree_mutation<R: Rng>(&self, rng: &mut R, a: &Program) -> Program {
        for _ in 0..TRIES {
            let graft = self.generator.tree_capped(
                rng,
                self.config.mutation_depth,
                Method::Grow,
                self.config.max_nodes,
            );
            let child = a.splice(self.point(rng, a), &graft, 0);
            if self.fits(&child) {
                return child;
            }
        }
        a.clone()
    }

    /// Point mutation: each node (outside macros) is, with some chance, swapped for
    /// another of the same arity: a function for a function, a leaf for a leaf.
    pub fn point_mutation<R: Rng>(&self, rng: &mut R, a: &Program) -> Program {
        let mut nodes = a.nodes().to_vec();
        for i in a.visible_points() {
            if !rng.random_bool(self.config.point_mutation_per_node) {
                continue;
            }
            let n = nodes[i];
            let replacement = match n.op {
                Op::Macro | Op::ProgN => None,
                _ if n.arity == 0 => {
                    (!self.leaves.is_empty()).then(|| self.leaves[rng.random_range(0..self.leaves.len())])
                }
                _ => {
                    let same = &self.by_arity[(n.arity as usize).min(3)];
                    (!same.is_empty()).then(|| Node::prim(same[rng.random_range(0..same.len())], n.arity))
                }
            };
            if let Some(mut r) = replacement {
                r.len = n.len;
                nodes[i] = r;
            }
        }
        Program::from_nodes(nodes, a.macro_names().to_vec()).unwrap_or_else(|_| a.clone())
    }
}

/// Whether `a` beats `b` (lower cost; with lexicographic parsimony, equal costs
/// go to the smaller tree).
pub fn better(parsimony: Parsimony, a: (f64, usize), b: (f64, usize)) -> bool {
    match parsimony {
        Parsimony::None => a.0 < b.0,
        Parsimony::Lexicographic => a.0 < b.0 || (a.0 == b.0 && a.1 < b.1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn ops_fixture() -> (PrimitiveSet, GpConfig) {
        (
            PrimitiveSet::full(),
            GpConfig { max_depth: 8, max_nodes: 60, population: 50, ..GpConfig::default() },
        )
    }

    #[test]
    fn offspring_respect_the_limits() {
        let (set, config) = ops_fixture();
        let ops = Operators::new(&set, &config);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let pop = ops.initial_population(&mut rng);
        assert_eq!(pop.len(), 50);
        for i in 0..500 {
            let (a, b) = (&pop[i % 50], &pop[(i * 7 + 3) % 50]);
            for child in [
                ops.crossover(&mut rng, a, b),
                ops.subtree_mutation(&mut rng, a),
                ops.point_mutation(&mut rng, a),
            ] {
                assert!(child.depth() <= 8 && child.len() <= 60, "{child}");
                // Every offspring is a well-formed program: it prints and parses back.
                assert_eq!(telecube_program::parse_any(&child.to_string()).unwrap(), child);
            }
        }
    }

    #[test]
    fn point_mutation_keeps_the_shape() {
        let (set, mut config) = ops_fixture();
        config.point_mutation_per_node = 1.0;
        let ops = Operators::new(&set, &config);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(4);
        let p = telecube_program::parse_any("(If (LT 0.1 (GetX)) (Move 0.2) (Add 1.0 2.0))").unwrap();
        let q = ops.point_mutation(&mut rng, &p);
        let shape = |p: &Program| p.nodes().iter().map(|n| (n.arity, n.len)).collect::<Vec<_>>();
        assert_eq!(shape(&p), shape(&q));
        assert_ne!(p, q);
    }

    #[test]
    fn lexicographic_parsimony_prefers_smaller_on_ties() {
        assert!(better(Parsimony::Lexicographic, (1.0, 3), (1.0, 9)));
        assert!(!better(Parsimony::None, (1.0, 3), (1.0, 9)));
        assert!(better(Parsimony::None, (0.5, 30), (1.0, 9)));
    }
}
