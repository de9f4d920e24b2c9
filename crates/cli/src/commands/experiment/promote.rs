//! A stage of an experiment that takes its primitive set from an earlier
//! stage's winners (`promote:` in the experiment file): the subtree they rely
//! on most becomes a macro of this stage's set (`telecube_evolve::promote`).
//!
//! Writes, under the condition's folder: `promoted.yaml` (the primitive set
//! with the macro, as `telecube analyse --promote` writes one, accepted by
//! `telecube check --primitives`) and `promotion.md` (the simplified winners
//! and the ranked candidates).

use super::Finished;
use crate::outputs::write_in_run;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use telecube_evolve::experiment::{ExperimentSpec, Promote};
use telecube_evolve::promote::{rank_subtrees, PromotionSettings};
use telecube_evolve::GpConfig;
use telecube_program::PrimitiveSet;
use telecube_world::seeds::mix;
use telecube_world::TaskSpec;

/// Candidates listed in `promotion.md`.
const LISTED: usize = 15;

/// The set of condition `c`: its own, plus the macro promoted from the
/// winners of `promote.from` (in `finished`), and the file it is written to.
#[allow(clippy::too_many_arguments)]
pub(super) fn promote(
    spec: &ExperimentSpec,
    c: usize,
    promote: &Promote,
    out: &Path,
    finished: &[Finished],
    tasks: &[TaskSpec],
    sets: &[PrimitiveSet],
    gps: &[GpConfig],
) -> Result<(PrimitiveSet, PathBuf)> {
    let condition = &spec.conditions[c];
    let source = spec.conditions.iter().position(|d| d.name == promote.from).expect("checked on reading");
    let winners = finished
        .iter()
        .filter(|f| f.condition == source)
        .map(|f| f.outcome.winner(&sets[source]).with_context(|| format!("a winner of \"{}\"", promote.from)))
        .collect::<Result<Vec<_>>>()?;
    if winners.is_empty() {
        bail!(
            "condition \"{}\" promotes from \"{}\", which has no finished run",
            condition.name,
            promote.from
        );
    }
    eprintln!(
        "condition \"{}\": ranking the subtrees of {} winners of \"{}\" by what removing each costs on {} fresh trials",
        condition.name,
        winners.len(),
        promote.from,
        promote.trials
    );
    // Trials no generation, selection or validation of the source used.
    let seed = mix(mix(spec.seed, 0x0070_726f_6d6f_7465), c as u64 + 1);
    let settings = PromotionSettings {
        min_size: promote.min_size,
        max_size: promote.max_size,
        trials: promote.trials,
        seed,
        budget: gps[source].budget,
    };
    let found = rank_subtrees(&winners, &tasks[source], settings)?;
    let Some(best) = found.candidates.first() else {
        bail!(
            "condition \"{}\": no subtree of {} to {} visible nodes in the winners of \"{}\" to promote",
            condition.name,
            promote.min_size,
            promote.max_size,
            promote.from
        );
    };
    let mut set = sets[c].clone();
    let why = format!(
        "promoted from {} of {} winners of \"{}\" (removing it costs them {:.3} in all)",
        best.winners,
        winners.len(),
        promote.from,
        best.score
    );
    set.add_macro(&promote.name, &why, &best.text)
        .with_context(|| format!("condition \"{}\": promoting {}", condition.name, best.text))?;
    set.name = format!("{}+{}", set.name, promote.name);
    set.description = format!("{} plus {} ({why})", set.description, promote.name);
    let dir = out.join(ExperimentSpec::slug(&condition.name));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join("promoted.yaml");
    let yaml = serde_yaml_ng::to_string(&set.to_file())?;
    let header = format!(
        "# Written by `telecube experiment` for condition \"{}\": its set plus {} = {}\n",
        condition.name, promote.name, best.text
    );
    write_in_run(&path, &format!("{header}{yaml}"))?;
    let mut md = format!(
        "# Promotion for \"{}\"\n\n{} = `{}`\n\n{why}.\n\nCandidates: subtrees of {} to {} visible nodes of the simplified winners of \"{}\", ranked by the sum over the winners holding one of (cost with it replaced by 0 - cost with it), on {} fresh trials of {} (seed {seed}).\n\n| rank | subtree | size | winners | score |\n|---|---|---|---|---|\n",
        condition.name,
        promote.name,
        best.text,
        promote.min_size,
        promote.max_size,
        promote.from,
        promote.trials,
        tasks[source].name,
    );
    for (i, k) in found.candidates.iter().take(LISTED).enumerate() {
        md.push_str(&format!("| {} | `{}` | {} | {} | {:.3} |\n", i + 1, k.text, k.size, k.winners, k.score));
    }
    md.push_str("\nThe simplified winners (dead code removed, cost unchanged):\n\n");
    for w in &found.simplified {
        md.push_str(&format!("- `{w}`\n"));
    }
    write_in_run(&dir.join("promotion.md"), &md)?;
    eprintln!(
        "condition \"{}\": {} = {} ({why}); set in {}",
        condition.name,
        promote.name,
        best.text,
        path.display()
    );
    Ok((set, path))
}
