//! A GP run as a pure function of its settings and seed.
//!
//! Generation g: evaluate every individual on the same trial seeds (derived from
//! the run seed and g) in parallel, record statistics, then breed generation g+1
//! with a random stream derived from the run seed and g. Because both streams
//! derive from (seed, g), a run resumed from the checkpoint of any generation
//! continues exactly as the uninterrupted run would, on any number of threads.
//!
//! The winner is not simply the last generation's best: that one was chosen on
//! a handful of trials and is often a lucky draw. [`Run::select_winner`]
//! re-evaluates the last generation's best few (`finalists`) on fresh trials
//! (`selection_trials`, a seed no generation and no validation sees) and picks
//! the best of those.

use crate::config::GpConfig;
use crate::evaluate::{Batch, EvaluationError, Evaluator, OnThisHost};
use crate::operators::{better, Operators};
use crate::stats::{median, GenerationStats};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use telecube_program::{parse, ParseLimits, PrimitiveSet, Program};
use telecube_world::seeds::mix;
use telecube_world::{TaskError, TaskSpec};

/// Everything a run depends on, and who evaluates its programs (which its
/// result does not depend on).
pub struct Run<'a> {
    pub task: &'a TaskSpec,
    pub set: &'a PrimitiveSet,
    pub config: &'a GpConfig,
    pub seed: u64,
    pub evaluator: &'a dyn Evaluator,
}

/// Whether a run goes on ([`Driver`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Stop,
}

/// What a run loop does besides breeding ([`Run::drive`]): it is told of each
/// generation and of each start again, may stop the run, and makes the run's
/// result once the last generation is bred (selection, validation: whatever
/// costs the result needs, so that their withdrawal starts the run again too).
pub trait Driver {
    type Output;
    type Error: From<RunError>;
    /// Before each generation is bred: [`Flow::Stop`] stops the run (a
    /// shutdown, say). Goes on by default.
    fn before_generation(&mut self) -> Flow {
        Flow::Continue
    }
    /// A generation was bred and its costs stand.
    fn generation(&mut self, state: &State, stats: &GenerationStats) -> Result<Flow, Self::Error>;
    /// Costs were withdrawn (`withdrawals` times in all so far): the run
    /// starts again from `from`, the state it was driven from (generation 0,
    /// or the checkpoint it was resumed at). Goes on by default.
    fn started_again(&mut self, withdrawals: u64, from: &State) -> Result<Flow, Self::Error> {
        let _ = (withdrawals, from);
        Ok(Flow::Continue)
    }
    /// The run's result, from its last state.
    fn finish(&mut self, run: &Run<'_>, state: &State) -> Result<Self::Output, Self::Error>;
}

/// The state between generations: what a checkpoint holds.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// The generation `population` belongs to (not yet evaluated).
    pub generation: u32,
    pub population: Vec<Program>,
    pub history: Vec<GenerationStats>,
    /// The best individual of the last evaluated generation and its cost.
    pub best: Option<(Program, f64)>,
    /// The last evaluated generation's best distinct programs, best first, with
    /// their costs on that generation's trials: the candidates for the winner.
    pub finalists: Vec<(Program, f64)>,
}

/// The run's winner, picked among the finalists on fresh trials.
#[derive(Clone, Debug, PartialEq)]
pub struct Winner {
    pub program: Program,
    /// Its cost on the last generation's trials.
    pub generation_cost: f64,
    /// Its cost on the selection trials, which picked it.
    pub selection_cost: f64,
    /// Its place among the finalists by generation cost (0: the generation's best).
    pub rank: usize,
}

/// A state as written to disk: programs as text, which round-trips exactly.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Checkpoint {
    pub format: u32,
    pub seed: u64,
    pub task: String,
    pub primitives: String,
    /// Everything the run's result depends on but the generation count (which a
    /// resumed run may extend): task, GP settings and primitive set, as JSON.
    pub settings: String,
    pub generation: u32,
    pub population: Vec<String>,
    pub history: Vec<GenerationStats>,
    /// Costs that are not finite are written so they read back (`stats::any_f64`).
    #[serde(with = "crate::stats::any_f64::costed_option")]
    pub best: Option<(String, f64)>,
    /// Absent before format 3: such a checkpoint then fails the format check, with its reason.
    #[serde(default, with = "crate::stats::any_f64::costed")]
    pub finalists: Vec<(String, f64)>,
}

