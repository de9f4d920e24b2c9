//! `telecube show`: the indented form, size, depth and primitive counts, or Graphviz.

use super::ProgramOptions;
use crate::input;
use anyhow::Result;
use std::collections::BTreeMap;
use std::process::ExitCode;
use telecube_program::{pretty, to_dot, Op};

#[derive(clap::Args)]
pub struct Args {
    /// Program file (`-` reads standard input).
    #[arg(value_name = "FILE")]
    file: String,
    /// Print the tree as a Graphviz digraph instead.
    #[arg(long)]
    dot: bool,
    /// Line width of the indented form.
    #[arg(long, default_value_t = 72)]
    width: usize,
    #[command(flatten)]
    opts: ProgramOptions,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let set = input::primitive_set(a.opts.primitives.as_deref())?;
    let p = input::program(&a.file, &set, a.opts.limits())?;
    if a.dot {
        print!("{}", to_dot(&p));
        return Ok(ExitCode::SUCCESS);
    }
    println!("{}", pretty(&p, a.width));
    println!();
    println!("size {} nodes, depth {}", p.visible_size(), p.depth());
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for i in p.visible_points() {
        let n = p.nodes()[i];
        let name = match n.op {
            Op::Const => "constants".to_string(),
            Op::Macro => p.macro_name(n.macro_id).to_string(),
            op => op.name().to_string(),
        };
        *counts.entry(name).or_default() += 1;
    }
    let mut rows: Vec<_> = counts.into_iter().collect();
    rows.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    for (name, n) in rows {
        println!("{n:6}  {name}");
    }
    Ok(ExitCode::SUCCESS)
}
