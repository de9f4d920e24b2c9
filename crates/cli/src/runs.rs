//! One GP run on disk: its directory, atomic checkpoints, statistics files,
//! the winner and its fitness plot. Shared by `evolve` and `experiment`.
//!
//! A run directory holds:
//! - `run.json`: what the run is (task, primitive set, GP settings, seed);
//! - `checkpoint.json`: the state after the last finished generation (atomic);
//! - `stats.jsonl`, `stats.csv`: one record per generation;
//! - `best.sexp`: the winner (the last generation's finalist that did best on
//!   fresh selection trials) with its costs;
//! - `fitness.png`, `fitness.svg`: best, median and mean cost per generation.

use crate::outputs::write_in_run;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use telecube_evolve::stats::any_f64;
use telecube_evolve::{Checkpoint, Driver, Flow, GenerationStats, GpConfig, Run, State};
use telecube_program::PrimitiveSet;
use telecube_render::plot::{line_plot, Series};
use telecube_world::TaskSpec;

/// What `run.json` records.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunInfo {
    pub task_file: String,
    pub primitives_file: String,
    pub seed: u64,
    pub task: TaskSpec,
    pub gp: GpConfig,
    pub primitives: telecube_program::PrimitiveSetFile,
}

/// The winner of a finished run, beside the last generation's best. Fields
/// after `validation` default, so runs written before re-evaluation still load;
/// costs that are not finite are written so they read back (`any_f64`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Outcome {
    pub program: String,
    /// Cost on the last generation's trials.
    #[serde(with = "any_f64")]
    pub cost: f64,
    /// Cost on the selection trials that picked it among the finalists.
    #[serde(default, with = "any_f64")]
    pub selection: f64,
    /// Its place among the finalists (0: it was also the generation's best).
    #[serde(default)]
    pub rank: usize,
    /// Cost on fresh validation trials.
    #[serde(with = "any_f64")]
    pub validation: f64,
    /// The last generation's best, its cost there and on the validation trials:
    /// what the winner would have been without re-evaluation.
    #[serde(default)]
    pub generation_best: String,
    #[serde(default, with = "any_f64")]
    pub generation_best_cost: f64,
    #[serde(default, with = "any_f64")]
    pub generation_best_validation: f64,
    pub generations: u32,
}

impl Outcome {
    /// The winner as a program of `set` (the run's own set, which its text was printed from).
    pub fn winner(&self, set: &PrimitiveSet) -> Result<telecube_program::Program> {
        telecube_program::parse(&self.program, set, telecube_program::ParseLimits::TOOLS)
            .map_err(|e| anyhow::anyhow!("the winner {:?} does not parse: {e}", self.program))
    }
}

/// Everything a run needs, loaded and checked.
pub struct RunSetup {
    pub dir: PathBuf,
    pub task: TaskSpec,
    pub set: PrimitiveSet,
    pub gp: GpConfig,
    pub seed: u64,
    pub task_file: String,
    pub primitives_file: String,
    /// Who evaluates (none: this host's cores); the result does not depend on it.
    pub evaluator: Option<std::sync::Arc<dyn telecube_evolve::Evaluator + Send + Sync>>,
}

