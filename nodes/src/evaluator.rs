//! `evaluator`: fitness evaluation as a ROS 2 action, on every core of its host.
//!
//! It serves `telecube_msgs/action/Evaluate` on `~/evaluate`
//! (`/telecube/<name>/evaluate`): a goal carries a batch of programs with the
//! task and primitive set (as YAML), budget, trials and evaluation seed and
//! the digest of what it is evaluated on; the result is each program's mean
//! cost, in order (telecube_evolve::evaluate: the same numbers as any other
//! host's). Feedback says how many programs are done; the first one, before
//! any evaluation, says how many cores the evaluator has (the action's goal
//! response is action_msgs' and has no room for it).
//!
//! A goal is refused (rejected, and said with the reason) when its digest is
//! not that of what it carries, when the evaluator was started with a task and
//! primitive set (`task`, `primitives`) and the goal is for others, or when a
//! program does not parse or a size is over its limit. A goal is accepted as
//! soon as it is checked and evaluated in turn, one at a time in the order
//! accepted; each uses every thread.
//!
//! The default name is unique (`evaluator_<host>_<pid>`): several evaluators on
//! one domain each serve their own action, which `gp_node` and `telecube
//! evolve --evaluators` discover by name (`<namespace>/*/evaluate`).
//! Parameters: [`PARAMS`]; a params file sets them under `/**:` (the name is
//! not known in advance).

use crate::params::{param, Acts::*, Kind::*, ParamTable, Values};
use crate::shell::{data_qos, latched_qos, say, shutdown_signal, start_node, NodeShell, Throttle};
use anyhow::{Context as _, Result};
use ros2_client::action::{AcceptedGoalHandle, ActionServerQosPolicies, AsyncActionServer, GoalEndStatus};
use ros2_client::{ros2, ServiceMapping};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use telecube_evolve::evaluate::costs_here;
use telecube_evolve::{Batch, Spec};
use telecube_msgs::{EvaluateFeedback, EvaluateGoal, EvaluateResult};
use telecube_program::{parse, PrimitiveSet, Program};
use telecube_world::limits::{MAX_FILE_BYTES, MAX_PROGRAM_BYTES};
use telecube_world::TaskSpec;

pub const NODE: &str = "evaluator";

pub use telecube_farm::ros::action_type;

// The goal limits are stated with the others, in telecube_world::limits.
pub use telecube_world::limits::{MAX_BATCH, MAX_TRIALS, PROGRAM_LIMITS};

#[rustfmt::skip]
pub const PARAMS: ParamTable = ParamTable {
    node: "evaluator",
    params: &[
        param("task", Text(""), AtStartup, "task file this evaluator serves only (with primitives); empty: any task a goal carries"),
        param("primitives", Text(""), AtStartup, "primitive set this evaluator serves only (with task); empty: any set a goal carries"),
        param("budget", Integer(telecube_program::DEFAULT_BUDGET as i64, 1..=u32::MAX as i64), AtStartup, "interpreter budget served, with task and primitives (the GP settings' budget)"),
        param("threads", Integer(0, 0..=telecube_world::limits::MAX_THREADS as i64), AtStartup, "threads to evaluate on; 0: every core"),
        param("file_roots", Text(""), AtStartup, "directories parameters may name files in, ':'-separated; empty: the working directory and the install's share/telecube_nodes"),
    ],
    restart_hint: "restart the evaluator",
};

/// A name no other evaluator on the domain has: `evaluator_<host>_<pid>`.
pub fn default_name() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    let host: String = host
        .trim()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' })
        .collect();
    let host = host.trim_matches('_');
    let host = if host.is_empty() || host.starts_with(|c: char| c.is_ascii_digit()) { "host" } else { host };
    format!("evaluator_{host}_{}", std::process::id())
}

/// The one task and set an evaluator started with them serves.
struct Pinned {
    digest: String,
    what: String,
}

