//! `telecube evolve`: one GP run, with a progress bar on a terminal (plain lines
//! otherwise), a checkpoint per generation and `--resume` after any interruption.

use crate::runs::{describe, gp_config, RunSetup};
use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Task YAML file.
    #[arg(long, value_name = "FILE")]
    task: PathBuf,
    /// Primitive-set YAML file.
    #[arg(long, value_name = "FILE")]
    primitives: PathBuf,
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
    /// Output directory (checkpoint, statistics, winner, plot).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Continue the run whose checkpoint is in --out.
    #[arg(long)]
    resume: bool,
    /// Worker threads (default: every core). The result does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
}

pub fn run(a: Args) -> Result<ExitCode> {
    if let Some(n) = a.threads {
        rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build_global().ok();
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
    let setup = RunSetup {
        dir: a.out.clone(),
        task: super::run::task(&a.task)?,
        set: crate::input::primitive_set(Some(&a.primitives))?,
        gp,
        seed: a.seed,
        task_file: a.task.display().to_string(),
        primitives_file: a.primitives.display().to_string(),
    };
    let outcome = evolve(&setup, a.resume)?;
    println!("winner: {}", outcome.program);
    println!(
        "cost {:.3} on the last generation's trials, {:.3} on {} validation trials",
        outcome.cost, outcome.validation, setup.gp.validation_trials
    );
    println!("files: {}/best.sexp, stats.csv, stats.jsonl, fitness.png, checkpoint.json", a.out.display());
    Ok(ExitCode::SUCCESS)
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
    let mut failure = None;
    run.run_to_end(&mut state, |state, stats| {
        if failure.is_none() {
            if let Err(e) = setup.save(state) {
                failure = Some(e);
            }
        }
        match &bar {
            Some(b) => {
                b.set_position(state.generation as u64);
                b.set_message(format!("best {:.2}  {:.0} evals/s", stats.best, stats.evaluations_per_second));
            }
            None => eprintln!("{}", describe(stats, total)),
        }
    })?;
    if let Some(e) = failure {
        return Err(e);
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    setup.finish(&state, run.validation_seed())
}