impl RunSetup {
    pub fn run(&self) -> Run<'_> {
        let run = Run::new(&self.task, &self.set, &self.gp, self.seed);
        match &self.evaluator {
            Some(e) => run.evaluated_by(e.as_ref()),
            None => run,
        }
    }

    fn checkpoint_path(&self) -> PathBuf {
        self.dir.join("checkpoint.json")
    }

    /// The state to start from: a fresh generation 0, or the checkpoint when resuming.
    pub fn start(&self, resume: bool) -> Result<State> {
        std::fs::create_dir_all(&self.dir)
            .with_context(|| format!("cannot create {}", self.dir.display()))?;
        let cp_path = self.checkpoint_path();
        let run = self.run();
        let info = RunInfo {
            task_file: self.task_file.clone(),
            primitives_file: self.primitives_file.clone(),
            seed: self.seed,
            task: self.task.clone(),
            gp: self.gp.clone(),
            primitives: self.set.to_file(),
        };
        let info_text = serde_json::to_string_pretty(&info)?;
        let info_path = self.dir.join("run.json");
        if resume && !cp_path.exists() && info_path.exists() {
            // Killed after run.json but before its first generation was saved: nothing
            // to lose, so this very run starts again. Anything else is refused.
            let results = ["stats.jsonl", "stats.csv", "outcome.json", "best.sexp"];
            let started_only = !results.iter().any(|f| self.dir.join(f).exists())
                && std::fs::read_to_string(&info_path).is_ok_and(|t| t == info_text);
            if !started_only {
                bail!(
                    "{} holds a run but no checkpoint.json to resume it from: remove the directory to start afresh, or choose another --out",
                    self.dir.display()
                );
            }
        }
        if cp_path.exists() {
            if !resume {
                bail!(
                    "{} already holds a run: pass --resume to continue it, or choose another --out",
                    self.dir.display()
                );
            }
            let text = std::fs::read_to_string(&cp_path)
                .with_context(|| format!("cannot read {}", cp_path.display()))?;
            let cp: Checkpoint = serde_json::from_str(&text)
                .with_context(|| format!("{} is not a checkpoint", cp_path.display()))?;
            let state = run.restore(&cp).with_context(|| cp_path.display().to_string())?;
            // Fewer generations than the run has would return the longer run's result as if it were theirs.
            if state.generation > self.gp.generations {
                bail!(
                    "{} holds a run of {} generations, more than the {} asked for: a run cannot be shortened (ask for {} or more, or choose another --out)",
                    self.dir.display(),
                    state.generation,
                    self.gp.generations,
                    state.generation
                );
            }
            return Ok(state);
        }
        write_in_run(&info_path, &info_text)?;
        Ok(run.initial())
    }

    /// After a generation: checkpoint first, then the statistics files.
    pub fn save(&self, state: &State) -> Result<()> {
        let run = self.run();
        let checkpoint = telecube_files::to_json(&run.checkpoint(state), "the checkpoint")?;
        write_in_run(&self.checkpoint_path(), &checkpoint)?;
        write_stats(&self.dir, &state.history)
    }

    /// Runs every generation left, saving each (`each` is told of it), then
    /// validates the winner and writes the outcome. Costs an evaluator gave
    /// that are withdrawn meanwhile (it was found to answer wrong ones) start
    /// the run again from where this call began it (generation 1, or the
    /// checkpoint it resumed), before anything of it is written as final
    /// ([`Run::drive`]).
    pub fn run_to_end(
        &self,
        state: &mut State,
        validation_seed: u64,
        each: impl FnMut(&State, &GenerationStats),
    ) -> Result<Outcome> {
        let run = self.run();
        let mut driver = Saving { setup: self, validation_seed, each };
        let Some(finish) = run.drive(state, &mut driver)? else { bail!("the run stopped before its end") };
        self.write_outcome(state, finish)
    }

    /// Writes best.sexp, outcome.json and the fitness plot of a finished run.
    fn write_outcome(&self, state: &State, finish: Finish) -> Result<Outcome> {
        let Finish { winner, validation, generation_best, generation_best_cost, generation_best_validation } =
            finish;
        let outcome = Outcome {
            program: winner.program.to_string(),
            cost: winner.generation_cost,
            selection: winner.selection_cost,
            rank: winner.rank,
            validation,
            generation_best: generation_best.to_string(),
            generation_best_cost,
            generation_best_validation,
            generations: state.generation,
        };
        let text = format!(
            "; winner of {} generations, task \"{}\", primitives \"{}\", seed {}\n; finalist {} of {}: cost {:.3} on the last generation's trials, {:.3} on {} selection trials, {:.3} on {} validation trials\n; (the generation's best: {:.3} there, {:.3} on the validation trials)\n{}\n",
            state.generation,
            self.task.name,
            self.set.name,
            self.seed,
            winner.rank + 1,
            state.finalists.len(),
            winner.generation_cost,
            winner.selection_cost,
            self.gp.selection_trials,
            validation,
            self.gp.validation_trials,
            generation_best_cost,
            generation_best_validation,
            telecube_program::pretty(&winner.program, 80)
        );
        write_in_run(&self.dir.join("best.sexp"), &text)?;
        write_in_run(&self.dir.join("outcome.json"), &telecube_files::to_json(&outcome, "outcome.json")?)?;
        let curve = |name: &str, f: fn(&GenerationStats) -> f64| Series {
            name: name.into(),
            points: state.history.iter().map(|s| (s.generation as f64, f(s), 0.0)).collect(),
        };
        let series = [curve("best", |s| s.best), curve("median", |s| s.median), curve("mean", |s| s.mean)];
        let title = format!("{} / {} (seed {})", self.task.name, self.set.name, self.seed);
        for ext in ["png", "svg"] {
            crate::outputs::picture(&self.dir.join(format!("fitness.{ext}")), true, |p| {
                Ok(line_plot(p, &title, "generation", "cost", &series)?)
            })?;
        }
        Ok(outcome)
    }
}

