//! `telecube`: the command-line face of the pure core.
//!
//! Each subcommand lives in its own module under `commands/`; this file only
//! parses arguments and maps errors to exit codes (0 ok, 1 failure, 2 usage).

mod commands;
mod evaluators;
mod input;
mod outputs;
mod runs;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "telecube", version, about = "Evolve and run decentralised TeleCube controllers")]
struct Cli {
    /// Replace files named by --out, --trace, --mcap or --frames that exist
    /// (without it, such a file is refused and left as it is).
    #[arg(long, global = true)]
    force: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Parse and validate programs against a primitive set; print every error.
    Check(commands::check::Args),
    /// Print a program indented, with its size, depth and primitive counts.
    Show(commands::show::Args),
    /// Run a program on a lone module and print the root value and registers per tick.
    Eval(commands::eval::Args),
    /// List primitives (all, or those of a primitive set) with arity and description.
    Primitives(commands::primitives::Args),
    /// Run a program on a task's trials; print the costs (and optionally a trace).
    Run(commands::run::Args),
    /// Draw a trace or a state: a PNG of one tick, an animated GIF, or PNG frames.
    Render(commands::render::Args),
    /// Evolve a controller by GP: checkpoints, statistics, the winner and a plot.
    Evolve(commands::evolve::Args),
    /// Run an experiment (conditions x runs) and write its plot and summary table.
    Experiment(commands::experiment::Args),
    /// Report primitive usage, unused primitives and frequent subtrees of winners.
    Analyse(commands::analyse::Args),
    /// Remove dead code from a program without changing its cost on a task.
    Simplify(commands::simplify::Args),
    /// Check task files (every error, by file, line and column) and draw their scenes.
    Task(commands::task::Args),
}

/// Output piped into `head` and closed early ends the command quietly, as
/// Unix tools end, instead of a panic in `println!` (Rust ignores SIGPIPE).
fn default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: first thing in main, before any other thread exists; SIG_DFL is
    // a valid disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    default_sigpipe();
    let cli = Cli::parse();
    outputs::set_force(cli.force);
    let result = match cli.command {
        Command::Check(a) => commands::check::run(a),
        Command::Show(a) => commands::show::run(a),
        Command::Eval(a) => commands::eval::run(a),
        Command::Primitives(a) => commands::primitives::run(a),
        Command::Run(a) => commands::run::run(a),
        Command::Render(a) => commands::render::run(a),
        Command::Evolve(a) => commands::evolve::run(a),
        Command::Experiment(a) => commands::experiment::run(a),
        Command::Analyse(a) => commands::analyse::run(a),
        Command::Simplify(a) => commands::simplify::run(a),
        Command::Task(a) => commands::task::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("telecube: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
