//! The goals an evaluator serves, checked before any work: DDS-free, so each
//! refusal is a unit test. A goal is refused (with the reason, never any of
//! its text) when its digest is not that of what it carries (the digest
//! covers the task with its trial count, the set and the budget), when the
//! evaluator is pinned to another task and set, when a program does not
//! parse or a size is over its limit (the work, programs x trials x ticks x
//! modules, included: `telecube_world::limits`).

use std::sync::Arc;
use telecube_evolve::Spec;
use telecube_msgs::EvaluateGoal;
use telecube_program::{parse, PrimitiveSet, Program};
use telecube_world::limits::{
    MAX_BATCH, MAX_FILE_BYTES, MAX_GOAL_MODULE_TICKS, MAX_GOAL_PROGRAM_BYTES, MAX_PROGRAM_BYTES, MAX_TRIALS,
    PROGRAM_LIMITS,
};
use telecube_world::TaskSpec;

/// The one task and set an evaluator started with them serves (at any trial count).
pub struct Pinned {
    pub digest: String,
    pub trials: u32,
    pub what: String,
}

/// The last task and set goals carried, parsed: a run sends the same ones
/// batch after batch.
#[derive(Default)]
pub struct Parsed {
    /// The task and set texts, and what they read as.
    last: Option<(String, String, Read)>,
}

/// A goal's task and set as read, and the task's module count (which takes
/// laying a trial out: once per task, not per goal).
#[derive(Clone)]
struct Read {
    task: Arc<TaskSpec>,
    set: Arc<PrimitiveSet>,
    modules: u64,
}

impl Parsed {
    fn get(&mut self, goal: &EvaluateGoal) -> Result<Read, String> {
        if let Some((task_text, set_text, read)) = &self.last {
            if *task_text == goal.task && *set_text == goal.primitives {
                return Ok(read.clone());
            }
        }
        let task = TaskSpec::from_yaml(&goal.task).map_err(|e| format!("the task does not read: {e}"))?;
        let set = PrimitiveSet::from_yaml(&goal.primitives)
            .map_err(|e| format!("the primitive set does not read: {e}"))?;
        let modules = task.modules() as u64;
        let read = Read { task: Arc::new(task), set: Arc::new(set), modules };
        self.last = Some((goal.task.clone(), goal.primitives.clone(), read.clone()));
        Ok(read)
    }
}

/// A goal's task (at the goal's trial count), set, programs and module-ticks, read and checked.
pub type Checked = (Arc<TaskSpec>, Arc<PrimitiveSet>, Vec<Program>, u64);

