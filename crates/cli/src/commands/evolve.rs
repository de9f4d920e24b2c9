//! `telecube evolve`: one GP run, with a progress bar on a terminal (plain lines
//! otherwise), a checkpoint per generation and `--resume` after any interruption.

use crate::runs::{describe, gp_config, RunSetup};
use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use telecube_program::{Interpreter, ParseLimits, PrimitiveSet};
use telecube_world::{Snapshot, TaskSpec};

#[derive(clap::Args)]
pub struct Args {
    /// Task YAML file (default: the built-in tunnel, params/tasks/tunnel.yaml).
    #[arg(long, value_name = "FILE")]
    task: Option<PathBuf>,
    /// Primitive-set YAML file (default: the built-in params/primitives/tunnel-gradient.yaml).
    #[arg(long, value_name = "FILE")]
    primitives: Option<PathBuf>,
    /// GP settings YAML file (default: built-in settings).
    #[arg(long, value_name = "FILE")]
    gp: Option<PathBuf>,
    #[arg(long)]
    generations: Option<u32>,
    #[arg(long)]
    population: Option<usize>,
    /// Trials per evaluation (default: the GP file's, else the task's).
    #[arg(long)]
    trials: Option<u32>,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory (checkpoint, statistics, winner, plot, animation).
    #[arg(long, value_name = "DIR", default_value = "out/evolve")]
    out: PathBuf,
    /// Skip the animated GIF of the winner.
    #[arg(long)]
    no_gif: bool,
    /// Continue the run whose checkpoint is in --out.
    #[arg(long)]
    resume: bool,
    /// Worker threads, 1 to 1024 (default: every core). The result does not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=telecube_world::limits::MAX_THREADS as i64))]
    threads: Option<u16>,
    #[command(flatten)]
    evaluators: crate::evaluators::EvaluatorArgs,
}

pub fn run(a: Args) -> Result<ExitCode> {
    if let Some(n) = a.threads {
        rayon::ThreadPoolBuilder::new().num_threads(usize::from(n)).build_global().ok();
    }
    let mut gp = gp_config(a.gp.as_deref())?;
    if let Some(g) = a.generations {
        gp.generations = g;
    }
    if let Some(p) = a.population {
        gp.population = p;
    }
    if a.trials.is_some() {
        gp.trials = a.trials;
    }
    gp.validate()?;
    let (task, task_file) = match &a.task {
        Some(p) => (super::run::task(p)?, p.display().to_string()),
        None => (TaskSpec::from_yaml(BUILTIN_TASK)?, "<built-in params/tasks/tunnel.yaml>".to_string()),
    };
    let (set, primitives_file) = match &a.primitives {
        Some(p) => (crate::input::primitive_set(Some(p))?, p.display().to_string()),
        None => (
            PrimitiveSet::from_yaml(BUILTIN_SET)?,
            "<built-in params/primitives/tunnel-gradient.yaml>".into(),
        ),
    };
    // One run writes a folder at a time: a second is refused by name.
    let _lock = crate::outputs::lock_folder(&a.out)?;
    crate::outputs::refuse_other_kind(&a.out, crate::outputs::FolderKind::Evolve)?;
    let farm = a.evaluators.farm()?;
    let evaluator = crate::evaluators::evaluator(&farm);
    let setup =
        RunSetup { dir: a.out.clone(), task, set, gp, seed: a.seed, task_file, primitives_file, evaluator };
    eprintln!(
        "evolving for task \"{}\" with primitives \"{}\": {} generations x {} programs, seed {}",
        setup.task.name, setup.set.name, setup.gp.generations, setup.gp.population, setup.seed
    );
    let outcome = evolve(&setup, a.resume)?;
    crate::evaluators::report(&farm, &a.out)?;
    if !a.no_gif {
        animate_winner(&setup, &outcome.program)?;
    }
    println!("winner: {}", outcome.program);
    println!(
        "cost {:.3} on the last generation's trials, {:.3} on {} selection trials, {:.3} on {} validation trials",
        outcome.cost, outcome.selection, setup.gp.selection_trials, outcome.validation, setup.gp.validation_trials
    );
    println!(
        "(the generation's best: {:.3} on its trials, {:.3} on the validation trials)",
        outcome.generation_best_cost, outcome.generation_best_validation
    );
    let gif = if a.no_gif { "" } else { ", winner.gif" };
    println!(
        "files: {}/best.sexp, stats.csv, stats.jsonl, fitness.png{gif}, checkpoint.json",
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

static BUILTIN_TASK: &str = include_str!("../../../../params/tasks/tunnel.yaml");
static BUILTIN_SET: &str = include_str!("../../../../params/primitives/tunnel-gradient.yaml");

/// Draws the winner's first validation trial as winner.gif.
fn animate_winner(setup: &RunSetup, program: &str) -> Result<()> {
    let program = telecube_program::parse(program, &setup.set, ParseLimits::TOOLS)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut frames = Vec::new();
    let every = (setup.task.ticks / 75).max(1) as u64;
    let mut interp = Interpreter::new(setup.gp.budget);
    setup.task.run_trial(&program, 0, setup.run().validation_seed(), &mut interp, |trial, _| {
        if trial.world.tick % every == 0 || trial.world.tick == setup.task.ticks as u64 {
            frames.push(Snapshot::with_goal(&trial.world, &trial.goal));
        }
    })?;
    crate::outputs::picture(&setup.dir.join("winner.gif"), true, |p| {
        Ok(telecube_render::world::gif(p, &frames, "winner  ", 900, 80)?)
    })?;
    Ok(())
}

/// Runs (or resumes) to the end, showing progress; returns the validated winner.
pub fn evolve(setup: &RunSetup, resume: bool) -> Result<crate::runs::Outcome> {
    let run = setup.run();
    let mut state = setup.start(resume)?;
    let total = setup.gp.generations;
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new(total as u64);
        bar.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:30}] gen {pos}/{len} eta {eta}  {msg}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_position(state.generation as u64);
        bar
    });
    if state.generation > 0 {
        eprintln!("resuming {} at generation {}", setup.dir.display(), state.generation + 1);
    }
    let outcome = setup.run_to_end(&mut state, run.validation_seed(), |state, stats| match &bar {
        Some(b) => {
            b.set_position(state.generation as u64);
            b.set_message(format!("best {:.2}  {:.0} evals/s", stats.best, stats.evaluations_per_second));
        }
        None => eprintln!("{}", describe(stats, total)),
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    outcome
}
