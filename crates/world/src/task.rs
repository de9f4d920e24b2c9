//! A task: a scene and a cost, both data (`params/tasks/*.yaml`; the schema
//! is docs/MODEL.md, "Writing a task"), and how a trial is laid out from a
//! seed and run. A fitness evaluation averages K trials whose seeds derive
//! from the evaluation seed.
//!
//! The scene ([`crate::scene`]) says what a trial's world holds: its size
//! and walls, bodies of modules, objects and their values per trial. The cost
//! ([`crate::cost`]) is a sum of named, weighted terms read off the world at
//! the end of the trial. The paper's tunnel, filtering and sorting membranes
//! are three such files; a researcher poses a new problem in a new file.
//!
//! Every cost is finite and at least 0 ([`is_valid_cost`]): every term is,
//! and a task file's weights must be. An evaluator's answer is checked
//! against this contract before it counts.

use crate::controller::Physics;
use crate::cost::{Goal, Term, TERM_NAMES};
#[cfg(test)]
use crate::lattice::Cell;
use crate::scene::Scene;
use crate::seeds::{mix, trial_seed};
use crate::world::{RestState, TickReport, World, WorldError};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use telecube_program::{Compiled, Interpreter, Program};

/// A task file (`params/tasks/*.yaml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Ticks per trial.
    pub ticks: u32,
    /// Trials per fitness evaluation.
    pub trials: u32,
    #[serde(default)]
    pub physics: Physics,
    /// What a trial's world holds. Its shapes and placements are written as
    /// one-key maps (`block: {...}`), not YAML tags.
    #[serde(with = "serde_yaml_ng::with::singleton_map_recursive")]
    pub scene: Scene,
    /// The cost's terms, summed in order.
    #[serde(with = "serde_yaml_ng::with::singleton_map_recursive")]
    pub cost: Vec<Term>,
}

/// Why a task file was refused.
#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    /// Not `#[source]`: its text is already in this one's (said once, not twice).
    #[error("not a valid task file: {0}")]
    Yaml(serde_yaml_ng::Error),
    /// The task `name` (from the file; empty when not known) cannot be laid
    /// out: `problem` says why.
    #[error("{}", invalid_text(.name, .problem))]
    Invalid { name: String, problem: String },
    #[error(transparent)]
    World(#[from] WorldError),
}

impl From<serde_yaml_ng::Error> for TaskError {
    fn from(e: serde_yaml_ng::Error) -> TaskError {
        TaskError::Yaml(e)
    }
}

fn invalid_text(name: &str, problem: &str) -> String {
    if name.is_empty() {
        problem.to_string()
    } else {
        format!("task \"{name}\": {problem}")
    }
}

/// A laid-out trial: the world at tick 0 and its goal.
#[derive(Clone, Debug)]
pub struct Trial {
    pub world: World,
    pub goal: Goal,
}

impl TaskSpec {
    pub fn from_yaml(text: &str) -> Result<TaskSpec, TaskError> {
        telecube_program::yaml_depth::check_yaml_nesting(text)
            .map_err(|problem| TaskError::Invalid { name: String::new(), problem })?;
        let spec: TaskSpec = serde_yaml_ng::from_str(text)?;
        spec.validate()?;
        Ok(spec)
    }

    fn validate(&self) -> Result<(), TaskError> {
        let bad = |m: String| Err(TaskError::Invalid { name: self.name.clone(), problem: m });
        if self.trials == 0 {
            return bad("trials must be at least 1".into());
        }
        // Checked before a trial is laid out, so an oversized task costs nothing.
        if let Err(problem) = self.scene.check_sizes() {
            return bad(problem);
        }
        if self.cost.is_empty() {
            return bad(format!("the cost has no terms (terms: {})", TERM_NAMES.join(", ")));
        }
        if self.cost.len() > crate::limits::MAX_COST_TERMS {
            return bad(format!(
                "the cost has {} terms; the limit is {}",
                self.cost.len(),
                crate::limits::MAX_COST_TERMS
            ));
        }
        for (i, t) in self.cost.iter().enumerate() {
            if let Err(problem) = t.check(i, self.scene.objects.len()) {
                return bad(problem);
            }
        }
        // Laying out one trial checks the physics, walls, bodies and objects;
        // every cell an object may start in is checked too (trial 0 draws one).
        self.trial(0, 0)?;
        self.scene
            .check_object_starts(&self.physics)
            .map_err(|problem| TaskError::Invalid { name: self.name.clone(), problem })
    }

