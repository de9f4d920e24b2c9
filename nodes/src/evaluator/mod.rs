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

pub mod goals;
pub mod queue;
pub mod settings;

use crate::lifecycle::{Role, Stop};
use anyhow::{Context as _, Result};
use goals::{check, Parsed, Pinned};
use queue::FairQueue;
use ros2_client::action::NewGoalHandle;
use ros2_client::action::{AcceptedGoalHandle, ActionServerQosPolicies, AsyncActionServer, GoalEndStatus};
use ros2_client::action::{ExecutingGoalHandle, GoalId, ResultRetention};
use ros2_client::dds::rustdds::GUID;
use ros2_client::Node;
use ros2_client::{ros2, ServiceMapping};
pub use settings::{default_name, Settings, PARAMS};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use telecube_evolve::evaluate::costs_until;
use telecube_evolve::Batch;
use telecube_msgs::{EvaluateFeedback, EvaluateGoal, EvaluateResult};
use telecube_program::{PrimitiveSet, Program};
use telecube_ros::params::{ParamTable, Values};
use telecube_ros::{data_qos, latched_qos, say, NodeShell, Throttle};
use telecube_world::limits::{KEPT_RESULT_SECONDS, MAX_KEPT_RESULTS};
#[cfg(doc)]
use telecube_world::limits::{MAX_GOALS_PER_CLIENT, MAX_QUEUED_GOALS};
use telecube_world::TaskSpec;

pub const NODE: &str = "evaluator";

pub use telecube_msgs::evaluate_action_type as action_type;

// The goal limits are stated with the others, in telecube_world::limits.
pub use telecube_world::limits::{MAX_BATCH, MAX_TRIALS, PROGRAM_LIMITS};

