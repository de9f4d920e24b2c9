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

    /// A file-system friendly form of a condition name.
    pub fn slug(name: &str) -> String {
        let s: String = name
            .chars()
            .map(|ch| if ch.is_ascii_alphanumeric() { ch.to_ascii_lowercase() } else { '-' })
            .collect();
        s.split('-').filter(|p| !p.is_empty()).collect::<Vec<_>>().join("-")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