/// A goal checked and parsed, ready to evaluate.
struct Work {
    goal: AcceptedGoalHandle<EvaluateGoal>,
    task: Arc<TaskSpec>,
    set: Arc<PrimitiveSet>,
    budget: u32,
    seed: u64,
    programs: Vec<Program>,
}

/// The last task and set goals carried, parsed: a run sends the same ones
/// batch after batch.
#[derive(Default)]
struct Parsed {
    /// The task and set texts, and what they read as.
    last: Option<(String, String, Arc<TaskSpec>, Arc<PrimitiveSet>)>,
}

impl Parsed {
    fn get(&mut self, goal: &EvaluateGoal) -> Result<(Arc<TaskSpec>, Arc<PrimitiveSet>), String> {
        if let Some((task_text, set_text, task, set)) = &self.last {
            if *task_text == goal.task && *set_text == goal.primitives {
                return Ok((task.clone(), set.clone()));
            }
        }
        let task = TaskSpec::from_yaml(&goal.task).map_err(|e| format!("the task does not read: {e}"))?;
        let set = PrimitiveSet::from_yaml(&goal.primitives)
            .map_err(|e| format!("the primitive set does not read: {e}"))?;
        let (task, set) = (Arc::new(task), Arc::new(set));
        self.last = Some((goal.task.clone(), goal.primitives.clone(), task.clone(), set.clone()));
        Ok((task, set))
    }
}

/// A goal's task, set and programs, read and checked.
type Checked = (Arc<TaskSpec>, Arc<PrimitiveSet>, Vec<Program>);

