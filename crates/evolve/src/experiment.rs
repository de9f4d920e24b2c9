//! Experiments: several conditions (primitive sets, or any other override) times
//! several runs, as an experiment file describes. Paths in the file are relative
//! to the file itself.
//!
//! ```yaml
//! name: fig4-tunnel
//! task: ../tasks/tunnel.yaml
//! gp: ../gp/fig4.yaml
//! runs: 24
//! seed: 2002
//! conditions:
//!   - name: no communication
//!     primitives: ../primitives/tunnel-nocomm.yaml
//! ```
//!
//! A condition may name its own GP settings (`gp:`) and task (`task:`), and
//! may take its primitive set from an earlier condition's winners
//! (`promote:`, [`Promote`]): the set it names gains, as a macro, the subtree
//! of those winners that costs most to remove ([`crate::promote`]). Such a
//! condition runs after the conditions it promotes from ([`ExperimentSpec::waves`]).
//! `claims:` ([`crate::claims::Claim`]) say what the file expects of its
//! conditions; each is decided by a test when the runs are done.
//!
//! An experiment is a list of (condition, run) pairs, condition-major
//! ([`ExperimentSpec::pairs`]). A cluster runs it in shards: shard K of N
//! ([`Shard`]) takes the pairs whose index is K modulo N, so every shard gets
//! its share of each condition and the shards together take each pair once.

use crate::claims::Claim;
use serde::{Deserialize, Serialize};
use telecube_world::seeds::mix;

/// Most runs per condition, conditions and claims an experiment file may have.
pub const MAX_RUNS: u32 = 10_000;
pub const MAX_CONDITIONS: usize = 256;
pub const MAX_CLAIMS: usize = 256;

/// An experiment file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentSpec {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub task: String,
    /// GP settings file; the defaults when absent.
    #[serde(default)]
    pub gp: Option<String>,
    /// Overrides the GP file's generation count.
    #[serde(default)]
    pub generations: Option<u32>,
    pub runs: u32,
    pub seed: u64,
    pub conditions: Vec<Condition>,
    /// What the experiment expects of its conditions, decided when the runs are done.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub claims: Vec<Claim>,
}

/// One condition: a name and the primitive set its runs use.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    pub name: String,
    pub primitives: String,
    /// Overrides the experiment's task for this condition.
    #[serde(default)]
    pub task: Option<String>,
    /// Overrides the experiment's GP settings file for this condition.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gp: Option<String>,
    /// Adds to `primitives` the subtree an earlier condition's winners rely on most, as a macro.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub promote: Option<Promote>,
}

/// Where a condition's promoted primitive comes from, and how it is judged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Promote {
    /// The condition whose winners it is taken from (run first).
    pub from: String,
    /// The macro's name in the new set.
    #[serde(default = "default_macro_name")]
    pub name: String,
    /// Smallest and largest candidate subtree, in visible nodes.
    #[serde(default = "default_min_size")]
    pub min_size: usize,
    #[serde(default = "default_max_size")]
    pub max_size: usize,
    /// Fresh trials (of the source condition's task) each knocked-out winner is judged on.
    #[serde(default = "default_promote_trials")]
    pub trials: u32,
}

fn default_macro_name() -> String {
    "Promoted".into()
}
fn default_min_size() -> usize {
    3
}
fn default_max_size() -> usize {
    16
}
fn default_promote_trials() -> u32 {
    20
}

