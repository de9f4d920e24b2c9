//! `telecube analyse`: what the winners of the runs under a directory are made
//! of -- primitive usage (uses and runs), unused primitives, frequent subtrees --
//! and `--promote`, which writes a chosen subtree into a primitive-set file as a
//! named macro (as the paper turned an evolved filter into Drop).

use crate::runs::RunInfo;
use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use telecube_evolve::analysis::{frequent_subtrees, primitive_usage, unused};
use telecube_program::{PrimitiveSet, Program};

#[derive(clap::Args)]
pub struct Args {
    /// A run directory, or a directory holding run directories (an experiment).
    #[arg(value_name = "DIR")]
    dir: PathBuf,
    /// Smallest and largest subtree (visible nodes) to count.
    #[arg(long, default_value_t = 3)]
    min_size: usize,
    #[arg(long, default_value_t = 12)]
    max_size: usize,
    /// How many frequent subtrees to list.
    #[arg(long, default_value_t = 10)]
    top: usize,
    /// Promote frequent subtree number N (as listed, from 1) to a macro.
    #[arg(long, value_name = "N")]
    promote: Option<usize>,
    /// Name of the promoted macro.
    #[arg(long, default_value = "Evolved")]
    name: String,
    /// Where to write the primitive set with the new macro (default: print it).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

/// Winners found under a directory, grouped by primitive set (keyed by its file form).
struct Group {
    set: PrimitiveSet,
    winners: Vec<Program>,
}

fn find_runs(dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    if dir.join("run.json").exists() && dir.join("outcome.json").exists() {
        out.push(dir.to_path_buf());
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    entries.sort();
    for e in entries {
        find_runs(&e, out)?;
    }
    Ok(())
}

fn load(dir: &Path) -> Result<BTreeMap<String, Group>> {
    let mut runs = Vec::new();
    find_runs(dir, &mut runs)?;
    if runs.is_empty() {
        bail!("no finished run (run.json + outcome.json) under {}", dir.display());
    }
    let mut groups: BTreeMap<String, Group> = BTreeMap::new();
    for run in runs {
        let info: RunInfo = serde_json::from_str(&std::fs::read_to_string(run.join("run.json"))?)
            .with_context(|| format!("{}/run.json", run.display()))?;
        let outcome: crate::runs::Outcome =
            serde_json::from_str(&std::fs::read_to_string(run.join("outcome.json"))?)
                .with_context(|| format!("{}/outcome.json", run.display()))?;
        let set = PrimitiveSet::from_file(info.primitives)?;
        let program = outcome.winner(&set).with_context(|| run.join("outcome.json").display().to_string())?;
        // Group by the whole set, not its name: two sets may share a name.
        let key = serde_json::to_string(&set.to_file())?;
        groups.entry(key).or_insert_with(|| Group { set, winners: Vec::new() }).winners.push(program);
    }
    Ok(groups)
}

pub fn run(a: Args) -> Result<ExitCode> {
    let groups = load(&a.dir)?;
    if a.promote.is_some() && groups.len() != 1 {
        bail!("--promote needs runs of a single primitive set; {} holds {}", a.dir.display(), groups.len());
    }
    for g in groups.values() {
        println!("== primitive set \"{}\": {} winners", g.set.name, g.winners.len());
        let usage = primitive_usage(&g.winners);
        let mut rows: Vec<_> = usage.iter().collect();
        rows.sort_by(|x, y| y.1.runs.cmp(&x.1.runs).then(y.1.uses.cmp(&x.1.uses)).then(x.0.cmp(y.0)));
        println!("{:<24} {:>6} {:>6}", "primitive", "runs", "uses");
        for (n, u) in rows {
            println!("{n:<24} {:>6} {:>6}", u.runs, u.uses);
        }
        let idle = unused(&g.set, &usage);
        if idle.is_empty() {
            println!("every primitive of the set is used by some winner");
        } else {
            println!("unused by every winner (consider deleting them): {}", idle.join(", "));
        }
        let frequent = frequent_subtrees(&g.winners, a.min_size, a.max_size);
        println!("frequent subtrees (in at least two winners; candidates for encapsulation):");
        for (i, s) in frequent.iter().take(a.top).enumerate() {
            println!("{:>3}. runs {:>3}  uses {:>4}  size {:>2}  {}", i + 1, s.runs, s.uses, s.size, s.text);
        }
        if let Some(n) = a.promote {
            let Some(chosen) = n.checked_sub(1).and_then(|i| frequent.get(i)) else {
                bail!("--promote {n}: there are {} frequent subtrees", frequent.len().min(a.top));
            };
            let mut set = g.set.clone();
            set.add_macro(&a.name, &format!("promoted from {} winners", chosen.runs), &chosen.text)?;
            let yaml = serde_yaml_ng::to_string(&set.to_file())?;
            match &a.out {
                Some(p) => {
                    crate::outputs::write_named(p, yaml.as_bytes())?;
                    println!("wrote {} with macro {} = {}", p.display(), a.name, chosen.text);
                }
                None => print!("{yaml}"),
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
