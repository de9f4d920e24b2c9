//! Who evaluates: the seam between the GP and the cores (or hosts) that run
//! its programs.
//!
//! A [`Batch`] is everything a cost depends on: the task (with its trial
//! count), the primitive set, the interpreter budget, the evaluation seed and
//! the programs. A program's cost is a pure function of these, so any
//! [`Evaluator`] that answers a batch (this host's cores, other hosts over
//! ROS 2, a mix, a batch answered twice) gives the run the same numbers: the
//! run's result cannot depend on who evaluated what.
//!
//! [`Spec`] is a batch's "what" without its programs and seed, as text that
//! travels (YAML of the task and the set) and its [`Spec::digest`], by which
//! an evaluator pinned to one task and set refuses the others.

use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use telecube_program::{Interpreter, PrimitiveSet, Program};
use telecube_world::{TaskError, TaskSpec};

/// A batch of programs to evaluate, with everything their costs depend on.
#[derive(Clone, Copy)]
pub struct Batch<'a> {
    /// The task, `trials` set to the trials each program is evaluated on.
    pub task: &'a TaskSpec,
    pub set: &'a PrimitiveSet,
    pub budget: u32,
    /// Every program of the batch is evaluated on the trials of this seed.
    pub seed: u64,
    pub programs: &'a [Program],
    /// How many of the batch's best programs (lowest costs, and any tied with
    /// the last of them) an evaluator that does not evaluate everything itself
    /// must have confirmed by a trusted taker before it answers: the
    /// generation's best and finalists, the winner.
    pub confirm: usize,
}

/// Why a batch could not be evaluated.
#[derive(Debug, thiserror::Error)]
pub enum EvaluationError {
    #[error(transparent)]
    Task(#[from] TaskError),
    #[error("evaluation stopped: {0}")]
    Stopped(String),
}

/// Answers batches: one mean cost per program, in the batch's order.
pub trait Evaluator: Sync {
    fn costs(&self, batch: &Batch<'_>) -> Result<Vec<f64>, EvaluationError>;

    /// How many times costs this evaluator answered were withdrawn since it
    /// started (they came from an evaluator found to answer wrong ones): a
    /// run that began before the last withdrawal may have used them, and
    /// starts again ([`crate::Run::drive`]).
    fn withdrawals(&self) -> u64 {
        0
    }
}

/// This host's cores (rayon's pool of the calling thread).
pub struct OnThisHost;

impl Evaluator for OnThisHost {
    fn costs(&self, batch: &Batch<'_>) -> Result<Vec<f64>, EvaluationError> {
        Ok(costs_here(batch, None)?)
    }
}

/// Ticks simulated on this host since the process started, and ticks the
/// evaluated trials have (they differ by the ticks of worlds that came to
/// rest, [`telecube_world::RestState`]). For throughput reports only.
static SIMULATED: AtomicU64 = AtomicU64::new(0);
static NOMINAL: AtomicU64 = AtomicU64::new(0);

/// (ticks simulated, ticks of the trials) by [`costs_here`] in this process so far.
pub fn ticks_here() -> (u64, u64) {
    (SIMULATED.load(Ordering::Relaxed), NOMINAL.load(Ordering::Relaxed))
}

/// The batch's costs on this host's cores; `done` (if given) counts finished programs.
pub fn costs_here(batch: &Batch<'_>, done: Option<&AtomicUsize>) -> Result<Vec<f64>, TaskError> {
    static NEVER: AtomicBool = AtomicBool::new(false);
    costs_until(batch, done, &NEVER).map(|costs| costs.expect("never stopped"))
}

/// Like [`costs_here`], until `stop` is set: then programs not yet started are
/// skipped and the answer is `None` (a cancelled goal stops within one
/// program's evaluation).
pub fn costs_until(
    batch: &Batch<'_>,
    done: Option<&AtomicUsize>,
    stop: &AtomicBool,
) -> Result<Option<Vec<f64>>, TaskError> {
    let costs: Vec<f64> = batch
        .programs
        .par_iter()
        .map_init(
            || Interpreter::new(batch.budget),
            |interp, p| {
                if stop.load(Ordering::Relaxed) {
                    return Ok(f64::NAN);
                }
                let Some(evaluation) = batch.task.evaluate_until(p, batch.seed, interp, stop)? else {
                    return Ok(f64::NAN);
                };
                SIMULATED.fetch_add(evaluation.ticks, Ordering::Relaxed);
                NOMINAL
                    .fetch_add(u64::from(batch.task.trials) * u64::from(batch.task.ticks), Ordering::Relaxed);
                if let Some(done) = done {
                    done.fetch_add(1, Ordering::Relaxed);
                }
                Ok(evaluation.mean)
            },
        )
        .collect::<Result<_, TaskError>>()?;
    Ok((!stop.load(Ordering::Relaxed)).then_some(costs))
}

/// What a batch is evaluated on, as it travels between hosts.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// The task as YAML (any trial count: batches carry theirs).
    pub task_yaml: String,
    /// The primitive set as YAML (its file form).
    pub set_yaml: String,
    pub budget: u32,
}

/// Version of what the digest covers and of the evaluation semantics: bump it
/// when a cost may change for the same task, set and program.
pub const EVALUATION_FORMAT: u32 = 2;

impl Spec {
    /// The travelling form of a task, set and budget.
    pub fn of(task: &TaskSpec, set: &PrimitiveSet, budget: u32) -> Spec {
        let task_yaml = serde_yaml_ng::to_string(task).expect("a task serializes");
        let set_yaml = serde_yaml_ng::to_string(&set.to_file()).expect("a primitive set serializes");
        Spec { task_yaml, set_yaml, budget }
    }

