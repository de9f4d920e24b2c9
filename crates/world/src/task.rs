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
    #[error("not a valid task file: {0}")]
    Yaml(#[from] serde_yaml_ng::Error),
    /// The task `name` (from the file; empty when not known) cannot be laid
    /// out: `problem` says why.
    #[error("{}", invalid_text(.name, .problem))]
    Invalid { name: String, problem: String },
    #[error(transparent)]
    World(#[from] WorldError),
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
        for (i, t) in self.cost.iter().enumerate() {
            if let Err(problem) = t.check(i, self.scene.objects.len()) {
                return bad(problem);
            }
        }
        // Laying out one trial checks the physics, walls, bodies and objects.
        self.trial(0, 0).map(|_| ())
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
        let mean = costs.iter().sum::<f64>() / costs.len().max(1) as f64;
        Ok(Evaluation { costs, mean, ticks })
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

    #[test]
    fn a_negative_break_penalty_is_refused_and_costs_keep_the_contract() {
        let membrane = |penalty: &str| {
            format!("name: m\nticks: 5\ntrials: 1\ntask: {{kind: filter, width: 4, depth: 4, layers: 1, gap: 1, headroom: 2, hole_period: 0, break_penalty: {penalty}}}\n")
        };
        let e = TaskSpec::from_yaml(&membrane("-1.0")).unwrap_err().to_string();
        assert!(e.contains("at least 0"), "{e}");
        assert!(TaskSpec::from_yaml(&membrane("0.0")).is_ok());
        assert!(is_valid_cost(0.0) && is_valid_cost(-0.0) && is_valid_cost(1e300));
        assert!(![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1e-300].into_iter().any(is_valid_cost));
    }

    /// Oversized tasks are refused from their sizes, before a trial is laid out.
    #[test]
    fn tasks_past_the_limits_are_refused_before_they_are_built() {
        let refused = |yaml: &str| TaskSpec::from_yaml(yaml).unwrap_err().to_string();
        let full = "name: big\nticks: 5\ntrials: 1\ntask: {kind: tunnel, size: [65536, 1024, 1], block: [65536, 1024, 1]}\n";
        assert!(refused(full).contains("larger than the limit of 16777216"), "{}", refused(full));
        let membrane = "name: m\nticks: 5\ntrials: 1\ntask: {kind: filter, width: 1500, depth: 1500, layers: 1, gap: 1, headroom: 1, hole_period: 0, break_penalty: 1.0}\n";
        assert!(
            refused(membrane).contains("up to 2250000 modules is more than the limit of 2097152"),
            "{}",
            refused(membrane)
        );
    }
}