/// Why a run could not go on.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Task(#[from] TaskError),
    #[error("checkpoint does not match this run: {0}")]
    Mismatch(String),
    #[error("checkpoint program {index} does not parse: {message}")]
    BadProgram { index: usize, message: String },
    #[error("the run has no evaluated generation, so no winner")]
    NoWinner,
    #[error(transparent)]
    Evaluation(#[from] EvaluationError),
}

const CHECKPOINT_FORMAT: u32 = 3;

impl<'a> Run<'a> {
    /// A run evaluated on this host's cores.
    pub fn new(task: &'a TaskSpec, set: &'a PrimitiveSet, config: &'a GpConfig, seed: u64) -> Run<'a> {
        Run { task, set, config, seed, evaluator: &OnThisHost }
    }

    /// The same run, its programs evaluated by `evaluator`.
    pub fn evaluated_by(self, evaluator: &'a dyn Evaluator) -> Run<'a> {
        Run { evaluator, ..self }
    }

    /// Mean costs of `programs` on `task`'s trials of `seed`, by the run's
    /// evaluator, the best `confirm` of them confirmed (see [`Batch::confirm`]).
    fn costs(
        &self,
        task: &TaskSpec,
        seed: u64,
        programs: &[Program],
        confirm: usize,
    ) -> Result<Vec<f64>, RunError> {
        let batch = Batch { task, set: self.set, budget: self.config.budget, seed, programs, confirm };
        Ok(self.evaluator.costs(&batch)?)
    }

    /// How many times the evaluator has withdrawn costs so far.
    pub fn withdrawals(&self) -> u64 {
        self.evaluator.withdrawals()
    }

    /// When costs were withdrawn since `seen` (the run may have used them),
    /// starts `state` again from `from` and says so; the evaluator's memo
    /// answers every other cost at once, so the run comes again to where it
    /// was at the cost of the withdrawn evaluations only, and its result is
    /// the one the true costs give. `from` is where this process began the
    /// run: the costs before it (a resumed checkpoint's) were never this
    /// evaluator's to withdraw.
    fn start_again_if_withdrawn(&self, state: &mut State, from: &State, seen: &mut u64) -> bool {
        let now = self.evaluator.withdrawals();
        if now == *seen {
            return false;
        }
        *seen = now;
        *state = from.clone();
        true
    }

    fn trials(&self) -> TaskSpec {
        let mut t = self.task.clone();
        if let Some(k) = self.config.trials {
            t.trials = k;
        }
        t
    }

    /// Generation 0, not yet evaluated.
    pub fn initial(&self) -> State {
        let ops = Operators::new(self.set, self.config);
        let mut rng = Pcg64Mcg::seed_from_u64(mix(self.seed, 0x696e_6974));
        State {
            generation: 0,
            population: ops.initial_population(&mut rng),
            history: Vec::new(),
            best: None,
            finalists: Vec::new(),
        }
    }

    /// The evaluation seed every individual of generation `g` shares.
    pub fn evaluation_seed(&self, g: u32) -> u64 {
        mix(self.seed, 0x6576_616c_0000_0000 | g as u64)
    }

    /// Mean cost of each program on the trials of generation `g`.
    pub fn evaluate(&self, population: &[Program], g: u32) -> Result<Vec<f64>, RunError> {
        Ok(self.evaluate_distinct(population, g)?.0)
    }

    /// Like [`Run::evaluate`], each distinct program evaluated once: every
    /// individual of a generation faces the same trials, so equal programs
    /// (equal nodes, constants compared by their bits) have equal costs.
    /// Also answers how many evaluations that saved (cache hits).
    fn evaluate_distinct(&self, population: &[Program], g: u32) -> Result<(Vec<f64>, u64), RunError> {
        let mut first_of: std::collections::HashMap<Vec<u64>, usize> = std::collections::HashMap::new();
        let mut distinct: Vec<Program> = Vec::new();
        let slots: Vec<usize> = population
            .iter()
            .map(|p| {
                *first_of.entry(canonical_key(p)).or_insert_with(|| {
                    distinct.push(p.clone());
                    distinct.len() - 1
                })
            })
            .collect();
        let costs =
            self.costs(&self.trials(), self.evaluation_seed(g), &distinct, self.config.finalists.max(1))?;
        let hits = (population.len() - distinct.len()) as u64;
        Ok((slots.iter().map(|&k| costs[k]).collect(), hits))
    }

    /// Whether the run has done all its generations.
    pub fn finished(&self, state: &State) -> bool {
        state.generation >= self.config.generations
    }

    /// Evaluates the current generation, records its statistics and breeds the next.
    pub fn step(&self, state: &mut State) -> Result<GenerationStats, RunError> {
        let started = Instant::now();
        let g = state.generation;
        let (costs, cache_hits) = self.evaluate_distinct(&state.population, g)?;
        let seconds = started.elapsed().as_secs_f64();
        let sizes: Vec<usize> = state.population.iter().map(|p| p.visible_size()).collect();
        let best = (0..costs.len())
            .reduce(|a, b| {
                if better(self.config.parsimony, (costs[b], sizes[b]), (costs[a], sizes[a])) {
                    b
                } else {
                    a
                }
            })
            .expect("population is never empty");
        let task = self.trials();
        let evaluations = costs.len() as u64 - cache_hits;
        let module_ticks = evaluations * task.module_ticks();
        let stats = GenerationStats {
            generation: g,
            best: costs[best],
            mean: costs.iter().sum::<f64>() / costs.len() as f64,
            median: median(&costs),
            worst: costs.iter().cloned().fold(f64::MIN, f64::max),
            best_size: sizes[best],
            best_depth: state.population[best].depth(),
            mean_size: sizes.iter().sum::<usize>() as f64 / sizes.len() as f64,
            diversity: evaluations as f64 / costs.len() as f64,
            cache_hits,
            evaluations_per_second: evaluations as f64 / seconds.max(1e-9),
            module_ticks_per_second: module_ticks as f64 / seconds.max(1e-9),
            seconds,
        };
        state.best = Some((state.population[best].clone(), costs[best]));
        state.history.push(stats.clone());
        let order = ranking(&costs, &sizes);
        state.finalists = self.finalists(&state.population, &costs, &order);
        // Breeding even after the last generation keeps a finished run extendable:
        // resuming it with more generations continues exactly as a longer run would.
        state.population = self.breed(&state.population, &costs, &sizes, &order, g);
        state.generation = g + 1;
        Ok(stats)
    }

    /// The best `finalists` distinct programs of a generation, in `order`.
    fn finalists(&self, population: &[Program], costs: &[f64], order: &[usize]) -> Vec<(Program, f64)> {
        let mut seen = std::collections::HashSet::new();
        order
            .iter()
            .filter(|&&i| seen.insert(population[i].to_string()))
            .take(self.config.finalists)
            .map(|&i| (population[i].clone(), costs[i]))
            .collect()
    }

    /// Generation g+1 from generation g: elites, then offspring by the configured rates.
    fn breed(
        &self,
        population: &[Program],
        costs: &[f64],
        sizes: &[usize],
        order: &[usize],
        g: u32,
    ) -> Vec<Program> {
        let ops = Operators::new(self.set, self.config);
        let c = self.config;
        let mut rng = Pcg64Mcg::seed_from_u64(mix(self.seed, 0x6272_6565_6400_0000 | g as u64));
        let mut next: Vec<Program> = order.iter().take(c.elitism).map(|&i| population[i].clone()).collect();
        while next.len() < c.population {
            let r: f64 = rng.random();
            let parent = &population[ops.tournament(&mut rng, costs, sizes)];
            let child = if r < c.crossover_rate {
                let other = &population[ops.tournament(&mut rng, costs, sizes)];
                ops.crossover(&mut rng, parent, other)
            } else if r < c.crossover_rate + c.subtree_mutation_rate {
                ops.subtree_mutation(&mut rng, parent)
            } else if r < c.crossover_rate + c.subtree_mutation_rate + c.point_mutation_rate {
                ops.point_mutation(&mut rng, parent)
            } else {
                parent.clone()
            };
            next.push(child);
        }
        next
    }

    /// Runs every remaining generation, calling `each` after each one.
    /// Starts again from `state` as given when costs are withdrawn meanwhile.
    pub fn run_to_end(
        &self,
        state: &mut State,
        each: impl FnMut(&State, &GenerationStats),
    ) -> Result<(), RunError> {
        struct Each<F>(F);
        impl<F: FnMut(&State, &GenerationStats)> Driver for Each<F> {
            type Output = ();
            type Error = RunError;
            fn generation(&mut self, state: &State, stats: &GenerationStats) -> Result<Flow, RunError> {
                (self.0)(state, stats);
                Ok(Flow::Continue)
            }
            fn finish(&mut self, _: &Run<'_>, _: &State) -> Result<(), RunError> {
                Ok(())
            }
        }
        self.drive(state, &mut Each(each)).map(|_| ())
    }

    /// Runs every remaining generation and then `driver`'s finish (the
    /// selection and validation of its winner), telling `driver` of each
    /// generation; the result is `driver`'s finish, or none if `driver`
    /// stopped the run.
    ///
    /// When the evaluator withdraws costs meanwhile (it was found to answer
    /// wrong ones, and the run may have used them), `state` starts again from
    /// what it was when given (generation 0, or a resumed checkpoint) and
    /// `driver` is told so: its memo answers every other cost
    /// at once, so the run comes back to where it was at the cost of the
    /// withdrawn evaluations only, and its result is the one true costs give.
    /// Nothing the run's costs decide (a generation told of, the finish) is
    /// handed on once a withdrawal is seen: the withdrawals are looked at
    /// after each generation and after the finish. (What was handed on before
    /// the withdrawal came, gp_node's published generations say, stands: the
    /// driver is told the run starts again.)
    pub fn drive<D: Driver>(&self, state: &mut State, driver: &mut D) -> Result<Option<D::Output>, D::Error> {
        let mut seen = self.withdrawals();
        let from = state.clone();
        loop {
            while !self.finished(state) {
                if driver.before_generation() == Flow::Stop {
                    return Ok(None);
                }
                let stats = self.step(state)?;
                if self.start_again_if_withdrawn(state, &from, &mut seen) {
                    if driver.started_again(seen, &from)? == Flow::Stop {
                        return Ok(None);
                    }
                    continue;
                }
                if driver.generation(state, &stats)? == Flow::Stop {
                    return Ok(None);
                }
            }
            let output = driver.finish(self, state)?;
            if !self.start_again_if_withdrawn(state, &from, &mut seen) {
                return Ok(Some(output));
            }
            if driver.started_again(seen, &from)? == Flow::Stop {
                return Ok(None);
            }
        }
    }

    /// The seed of the trials the finalists are re-evaluated on.
    pub fn selection_seed(&self) -> u64 {
        mix(self.seed, 0x7365_6c65_6374)
    }

    /// The winner: the finalist with the lowest cost on `selection_trials` fresh
    /// trials (ties: the better one in the last generation).
    pub fn select_winner(&self, state: &State) -> Result<Winner, RunError> {
        let mut task = self.task.clone();
        task.trials = self.config.selection_trials.max(1);
        let finalists: Vec<Program> = state.finalists.iter().map(|(p, _)| p.clone()).collect();
        let costs = self.costs(&task, self.selection_seed(), &finalists, usize::MAX)?;
        let rank = (0..costs.len())
            .reduce(|a, b| if costs[b] < costs[a] { b } else { a })
            .ok_or(RunError::NoWinner)?;
        let (program, generation_cost) = state.finalists[rank].clone();
        Ok(Winner { program, generation_cost, selection_cost: costs[rank], rank })
    }

    /// What every run's end does: the winner ([`Run::select_winner`]) and its
    /// cost on `trials` validation trials of `seed` ([`Run::validate`]).
    pub fn select_and_validate(
        &self,
        state: &State,
        trials: u32,
        seed: u64,
    ) -> Result<(Winner, f64), RunError> {
        let winner = self.select_winner(state)?;
        let validation = self.validate(&winner.program, trials, seed)?;
        Ok((winner, validation))
    }

    /// The seed of this run's validation trials, which no generation sees.
    pub fn validation_seed(&self) -> u64 {
        mix(self.seed, 0x7661_6c69_6461_7465)
    }

    /// Cost of `program` on `trials` trials of evaluation seed `seed` (see
    /// [`Run::validation_seed`]; experiments pass one seed for all their runs).
    pub fn validate(&self, program: &Program, trials: u32, seed: u64) -> Result<f64, RunError> {
        let mut task = self.task.clone();
        task.trials = trials.max(1);
        Ok(self.costs(&task, seed, std::slice::from_ref(program), 1)?[0])
    }

    /// The run's settings but the generation count, as compared on resume.
    fn settings(&self) -> String {
        let mut gp = self.config.clone();
        gp.generations = 0;
        serde_json::json!({ "task": self.task, "gp": gp, "primitives": self.set.to_file() }).to_string()
    }

    pub fn checkpoint(&self, state: &State) -> Checkpoint {
        Checkpoint {
            format: CHECKPOINT_FORMAT,
            seed: self.seed,
            task: self.task.name.clone(),
            primitives: self.set.name.clone(),
            settings: self.settings(),
            generation: state.generation,
            population: state.population.iter().map(|p| p.to_string()).collect(),
            history: state.history.clone(),
            best: state.best.as_ref().map(|(p, c)| (p.to_string(), *c)),
            finalists: state.finalists.iter().map(|(p, c)| (p.to_string(), *c)).collect(),
        }
    }

    /// The state a checkpoint describes, checked against this run.
    pub fn restore(&self, cp: &Checkpoint) -> Result<State, RunError> {
        if cp.format != CHECKPOINT_FORMAT {
            return Err(RunError::Mismatch(format!("format {} (expected {CHECKPOINT_FORMAT})", cp.format)));
        }
        if cp.seed != self.seed || cp.task != self.task.name || cp.primitives != self.set.name {
            return Err(RunError::Mismatch(format!(
                "it is seed {} / task \"{}\" / primitives \"{}\", this run is seed {} / \"{}\" / \"{}\"",
                cp.seed, cp.task, cp.primitives, self.seed, self.task.name, self.set.name
            )));
        }
        if cp.settings != self.settings() {
            return Err(RunError::Mismatch(
                "the task, GP settings or primitive set changed since it was written (only --generations may change)"
                    .into(),
            ));
        }
        // A checkpoint of generation g holds the statistics of g generations.
        if cp.history.len() != cp.generation as usize
            || cp.history.iter().enumerate().any(|(g, s)| s.generation as usize != g)
        {
            return Err(RunError::Mismatch(format!(
                "it claims generation {} but holds the statistics of {} generations",
                cp.generation,
                cp.history.len()
            )));
        }
        if cp.population.len() != self.config.population {
            return Err(RunError::Mismatch(format!(
                "it holds {} programs, the population is {}",
                cp.population.len(),
                self.config.population
            )));
        }
        let limits = ParseLimits {
            max_nodes: self.config.max_nodes.max(ParseLimits::TOOLS.max_nodes),
            ..ParseLimits::TOOLS
        };
        let parse_one = |index: usize, text: &str| {
            parse(text, self.set, limits).map_err(|e| RunError::BadProgram { index, message: e.to_string() })
        };
        let population =
            cp.population.iter().enumerate().map(|(i, t)| parse_one(i, t)).collect::<Result<_, _>>()?;
        let best = match &cp.best {
            Some((t, c)) => Some((parse_one(usize::MAX, t)?, *c)),
            None => None,
        };
        let finalists = cp
            .finalists
            .iter()
            .enumerate()
            .map(|(i, (t, c))| Ok((parse_one(i, t)?, *c)))
            .collect::<Result<_, RunError>>()?;
        Ok(State { generation: cp.generation, population, history: cp.history.clone(), best, finalists })
    }
}

/// A program's nodes as words (operation, arity, macro and subtree length;
/// the constant's bits): equal keys are equal trees to evaluate (a macro's
/// body follows it inline, so it is compared too), and 0.0 differs from -0.0.
fn canonical_key(p: &Program) -> Vec<u64> {
    p.nodes()
        .iter()
        .flat_map(|n| {
            let shape =
                n.op as u64 | (n.arity as u64) << 8 | (n.macro_id as u64) << 16 | (n.len as u64) << 32;
            [shape, n.value.to_bits()]
        })
        .collect()
}

/// Indices of a generation from best to worst: cost, then size, then index.
fn ranking(costs: &[f64], sizes: &[usize]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]).then(sizes[a].cmp(&sizes[b])).then(a.cmp(&b)));
    order
}
