//! The paper's collaboration as a tool: from one stage's winners, the subtree
//! most worth making a primitive of the next stage.
//!
//! The winners are simplified first (dead code removed, cost unchanged,
//! [`crate::analysis::simplify`]), so a candidate is code that runs. Every
//! subtree of a simplified winner within the size bounds is a candidate; it
//! is ranked by what removing it costs: in each winner that holds it, every
//! occurrence is replaced by the constant 0 (the value of doing nothing) and
//! the winner is evaluated again on fresh trials. A candidate's score is the
//! sum over winners of (cost without it - cost with it): code that many
//! winners rely on, and that costs much to lose, ranks first. Compression
//! alone (Stitch, DreamCoder) would rank by size and frequency; the paper
//! judged a subtree by its use on the task.

use crate::analysis::simplify;
use rayon::prelude::*;
use std::collections::BTreeMap;
use telecube_program::{subtree_text, Interpreter, Node, Program};
use telecube_world::{TaskError, TaskSpec};

/// How candidates are found and judged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PromotionSettings {
    /// Smallest and largest candidate, in visible nodes.
    pub min_size: usize,
    pub max_size: usize,
    /// Fresh trials each knocked-out winner is evaluated on.
    pub trials: u32,
    /// Seed of those trials (and of the simplification's).
    pub seed: u64,
    /// Node budget per module and tick.
    pub budget: u32,
}

/// A subtree of the winners and what removing it costs them.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    pub text: String,
    pub size: usize,
    /// Winners holding it.
    pub winners: usize,
    /// Sum over those winners of their cost without it minus their cost with it.
    pub score: f64,
}

/// What a promotion found: the simplified winners and the ranked candidates, best first.
#[derive(Clone, Debug, PartialEq)]
pub struct Promotion {
    pub simplified: Vec<Program>,
    pub candidates: Vec<Candidate>,
}

/// `program` with every occurrence of the subtree printed as `text` replaced by 0.
fn knock_out(program: &Program, text: &str) -> Program {
    let zero = Program::from_nodes(vec![Node::constant(0.0)], Vec::new()).expect("a constant is a program");
    // Occurrences in prefix order, none inside another (it goes with it).
    let mut at = Vec::new();
    let mut end = 0;
    for i in program.visible_points() {
        if i >= end && subtree_text(program, i) == text {
            at.push(i);
            end = i + program.subtree(i).len();
        }
    }
    // The last first: splicing there leaves the earlier indices where they were.
    at.iter().rev().fold(program.clone(), |p, &i| p.splice(i, &zero, 0))
}

/// Ranks the subtrees of `winners` by what removing each costs on `task`.
pub fn rank_subtrees(
    winners: &[Program],
    task: &TaskSpec,
    settings: PromotionSettings,
) -> Result<Promotion, TaskError> {
    let mut judged = task.clone();
    judged.trials = settings.trials.max(1);
    let cost = |p: &Program| -> Result<f64, TaskError> {
        Ok(judged.evaluate(p, settings.seed, &mut Interpreter::new(settings.budget))?.mean)
    };
    let simplified: Vec<Program> = winners
        .par_iter()
        .map(|w| Ok(simplify(w, task, settings.seed, settings.budget)?.program))
        .collect::<Result<_, TaskError>>()?;
    let base: Vec<f64> = simplified.par_iter().map(cost).collect::<Result<_, _>>()?;
    // Candidates by text, with the winners holding each (a BTreeMap: a stable order).
    let mut holders: BTreeMap<String, (usize, Vec<usize>)> = BTreeMap::new();
    for (w, p) in simplified.iter().enumerate() {
        for i in p.visible_points() {
            let size = p.subtree(i).len();
            let sub = Program::from_nodes(p.subtree(i).to_vec(), p.macro_names().to_vec());
            let visible = sub.map(|s| s.visible_size()).unwrap_or(size);
            if visible < settings.min_size || visible > settings.max_size {
                continue;
            }
            let entry = holders.entry(subtree_text(p, i)).or_insert((visible, Vec::new()));
            if entry.1.last() != Some(&w) {
                entry.1.push(w);
            }
        }
    }
    let jobs: Vec<(String, usize, Vec<usize>)> =
        holders.into_iter().map(|(text, (size, ws))| (text, size, ws)).collect();
    let mut candidates: Vec<Candidate> = jobs
        .par_iter()
        .map(|(text, size, ws)| {
            let mut score = 0.0;
            for &w in ws {
                score += cost(&knock_out(&simplified[w], text))? - base[w];
            }
            Ok(Candidate { text: text.clone(), size: *size, winners: ws.len(), score })
        })
        .collect::<Result<_, TaskError>>()?;
    // Best first; ties to the smaller, then by text, so the order is reproducible.
    candidates
        .sort_by(|a, b| b.score.total_cmp(&a.score).then(a.size.cmp(&b.size)).then(a.text.cmp(&b.text)));
    Ok(Promotion { simplified, candidates })
}

#[cfg(test)]
mod tests {
    use super::*;
    use telecube_program::parse_any;

    fn filter() -> TaskSpec {
        let path = format!("{}/../../params/tasks/filter.yaml", env!("CARGO_MANIFEST_DIR"));
        TaskSpec::from_yaml(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    #[test]
    fn knocking_out_replaces_every_occurrence() {
        let p = parse_any("(ProgN (Move 0.2) (If 1.0 (Move 0.2) (Move 0.4)))").unwrap();
        assert_eq!(knock_out(&p, "(Move 0.2)").to_string(), "(ProgN 0.0 (If 1.0 0.0 (Move 0.4)))");
        assert_eq!(knock_out(&p, "(Move 0.8)"), p);
        // Knocking out a zero leaves it (and ends).
        assert_eq!(knock_out(&p, "0.0"), p);
        let nested = parse_any("(ProgN (ProgN 1.0 1.0) (ProgN (ProgN 1.0 1.0) 0.2))").unwrap();
        assert_eq!(knock_out(&nested, "(ProgN 1.0 1.0)").to_string(), "(ProgN 0.0 (ProgN 0.0 0.2))");
    }

    #[test]
    fn the_code_a_filter_relies_on_ranks_first() {
        // Two winners that filter with the reference's test (params/programs/
        // filter-shouldpass.sexp); the second also carries a register write,
        // which costs nothing to lose.
        let filter_body = "(If (ReadSensorShouldPass 0.0) (If (Move 1.0) 1.0 (If (Move 0.8) 1.0 (If (Move 0.4) 1.0 (Move 0.6)))) 0.0)";
        let winners = [
            parse_any(filter_body).unwrap(),
            parse_any(&format!("(ProgN (SetReg 0.0 1.0) {filter_body})")).unwrap(),
        ];
        let settings = PromotionSettings { min_size: 2, max_size: 12, trials: 8, seed: 3, budget: 10_000 };
        let found = rank_subtrees(&winners, &filter(), settings).unwrap();
        let best = &found.candidates[0];
        assert_eq!(best.winners, 2, "{:?}", found.candidates);
        assert!(best.text.contains("ReadSensorShouldPass"), "{}", best.text);
        assert!(best.score > 0.0);
        let reg = found.candidates.iter().find(|c| c.text == "(SetReg 0.0 1.0)").unwrap();
        assert!(reg.score.abs() < best.score, "{reg:?}");
        // Ranked best first, and the same on every call.
        assert!(found.candidates.windows(2).all(|w| w[0].score >= w[1].score));
        assert_eq!(rank_subtrees(&winners, &filter(), settings).unwrap(), found);
    }
}