    /// Lays out trial `k` from its own seed.
    pub fn trial(&self, k: u32, seed: u64) -> Result<Trial, TaskError> {
        let mut rng = Pcg64Mcg::seed_from_u64(mix(seed, 0x6c61_796f_7574));
        if !self.physics.is_valid() {
            return Err(WorldError::BadPhysics.into());
        }
        let world = self
            .scene
            .lay_out(&self.physics, k, seed, &mut rng, self.module_room())
            .map_err(|problem| TaskError::Invalid { name: self.name.clone(), problem })?;
        let goal = Goal::resolve(&self.cost, k, &world);
        Ok(Trial { world, goal })
    }

    /// Runs trial `k` of an evaluation seeded `seed`; `observe` sees tick 0 and every tick after.
    pub fn run_trial(
        &self,
        program: &Program,
        k: u32,
        seed: u64,
        interp: &mut Interpreter,
        mut observe: impl FnMut(&Trial, &TickReport),
    ) -> Result<f64, TaskError> {
        let mut trial = self.trial(k, trial_seed(seed, k))?;
        observe(&trial, &TickReport::default());
        for _ in 0..self.ticks {
            let report = trial.world.step(program, interp);
            observe(&trial, &report);
        }
        Ok(trial.goal.cost(&trial.world))
    }

    /// The fitness of `program`: the cost of each of the task's trials and their mean.
    ///
    /// The program runs compiled (`telecube_program::Compiled`: folded, then
    /// flat code; exact) when the budget cannot stop it. A trial
    /// stops being simulated once a tick leaves its world unchanged
    /// (it rests: [`RestState`]); every later tick would be the same, and a
    /// cost depends on the final world only, so the cost is exact.
    /// `Evaluation::ticks` counts the ticks simulated.
    pub fn evaluate(
        &self,
        program: &Program,
        seed: u64,
        interp: &mut Interpreter,
    ) -> Result<Evaluation, TaskError> {
        let never = std::sync::atomic::AtomicBool::new(false);
        Ok(self.evaluate_until(program, seed, interp, &never)?.expect("never stopped"))
    }

    /// [`TaskSpec::evaluate`], given up (`None`) as soon as `stop` is set: it
    /// is looked at every tick, so a long evaluation ends within one tick of
    /// a cancel, a time limit or a shutdown.
    pub fn evaluate_until(
        &self,
        program: &Program,
        seed: u64,
        interp: &mut Interpreter,
        stop: &std::sync::atomic::AtomicBool,
    ) -> Result<Option<Evaluation>, TaskError> {
        use std::sync::atomic::Ordering::Relaxed;
        // Run thousands of times (modules x ticks x trials): compile it once
        // (folded, then flat code), unless the budget could stop it.
        let compiled = Compiled::within(program, interp.budget());
        let mut rest = RestState::default();
        let mut ticks = 0u64;
        let costs = (0..self.trials)
            .map(|k| {
                let mut trial = self.trial(k, trial_seed(seed, k))?;
                // A tick that leaves the world as it was moves nothing, so a world
                // is captured only after a tick without moves or falls (most
                // ticks of an evolved swarm move): rest is then seen one tick
                // late at most, and the copy is rarely made.
                let mut still = true;
                for _ in 0..self.ticks {
                    if stop.load(Relaxed) {
                        return Ok(f64::NAN);
                    }
                    if still {
                        trial.world.capture(&mut rest);
                    }
                    let report = match &compiled {
                        Some(code) => trial.world.step_compiled(code),
                        None => trial.world.step(program, interp),
                    };
                    ticks += 1;
                    if still && trial.world.rests_as(&rest) {
                        break;
                    }
                    still = report.moves == 0 && report.falls == 0;
                }
                Ok(trial.goal.cost(&trial.world))
            })
            .collect::<Result<Vec<f64>, TaskError>>()?;
        if stop.load(Relaxed) {
            return Ok(None);
        }
        let mean = costs.iter().sum::<f64>() / costs.len().max(1) as f64;
        Ok(Some(Evaluation { costs, mean, ticks }))
    }

