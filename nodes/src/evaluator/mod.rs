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
//! not that of what it carries (the digest covers the task with its trial
//! count, the set and the budget), when the evaluator was started with a task
//! and primitive set (`task`, `primitives`) and the goal is for others, when a
//! program does not parse or a size is over its limit (the work, programs x
//! trials x ticks x modules, included: `limits.rs`), or when its client holds
//! [`MAX_GOALS_PER_CLIENT`] goals here or [`MAX_QUEUED_GOALS`] goals already
//! wait (busy). A goal is accepted as soon as it is checked; goals are
//! evaluated one at a time, each on every thread, the clients served in turn
//! ([`queue::FairQueue`]).
//!
//! Nobody can lock the others out: a result is sent when its client asks,
//! without anyone waiting for that (ros2-client patch 0004); results nobody
//! asked for are kept at most [`KEPT_RESULT_SECONDS`] and
//! [`MAX_KEPT_RESULTS`] of them. A goal runs at most `max_goal_seconds`
//! (then it is aborted with the reason); the goals of a client that has left
//! the domain (no writer of its participant in discovery for two checks a
//! second apart) are given up; a cancel request is answered at once and
//! honoured. A stopped goal stops within one tick of the simulation
//! (`TaskSpec::evaluate_until`), and SIGTERM or SIGINT stops every goal so.
//!
//! The default name is unique (`evaluator_<host>_<pid>`): several evaluators on
//! one domain each serve their own action, which `gp_node` and `telecube
//! evolve --evaluators` discover by name (`<namespace>/*/evaluate`).
//! Parameters: [`PARAMS`]; a params file sets them under `/**:` (the name is
//! not known in advance).

pub mod queue;

use crate::params::{param, Acts::*, Kind::*, ParamTable, Values};
use crate::shell::{data_qos, latched_qos, say, shutdown_signal, start_node, NodeShell, Throttle};
use anyhow::{Context as _, Result};
use queue::FairQueue;
use ros2_client::action::{AcceptedGoalHandle, ActionServerQosPolicies, AsyncActionServer, GoalEndStatus};
use ros2_client::action::{ExecutingGoalHandle, GoalId, ResultRetention};
use ros2_client::dds::rustdds::GUID;
use ros2_client::{ros2, ServiceMapping};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use telecube_evolve::evaluate::costs_until;
use telecube_evolve::{Batch, Spec};
use telecube_msgs::{EvaluateFeedback, EvaluateGoal, EvaluateResult};
use telecube_program::{parse, PrimitiveSet, Program};
use telecube_world::limits::{
    DEFAULT_MAX_GOAL_SECONDS, KEPT_RESULT_SECONDS, MAX_FILE_BYTES, MAX_GOAL_MODULE_TICKS,
    MAX_GOAL_PROGRAM_BYTES, MAX_KEPT_RESULTS, MAX_PROGRAM_BYTES,
};
#[cfg(doc)]
use telecube_world::limits::{MAX_GOALS_PER_CLIENT, MAX_QUEUED_GOALS};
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
        param("max_goal_seconds", Number(DEFAULT_MAX_GOAL_SECONDS, 1.0..=86_400.0), AtStartup, "longest one goal is worked on; then it is aborted with the reason"),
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

/// The one task and set an evaluator started with them serves (at any trial count).
struct Pinned {
    digest: String,
    trials: u32,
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
    /// Module-ticks the goal simulates (checked against the work limit).
    module_ticks: u64,
    stop: Arc<Stop>,
}

/// Why a goal stops before its end.
#[derive(Clone, Copy, Debug, PartialEq)]
enum StopWhy {
    Cancelled,
    ClientLeft,
    OverTime,
    Shutdown,
}

/// A goal's stop flag (looked at every tick) and the first reason it was set.
#[derive(Default)]
struct Stop {
    flag: AtomicBool,
    why: Mutex<Option<StopWhy>>,
}

impl Stop {
    fn set(&self, why: StopWhy) {
        self.why.lock().expect("stop").get_or_insert(why);
        self.flag.store(true, Ordering::Relaxed);
    }

    fn why(&self) -> Option<StopWhy> {
        *self.why.lock().expect("stop")
    }
}

