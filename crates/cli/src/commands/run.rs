//! `telecube run`: run a program on a task's trials and print each trial's cost
//! and the mean; `--trace` writes the world at every tick as JSON lines.

use super::ProgramOptions;
use crate::input;
use anyhow::{Context, Result};
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use telecube_program::Interpreter;
use telecube_world::{Snapshot, TaskSpec, TraceLine};

#[derive(clap::Args)]
pub struct Args {
    /// Task YAML file (params/tasks/*.yaml).
    #[arg(long, value_name = "FILE")]
    task: PathBuf,
    /// Program file (`-` reads standard input).
    #[arg(long, value_name = "FILE")]
    program: String,
    /// Evaluation seed; trial seeds derive from it.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Ticks per trial (default: the task's).
    #[arg(long)]
    ticks: Option<u32>,
    /// Trials (default: the task's).
    #[arg(long)]
    trials: Option<u32>,
    /// Node evaluations allowed per module per tick.
    #[arg(long, default_value_t = telecube_program::DEFAULT_BUDGET)]
    budget: u32,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Write every tick of every trial as JSON lines (one Snapshot per line).
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    #[command(flatten)]
    opts: ProgramOptions,
}

/// Reads and checks a task file.
pub fn task(path: &std::path::Path) -> Result<TaskSpec> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    TaskSpec::from_yaml(&text).with_context(|| path.display().to_string())
}

pub fn run(a: Args) -> Result<ExitCode> {
    let mut spec = task(&a.task)?;
    if let Some(t) = a.ticks {
        spec.ticks = t;
    }
    if let Some(k) = a.trials {
        anyhow::ensure!(k > 0, "--trials must be at least 1");
        spec.trials = k;
    }
    let set = input::primitive_set(a.opts.primitives.as_deref())?;
    let program = input::program(&a.program, &set, a.opts.limits())?;
    let mut trace = match &a.trace {
        Some(p) => Some(BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("cannot create {}", p.display()))?,
        )),
        None => None,
    };
    let mut interp = Interpreter::new(a.budget);
    let mut costs = Vec::new();
    let mut trace_error = None;
    for k in 0..spec.trials {
        let cost = spec.run_trial(&program, k, a.seed, &mut interp, |trial, _| {
            if let Some(out) = trace.as_mut() {
                let state = Snapshot::with_cost(&trial.world, trial.goal.cost(&trial.world));
                if let Err(e) = writeln!(out, "{}", TraceLine { trial: k, state }.to_line()) {
                    trace_error.get_or_insert(e);
                }
            }
        })?;
        if !a.json {
            println!("trial {k}: cost {cost:.3}");
        }
        costs.push(cost);
    }
    if let Some(e) = trace_error {
        return Err(e).context("writing the trace");
    }
    if let Some(mut out) = trace {
        out.flush().context("writing the trace")?;
    }
    let mean = costs.iter().sum::<f64>() / costs.len() as f64;
    if a.json {
        println!(
            "{}",
            serde_json::json!({ "task": spec.name, "seed": a.seed, "costs": costs, "mean": mean })
        );
    } else {
        println!("mean cost {mean:.3} over {} trials ({} ticks each)", costs.len(), spec.ticks);
    }
    Ok(ExitCode::SUCCESS)
}