    /// Which nodes of `program` any module evaluates in any of the evaluation's
    /// trials (one flag per node), with the evaluation's mean cost.
    pub fn coverage(
        &self,
        program: &Program,
        seed: u64,
        interp: &mut Interpreter,
    ) -> Result<(Vec<bool>, f64), TaskError> {
        let mut visited = vec![false; program.len()];
        let mut total = 0.0;
        for k in 0..self.trials {
            let mut trial = self.trial(k, trial_seed(seed, k))?;
            for _ in 0..self.ticks {
                trial.world.step_covered(program, interp, &mut visited);
            }
            total += trial.goal.cost(&trial.world);
        }
        Ok((visited, total / self.trials.max(1) as f64))
    }

    /// The most modules a trial can lay out, from the sizes alone.
    fn max_modules(&self) -> i64 {
        self.scene.max_modules()
    }

    /// Room to reserve for a trial's modules (the most it can lay out, within the limit).
    fn module_room(&self) -> usize {
        self.max_modules().clamp(0, crate::limits::MAX_MODULES as i64) as usize
    }

    /// Modules in a trial of this task (the same in every trial).
    pub fn modules(&self) -> usize {
        self.trial(0, 0).map(|t| t.world.modules.len()).unwrap_or(0)
    }

    /// Module-ticks one evaluation simulates (every trial), for throughput figures.
    pub fn module_ticks(&self) -> u64 {
        self.trials as u64 * self.ticks as u64 * self.modules() as u64
    }
}

/// Whether `cost` keeps the tasks' contract: finite and at least 0 (-0.0 included).
pub fn is_valid_cost(cost: f64) -> bool {
    cost.is_finite() && cost >= 0.0
}