/// A client of the action: the DDS participant (its GUID prefix) that sent the goal.
type Client = [u8; 12];

fn participant_of(guid: GUID) -> Client {
    let mut c = [0; 12];
    c.copy_from_slice(&guid.prefix.as_ref()[..12]);
    c
}

/// The goals accepted and not yet answered: their client and stop flag.
type Goals = Arc<Mutex<BTreeMap<GoalId, (Client, Arc<Stop>)>>>;

/// The last task and set goals carried, parsed: a run sends the same ones
/// batch after batch.
#[derive(Default)]
struct Parsed {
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
type Checked = (Arc<TaskSpec>, Arc<PrimitiveSet>, Vec<Program>, u64);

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

type Server = AsyncActionServer<EvaluateGoal, EvaluateResult, EvaluateFeedback>;

/// What an evaluator has done, said when it stops.
#[derive(Default)]
struct Served {
    goals: u64,
    programs: u64,
    refused: u64,
    busy_refused: u64,
    cancelled: u64,
    client_left: u64,
    over_time: u64,
    failed: u64,
    module_ticks: u64,
    busy: Duration,
}

/// Evaluates one accepted goal: feedback while it runs, then the result
/// (ABORTED with the error if the task cannot be laid out, CANCELED if a
/// cancel request came first). The result is sent when its client asks.
async fn execute(
    server: &Server,
    work: Work,
    cores: u32,
    limit: Duration,
    served: &Mutex<Served>,
) -> Result<()> {
    let executing = server
        .start_executing_goal(work.goal)
        .await
        .map_err(|e| anyhow::anyhow!("starting a goal: {e:?}"))?;
    let total = work.programs.len() as u32;
    let feedback = |done: u32| EvaluateFeedback { done, total, cores };
    if let Some(why) = work.stop.why() {
        return finish(server, executing, Outcome::Stopped(why, limit), cores, served, Duration::ZERO).await;
    }
    let _ = server.publish_feedback(executing.clone(), feedback(0)).await;
    let started = Instant::now();
    let done = Arc::new(AtomicUsize::new(0));
    let mut job = {
        let done = done.clone();
        let stop = work.stop.clone();
        tokio::task::spawn_blocking(move || {
            let batch = Batch {
                task: &work.task,
                set: &work.set,
                budget: work.budget,
                seed: work.seed,
                programs: &work.programs,
                // It evaluates everything itself: nothing to confirm.
                confirm: 0,
            };
            costs_until(&batch, Some(&done), &stop.flag).map(|costs| costs.map(|c| (c, work.module_ticks)))
        })
    };
    let mut every = tokio::time::interval(Duration::from_millis(250));
    every.tick().await;
    let over_time = tokio::time::sleep(limit);
    tokio::pin!(over_time);
    let outcome = loop {
        tokio::select! {
            finished = &mut job => break finished,
            _ = &mut over_time, if work.stop.why().is_none() => work.stop.set(StopWhy::OverTime),
            // A goal being stopped is no longer executing (ros2-client would log an error).
            _ = every.tick(), if work.stop.why().is_none() => {
                let _ = server.publish_feedback(executing.clone(), feedback(done.load(Ordering::Relaxed) as u32)).await;
            }
        }
    };
    let outcome = match outcome {
        Ok(Ok(Some((costs, module_ticks)))) => Outcome::Costs(costs, module_ticks),
        Ok(Ok(None)) => Outcome::Stopped(work.stop.why().unwrap_or(StopWhy::Cancelled), limit),
        Ok(Err(e)) => Outcome::Failed(e.to_string()),
        Err(e) => Outcome::Failed(format!("evaluation failed: {e}")),
    };
    finish(server, executing, outcome, cores, served, started.elapsed()).await
}

/// How a goal ended.
enum Outcome {
    Costs(Vec<f64>, u64),
    /// Stopped before its end, and why (with the time limit, to say it).
    Stopped(StopWhy, Duration),
    Failed(String),
}

/// Counts a goal's outcome and hands its result to the action server.
async fn finish(
    server: &Server,
    executing: ExecutingGoalHandle<EvaluateGoal>,
    outcome: Outcome,
    cores: u32,
    served: &Mutex<Served>,
    busy: Duration,
) -> Result<()> {
    let (status, result) = {
        let mut s = served.lock().expect("served");
        s.busy += busy;
        match outcome {
            Outcome::Costs(costs, module_ticks) => {
                s.goals += 1;
                s.programs += costs.len() as u64;
                s.module_ticks += module_ticks;
                (
                    GoalEndStatus::Succeeded,
                    EvaluateResult { costs, module_ticks, cores, error: String::new() },
                )
            }
            Outcome::Stopped(StopWhy::OverTime, limit) => {
                s.over_time += 1;
                let error = format!(
                    "it took over {:.0} s, this evaluator's limit for one goal (max_goal_seconds): send fewer programs or trials a goal",
                    limit.as_secs_f64()
                );
                (GoalEndStatus::Aborted, EvaluateResult { cores, error, ..Default::default() })
            }
            Outcome::Stopped(why, _) => {
                let error = match why {
                    StopWhy::ClientLeft => {
                        s.client_left += 1;
                        "given up: its client has left"
                    }
                    StopWhy::Shutdown => "the evaluator is shutting down",
                    _ => {
                        s.cancelled += 1;
                        "cancelled"
                    }
                };
                let error = error.to_string();
                (GoalEndStatus::Canceled, EvaluateResult { cores, error, ..Default::default() })
            }
            Outcome::Failed(error) => {
                s.failed += 1;
                (GoalEndStatus::Aborted, EvaluateResult { cores, error, ..Default::default() })
            }
        }
    };
    server
        .send_result_response(executing, status, result)
        .await
        .map_err(|e| anyhow::anyhow!("sending a result: {e:?}"))
}

/// Answers cancel requests for as long as it runs: the goals named that are
/// still accepted or executing are cancelled (their flag set), the others not.
async fn serve_cancels(server: Arc<Server>, goals: Goals, log: ros2_client::NodeLoggingHandle) {
    let mut said = Throttle::default();
    loop {
        let Ok(request) = server.receive_cancel_request().await else { continue };
        let goals: Vec<GoalId> = {
            let goals = goals.lock().expect("goals");
            request
                .goals()
                .filter(|g| match goals.get(g) {
                    Some((_, stop)) => {
                        stop.set(StopWhy::Cancelled);
                        true
                    }
                    None => false,
                })
                .collect()
        };
        if let Err(e) = server.respond_to_cancel_requests(&request, goals.iter().copied()).await {
            if let Some(more) = said.may_say() {
                say(&log, ros2::LogLevel::Warn, &format!("answering a cancel request: {e:?}{more}"));
            }
        } else if let Some(more) = said.may_say() {
            say(&log, ros2::LogLevel::Info, &format!("cancelled {} goals on request{more}", goals.len()));
        }
    }
}

/// How often the evaluator looks for the clients of its goals in discovery.
const CLIENT_CHECK_PERIOD: Duration = Duration::from_secs(1);

/// Gives up the goals of clients that have left the domain: a client none of
/// whose participant's writers discovery knows, two looks in a row (a
/// participant that leaves says so; one that dies is forgotten when its
/// lease ends).
async fn give_up_for_clients_gone(participant: ros2_client::dds::rustdds::DomainParticipant, goals: Goals) {
    let mut missed: BTreeMap<Client, u32> = BTreeMap::new();
    let mut every = tokio::time::interval(CLIENT_CHECK_PERIOD);
    loop {
        every.tick().await;
        let clients: std::collections::BTreeSet<Client> =
            goals.lock().expect("goals").values().map(|(c, _)| *c).collect();
        if clients.is_empty() {
            missed.clear();
            continue;
        }
        let present: std::collections::BTreeSet<Client> = participant
            .discovered_writers()
            .iter()
            .map(|w| participant_of(w.writer_proxy.remote_writer_guid))
            .collect();
        missed.retain(|c, _| clients.contains(c));
        for c in clients {
            let n = missed.entry(c).or_default();
            *n = if present.contains(&c) { 0 } else { *n + 1 };
        }
        for (client, stop) in goals.lock().expect("goals").values() {
            if missed.get(client).is_some_and(|&n| n >= 2) {
                stop.set(StopWhy::ClientLeft);
            }
        }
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

    server.set_result_retention(ResultRetention {
        max_age: Duration::from_secs(KEPT_RESULT_SECONDS),
        max_count: MAX_KEPT_RESULTS,
    });
    let served = Arc::new(Mutex::new(Served::default()));
    let goals: Goals = Arc::default();
    let queue: Arc<Mutex<FairQueue<Client, Work>>> = Arc::default();
    let queued = Arc::new(tokio::sync::Notify::new());
    let limit = Duration::from_secs_f64(values.number("max_goal_seconds")?);
    let mut helpers = tokio::task::JoinSet::new();
    {
        let server = server.clone();
        helpers.spawn(async move {
            // It ends only if the result requests' reader fails.
            let _ = server.serve_result_requests().await;
        });
    }
    helpers.spawn(serve_cancels(server.clone(), goals.clone(), node.logging_handle()));
    helpers.spawn(give_up_for_clients_gone(shell.context()?.domain_participant(), goals.clone()));
    let executor = {
        let (server, served, goals, queue, queued, log) = (
            server.clone(),
            served.clone(),
            goals.clone(),
            queue.clone(),
            queued.clone(),
            node.logging_handle(),
        );
        tokio::spawn(async move {
            let mut trouble = Throttle::default();
            loop {
                let next = queue.lock().expect("queue").pop();
                let Some((client, work)) = next else {
                    queued.notified().await;
                    continue;
                };
                let id = work.goal.goal_id();
                if let Err(e) = execute(&server, work, cores, limit, &served).await {
                    if let Some(more) = trouble.may_say() {
                        say(&log, ros2::LogLevel::Warn, &format!("{e:#}{more}"));
                    }
                }
                queue.lock().expect("queue").finished(&client);
                goals.lock().expect("goals").remove(&id);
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
                let client = participant_of(GUID::from(handle.request_id().writer_gid));
                // Room for its client first: a busy evaluator refuses before any parsing.
                let busy = queue.lock().expect("queue").refusal(&client);
                let checked = match busy {
                    None => check(&goal, pinned.as_ref(), &mut parsed),
                    Some(reason) => Err(reason),
                };
                match checked {
                    Ok((task, set, programs, module_ticks)) => {
                        // Accepted at once, as ROS 2 expects; evaluated in turn.
                        let accepted = match server.accept_goal(handle).await {
                            Ok(a) => a,
                            Err(e) => {
                                say(&node, ros2::LogLevel::Warn, &format!("accepting a goal: {e:?}"));
                                continue;
                            }
                        };
                        let stop = Arc::new(Stop::default());
                        goals.lock().expect("goals").insert(accepted.goal_id(), (client, stop.clone()));
                        let work = Work { goal: accepted, task, set, budget: goal.budget, seed: goal.seed, programs, module_ticks, stop };
                        queue.lock().expect("queue").push(client, work);
                        queued.notify_one();
                    }
                    Err(reason) => {
                        {
                            let mut s = served.lock().expect("served");
                            if reason.starts_with("busy") { s.busy_refused += 1 } else { s.refused += 1 }
                        }
                        if let Some(more) = refusals.may_say() {
                            say(&node, ros2::LogLevel::Warn, &format!("refused a batch of {} programs: {reason}{more}", goal.programs.len()));
                        }
                        let _ = server.reject_goal(handle).await;
                    }
                }
            }
        }
    }
    // Every goal stops within a tick; the one executing answers CANCELED.
    for (_, stop) in goals.lock().expect("goals").values() {
        stop.set(StopWhy::Shutdown);
    }
    let _ = tokio::time::timeout(Duration::from_secs(1), async {
        while !goals.lock().expect("goals").is_empty() {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })
    .await;
    executor.abort();
    helpers.abort_all();
    let s = served.lock().expect("served");
    say(
        &node,
        ros2::LogLevel::Info,
        &format!(
            "{}: served {} batches, {} programs ({:.0} programs/s while busy, {:.2e} module-ticks), refused {} (and {} while busy), cancelled {}, failed {}, given up for clients that left {}, over time {}",
            shell.name,
            s.goals,
            s.programs,
            s.programs as f64 / s.busy.as_secs_f64().max(1e-9),
            s.module_ticks as f64,
            s.refused,
            s.busy_refused,
            s.cancelled,
            s.failed,
            s.client_left,
            s.over_time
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
                trials: task.trials,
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
