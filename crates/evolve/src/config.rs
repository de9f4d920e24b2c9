//! GP settings (`params/gp/*.yaml`): population, operators and their rates, limits.

use serde::{Deserialize, Serialize};

/// How selection treats program size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parsimony {
    /// Cost alone decides.
    None,
    /// Equal costs are broken by smaller size (Luke and Panait's lexicographic parsimony).
    Lexicographic,
}

/// Every knob of a run. Rates of crossover, subtree and point mutation are
/// probabilities per offspring; the remainder is reproduction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GpConfig {
    pub population: usize,
    pub generations: u32,
    pub tournament: usize,
    /// Best individuals copied unchanged into the next generation.
    pub elitism: usize,
    pub crossover_rate: f64,
    pub subtree_mutation_rate: f64,
    pub point_mutation_rate: f64,
    /// Chance that point mutation changes each node.
    pub point_mutation_per_node: f64,
    /// Crossover picks an internal node this often (Koza's 90/10 rule).
    pub internal_point_bias: f64,
    /// Ramped half-and-half depths, inclusive.
    pub init_depth: [usize; 2],
    /// Deepest tree offspring may have (Koza: 17).
    pub max_depth: usize,
    /// Largest tree offspring may have (nodes, macro bodies included).
    pub max_nodes: usize,
    /// Depth of the random subtrees subtree mutation grows.
    pub mutation_depth: usize,
    pub parsimony: Parsimony,
    /// Trials per evaluation; `null` takes the task's.
    pub trials: Option<u32>,
    /// Trials of the final validation of the winner on fresh seeds.
    pub validation_trials: u32,
    /// The last generation's best few (distinct programs; at most the
    /// population) re-evaluated to pick the winner, so a lucky draw of trials
    /// does not decide it.
    pub finalists: usize,
    /// Trials each finalist is re-evaluated on (fresh seeds, not the validation's).
    pub selection_trials: u32,
    /// Node evaluations allowed per module per tick.
    pub budget: u32,
}

impl Default for GpConfig {
    fn default() -> Self {
        GpConfig {
            population: 100,
            generations: 50,
            tournament: 4,
            elitism: 2,
            crossover_rate: 0.8,
            subtree_mutation_rate: 0.1,
            point_mutation_rate: 0.05,
            point_mutation_per_node: 0.1,
            internal_point_bias: 0.9,
            init_depth: [2, 6],
            max_depth: 17,
            max_nodes: 500,
            mutation_depth: 4,
            parsimony: Parsimony::Lexicographic,
            trials: None,
            validation_trials: 20,
            finalists: 10,
            selection_trials: 20,
            budget: telecube_program::DEFAULT_BUDGET,
        }
    }
}

/// Why a GP configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("not a valid GP settings file: {0}")]
    Yaml(#[from] serde_yaml_ng::Error),
    #[error("GP settings: {0}")]
    Invalid(String),
}

impl GpConfig {
    pub fn from_yaml(text: &str) -> Result<GpConfig, ConfigError> {
        telecube_program::yaml_depth::check_yaml_nesting(text).map_err(ConfigError::Invalid)?;
        let c: GpConfig = serde_yaml_ng::from_str(text)?;
        c.validate()?;
        Ok(c)
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |m: String| Err(ConfigError::Invalid(m));
        if self.population < 2 || self.population > 1_000_000 {
            return bad("population must be between 2 and 1,000,000".into());
        }
        if self.generations < 1 {
            return bad("generations must be at least 1".into());
        }
        if self.tournament < 1 || self.tournament > self.population {
            return bad(format!("tournament must be between 1 and the population ({})", self.population));
        }
        if self.elitism >= self.population {
            return bad("elitism must be smaller than the population".into());
        }
        let rates = [self.crossover_rate, self.subtree_mutation_rate, self.point_mutation_rate];
        if rates.iter().any(|r| !(0.0..=1.0).contains(r)) || rates.iter().sum::<f64>() > 1.0 + 1e-9 {
            return bad("operator rates must be in [0, 1] and sum to at most 1".into());
        }
        if !(0.0..=1.0).contains(&self.point_mutation_per_node)
            || !(0.0..=1.0).contains(&self.internal_point_bias)
        {
            return bad("point_mutation_per_node and internal_point_bias must be in [0, 1]".into());
        }
        let [lo, hi] = self.init_depth;
        if lo < 1 || lo > hi || hi > self.max_depth {
            return bad("init_depth must be [min, max] with 1 <= min <= max <= max_depth".into());
        }
        if self.max_depth > 64 || self.max_nodes < 1 {
            return bad(
                "max_depth must be at most 64 (the parser's default limit) and max_nodes at least 1".into()
            );
        }
        if self.trials == Some(0) || self.budget == 0 {
            return bad("trials and budget must be at least 1".into());
        }
        if self.validation_trials == 0 || self.selection_trials == 0 {
            return bad("validation_trials and selection_trials must be at least 1".into());
        }
        if self.finalists < 1 {
            return bad("finalists must be at least 1 (more than the population takes them all)".into());
        }
        Ok(())
    }
}