/// Costs of one fitness evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    pub costs: Vec<f64>,
    pub mean: f64,
    /// Ticks simulated over all trials (fewer than trials x ticks when worlds came to rest).
    #[serde(default)]
    pub ticks: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A task of `scene` and `cost` (YAML flow text).
    fn task(scene: &str, cost: &str) -> Result<TaskSpec, String> {
        TaskSpec::from_yaml(&format!("name: t\nticks: 5\ntrials: 2\nscene: {scene}\ncost: {cost}\n"))
            .map_err(|e| e.to_string())
    }

    const BLOCK: &str = "{size: [6, 4, 3], bodies: [{block: {at: [0, 0, 0], size: [2, 2, 1]}}], objects: [{start: {in_wall: {axis: y}}}]}";

    #[test]
    fn a_negative_weight_is_refused_and_costs_keep_the_contract() {
        let e = task(BLOCK, "[{term: extra_pieces, weight: -1.0}]").unwrap_err();
        assert!(e.contains("cost term 0 (extra_pieces): weight must be between 0 and 1e6"), "{e}");
        // The last round's break_penalty of 1e308 made every cost infinite: no weight may.
        for w in ["1.0e308", ".inf", ".nan", "1000000.5"] {
            let e = task(BLOCK, &format!("[{{term: extra_pieces, weight: {w}}}]")).unwrap_err();
            assert!(e.contains("weight must be between 0 and 1e6"), "{w}: {e}");
        }
        let e = task(BLOCK, "[{term: centroid_short_of, axis: x, at: 1.0e300}]").unwrap_err();
        assert!(e.contains("`at` must be a coordinate within 65536"), "{e}");
        let many = format!("[{}]", vec!["{term: extra_pieces}"; 65].join(", "));
        assert!(task(BLOCK, &many).unwrap_err().contains("the cost has 65 terms; the limit is 64"));
        assert!(task(BLOCK, "[{term: extra_pieces, weight: 0.0}]").is_ok());
        assert!(is_valid_cost(0.0) && is_valid_cost(-0.0) && is_valid_cost(1e300));
        assert!(![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1e-300].into_iter().any(is_valid_cost));
    }

    /// Oversized tasks are refused from their sizes, before a trial is laid out.
    #[test]
    fn tasks_past_the_limits_are_refused_before_they_are_built() {
        let full = task(
            "{size: [65536, 1024, 1], bodies: [{block: {at: [0, 0, 0], size: [65536, 1024, 1]}}]}",
            "[{term: extra_pieces}]",
        )
        .unwrap_err();
        assert!(full.contains("larger than the limit of 16777216"), "{full}");
        let many = task(
            "{size: [1500, 1500, 4], bodies: [{slab: {at: [0, 0, 1], size: [1500, 1500, 1], hole_period: 0}}]}",
            "[{term: extra_pieces}]",
        )
        .unwrap_err();
        assert!(many.contains("up to 2250000 modules is more than the limit of 2097152"), "{many}");
    }

    #[test]
    fn scenes_that_cannot_be_laid_out_are_refused_by_name() {
        let cost = "[{term: extra_pieces}]";
        for (scene, says) in [
            (
                "{size: [4, 4, 2], bodies: [{block: {at: [0, 0, 0], size: [2, 2, 1]}}, {cells: [[1, 1, 0]]}]}",
                "body 1: cell [1, 1, 0] overlaps body 0",
            ),
            ("{size: [4, 4, 2], bodies: [{block: {at: [3, 0, 0], size: [2, 1, 1]}}]}", "body 0: cell [4, 0, 0] is outside the world [4, 4, 2]"),
            (
                "{size: [4, 4, 2], walls: [{cells: [[0, 0, 0]]}], bodies: [{cells: [[0, 0, 0]]}]}",
                "body 0: cell [0, 0, 0] overlaps a wall",
            ),
            ("{size: [4, 4, 2], bodies: []}", "no bodies"),
            ("{size: [4, 4, 2], bodies: [{block: {at: [0, 0, 0], size: [0, 1, 1]}}]}", "body 0: every size must be at least 1"),
            (
                "{size: [4, 4, 2], bodies: [{cells: [[0, 0, 0]]}], objects: [{start: {on_top_of: {body: 3}}}]}",
                "object 0: on_top_of body 3, but the scene has 1 bodies",
            ),
            (
                "{size: [4, 4, 2], bodies: [{cells: [[0, 0, 0]]}], objects: [{start: {at: [0, 0, 0]}}]}",
                "object 0: its cell [0, 0, 0] is not empty",
            ),
        ] {
            let e = task(scene, cost).unwrap_err();
            assert!(e.contains(says), "{scene}: {e}");
        }
        let e = task(BLOCK, "[{term: module_distance_to_object, object: 2}]").unwrap_err();
        assert!(e.contains("object 2, but the scene has 1 objects"), "{e}");
        let e = task(BLOCK, "[]").unwrap_err();
        assert!(e.contains("the cost has no terms (terms: module_distance_to_object,"), "{e}");
    }

    #[test]
    fn a_misspelt_field_or_term_says_where_and_what_would_do() {
        let e = task(BLOCK, "[{term: centroid_to_line, axis: x, at: 3}]").unwrap_err();
        assert!(e.contains("unknown variant `centroid_to_line`") && e.contains("centroid_short_of"), "{e}");
        assert!(e.contains("line 5 column"), "{e}");
        let e = task(
            "{size: [4, 4, 2], bodies: [{blok: {at: [0, 0, 0], size: [1, 1, 1]}}]}",
            "[{term: extra_pieces}]",
        )
        .unwrap_err();
        assert!(e.contains("blok") && e.contains("block") && e.contains("line 4"), "{e}");
        let e = task(BLOCK, "[{term: object_outside, region: {w: [1, 2]}}]").unwrap_err();
        assert!(e.contains("line 5"), "{e}");
    }

    #[test]
    fn every_term_reads_the_world_as_documented() {
        // A 2 x 2 x 1 block at the origin; the object in a wall.
        let t = task(
            BLOCK,
            "[{term: centroid_short_of, axis: x, at: 4.0}, {term: empty_target_cells, target: {block: {at: [0, 0, 0], size: [1, 1, 3]}}}, \
              {term: modules_outside_target, target: {block: {at: [0, 0, 0], size: [1, 1, 3]}}, weight: 0.5}, \
              {term: extra_pieces, weight: 2.0}, {term: object_in_region, region: {y: [null, -1]}}, \
              {term: modules_distance_to_target, target: {cells: [[0, 0, 0], [4, 1, 0]]}}]",
        )
        .unwrap();
        let trial = t.trial(0, 7).unwrap();
        let b = trial.goal.breakdown(&trial.world);
        let names: Vec<&str> = b.iter().map(|x| x.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "centroid_short_of",
                "empty_target_cells",
                "modules_outside_target",
                "extra_pieces",
                "object_in_region",
                "modules_distance_to_target"
            ]
        );
        // Centroid x 0.5: 3.5 short of x = 4; a column of 3 with one module: 2 empty;
        // 3 modules outside it, weighed 0.5; one piece, as it started.
        let values: Vec<f64> = b.iter().map(|x| x.1).collect();
        assert_eq!(&values[..4], &[3.5, 2.0, 1.5, 0.0]);
        let in_low_wall = trial.world.objects[0].cell[1] == -1;
        assert_eq!(b[4].1, if in_low_wall { 1.0 } else { 0.0 });
        // Modules at (0,0), (1,0), (0,1), (1,1): to the nearer of (0,0,0) and (4,1,0).
        assert_eq!(b[5].1, 0.0 + 1.0 + 1.0 + 2f64.sqrt());
        assert_eq!(trial.goal.cost(&trial.world), b.iter().map(|x| x.1).sum::<f64>());
    }

    #[test]
    fn a_term_named_twice_is_labelled_by_its_place() {
        let t = task(
            BLOCK,
            "[{term: extra_pieces}, {term: centroid_short_of, axis: x, at: 1}, {term: extra_pieces}]",
        )
        .unwrap();
        let trial = t.trial(0, 1).unwrap();
        assert_eq!(
            trial.goal.labels().collect::<Vec<_>>(),
            ["extra_pieces_0", "centroid_short_of", "extra_pieces_2"]
        );
        let snap = crate::Snapshot::with_goal(&trial.world, &trial.goal);
        assert_eq!(snap.terms.len(), 3);
        assert_eq!(snap.cost, Some(snap.terms.iter().map(|t| t.cost).sum()));
    }

    #[test]
    fn pictures_lay_out_towers_and_arches() {
        let t = task(
            "{size: [5, 1, 4], bodies: [{picture: {at: [1, 0, 0], rows: [\"###\", \"#.#\", \"#.#\"]}}]}",
            "[{term: extra_pieces}]",
        )
        .unwrap();
        let w = t.trial(0, 1).unwrap().world;
        let cells: Vec<Cell> = w.modules.iter().map(|m| m.cell).collect();
        assert_eq!(cells.len(), 7);
        assert!(cells.contains(&[2, 0, 2]) && !cells.contains(&[2, 0, 0]), "{cells:?}");
    }
}
