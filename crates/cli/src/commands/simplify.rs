//! `telecube simplify`: remove dead code from a program without changing its
//! cost on a task's trials (as the paper's authors did by hand in section 5.4).

use super::ProgramOptions;
use crate::input;
use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;
use telecube_evolve::analysis::simplify;
use telecube_program::pretty;

#[derive(clap::Args)]
pub struct Args {
    /// Program file (`-` reads standard input).
    #[arg(value_name = "FILE")]
    file: String,
    /// Task YAML file whose trials decide what is dead.
    #[arg(long, value_name = "FILE")]
    task: PathBuf,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Trials (default: the task's).
    #[arg(long)]
    trials: Option<u32>,
    /// Write the simplified program here.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    #[command(flatten)]
    opts: ProgramOptions,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let mut task = super::run::task(&a.task)?;
    if let Some(k) = a.trials {
        anyhow::ensure!(k > 0, "--trials must be at least 1");
        task.trials = k;
    }
    let set = input::primitive_set(a.opts.primitives.as_deref())?;
    let program = input::program(&a.file, &set, a.opts.limits())?;
    let s = simplify(&program, &task, a.seed, telecube_program::DEFAULT_BUDGET)?;
    println!("{}", pretty(&s.program, 80));
    println!();
    println!(
        "size {} -> {} nodes, depth {} -> {}; cost {:.4} -> {:.4} on {} trials of \"{}\" (seed {})",
        program.visible_size(),
        s.program.visible_size(),
        program.depth(),
        s.program.depth(),
        s.cost_before,
        s.cost_after,
        task.trials,
        task.name,
        a.seed
    );
    if let Some(p) = &a.out {
        crate::outputs::write_named(p, format!("{}\n", s.program).as_bytes())?;
    }
    Ok(ExitCode::SUCCESS)
}
