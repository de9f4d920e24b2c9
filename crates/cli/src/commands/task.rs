//! `telecube task`: task files (`params/tasks/*.yaml`, docs/MODEL.md
//! "Writing a task") checked, and their scenes drawn.
//!
//! - `telecube task check FILE...`: each file valid (with what it lays out
//!   and what doing nothing costs), or its error with the file, line and
//!   column, the field or term, and what would be valid; exit 1 if any is bad.
//! - `telecube task show FILE --out start.png`: the start of a trial as
//!   `telecube render` draws a trace; each cost term's value is printed.

use crate::input;
use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;
use telecube_program::{parse_any, Interpreter, DEFAULT_BUDGET};
use telecube_world::Snapshot;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: TaskCommand,
}

#[derive(clap::Subcommand)]
enum TaskCommand {
    /// Check task files: each valid, with what it lays out, or its error.
    Check {
        /// Task YAML files.
        #[arg(value_name = "FILE", required = true)]
        files: Vec<PathBuf>,
        /// Trials doing nothing is evaluated on, for the baseline cost printed.
        #[arg(long, default_value_t = 20)]
        trials: u32,
    },
    /// Draw the start of a trial (PNG), captioned with the cost's terms.
    Show {
        #[arg(value_name = "FILE")]
        file: PathBuf,
        /// The picture to write.
        #[arg(long, value_name = "PNG")]
        out: PathBuf,
        /// Which trial (trial classes differ: even and odd).
        #[arg(long, default_value_t = 0)]
        trial: u32,
        /// Evaluation seed the trial's seed derives from.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Picture width in pixels.
        #[arg(long, default_value_t = 900)]
        width: u32,
    },
}

pub fn run(a: Args) -> Result<ExitCode> {
    match a.command {
        TaskCommand::Check { files, trials } => {
            anyhow::ensure!(
                (1..=telecube_world::limits::MAX_TRIALS).contains(&trials),
                "--trials must be 1 to {}",
                telecube_world::limits::MAX_TRIALS
            );
            let mut bad = 0;
            for f in &files {
                match check(f, trials) {
                    Ok(line) => println!("{}: ok: {line}", f.display()),
                    Err(e) => {
                        bad += 1;
                        println!("{}: {e:#}", f.display());
                    }
                }
            }
            Ok(if bad == 0 { ExitCode::SUCCESS } else { ExitCode::from(1) })
        }
        TaskCommand::Show { file, out, trial, seed, width } => {
            let spec = super::run::task(&file)?;
            let laid = spec.trial(trial, telecube_world::seeds::trial_seed(seed, trial))?;
            let snap = Snapshot::with_goal(&laid.world, &laid.goal);
            let terms: Vec<String> = snap.terms.iter().map(|t| format!("{} {:.3}", t.term, t.cost)).collect();
            // The caption is one line: the terms go to the terminal.
            let label = format!("{} trial {trial}  ", spec.name);
            crate::outputs::picture(&out, false, |p| {
                Ok(telecube_render::world::png(p, &snap, &label, width)?)
            })?;
            println!(
                "wrote {} ({} modules, {} objects); at the start: {}",
                out.display(),
                laid.world.modules.len(),
                laid.world.objects.len(),
                terms.join(", ")
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// What a valid task lays out and what doing nothing costs there.
fn check(file: &std::path::Path, trials: u32) -> Result<String> {
    let text = input::read_file(file)?;
    let mut spec = telecube_world::TaskSpec::from_yaml(&text)?;
    let first = spec.trial(0, 0)?;
    let terms: Vec<&str> = first.goal.labels().collect();
    let per_evaluation = spec.trials;
    spec.trials = trials;
    let nothing = parse_any("0.0").expect("a constant parses");
    let baseline = spec.evaluate(&nothing, 1, &mut Interpreter::new(DEFAULT_BUDGET))?.mean;
    Ok(format!(
        "task \"{}\": {} modules, {} objects in a {:?} world, {} ticks x {} trials an evaluation; cost = {}; doing nothing costs {baseline:.3} over {trials} trials (--trials)",
        spec.name,
        first.world.modules.len(),
        first.world.objects.len(),
        spec.scene.size,
        spec.ticks,
        per_evaluation,
        terms.join(" + ")
    ))
}
