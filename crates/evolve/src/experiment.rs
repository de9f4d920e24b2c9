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
//! An experiment is a list of (condition, run) pairs, condition-major
//! ([`ExperimentSpec::pairs`]). A cluster runs it in shards: shard K of N
//! ([`Shard`]) takes the pairs whose index is K modulo N, so every shard gets
//! its share of each condition and the shards together take each pair once.

use serde::{Deserialize, Serialize};
use telecube_world::seeds::mix;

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
}

impl ExperimentSpec {
    pub fn from_yaml(text: &str) -> Result<ExperimentSpec, String> {
        let e: ExperimentSpec =
            serde_yaml_ng::from_str(text).map_err(|e| format!("not a valid experiment file: {e}"))?;
        if e.runs == 0 || e.conditions.is_empty() {
            return Err(format!("experiment \"{}\" needs at least one run and one condition", e.name));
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
        Ok(e)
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
    use std::collections::HashSet;
}
