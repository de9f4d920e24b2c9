//! `telecube primitives`: the registry, or one primitive set, as a table.

use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;
use telecube_program::PRIMITIVES;

#[derive(clap::Args)]
pub struct Args {
    /// Primitive-set YAML file: list only what it allows, its constants and macros.
    #[arg(long, value_name = "FILE")]
    set: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let set = crate::input::primitive_set(a.set.as_deref())?;
    println!(
        "primitive set \"{}\"{}",
        set.name,
        if set.description.is_empty() { String::new() } else { format!(": {}", set.description) }
    );
    println!("{:<24} {:<7} {:<12} {:<24} description", "name", "arity", "family", "capability");
    let mut variadic = None;
    for p in PRIMITIVES.iter().filter(|p| set.allows(p.op)) {
        let arity = if p.is_variadic() {
            variadic = Some(p);
            format!("{}-{}", p.min_arity, p.max_arity)
        } else {
            p.min_arity.to_string()
        };
        println!(
            "{:<24} {:<7} {:<12} {:<24} {}",
            p.name,
            arity,
            p.family.to_string(),
            p.capability,
            p.description
        );
    }
    for m in set.macros() {
        println!("{:<24} {:<7} {:<12} {:<24} {} = {}", m.name, 0, "macro", "-", m.description, m.body);
    }
    if let Some(p) = variadic {
        // What programs may hold, and what the GP's generator makes.
        println!(
            "({} takes {}-{} arguments in program text; the GP generates it with {}-{})",
            p.name, p.min_arity, p.max_arity, set.progn_arity.0, set.progn_arity.1
        );
    }
    let consts: Vec<String> = set.constants.iter().map(|c| format!("{c:?}")).collect();
    println!("constants: {}", consts.join(" "));
    Ok(ExitCode::SUCCESS)
}
