//! The GP engine: breeds Telecube controller programs against the simulated
//! swarm, reproducibly.
//!
//! - [`config`]: the settings of a run (`params/gp/*.yaml`).
//! - [`operators`]: ramped half-and-half, tournament selection with optional
//!   lexicographic parsimony, subtree crossover, subtree and point mutation.
//! - [`engine`]: a run as a pure function of its settings and seed; generations,
//!   parallel evaluation (rayon), checkpoints that resume exactly.
//! - [`evaluate`]: who evaluates a batch of programs ([`Evaluator`]: this
//!   host's cores, or other hosts), and the digest of what a batch is run on.
//! - [`experiment`]: conditions x runs as described by `params/experiments/*.yaml`.
//! - [`stats`]: per-generation statistics, summaries, the Mann-Whitney U test.
//! - [`analysis`]: primitive usage, unused primitives, frequent subtrees, simplification.
//! - [`claims`]: an experiment's claims about its conditions, decided by tests.
//! - [`promote`]: the subtree of a stage's winners most worth a primitive of the next.
//!
//! Pure: no file or terminal I/O (the `telecube` binary does that), no DDS.

pub mod analysis;
pub mod claims;
pub mod config;
pub mod engine;
pub mod evaluate;
pub mod experiment;
pub mod operators;
pub mod promote;
pub mod stats;

pub use config::{ConfigError, GpConfig, Parsimony};
pub use engine::{Checkpoint, Driver, Flow, Run, RunError, State, Winner};
pub use evaluate::{Batch, EvaluationError, Evaluator, OnThisHost, Spec};
pub use stats::GenerationStats;