impl ExperimentSpec {
    pub fn from_yaml(text: &str) -> Result<ExperimentSpec, String> {
        let e: ExperimentSpec = telecube_program::yaml_depth::check_yaml_nesting(text)
            .and_then(|()| serde_yaml_ng::from_str(text).map_err(|e| e.to_string()))
            .map_err(|e| format!("not a valid experiment file: {e}"))?;
        if e.runs == 0 || e.conditions.is_empty() {
            return Err(format!("experiment \"{}\" needs at least one run and one condition", e.name));
        }
        // Refused by name before anything of their size is made (pairs, folders, progress).
        if e.runs > MAX_RUNS || e.conditions.len() > MAX_CONDITIONS || e.claims.len() > MAX_CLAIMS {
            return Err(format!(
                "experiment \"{}\": {} runs, {} conditions and {} claims; the limits are {MAX_RUNS}, {MAX_CONDITIONS} and {MAX_CLAIMS}",
                e.name,
                e.runs,
                e.conditions.len(),
                e.claims.len()
            ));
        }
        if Self::slug(&e.name).is_empty() {
            return Err(format!("experiment name {:?} needs a letter or digit (it names files)", e.name));
        }
        if let Some(c) = e.conditions.iter().find(|c| Self::slug(&c.name).is_empty()) {
            return Err(format!(
                "experiment \"{}\": condition name {:?} needs a letter or digit (it names a directory)",
                e.name, c.name
            ));
        }
        // Conditions write to directories named after them: the names must differ there too.
        let mut slugs: Vec<String> = e.conditions.iter().map(|c| Self::slug(&c.name)).collect();
        slugs.sort();
        if slugs.iter().any(|s| s.is_empty()) || slugs.windows(2).any(|w| w[0] == w[1]) {
            return Err(format!(
                "experiment \"{}\": condition names must differ in their letters and digits (they name directories)",
                e.name
            ));
        }
        let index = |name: &str| e.conditions.iter().position(|c| c.name == name);
        let names = || e.conditions.iter().map(|c| format!("\"{}\"", c.name)).collect::<Vec<_>>().join(", ");
        for c in &e.conditions {
            if let Some(p) = &c.promote {
                if index(&p.from).is_none() {
                    return Err(format!(
                        "condition \"{}\" promotes from \"{}\", which is not a condition of this experiment (conditions: {})",
                        c.name,
                        p.from,
                        names()
                    ));
                }
                if p.min_size < 1 || p.min_size > p.max_size || p.trials == 0 || p.trials > 10_000 {
                    return Err(format!(
                        "condition \"{}\": promote needs 1 <= min_size <= max_size and 1 <= trials <= 10000",
                        c.name
                    ));
                }
            }
        }
        if e.conditions.iter().any(|c| c.promote.is_some()) && e.waves().is_none() {
            return Err(format!("experiment \"{}\": conditions promote from each other in a cycle", e.name));
        }
        for claim in &e.claims {
            claim.check()?;
            for name in [Some(claim.subject()), claim.other()].into_iter().flatten() {
                if index(name).is_none() {
                    return Err(format!(
                        "claim \"{}\" names \"{name}\", which is not a condition of this experiment (conditions: {})",
                        claim.text(),
                        names()
                    ));
                }
            }
            let a = index(claim.subject()).unwrap_or(0);
            let b = claim.other().and_then(index).unwrap_or(a);
            if e.task_of(a) != e.task_of(b) {
                return Err(format!(
                    "claim \"{}\" compares conditions of different tasks ({} and {}): their costs are not comparable",
                    claim.text(),
                    e.task_of(a),
                    e.task_of(b)
                ));
            }
        }
        Ok(e)
    }

    /// The task file (as written) of condition `c`.
    pub fn task_of(&self, c: usize) -> &str {
        self.conditions[c].task.as_deref().unwrap_or(&self.task)
    }

    /// The conditions in the order they can run: each wave only promotes
    /// from conditions of earlier waves (None if promotions form a cycle).
    pub fn waves(&self) -> Option<Vec<Vec<usize>>> {
        let n = self.conditions.len();
        let source = |c: usize| {
            self.conditions[c]
                .promote
                .as_ref()
                .and_then(|p| self.conditions.iter().position(|d| d.name == p.from))
        };
        let mut wave_of: Vec<Option<usize>> = vec![None; n];
        for _ in 0..=n {
            for c in 0..n {
                if wave_of[c].is_none() {
                    wave_of[c] = match source(c) {
                        None => Some(0),
                        Some(s) => wave_of[s].map(|w| w + 1),
                    };
                }
            }
        }
        let last = wave_of.iter().map(|w| w.unwrap_or(usize::MAX)).max().unwrap_or(0);
        if last == usize::MAX {
            return None;
        }
        Some((0..=last).map(|w| (0..n).filter(|&c| wave_of[c] == Some(w)).collect()).collect())
    }

