//! `telecube check`: parse and validate programs; exit 1 and print every error.

use super::ProgramOptions;
use crate::input;
use anyhow::Result;
use std::process::ExitCode;
use telecube_program::parse;

#[derive(clap::Args)]
pub struct Args {
    /// Program files (`-` reads standard input).
    #[arg(required = true, value_name = "FILE")]
    files: Vec<String>,
    #[command(flatten)]
    opts: ProgramOptions,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let set = input::primitive_set(a.opts.primitives.as_deref())?;
    let mut failed = false;
    for file in &a.files {
        let text = input::read_text(file)?;
        match parse(&text, &set, a.opts.limits()) {
            Ok(p) => {
                println!("{file}: ok ({} nodes, depth {}, set \"{}\")", p.visible_size(), p.depth(), set.name)
            }
            Err(e) => {
                eprintln!("{}", input::describe_errors(file, &e));
                failed = true;
            }
        }
    }
    Ok(if failed { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}
