//! The paper's tasks as data: how a trial's world is laid out from a seed, and
//! what it costs at the end. A fitness evaluation averages K trials whose seeds
//! derive from the evaluation seed.
//!
//! - **tunnel**: a walled `size` world; a `block` of modules in the corner at the
//!   origin; an object embedded at a random cell of one of the two long walls
//!   (y = -1 or y = size.y). Cost: sum over modules of the Euclidean distance
//!   from the module's cell to the object's cell.
//! - **filter**: a porous slab of modules (`layers` thick, spanning the world's
//!   `width` x `depth`) held `gap` cells above the floor; an object rests on top
//!   above a module. Even trials carry a value above 0.5 (accept: it must leave
//!   through the bottom, z < gap), odd trials a value below (reject: it must stay
//!   on top, z >= gap + layers). Cost: cells from the goal region plus
//!   `break_penalty` per extra piece the membrane has broken into.
//! - **sort**: the same membrane; every object must be accepted and end at the
//!   +X end (value above 0.5) or the -X end (below). Cost: |x - goal x| plus 1 if
//!   still on top, plus the break penalty.
//!
//! Every cost is finite and at least 0 ([`is_valid_cost`]): distances and
//! counts are, and a task file's `break_penalty` must be. An evaluator's
//! answer is checked against this contract before it counts.

use crate::controller::Physics;
use crate::lattice::{distance, Cell};
use crate::seeds::{mix, trial_seed};
use crate::world::{RestState, TickReport, World, WorldError};
use rand::{Rng, SeedableRng};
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
    pub task: TaskKind,
}

/// The layout and cost of a task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TaskKind {
    Tunnel { size: [i32; 3], block: [i32; 3] },
    Filter(Membrane),
    Sort(Membrane),
}

/// A porous membrane between the floor and open space above.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Membrane {
    /// Cells along X.
    pub width: i32,
    /// Cells along Y.
    pub depth: i32,
    /// Module layers.
    pub layers: i32,
    /// Empty cells between the floor and the membrane's bottom layer.
    pub gap: i32,
    /// Empty cells above the membrane's top layer.
    pub headroom: i32,
    /// Cell (x, y, layer) is a hole when (x + y + layer) % hole_period == 0; 0 for none.
    pub hole_period: i32,
    /// Cost per extra piece the membrane breaks into.
    pub break_penalty: f64,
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