/// What a finished run's costs decide: its winner and the validations.
struct Finish {
    winner: telecube_evolve::Winner,
    validation: f64,
    generation_best: telecube_program::Program,
    generation_best_cost: f64,
    generation_best_validation: f64,
}

/// Drives a run on disk: each generation is saved before `each` hears of it;
/// the finish selects and validates the winner (written only once its costs
/// stand).
struct Saving<'s, F> {
    setup: &'s RunSetup,
    validation_seed: u64,
    each: F,
}

impl<F: FnMut(&State, &GenerationStats)> Driver for Saving<'_, F> {
    type Output = Finish;
    type Error = anyhow::Error;

    fn generation(&mut self, state: &State, stats: &GenerationStats) -> Result<Flow> {
        // Checkpoint before anything else: a failure to save stops the run here.
        self.setup.save(state)?;
        (self.each)(state, stats);
        Ok(Flow::Continue)
    }

    fn started_again(&mut self, _withdrawals: u64, from: &State) -> Result<Flow> {
        eprintln!(
            "{}: costs an evaluator gave were withdrawn: the run starts again from generation {} (every other cost is remembered)",
            self.setup.dir.display(),
            from.generation + 1
        );
        Ok(Flow::Continue)
    }

    fn finish(&mut self, run: &Run<'_>, state: &State) -> Result<Finish> {
        let Some((generation_best, generation_best_cost)) = state.best.clone() else {
            bail!("the run has no evaluated generation")
        };
        let trials = self.setup.gp.validation_trials;
        let (winner, validation) = run.select_and_validate(state, trials, self.validation_seed)?;
        let generation_best_validation = if generation_best == winner.program {
            validation
        } else {
            run.validate(&generation_best, trials, self.validation_seed)?
        };
        Ok(Finish { winner, validation, generation_best, generation_best_cost, generation_best_validation })
    }
}

fn write_stats(dir: &Path, history: &[GenerationStats]) -> Result<()> {
    let mut jsonl = String::new();
    let mut csv = format!("{}\n", GenerationStats::CSV_HEADER);
    for s in history {
        jsonl.push_str(&serde_json::to_string(s)?);
        jsonl.push('\n');
        csv.push_str(&s.csv_row());
        csv.push('\n');
    }
    write_in_run(&dir.join("stats.jsonl"), &jsonl)?;
    write_in_run(&dir.join("stats.csv"), &csv)
}

/// Reads a GP settings file, or the defaults.
pub fn gp_config(path: Option<&Path>) -> Result<GpConfig> {
    match path {
        None => Ok(GpConfig::default()),
        Some(p) => {
            let text = crate::input::read_file(p)?;
            GpConfig::from_yaml(&text).with_context(|| p.display().to_string())
        }
    }
}

/// One line describing a generation, for logs and non-terminal output.
pub fn describe(s: &GenerationStats, of: u32) -> String {
    format!(
        "gen {:>4}/{of}  best {:>9.3}  median {:>9.3}  mean {:>9.3}  size {:>3}  diversity {:.2}  {:>7.0} evals/s  {:>5.1}M module-ticks/s",
        s.generation + 1,
        s.best,
        s.median,
        s.mean,
        s.best_size,
        s.diversity,
        s.evaluations_per_second,
        s.module_ticks_per_second / 1e6
    )
}