/// Whether a goal may be served, and what it is: `Err` says why not.
pub fn check(goal: &EvaluateGoal, pinned: Option<&Pinned>, parsed: &mut Parsed) -> Result<Checked, String> {
    let max_text = MAX_FILE_BYTES as usize;
    if goal.task.len() > max_text || goal.primitives.len() > max_text {
        return Err(format!("a task or primitive set over {max_text} bytes"));
    }
    if goal.programs.is_empty() || goal.programs.len() > MAX_BATCH {
        return Err(format!("{} programs (1 to {MAX_BATCH} per goal)", goal.programs.len()));
    }
    if !(1..=MAX_TRIALS).contains(&goal.trials) || goal.budget == 0 {
        return Err(format!(
            "trials {} (1 to {MAX_TRIALS}), budget {} (at least 1)",
            goal.trials, goal.budget
        ));
    }
    let text: usize = goal.programs.iter().map(String::len).sum();
    if text > MAX_GOAL_PROGRAM_BYTES {
        return Err(format!("{text} bytes of programs (at most {MAX_GOAL_PROGRAM_BYTES} per goal)"));
    }
    let Read { task, set, modules } = parsed.get(goal)?;
    let mut task = (*task).clone();
    if let Some(pin) = pinned {
        task.trials = pin.trials;
        if Spec::digest(&task, &set, goal.budget) != pin.digest {
            return Err(format!(
                "it is for another task, primitive set or budget (digest {}), this evaluator serves only {} (digest {})",
                short(&goal.digest),
                pin.what,
                short(&pin.digest)
            ));
        }
    }
    task.trials = goal.trials;
    let digest = Spec::digest(&task, &set, goal.budget);
    if digest != goal.digest {
        return Err(format!(
            "its digest {} is not that of the task (at {} trials), primitive set and budget it carries ({})",
            short(&goal.digest),
            goal.trials,
            short(&digest)
        ));
    }
    let work =
        (u64::from(task.trials) * u64::from(task.ticks) * modules).saturating_mul(goal.programs.len() as u64);
    if work > MAX_GOAL_MODULE_TICKS {
        return Err(format!(
            "{:.2e} module-ticks of work ({} programs x {} trials x {} ticks x {} modules; at most {MAX_GOAL_MODULE_TICKS:.0e} per goal)",
            work as f64,
            goal.programs.len(),
            goal.trials,
            task.ticks,
            modules
        ));
    }
    let programs = goal
        .programs
        .iter()
        .enumerate()
        .map(|(i, text)| {
            if text.len() > MAX_PROGRAM_BYTES {
                return Err(format!("program {i} is over {MAX_PROGRAM_BYTES} bytes"));
            }
            parse(text, &set, PROGRAM_LIMITS)
                .map_err(|e| format!("program {i} does not parse: {}", e.redacted()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((Arc::new(task), set, programs, work))
}

fn short(digest: &str) -> &str {
    digest.get(..12).unwrap_or(digest)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn goal(programs: &[&str]) -> EvaluateGoal {
        let mut task = TaskSpec::from_yaml(include_str!("../../../params/tasks/tunnel.yaml")).unwrap();
        task.trials = 2;
        let set =
            PrimitiveSet::from_yaml(include_str!("../../../params/primitives/tunnel-gradient.yaml")).unwrap();
        let spec = Spec::of(&task, &set, 500);
        EvaluateGoal {
            task: spec.task_yaml,
            primitives: spec.set_yaml,
            budget: 500,
            trials: 2,
            seed: 1,
            programs: programs.iter().map(|p| p.to_string()).collect(),
            digest: Spec::digest(&task, &set, 500),
        }
    }

    #[test]
    fn a_goal_is_checked_before_it_is_served() {
        let mut parsed = Parsed::default();
        let ok = goal(&["(Move 4)"]);
        assert_eq!(check(&ok, None, &mut parsed).unwrap().2.len(), 1);
        let refused =
            |g: &EvaluateGoal, pin: Option<&Pinned>| check(g, pin, &mut Parsed::default()).unwrap_err();
        assert!(
            refused(&EvaluateGoal { digest: "00".repeat(32), ..ok.clone() }, None).contains("not that of")
        );
        let pin = Pinned { digest: "ff".repeat(32), trials: 4, what: "task \"sort\"".into() };
        assert!(refused(&ok, Some(&pin)).contains("serves only task \"sort\""));
        assert!(refused(&goal(&["(Move"]), None).contains("program 0 does not parse"));
        assert!(refused(&goal(&[]), None).contains("0 programs"));
        assert!(refused(&EvaluateGoal { trials: 0, ..ok.clone() }, None).contains("trials 0"));
        assert!(
            refused(&EvaluateGoal { task: "x: [".into(), ..ok.clone() }, None).contains("task does not read")
        );
        // The digest covers the trials; a goal over the work limit is refused before it is parsed.
        assert!(refused(&EvaluateGoal { trials: 3, ..ok.clone() }, None)
            .contains("not that of the task (at 3 trials)"));
        let mut task = TaskSpec::from_yaml(include_str!("../../../params/tasks/tunnel.yaml")).unwrap();
        task.trials = MAX_TRIALS;
        let set =
            PrimitiveSet::from_yaml(include_str!("../../../params/primitives/tunnel-gradient.yaml")).unwrap();
        let huge = EvaluateGoal {
            trials: MAX_TRIALS,
            digest: Spec::digest(&task, &set, 500),
            programs: vec!["(Move".into(); MAX_BATCH],
            ..ok.clone()
        };
        assert!(refused(&huge, None).contains("module-ticks of work (100000 programs x 10000 trials"));
        let pin_tunnel =
            Pinned { digest: Spec::digest(&task, &set, 500), trials: MAX_TRIALS, what: "tunnel".into() };
        assert_eq!(
            check(&ok, Some(&pin_tunnel), &mut Parsed::default()).unwrap().0.trials,
            2,
            "pinned at any trial count"
        );
        let secret = "(Move 4) secret-text";
        let e = refused(&goal(&[secret]), None);
        assert!(!e.contains("secret"), "{e}");
    }
}
