//! One module per subcommand: its clap arguments and its `run`.

pub mod analyse;
pub mod check;
pub mod eval;
pub mod evolve;
pub mod experiment;
pub mod primitives;
pub mod render;
pub mod run;
pub mod show;
pub mod simplify;
pub mod task;

use clap::Args as ClapArgs;
use std::path::PathBuf;
use telecube_program::ParseLimits;

/// Options every command that reads programs shares.
#[derive(ClapArgs, Debug, Clone)]
pub struct ProgramOptions {
    /// Primitive-set YAML file (default: every primitive allowed).
    #[arg(long, value_name = "FILE")]
    pub primitives: Option<PathBuf>,
    /// Deepest nesting allowed.
    #[arg(long, default_value_t = 64)]
    pub max_depth: usize,
    /// Most nodes allowed (macro bodies included).
    #[arg(long, default_value_t = 10_000)]
    pub max_nodes: usize,
}

impl ProgramOptions {
    pub fn limits(&self) -> ParseLimits {
        ParseLimits { max_depth: self.max_depth, max_nodes: self.max_nodes }
    }
}
