//! What the winners are made of, for the human half of the collaboration:
//! primitive usage across runs, unused primitives, frequent subtrees worth
//! encapsulating, and dead-code removal that keeps a program's cost.

use std::collections::{BTreeMap, HashMap, HashSet};
use telecube_program::{subtree_text, Interpreter, LoneModule, Node, Op, PrimitiveSet, Program};
use telecube_world::{TaskError, TaskSpec};

/// How often a name (primitive, macro or "constants") appears across winners.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Usage {
    /// Occurrences in all winners together.
    pub uses: usize,
    /// Winners using it at least once.
    pub runs: usize,
}

fn node_name(p: &Program, n: &Node) -> String {
    match n.op {
        Op::Const => "constants".into(),
        Op::Macro => p.macro_name(n.macro_id).to_string(),
        op => op.name().into(),
    }
}

/// Usage of every name across `winners`, by name.
pub fn primitive_usage(winners: &[Program]) -> BTreeMap<String, Usage> {
    let mut out: BTreeMap<String, Usage> = BTreeMap::new();
    for p in winners {
        let mut seen = HashSet::new();
        for i in p.visible_points() {
            let name = node_name(p, &p.nodes()[i]);
            let u = out.entry(name.clone()).or_default();
            u.uses += 1;
            if seen.insert(name) {
                u.runs += 1;
            }
        }
    }
    out
}

/// Primitives and macros the set allows that no winner uses.
pub fn unused(set: &PrimitiveSet, usage: &BTreeMap<String, Usage>) -> Vec<String> {
    set.allowed()
        .iter()
        .map(|op| op.name().to_string())
        .chain(set.macros().iter().map(|m| m.name.clone()))
        .filter(|n| !usage.contains_key(n))
        .collect()
}

/// A subtree seen in several winners.
#[derive(Clone, Debug, PartialEq)]
pub struct FrequentSubtree {
    pub text: String,
    pub size: usize,
    /// Winners containing it.
    pub runs: usize,
    pub uses: usize,
}

/// Subtrees of `min_size..=max_size` visible nodes found in at least two winners,
/// most widespread (then largest) first.
pub fn frequent_subtrees(winners: &[Program], min_size: usize, max_size: usize) -> Vec<FrequentSubtree> {
    let mut table: HashMap<String, FrequentSubtree> = HashMap::new();
    for p in winners {
        let mut seen = HashSet::new();
        for i in p.visible_points() {
            let sub = Program::from_nodes(p.subtree(i).to_vec(), p.macro_names().to_vec());
            let Ok(sub) = sub else { continue };
            let size = sub.visible_size();
            if size < min_size || size > max_size {
                continue;
            }
            let text = subtree_text(p, i);
            let e = table.entry(text.clone()).or_insert(FrequentSubtree {
                text: text.clone(),
                size,
                runs: 0,
                uses: 0,
            });
            e.uses += 1;
            if seen.insert(text) {
                e.runs += 1;
            }
        }
    }
    let mut out: Vec<FrequentSubtree> = table.into_values().filter(|s| s.runs >= 2).collect();
    out.sort_by(|a, b| b.runs.cmp(&a.runs).then(b.size.cmp(&a.size)).then(a.text.cmp(&b.text)));
    out
}

/// The outcome of [`simplify`].
#[derive(Clone, Debug, PartialEq)]
pub struct Simplified {
    pub program: Program,
    pub cost_before: f64,
    pub cost_after: f64,
}

/// Whether the subtree at `i` has no side effects (it may still read sensors).
fn pure(p: &Program, i: usize) -> bool {
    p.subtree(i).iter().all(|n| n.op == Op::Const || n.op.info().is_some_and(|info| !info.side_effects))
}

/// Whether the subtree at `i` depends on nothing but constants (it can be folded).
fn constant(p: &Program, i: usize) -> bool {
    p.subtree(i).iter().all(|n| {
        matches!(
            n.op,
            Op::Const | Op::Add | Op::Sub | Op::LT | Op::And | Op::Not | Op::If | Op::ProgN | Op::OppDir
        )
    })
}