/// A goal checked and parsed, ready to evaluate.
struct Job {
    goal: AcceptedGoalHandle<EvaluateGoal>,
    task: Arc<TaskSpec>,
    set: Arc<PrimitiveSet>,
    budget: u32,
    seed: u64,
    programs: Vec<Program>,
    /// Module-ticks the goal simulates (checked against the work limit).
    module_ticks: u64,
    stop: Arc<GoalStop>,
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
struct GoalStop {
    flag: AtomicBool,
    why: Mutex<Option<StopWhy>>,
}

impl GoalStop {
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
type Goals = Arc<Mutex<BTreeMap<GoalId, (Client, Arc<GoalStop>)>>>;

type Server = AsyncActionServer<EvaluateGoal, EvaluateResult, EvaluateFeedback>;

/// What an evaluator has done, said when it stops.
#[derive(Default, serde::Serialize)]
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
    job: Job,
    cores: u32,
    limit: Duration,
    served: &Mutex<Served>,
) -> Result<()> {
    let executing =
        server.start_executing_goal(job.goal).await.map_err(|e| anyhow::anyhow!("starting a goal: {e:?}"))?;
    let total = job.programs.len() as u32;
    let feedback = |done: u32| EvaluateFeedback { done, total, cores };
    if let Some(why) = job.stop.why() {
        return answer(server, executing, Outcome::Stopped(why, limit), cores, served, Duration::ZERO).await;
    }
    let _ = server.publish_feedback(executing.clone(), feedback(0)).await;
    let started = Instant::now();
    let done = Arc::new(AtomicUsize::new(0));
    let stop = job.stop.clone();
    let mut evaluation = {
        let (done, stop) = (done.clone(), stop.clone());
        tokio::task::spawn_blocking(move || {
            let batch = Batch {
                task: &job.task,
                set: &job.set,
                budget: job.budget,
                seed: job.seed,
                programs: &job.programs,
                // It evaluates everything itself: nothing to confirm.
                confirm: 0,
            };
            costs_until(&batch, Some(&done), &stop.flag).map(|costs| costs.map(|c| (c, job.module_ticks)))
        })
    };
    let mut every = tokio::time::interval(Duration::from_millis(250));
    every.tick().await;
    let over_time = tokio::time::sleep(limit);
    tokio::pin!(over_time);
    let outcome = loop {
        tokio::select! {
            finished = &mut evaluation => break finished,
            _ = &mut over_time, if stop.why().is_none() => stop.set(StopWhy::OverTime),
            // A goal being stopped is no longer executing (ros2-client would log an error).
            _ = every.tick(), if stop.why().is_none() => {
                let _ = server.publish_feedback(executing.clone(), feedback(done.load(Ordering::Relaxed) as u32)).await;
            }
        }
    };
    let outcome = match outcome {
        Ok(Ok(Some((costs, module_ticks)))) => Outcome::Costs(costs, module_ticks),
        Ok(Ok(None)) => Outcome::Stopped(stop.why().unwrap_or(StopWhy::Cancelled), limit),
        Ok(Err(e)) => Outcome::Failed(e.to_string()),
        Err(e) => Outcome::Failed(format!("evaluation failed: {e}")),
    };
    answer(server, executing, outcome, cores, served, started.elapsed()).await
}

/// How a goal ended.
enum Outcome {
    Costs(Vec<f64>, u64),
    /// Stopped before its end, and why (with the time limit, to say it).
    Stopped(StopWhy, Duration),
    Failed(String),
}

/// Counts a goal's outcome and hands its result to the action server.
async fn answer(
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

/// The evaluator node: its action server, the goals accepted and the queue
/// they wait in, and the tasks that serve results, cancels and departures.
pub struct Evaluator {
    server: Arc<Server>,
    pinned: Option<Pinned>,
    served: Arc<Mutex<Served>>,
    goals: Goals,
    queue: Arc<Mutex<FairQueue<Client, Job>>>,
    queued: Arc<tokio::sync::Notify>,
    helpers: tokio::task::JoinSet<()>,
    parsed: Parsed,
    refusals: Throttle,
    /// What it served, as a `"served"` record when it stops (`report_file`).
    report: telecube_ros::report::Report,
}

impl Role for Evaluator {
    type Settings = Settings;
    const PARAMS: ParamTable = PARAMS;

    const NAME: &'static str = NODE;

    fn default_name() -> String {
        default_name()
    }

    fn settings(values: &Values, _shell: &NodeShell) -> Result<Settings> {
        let s = Settings::from(values)?;
        if s.threads > 0 {
            rayon::ThreadPoolBuilder::new()
                .num_threads(s.threads)
                .build_global()
                .context("starting the evaluation threads")?;
        }
        Ok(s)
    }

    async fn start(node: &mut Node, shell: &NodeShell, s: Settings) -> Result<Evaluator> {
        let cores = rayon::current_num_threads() as u32;
        let name = shell.private("evaluate")?;
        let server = Arc::new(action_server(node, &name)?);
        let serves = s
            .pinned
            .as_ref()
            .map_or("any task and primitive set a goal carries".to_string(), |p| p.what.clone());
        let text = format!("{}: evaluating on {cores} threads at {name}; serves {serves}", shell.name);
        say(node, ros2::LogLevel::Info, &text);
        let mut e = Evaluator {
            server,
            pinned: s.pinned,
            served: Arc::default(),
            goals: Arc::default(),
            queue: Arc::default(),
            queued: Arc::new(tokio::sync::Notify::new()),
            helpers: tokio::task::JoinSet::new(),
            parsed: Parsed::default(),
            refusals: Throttle::default(),
            report: telecube_ros::report::Report::open(&s.report_file, false)?,
        };
        let server = e.server.clone();
        // It ends only if the result requests' reader fails.
        e.helpers.spawn(async move { drop(server.serve_result_requests().await) });
        e.helpers.spawn(serve_cancels(e.server.clone(), e.goals.clone(), node.logging_handle()));
        e.helpers.spawn(give_up_for_clients_gone(shell.context()?.domain_participant(), e.goals.clone()));
        e.helpers.spawn(e.executor(cores, s.limit, node.logging_handle()));
        Ok(e)
    }

    async fn run(&mut self, node: &mut Node, _shell: &NodeShell, stop: &Stop) -> Result<()> {
        loop {
            let server = self.server.clone();
            tokio::select! {
                _ = stop.wait() => return Ok(()),
                new = server.receive_new_goal() => match new {
                    Ok(handle) => self.on_goal(node, handle).await,
                    Err(e) => {
                        if let Some(more) = self.refusals.may_say() {
                            say(node, ros2::LogLevel::Warn, &format!("a goal could not be read: {e:?}{more}"));
                        }
                    }
                },
            }
        }
    }

    /// Every goal stops within a tick; the one executing answers CANCELED.
    async fn finish(mut self, node: &Node, shell: &NodeShell) -> Result<()> {
        for (_, stop) in self.goals.lock().expect("goals").values() {
            stop.set(StopWhy::Shutdown);
        }
        let _ = tokio::time::timeout(Duration::from_secs(1), async {
            while !self.goals.lock().expect("goals").is_empty() {
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        })
        .await;
        self.helpers.abort_all();
        let served = self.served.lock().expect("served");
        say(node, ros2::LogLevel::Info, &served.summary(&shell.name));
        self.report.write("served", &*served);
        Ok(())
    }
}

/// The action server on `name`, results kept as [`KEPT_RESULT_SECONDS`] and
/// [`MAX_KEPT_RESULTS`] say.
fn action_server(node: &mut Node, name: &ros2_client::Name) -> Result<Server> {
    let qos = ActionServerQosPolicies {
        goal_service: data_qos(10),
        result_service: data_qos(10),
        cancel_service: data_qos(10),
        feedback_publisher: data_qos(10),
        status_publisher: latched_qos(),
    };
    let server = AsyncActionServer::new(
        node.create_action_server::<EvaluateGoal, EvaluateResult, EvaluateFeedback>(
            ServiceMapping::Enhanced,
            name,
            &action_type(),
            qos,
        )
        .map_err(|e| anyhow::anyhow!("creating the action {name}: {e:?}"))?,
    );
    server.set_result_retention(ResultRetention {
        max_age: Duration::from_secs(KEPT_RESULT_SECONDS),
        max_count: MAX_KEPT_RESULTS,
    });
    Ok(server)
}

impl Evaluator {
    /// Evaluates the queued goals one at a time, the clients served in turn.
    fn executor(
        &self,
        cores: u32,
        limit: Duration,
        log: ros2_client::NodeLoggingHandle,
    ) -> impl std::future::Future<Output = ()> {
        let (server, served, goals, queue, queued) = (
            self.server.clone(),
            self.served.clone(),
            self.goals.clone(),
            self.queue.clone(),
            self.queued.clone(),
        );
        async move {
            let mut trouble = Throttle::default();
            loop {
                let next = queue.lock().expect("queue").pop();
                let Some((client, job)) = next else {
                    queued.notified().await;
                    continue;
                };
                let id = job.goal.goal_id();
                if let Err(e) = execute(&server, job, cores, limit, &served).await {
                    if let Some(more) = trouble.may_say() {
                        say(&log, ros2::LogLevel::Warn, &format!("{e:#}{more}"));
                    }
                }
                queue.lock().expect("queue").finished(&client);
                goals.lock().expect("goals").remove(&id);
            }
        }
    }

    /// A new goal: room for its client first (a busy evaluator refuses
    /// before any parsing), then checked; accepted at once, as ROS 2
    /// expects, and queued, or rejected with the reason said.
    async fn on_goal(&mut self, node: &Node, handle: NewGoalHandle<EvaluateGoal>) {
        let Some(goal) = self.server.get_new_goal(handle.clone()) else { return };
        let client = participant_of(GUID::from(handle.request_id().writer_gid));
        let busy = self.queue.lock().expect("queue").refusal(&client);
        let checked = match busy {
            None => check(&goal, self.pinned.as_ref(), &mut self.parsed),
            Some(reason) => Err(reason),
        };
        let (task, set, programs, module_ticks) = match checked {
            Ok(checked) => checked,
            Err(reason) => {
                {
                    let mut s = self.served.lock().expect("served");
                    if reason.starts_with("busy") {
                        s.busy_refused += 1
                    } else {
                        s.refused += 1
                    }
                }
                if let Some(more) = self.refusals.may_say() {
                    let text = format!("refused a batch of {} programs: {reason}{more}", goal.programs.len());
                    say(node, ros2::LogLevel::Warn, &text);
                }
                let _ = self.server.reject_goal(handle).await;
                return;
            }
        };
        let accepted = match self.server.accept_goal(handle).await {
            Ok(a) => a,
            Err(e) => return say(node, ros2::LogLevel::Warn, &format!("accepting a goal: {e:?}")),
        };
        let stop = Arc::new(GoalStop::default());
        self.goals.lock().expect("goals").insert(accepted.goal_id(), (client, stop.clone()));
        let (budget, seed) = (goal.budget, goal.seed);
        let job = Job { goal: accepted, task, set, budget, seed, programs, module_ticks, stop };
        self.queue.lock().expect("queue").push(client, job);
        self.queued.notify_one();
    }
}

impl Served {
    /// The line an evaluator says when it stops.
    fn summary(&self, name: &str) -> String {
        format!(
            "{name}: served {} batches, {} programs ({:.0} programs/s while busy, {:.2e} module-ticks), refused {} (and {} while busy), cancelled {}, failed {}, given up for clients that left {}, over time {}",
            self.goals,
            self.programs,
            self.programs as f64 / self.busy.as_secs_f64().max(1e-9),
            self.module_ticks as f64,
            self.refused,
            self.busy_refused,
            self.cancelled,
            self.failed,
            self.client_left,
            self.over_time
        )
    }
}