/// Whether a goal may be served, and what it is: `Err` says why not.
fn check(goal: &EvaluateGoal, pinned: Option<&Pinned>, parsed: &mut Parsed) -> Result<Checked, String> {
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
    if let Some(pin) = pinned {
        if goal.digest != pin.digest {
            return Err(format!(
                "it is for another task, primitive set or budget (digest {}), this evaluator serves only {} (digest {})",
                short(&goal.digest),
                pin.what,
                short(&pin.digest)
            ));
        }
    }
    let (task, set) = parsed.get(goal)?;
    let digest = Spec::digest(&task, &set, goal.budget);
    if digest != goal.digest {
        return Err(format!(
            "its digest {} is not that of the task, primitive set and budget it carries ({})",
            short(&goal.digest),
            short(&digest)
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
    Ok((task, set, programs))
}

fn short(digest: &str) -> &str {
    digest.get(..12).unwrap_or(digest)
}

type Server = AsyncActionServer<EvaluateGoal, EvaluateResult, EvaluateFeedback>;

/// What an evaluator has done, said when it stops.
#[derive(Default)]
struct Served {
    goals: u64,
    programs: u64,
    refused: u64,
    failed: u64,
    module_ticks: u64,
    busy: Duration,
}

/// Evaluates one accepted goal: feedback while it runs, then the result
/// (ABORTED with the error if the task cannot be laid out).
async fn execute(server: &Server, work: Work, cores: u32, served: &std::sync::Mutex<Served>) -> Result<()> {
    let executing = server
        .start_executing_goal(work.goal.clone())
        .await
        .map_err(|e| anyhow::anyhow!("starting a goal: {e:?}"))?;
    let total = work.programs.len() as u32;
    let feedback = |done: u32| EvaluateFeedback { done, total, cores };
    let _ = server.publish_feedback(executing.clone(), feedback(0)).await;
    let started = Instant::now();
    let done = Arc::new(AtomicUsize::new(0));
    let mut job = {
        let done = done.clone();
        tokio::task::spawn_blocking(move || {
            let batch = Batch {
                task: &work.task,
                set: &work.set,
                budget: work.budget,
                seed: work.seed,
                programs: &work.programs,
            };
            let ticks = batch.task.module_ticks() * work.programs.len() as u64;
            costs_here(&batch, Some(&done)).map(|costs| (costs, ticks))
        })
    };
    let mut every = tokio::time::interval(Duration::from_millis(250));
    every.tick().await;
    let outcome = loop {
        tokio::select! {
            finished = &mut job => break finished,
            _ = every.tick() => {
                let _ = server.publish_feedback(executing.clone(), feedback(done.load(Ordering::Relaxed) as u32)).await;
            }
        }
    };
    let outcome =
        outcome.map_err(|e| format!("evaluation failed: {e}")).and_then(|r| r.map_err(|e| e.to_string()));
    let (status, result) = match outcome {
        Ok((costs, module_ticks)) => {
            let mut s = served.lock().expect("served");
            s.goals += 1;
            s.programs += costs.len() as u64;
            s.module_ticks += module_ticks;
            s.busy += started.elapsed();
            (GoalEndStatus::Succeeded, EvaluateResult { costs, module_ticks, cores, error: String::new() })
        }
        Err(error) => {
            served.lock().expect("served").failed += 1;
            (GoalEndStatus::Aborted, EvaluateResult { cores, error, ..Default::default() })
        }
    };
    // The result goes when the client asks for it; a client that is gone never does.
    match tokio::time::timeout(
        Duration::from_secs(30),
        server.send_result_response(executing, status, result),
    )
    .await
    {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => anyhow::bail!("sending a result: {e:?}"),
        Err(_) => anyhow::bail!("no client asked for a result within 30 s"),
    }
}

pub async fn run(shell: NodeShell) -> Result<()> {
    let values = PARAMS.read(&shell.args.params)?;
    crate::files::set_roots(&values.text("file_roots")?)?;
    let pinned = pinned(&values)?;
    let threads: usize = values.count("threads")?;
    if threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .context("starting the evaluation threads")?;
    }
    let cores = rayon::current_num_threads() as u32;
    let mut node = start_node(&shell, PARAMS, &values, None, None)?;
    let name = shell.private("evaluate")?;
    let qos = ActionServerQosPolicies {
        goal_service: data_qos(10),
        result_service: data_qos(10),
        cancel_service: data_qos(10),
        feedback_publisher: data_qos(10),
        status_publisher: latched_qos(),
    };
    let server = Arc::new(AsyncActionServer::new(
        node.create_action_server::<EvaluateGoal, EvaluateResult, EvaluateFeedback>(
            ServiceMapping::Enhanced,
            &name,
            &action_type(),
            qos,
        )
        .map_err(|e| anyhow::anyhow!("creating the action {name}: {e:?}"))?,
    ));
    let serves =
        pinned.as_ref().map_or("any task and primitive set a goal carries".to_string(), |p| p.what.clone());
    say(
        &node,
        ros2::LogLevel::Info,
        &format!("{}: evaluating on {cores} threads at {name}; serves {serves}", shell.name),
    );

    let served = Arc::new(std::sync::Mutex::new(Served::default()));
    let (queue, mut accepted) = tokio::sync::mpsc::unbounded_channel::<Work>();
    let executor = {
        let (server, served, log) = (server.clone(), served.clone(), node.logging_handle());
        tokio::spawn(async move {
            let mut trouble = Throttle::default();
            while let Some(work) = accepted.recv().await {
                if let Err(e) = execute(&server, work, cores, &served).await {
                    if let Some(more) = trouble.may_say() {
                        say(&log, ros2::LogLevel::Warn, &format!("{e:#}{more}"));
                    }
                }
            }
        })
    };
    let mut parsed = Parsed::default();
    let mut refusals = Throttle::default();
    let mut shutdown = Box::pin(shutdown_signal());
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            new = server.receive_new_goal() => {
                let handle = match new {
                    Ok(h) => h,
                    Err(e) => {
                        if let Some(more) = refusals.may_say() {
                            say(&node, ros2::LogLevel::Warn, &format!("a goal could not be read: {e:?}{more}"));
                        }
                        continue;
                    }
                };
                let Some(goal) = server.get_new_goal(handle.clone()) else { continue };
                match check(&goal, pinned.as_ref(), &mut parsed) {
                    Ok((task, set, programs)) => {
                        // Accepted at once, as ROS 2 expects; evaluated in turn.
                        let accepted = match server.accept_goal(handle).await {
                            Ok(a) => a,
                            Err(e) => {
                                say(&node, ros2::LogLevel::Warn, &format!("accepting a goal: {e:?}"));
                                continue;
                            }
                        };
                        let mut task_for_trials = (*task).clone();
                        task_for_trials.trials = goal.trials;
                        let work = Work {
                            goal: accepted,
                            task: Arc::new(task_for_trials),
                            set,
                            budget: goal.budget,
                            seed: goal.seed,
                            programs,
                        };
                        let _ = queue.send(work);
                    }
                    Err(reason) => {
                        served.lock().expect("served").refused += 1;
                        if let Some(more) = refusals.may_say() {
                            say(&node, ros2::LogLevel::Warn, &format!("refused a batch of {} programs: {reason}{more}", goal.programs.len()));
                        }
                        let _ = server.reject_goal(handle).await;
                    }
                }
            }
        }
    }
    executor.abort();
    let s = served.lock().expect("served");
    say(
        &node,
        ros2::LogLevel::Info,
        &format!(
            "{}: served {} batches, {} programs ({:.0} programs/s while busy, {:.2e} module-ticks), refused {}, failed {}",
            shell.name,
            s.goals,
            s.programs,
            s.programs as f64 / s.busy.as_secs_f64().max(1e-9),
            s.module_ticks as f64,
            s.refused,
            s.failed
        ),
    );
    Ok(())
}