/// Removes dead code from `program` without changing its cost on the task's
/// trials for `seed`: branches no module ever took on those trials, side-effect
/// free computations whose values are thrown away (ProgN's non-last arguments,
/// arithmetic at the root), and constant subexpressions (folded). The cost is checked before and after; if it
/// changed (it cannot for these rewrites, but the check is cheap) the original
/// is returned.
pub fn simplify(program: &Program, task: &TaskSpec, seed: u64, budget: u32) -> Result<Simplified, TaskError> {
    let mut interp = Interpreter::new(budget);
    let (visited, cost_before) = task.coverage(program, seed, &mut interp)?;
    let mut nodes = Vec::new();
    rebuild(program, 0, &visited, false, &mut nodes);
    let simplified =
        Program::from_nodes(nodes, program.macro_names().to_vec()).unwrap_or_else(|_| program.clone());
    let cost_after = task.evaluate(&simplified, seed, &mut interp)?.mean;
    if cost_after != cost_before {
        return Ok(Simplified { program: program.clone(), cost_before, cost_after: cost_before });
    }
    Ok(Simplified { program: simplified, cost_before, cost_after })
}

/// Whether `program` moves some module at least one cell net (its cell at
/// the end of a trial is not its cell at the start) in any of `trials` trials
/// of evaluation seed `seed`: counted from the run itself, not from the text,
/// so a Move that never succeeds and an arm sequence that slides both count
/// for what they do.
pub fn moves_a_module(
    program: &Program,
    task: &TaskSpec,
    seed: u64,
    trials: u32,
    budget: u32,
) -> Result<bool, TaskError> {
    let mut interp = Interpreter::new(budget);
    for k in 0..trials {
        let mut start: Vec<[i32; 3]> = Vec::new();
        let mut moved = false;
        task.run_trial(program, k, seed, &mut interp, |trial, _| {
            let cells = trial.world.modules.iter().map(|m| m.cell);
            if start.is_empty() {
                start = cells.collect();
            } else {
                moved = cells.zip(&start).any(|(now, was)| now != *was);
            }
        })?;
        if moved {
            return Ok(true);
        }
    }
    Ok(false)
}

fn push_constant(nodes: &mut Vec<Node>, v: f64) {
    nodes.push(Node::constant(v));
}