    /// SHA-256 (hex) over the evaluation format, the task (its trial count
    /// included: everything that sets the work), the primitive set and the
    /// budget, each in a canonical JSON form: equal digests mean equal costs.
    pub fn digest(task: &TaskSpec, set: &PrimitiveSet, budget: u32) -> String {
        use sha2::Digest as _;
        let canonical = serde_json::json!({
            "format": EVALUATION_FORMAT,
            "task": task,
            "primitives": set.to_file(),
            "budget": budget,
        });
        let hash = sha2::Sha256::digest(canonical.to_string().as_bytes());
        hash.iter().map(|b| format!("{b:02x}")).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use telecube_program::{parse, ParseLimits};

    const TASK: &str = include_str!("../../../params/tasks/tunnel.yaml");
    const SET: &str = include_str!("../../../params/primitives/tunnel-gradient.yaml");

    #[test]
    fn the_travelling_form_reads_back_to_the_same_digest() {
        let task = TaskSpec::from_yaml(TASK).unwrap();
        let set = PrimitiveSet::from_yaml(SET).unwrap();
        let spec = Spec::of(&task, &set, 500);
        let task2 = TaskSpec::from_yaml(&spec.task_yaml).unwrap();
        let set2 = PrimitiveSet::from_yaml(&spec.set_yaml).unwrap();
        assert_eq!(task2, task);
        assert_eq!(Spec::digest(&task2, &set2, 500), Spec::digest(&task, &set, 500));
        // The trial count sets the work: the digest covers it, and the budget.
        let mut more_trials = task.clone();
        more_trials.trials += 3;
        assert_ne!(Spec::digest(&more_trials, &set, 500), Spec::digest(&task, &set, 500));
        assert_ne!(Spec::digest(&task, &set, 501), Spec::digest(&task, &set, 500));
        let mut other = task.clone();
        other.ticks += 1;
        assert_ne!(Spec::digest(&other, &set, 500), Spec::digest(&task, &set, 500));
    }

    #[test]
    fn costs_here_counts_and_matches_one_by_one() {
        let mut task = TaskSpec::from_yaml(TASK).unwrap();
        task.trials = 2;
        let set = PrimitiveSet::from_yaml(SET).unwrap();
        let programs: Vec<Program> =
            ["(Move 4)", "(ProgN (Move (RandDir)) (SetReg 0 0.2))", "(If (HasNeighbor 2) (Move 5) (Move 4))"]
                .iter()
                .map(|t| parse(t, &set, ParseLimits::default()).unwrap())
                .collect();
        let batch = Batch { task: &task, set: &set, budget: 500, seed: 9, programs: &programs, confirm: 0 };
        let done = AtomicUsize::new(0);
        let costs = costs_here(&batch, Some(&done)).unwrap();
        assert_eq!(done.load(Ordering::Relaxed), programs.len());
        assert!(
            costs_until(&batch, None, &AtomicBool::new(true)).unwrap().is_none(),
            "a stopped batch has no costs"
        );
        for (p, c) in programs.iter().zip(&costs) {
            let one = task.evaluate(p, 9, &mut Interpreter::new(500)).unwrap().mean;
            assert_eq!(one.to_bits(), c.to_bits());
        }
    }
}