    /// The seed of the validation trials every run's winner is scored on
    /// (one for all runs, so the conditions are compared on the same trials).
    pub fn validation_seed(&self) -> u64 {
        mix(self.seed, 0x7661_6c69_6461_7465)
    }

    /// The seed of run `r` of condition `c`: distinct for every pair, derived from the experiment seed.
    pub fn run_seed(&self, c: usize, r: u32) -> u64 {
        mix(mix(self.seed, c as u64 + 1), r as u64 + 1)
    }

    /// Every (condition, run) pair of the experiment, condition-major.
    pub fn pairs(&self) -> Vec<(usize, u32)> {
        (0..self.conditions.len()).flat_map(|c| (0..self.runs).map(move |r| (c, r))).collect()
    }

    /// A file-system friendly form of a condition name.
    pub fn slug(name: &str) -> String {
        let s: String = name
            .chars()
            .map(|ch| if ch.is_ascii_alphanumeric() { ch.to_ascii_lowercase() } else { '-' })
            .collect();
        s.split('-').filter(|p| !p.is_empty()).collect::<Vec<_>>().join("-")
    }
}

/// One share of an experiment: shard `index` of `count` (0-based, as a Slurm
/// job array's `SLURM_ARRAY_TASK_ID` counts).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    /// The pairs of `spec` this shard runs: those whose index is `index` modulo `count`.
    pub fn pairs(&self, spec: &ExperimentSpec) -> Vec<(usize, u32)> {
        let all = spec.pairs();
        all.into_iter()
            .enumerate()
            .filter(|(i, _)| *i as u32 % self.count == self.index)
            .map(|(_, p)| p)
            .collect()
    }

    /// `K/N` as the folder name of its output, `shard-K-of-N`.
    pub fn folder(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `K/N` with 0 <= K < N.
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || {
            format!(
                "--shard takes K/N with 0 <= K < N (K counts from 0, as SLURM_ARRAY_TASK_ID does), got {s:?}"
            )
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let digits = |t: &str| !t.is_empty() && t.len() <= 6 && t.bytes().all(|b| b.is_ascii_digit());
        if !digits(k) || !digits(n) {
            return Err(bad());
        }
        let (index, count): (u32, u32) = (k.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_take_every_pair_once_and_share_the_conditions() {
        let e = ExperimentSpec::from_yaml(
            "name: e\ntask: t.yaml\nruns: 5\nseed: 1\nconditions: [{name: a, primitives: a.yaml}, {name: b, primitives: b.yaml}, {name: c, primitives: c.yaml}]\n",
        )
        .unwrap();
        for count in [1, 2, 4, 7, 15, 20] {
            let mut taken: Vec<(usize, u32)> =
                (0..count).flat_map(|index| Shard { index, count }.pairs(&e)).collect();
            taken.sort();
            assert_eq!(taken, e.pairs(), "{count} shards");
        }
        // Four shards of 15 pairs: 4, 4, 4 and 3, each with runs of every condition.
        for index in 0..4 {
            let mine = Shard { index, count: 4 }.pairs(&e);
            assert!(mine.len() == 4 || mine.len() == 3);
            assert_eq!(mine.iter().map(|p| p.0).collect::<HashSet<_>>().len(), 3, "{mine:?}");
        }
        assert_eq!(
            Shard { index: 2, count: 4 }.to_string().parse::<Shard>(),
            Ok(Shard { index: 2, count: 4 })
        );
        for bad in ["4/4", "1", "-1/3", "1/0", "a/2", "1/2/3", " 1/2", "1/9999999", "+1/2"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn seeds_differ_per_condition_and_run() {
        let e = ExperimentSpec::from_yaml(
            "name: e\ntask: t.yaml\nruns: 2\nseed: 1\nconditions: [{name: a, primitives: a.yaml}, {name: b, primitives: b.yaml}]\n",
        )
        .unwrap();
        let seeds: HashSet<u64> =
            (0..2).flat_map(|c| (0..2).map(move |r| (c, r))).map(|(c, r)| e.run_seed(c, r)).collect();
        assert_eq!(seeds.len(), 4);
        assert_eq!(ExperimentSpec::slug("No communication!"), "no-communication");
        let clash = "name: e\ntask: t\nruns: 1\nseed: 1\nconditions: [{name: a b, primitives: p}, {name: a-b, primitives: p}]\n";
        assert!(ExperimentSpec::from_yaml(clash).unwrap_err().contains("must differ"));
        let empty = "name: e\ntask: t\nruns: 1\nseed: 1\nconditions: [{name: \"\", primitives: p}]\n";
        assert!(ExperimentSpec::from_yaml(empty).unwrap_err().contains("needs a letter or digit"));
        let unnamed = "name: \"/\"\ntask: t\nruns: 1\nseed: 1\nconditions: [{name: a, primitives: p}]\n";
        assert!(ExperimentSpec::from_yaml(unnamed).unwrap_err().contains("needs a letter or digit"));
        assert_eq!(ExperimentSpec::slug("/elsewhere/x"), "elsewhere-x", "a name never leaves out/");
    }
    #[test]
    fn promotions_run_in_waves_and_claims_name_conditions() {
        let base = "name: e\ntask: t\nruns: 1\nseed: 1\n";
        let e = ExperimentSpec::from_yaml(&format!(
            "{base}conditions:\n  - {{name: sort, primitives: s, promote: {{from: filter}}}}\n  - {{name: filter, primitives: f, task: u}}\n  - {{name: plain, primitives: s}}\n  - {{name: second, primitives: s, promote: {{from: sort}}}}\n"
        ))
        .unwrap();
        assert_eq!(e.waves(), Some(vec![vec![1, 2], vec![0], vec![3]]));
        assert_eq!(e.conditions[0].promote.as_ref().unwrap().name, "Promoted");
        let cycle = format!(
            "{base}conditions:\n  - {{name: a, primitives: s, promote: {{from: b}}}}\n  - {{name: b, primitives: s, promote: {{from: a}}}}\n"
        );
        assert!(ExperimentSpec::from_yaml(&cycle).unwrap_err().contains("cycle"));
        let unknown = format!("{base}conditions:\n  - {{name: a, primitives: s, promote: {{from: z}}}}\n");
        assert!(ExperimentSpec::from_yaml(&unknown).unwrap_err().contains("\"z\", which is not a condition"));
        let two =
            format!("{base}conditions: [{{name: a, primitives: s}}, {{name: b, primitives: s, task: u}}]\n");
        let claim = |c: &str| ExperimentSpec::from_yaml(&format!("{two}claims: [{c}]\n"));
        assert!(claim("{better: a, than: c}").unwrap_err().contains("\"c\", which is not a condition"));
        assert!(claim("{better: a, than: b}").unwrap_err().contains("different tasks"));
        assert!(claim("{better: a, than: a}").unwrap_err().contains("itself"));
        let huge = "name: e\ntask: t\nruns: 1000000000\nseed: 1\nconditions: [{name: a, primitives: s}]\n";
        assert!(ExperimentSpec::from_yaml(huge)
            .unwrap_err()
            .contains("1000000000 runs, 1 conditions and 0 claims; the limits are 10000"));
    }
    use std::collections::HashSet;
}