/// The task and set `task` and `primitives` pin, if given (both or neither).
fn pinned(values: &Values) -> Result<Option<Pinned>> {
    let (task_file, set_file) = (values.text("task")?, values.text("primitives")?);
    match (task_file.is_empty(), set_file.is_empty()) {
        (true, true) => Ok(None),
        (false, false) => {
            let read = crate::shell::read_file;
            let task = TaskSpec::from_yaml(&read(&task_file)?).with_context(|| task_file.clone())?;
            let set = PrimitiveSet::from_yaml(&read(&set_file)?).with_context(|| set_file.clone())?;
            let budget: u32 = values.count("budget")?;
            Ok(Some(Pinned {
                digest: Spec::digest(&task, &set, budget),
                what: format!("task \"{}\" with primitives \"{}\", budget {budget}", task.name, set.name),
            }))
        }
        _ => anyhow::bail!(
            "task and primitives are given together (an evaluator serves one pair) or not at all"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn goal(programs: &[&str]) -> EvaluateGoal {
        let task = TaskSpec::from_yaml(include_str!("../../params/tasks/tunnel.yaml")).unwrap();
        let set =
            PrimitiveSet::from_yaml(include_str!("../../params/primitives/tunnel-gradient.yaml")).unwrap();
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
        let pin = Pinned { digest: "ff".repeat(32), what: "task \"sort\"".into() };
        assert!(refused(&ok, Some(&pin)).contains("serves only task \"sort\""));
        assert!(refused(&goal(&["(Move"]), None).contains("program 0 does not parse"));
        assert!(refused(&goal(&[]), None).contains("0 programs"));
        assert!(refused(&EvaluateGoal { trials: 0, ..ok.clone() }, None).contains("trials 0"));
        assert!(
            refused(&EvaluateGoal { task: "x: [".into(), ..ok.clone() }, None).contains("task does not read")
        );
        let secret = "(Move 4) secret-text";
        let e = refused(&goal(&[secret]), None);
        assert!(!e.contains("secret"), "{e}");
    }

    #[test]
    fn default_names_are_ros_names() {
        let n = default_name();
        assert!(
            n.starts_with("evaluator_") && n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'),
            "{n}"
        );
        assert!(ros2_client::NodeName::new("/telecube", &n).is_ok());
    }
}