/// What a trial must achieve, fixed when it is laid out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Goal {
    /// Every module as close as possible to the object.
    Gather { object: Cell },
    /// The object below `bottom_z` when accepted, else at or above `top_z`.
    Filter { accept: bool, bottom_z: i32, top_z: i32, pieces: usize, penalty: f64 },
    /// The object at `goal_x`, no longer on top.
    Sort { goal_x: i32, top_z: i32, pieces: usize, penalty: f64 },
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
        let bad = |m: &str| Err(TaskError::Invalid { name: self.name.clone(), problem: m.to_string() });
        if self.trials == 0 {
            return bad("trials must be at least 1");
        }
        match &self.task {
            TaskKind::Tunnel { size, block } => {
                if size.iter().any(|&s| s < 1) || (0..3).any(|i| block[i] < 1 || block[i] > size[i]) {
                    return bad("the block must fit inside the world (every size at least 1)");
                }
                let cells = size.iter().map(|&s| i64::from(s)).product::<i64>();
                if size.iter().any(|&s| s > crate::limits::MAX_SIDE) || cells > crate::limits::MAX_CELLS {
                    return bad(&format!(
                        "a world of {cells} cells is larger than the limit of {} (sides at most {})",
                        crate::limits::MAX_CELLS,
                        crate::limits::MAX_SIDE
                    ));
                }
            }
            TaskKind::Filter(m) | TaskKind::Sort(m) => {
                if [m.width, m.depth, m.layers, m.gap, m.headroom, m.hole_period].iter().any(|&v| v > 65_536)
                {
                    return bad("membrane sizes must be at most 65536");
                }
                if m.width < 2
                    || m.depth < 1
                    || m.layers < 1
                    || m.gap < 1
                    || m.headroom < 1
                    || m.hole_period < 0
                {
                    return bad(
                        "a membrane needs width >= 2, depth, layers, gap and headroom >= 1, hole_period >= 0",
                    );
                }
                if !m.break_penalty.is_finite() || m.break_penalty < 0.0 {
                    return bad("break_penalty must be finite and at least 0 (no cost is below 0)");
                }
            }
        }
        // Checked before a trial is laid out, so an oversized task costs nothing.
        let modules = self.max_modules();
        if modules > crate::limits::MAX_MODULES as i64 {
            return bad(&format!(
                "up to {modules} modules is more than the limit of {}",
                crate::limits::MAX_MODULES
            ));
        }
        // Building one trial checks the physics and the world size.
        self.trial(0, 0).map(|_| ())
    }

    /// Lays out trial `k` from its own seed.
    pub fn trial(&self, k: u32, seed: u64) -> Result<Trial, TaskError> {
        let mut rng = Pcg64Mcg::seed_from_u64(mix(seed, 0x6c61_796f_7574));
        match &self.task {
            TaskKind::Tunnel { size, block } => {
                let mut world = World::new(*size, self.physics)?;
                world.reserve_modules(self.module_room());
                for z in 0..block[2] {
                    for y in 0..block[1] {
                        for x in 0..block[0] {
                            world.add_module([x, y, z], seed)?;
                        }
                    }
                }
                let x = rng.random_range(0..size[0]);
                let z = rng.random_range(0..size[2]);
                let y = if rng.random_bool(0.5) { -1 } else { size[1] };
                world.add_object([x, y, z], 1.0, true)?;
                Ok(Trial { world, goal: Goal::Gather { object: [x, y, z] } })
            }
            TaskKind::Filter(m) | TaskKind::Sort(m) => {
                let (mut world, object_cell) =
                    membrane_world(m, &self.physics, seed, &mut rng, self.module_room())?;
                let accept = k.is_multiple_of(2);
                let u: f64 = rng.random();
                let value = if accept { 1.0 - 0.5 * u } else { 0.5 * u };
                world.add_object(object_cell, value, false)?;
                let pieces = world.components();
                let top_z = m.gap + m.layers;
                let goal = match self.task {
                    TaskKind::Filter(_) => {
                        Goal::Filter { accept, bottom_z: m.gap, top_z, pieces, penalty: m.break_penalty }
                    }
                    _ => Goal::Sort {
                        goal_x: if value > 0.5 { m.width - 1 } else { 0 },
                        top_z,
                        pieces,
                        penalty: m.break_penalty,
                    },
                };
                Ok(Trial { world, goal })
            }
        }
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

    /// Modules in a trial of this task (the same in every trial).
    /// The most modules a trial can lay out, from the sizes alone.
    fn max_modules(&self) -> i64 {
        match &self.task {
            TaskKind::Tunnel { block, .. } => block.iter().map(|&b| i64::from(b)).product(),
            TaskKind::Filter(m) | TaskKind::Sort(m) => {
                i64::from(m.width) * i64::from(m.depth) * i64::from(m.layers)
            }
        }
    }

    /// Room to reserve for a trial's modules (the most it can lay out, within the limit).
    fn module_room(&self) -> usize {
        self.max_modules().clamp(0, crate::limits::MAX_MODULES as i64) as usize
    }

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

impl Goal {
    /// The cost of a world against this goal (lower is better, 0 is perfect for membranes).
    pub fn cost(&self, world: &World) -> f64 {
        let object = world.objects.first().map(|o| o.cell).unwrap_or([0, 0, 0]);
        let broken = |pieces: usize, penalty: f64| penalty * world.components().saturating_sub(pieces) as f64;
        match *self {
            Goal::Gather { object } => world.modules.iter().map(|m| distance(m.cell, object)).sum(),
            Goal::Filter { accept, bottom_z, top_z, pieces, penalty } => {
                let off = if accept { object[2] - (bottom_z - 1) } else { top_z - object[2] };
                off.max(0) as f64 + broken(pieces, penalty)
            }
            Goal::Sort { goal_x, top_z, pieces, penalty } => {
                let on_top = if object[2] >= top_z { 1.0 } else { 0.0 };
                (object[0] - goal_x).abs() as f64 + on_top + broken(pieces, penalty)
            }
        }
    }
}

/// The membrane's modules (`room` reserved for them) and the cell the object starts in.
fn membrane_world(
    m: &Membrane,
    physics: &Physics,
    seed: u64,
    rng: &mut Pcg64Mcg,
    room: usize,
) -> Result<(World, Cell), TaskError> {
    let height = m.gap + m.layers + m.headroom;
    let mut world = World::new([m.width, m.depth, height], *physics)?;
    world.reserve_modules(room);
    let hole = |x: i32, y: i32, layer: i32| m.hole_period > 0 && (x + y + layer) % m.hole_period == 0;
    for layer in 0..m.layers {
        for y in 0..m.depth {
            for x in 0..m.width {
                if !hole(x, y, layer) {
                    world.add_module([x, y, m.gap + layer], seed)?;
                }
            }
        }
    }
    // The object rests on a module of the top layer, away from the walls if possible.
    let top = m.layers - 1;
    let inner = |lo: i32, hi: i32| if hi - lo > 2 { (lo + 1, hi - 1) } else { (lo, hi) };
    let (x0, x1) = inner(0, m.width);
    let (y0, y1) = inner(0, m.depth);
    let columns: Vec<(i32, i32)> =
        (y0..y1).flat_map(|y| (x0..x1).map(move |x| (x, y))).filter(|&(x, y)| !hole(x, y, top)).collect();
    if columns.is_empty() {
        return Err(TaskError::Invalid {
            name: String::new(),
            problem: "the membrane's top layer has no module to rest an object on".into(),
        });
    }
    let (x, y) = columns[rng.random_range(0..columns.len())];
    Ok((world, [x, y, m.gap + m.layers]))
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