/// Appends the simplified subtree at `i` to `out`. `used` says whether anything
/// reads its value: the root's value and those of ProgN's non-last arguments are
/// thrown away, so there only side effects need to survive.
fn rebuild(p: &Program, i: usize, visited: &[bool], used: bool, out: &mut Vec<Node>) {
    let n = p.nodes()[i];
    if !used && pure(p, i) {
        push_constant(out, 0.0);
        return;
    }
    if n.op == Op::Macro || n.arity == 0 {
        out.extend_from_slice(p.subtree(i));
        return;
    }
    if n.op != Op::Const && constant(p, i) {
        let sub = Program::from_nodes(p.subtree(i).to_vec(), Vec::new()).expect("subtree is well formed");
        let v = Interpreter::default().run(&sub, &mut LoneModule::new(vec![0.0], [0, 0, 0], 0)).value;
        // Only finite values can be written back as program text.
        if v.is_finite() {
            push_constant(out, v);
            return;
        }
    }
    let kids: Vec<usize> = p.children(i).collect();
    let sequence = |out: &mut Vec<Node>, items: &[usize], last_used: bool| {
        // ProgN of `items` (all but the last only for their effects), minus pure ones.
        let last = *items.last().expect("non-empty");
        let keep: Vec<usize> = items.iter().copied().filter(|&k| k == last || !pure(p, k)).collect();
        if keep.len() == 1 {
            rebuild(p, keep[0], visited, last_used, out);
        } else {
            out.push(Node::prim(Op::ProgN, keep.len() as u8));
            for &k in &keep {
                rebuild(p, k, visited, k == last && last_used, out);
            }
        }
    };
    match n.op {
        Op::If => {
            let (cond, then, other) = (kids[0], kids[1], kids[2]);
            match (visited[then], visited[other]) {
                (false, true) => sequence(out, &[cond, other], used),
                (true, false) => sequence(out, &[cond, then], used),
                _ => {
                    out.push(Node::prim(Op::If, 3));
                    rebuild(p, cond, visited, true, out);
                    rebuild(p, then, visited, used, out);
                    rebuild(p, other, visited, used, out);
                }
            }
        }
        Op::And if !visited[kids[1]] => {
            // b never ran, so a was never true: the value is always 0.
            if used {
                out.push(Node::prim(Op::ProgN, 2));
                rebuild(p, kids[0], visited, false, out);
                push_constant(out, 0.0);
            } else {
                rebuild(p, kids[0], visited, false, out);
            }
        }
        Op::ProgN => sequence(out, &kids, used),
        // Value-only operations whose value nobody reads: keep their arguments' effects.
        Op::Add | Op::Sub | Op::LT | Op::Not | Op::OppDir if !used => {
            let effects: Vec<usize> = kids.iter().copied().filter(|&k| !pure(p, k)).collect();
            match effects.len() {
                0 => push_constant(out, 0.0),
                _ => sequence(out, &effects, false),
            }
        }
        _ => {
            out.push(Node { len: 1, ..n });
            for k in kids {
                rebuild(p, k, visited, true, out);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use telecube_program::parse_any;

    #[test]
    fn usage_counts_runs_and_uses() {
        let w =
            vec![parse_any("(Move (RandDir))").unwrap(), parse_any("(ProgN (Move 0.2) (Move 0.4))").unwrap()];
        let u = primitive_usage(&w);
        assert_eq!(u["Move"], Usage { uses: 3, runs: 2 });
        assert_eq!(u["RandDir"], Usage { uses: 1, runs: 1 });
        let set =
            PrimitiveSet::from_yaml("name: s\nprimitives: [Move, RandDir, ProgN, HandleGradient]\n").unwrap();
        assert_eq!(unused(&set, &u), vec!["HandleGradient".to_string()]);
    }

    #[test]
    fn simplify_drops_dead_code_and_keeps_the_cost() {
        let path = format!("{}/../../params/tasks/filter.yaml", env!("CARGO_MANIFEST_DIR"));
        let task = TaskSpec::from_yaml(&std::fs::read_to_string(path).unwrap()).unwrap();
        // The root's Sub and Not are thrown away, GetX's value is discarded by the
        // ProgN, (Add 0.1 0.3) folds; both branches of the If run (accept and
        // reject trials), so it stays.
        let p = parse_any(
            "(Sub (ProgN (GetX) (If (ReadSensorShouldPass 0.0) (Move (Add 0.1 0.3)) (SetReg 0 1))) (Not 1.0))",
        )
        .unwrap();
        let s = simplify(&p, &task, 1, telecube_program::DEFAULT_BUDGET).unwrap();
        assert_eq!(s.cost_before, s.cost_after);
        assert_eq!(s.program.to_string(), "(If (ReadSensorShouldPass 0.0) (Move 0.4) (SetReg 0.0 1.0))");
    }

    #[test]
    fn moving_is_counted_from_the_run() {
        let path = format!("{}/../../params/tasks/tunnel.yaml", env!("CARGO_MANIFEST_DIR"));
        let task = TaskSpec::from_yaml(&std::fs::read_to_string(path).unwrap()).unwrap();
        let moves = |src: &str| moves_a_module(&parse_any(src).unwrap(), &task, 1, 3, 10_000).unwrap();
        assert!(moves("(Move (RandDir))"));
        assert!(!moves("(SetReg 0 1)"));
        // Arms that only extend and retract in place move no module.
        assert!(!moves("(ProgN (ExtendArm 0.0) (RetractArm 0.0))"));
    }

    #[test]
    fn shared_subtrees_are_found() {
        let w = vec![
            parse_any("(If (HandleGradient) 1.0 (Move (RandDir)))").unwrap(),
            parse_any("(ProgN (SetReg 0 1) (Move (RandDir)))").unwrap(),
        ];
        let f = frequent_subtrees(&w, 2, 10);
        assert_eq!(f[0].text, "(Move (RandDir))");
        assert_eq!(f[0].runs, 2);
    }
}
