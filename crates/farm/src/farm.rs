//! The evaluation farm: a GP's batches split over its own cores and every
//! evaluator (telecube_msgs/action/Evaluate) it discovers on the domain.
//!
//! [`Farm`] is a [`telecube_evolve::Evaluator`]: the GP thread calls
//! [`Farm::costs`] with a batch and gets one cost per program, as from its own
//! cores. Inside, the batch's programs are cut into pieces by guided
//! self-scheduling (each piece about half the unassigned programs times the
//! taker's share of the farm's throughput, capped at `batch_seconds` of its
//! work), so pieces shrink toward a generation's end and no one is left
//! waiting on a big last piece. The calling thread evaluates pieces on this
//! host's rayon pool (unless `local` is off); a dispatcher task on the farm's
//! own runtime sends pieces to evaluators, one goal in flight per evaluator.
//!
//! Faults: a piece not answered within its deadline (`deadline` plus three
//! times the evaluator's expected time for it) goes back to the unassigned
//! programs and is taken again, by this host or another evaluator; that
//! evaluator gets nothing more until it answers or is given up (four deadlines)
//! and found again by discovery. An evaluator that rejects a goal (another
//! task or set pinned, a digest mismatch) is not used for that digest again.
//! A late answer fills only the costs still missing, which are the same
//! numbers anyway: a cost is a pure function of the batch. So the run's result
//! is the local run's, whatever the number of evaluators and whichever die.
//!
//! A batch that starts while no evaluator is known is evaluated here alone
//! (its programs are not even printed to text); the next one goes out.
//!
//! Discovery: evaluators are the action servers under the farm's namespace
//! whose goal service is `<namespace>/<name>/evaluate` with the Evaluate
//! type, found in DDS discovery (as `ros2 action list` finds them).

use crate::ros::{action_type, data_qos, latched_qos, say};
use anyhow::Result;
use ros2_client::action::{ActionClient, ActionClientQosPolicies};
use ros2_client::action_msgs::GoalStatusEnum;
use ros2_client::ros2::LogLevel as Level;
use ros2_client::{Context, Name, Node, NodeLoggingHandle, NodeName, NodeOptions, ServiceMapping};
use std::collections::{BTreeMap, HashSet, VecDeque};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};
use telecube_evolve::evaluate::costs_here;
use telecube_evolve::{Batch, EvaluationError, Evaluator, Spec};
use telecube_msgs::{EvaluateFeedback, EvaluateGoal, EvaluateResult};

/// How a farm works.
#[derive(Clone, Debug)]
pub struct FarmSettings {
    /// Where evaluators are looked for (`/telecube`).
    pub namespace: String,
    /// Evaluate on this host's cores too.
    pub local: bool,
    /// The least time a piece is given before it is sent again elsewhere.
    pub deadline: Duration,
    /// The most work (at the taker's rate) one piece holds.
    pub batch_seconds: f64,
}

impl Default for FarmSettings {
    fn default() -> FarmSettings {
        FarmSettings {
            namespace: "/telecube".into(),
            local: true,
            deadline: Duration::from_secs(10),
            batch_seconds: 1.0,
        }
    }
}

/// Who evaluated what, for the farm's report.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    pub pieces: u64,
    pub programs: u64,
}

/// What a farm has done so far.
#[derive(Clone, Debug, Default)]
pub struct FarmReport {
    pub local: Tally,
    /// By evaluator (its action name).
    pub remote: BTreeMap<String, Tally>,
    /// Pieces sent again after a deadline or a failure.
    pub resent: u64,
    /// Answers that came after their piece was done elsewhere (ignored).
    pub late: u64,
    /// Evaluators that refused a digest (by action name).
    pub refused: BTreeMap<String, u64>,
    /// Serialized (CDR) bytes of the goals sent and of the results received.
    pub goal_bytes: u64,
    pub result_bytes: u64,
}

impl std::fmt::Display for FarmReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "evaluated here: {} programs in {} pieces", self.local.programs, self.local.pieces)?;
        for (name, t) in &self.remote {
            write!(f, "; by {name}: {} programs in {} pieces", t.programs, t.pieces)?;
        }
        write!(f, "; sent again: {}; late answers ignored: {}", self.resent, self.late)?;
        for (name, n) in &self.refused {
            write!(f, "; refused by {name}: {n} goals")?;
        }
        Ok(())
    }
}

/// One batch in progress.
struct Job {
    id: u64,
    /// The batch as evaluators get it; none while no evaluator is known
    /// (a batch that starts so stays here: the next one goes out).
    goal: Option<Arc<EvaluateGoal>>,
    costs: Vec<Option<f64>>,
    missing: usize,
    unassigned: VecDeque<Range<usize>>,
    failures: u32,
    error: Option<String>,
}

impl Job {
    fn unassigned_count(&self) -> usize {
        self.unassigned.iter().map(|r| r.len()).sum()
    }

    /// The next piece for a taker with `share` of the farm's rate and `cap` programs at most.
    fn take(&mut self, share: f64, cap: usize) -> Option<Range<usize>> {
        let left = self.unassigned_count();
        let front = self.unassigned.pop_front()?;
        let want = ((left as f64 * share / 2.0).ceil() as usize).clamp(1, cap.max(1));
        let n = want.min(front.len());
        if n < front.len() {
            self.unassigned.push_front(front.start + n..front.end);
        }
        Some(front.start..front.start + n)
    }

    /// Stores costs for `range`; returns how many were still missing.
    fn fill(&mut self, range: Range<usize>, costs: &[f64]) -> usize {
        let mut filled = 0;
        for (slot, &c) in self.costs[range].iter_mut().zip(costs) {
            if slot.is_none() {
                *slot = Some(c);
                filled += 1;
            }
        }
        self.missing -= filled;
        filled
    }

    /// Puts back what is still missing of `range`, first in line.
    fn give_back(&mut self, range: Range<usize>) {
        let mut runs = Vec::new();
        let mut i = range.start;
        while i < range.end {
            if self.costs[i].is_some() {
                i += 1;
                continue;
            }
            let start = i;
            while i < range.end && self.costs[i].is_none() {
                i += 1;
            }
            runs.push(start..i);
        }
        for r in runs.into_iter().rev() {
            self.unassigned.push_front(r);
        }
    }
}

/// All of a batch of `n`, unassigned: one piece (none if empty).
fn whole(n: usize) -> VecDeque<Range<usize>> {
    let mut all = VecDeque::new();
    if n > 0 {
        all.push_back(0..n);
    }
    all
}

/// A throughput estimate, programs per second.
#[derive(Clone, Copy, Default)]
struct Rate(Option<f64>);

impl Rate {
    fn observe(&mut self, programs: usize, took: Duration) {
        let r = programs as f64 / took.as_secs_f64().max(1e-6);
        self.0 = Some(match self.0 {
            Some(old) => 0.6 * old + 0.4 * r,
            None => r,
        });
    }
}

enum Busy {
    Idle,
    /// A goal in flight: its job and piece, when it was sent, its deadline.
    Working {
        job: u64,
        range: Range<usize>,
        sent: Instant,
        deadline: Instant,
        expired: bool,
    },
}

/// Goals in flight per evaluator: the next one waits in the evaluator's queue
/// while the current one runs, so no round trip leaves it idle.
const SLOTS: usize = 2;

type Client = Arc<ActionClient<EvaluateGoal, EvaluateResult, EvaluateFeedback>>;

/// One goal in flight at most. Each slot has its own client: a client's
/// responses are read by whoever waits on it, so concurrent goals on one
/// client would take each other's answers.
struct Slot {
    client: Client,
    busy: Busy,
}

/// An answer on its way back: evaluator, slot, job, piece, answer.
type Delivery = (String, usize, u64, Range<usize>, Answer);

struct Remote {
    slots: Vec<Slot>,
    /// Matching takes a moment after discovery: no goal before this.
    ready_at: Instant,
    /// When its last answer came (its rate counts from the later of this and a goal's sending).
    last_answer: Option<Instant>,
    rate: Rate,
    refused: HashSet<String>,
    /// Whether discovery still sees it.
    seen: bool,
}

struct Book {
    jobs: Vec<Job>,
    next_job: u64,
    remotes: BTreeMap<String, Remote>,
    local_rate: Rate,
    report: FarmReport,
}

impl Book {
    /// The farm's total rate and `taker`'s share of it (unknown rates count as the known mean).
    fn share(&self, taker: Option<&str>, local: bool) -> (f64, f64) {
        let usable = |r: &&Remote| r.seen;
        let known: Vec<f64> = self
            .remotes
            .values()
            .filter(usable)
            .filter_map(|r| r.rate.0)
            .chain(local.then_some(self.local_rate.0).flatten())
            .collect();
        let mean = if known.is_empty() { 1.0 } else { known.iter().sum::<f64>() / known.len() as f64 };
        let rate_of = |r: Rate| r.0.unwrap_or(mean);
        let total: f64 = self.remotes.values().filter(usable).map(|r| rate_of(r.rate)).sum::<f64>()
            + if local { rate_of(self.local_rate) } else { 0.0 };
        let mine = match taker {
            Some(name) => self.remotes.get(name).map_or(mean, |r| rate_of(r.rate)),
            None => rate_of(self.local_rate),
        };
        (mine, (mine / total.max(1e-9)).min(1.0))
    }
}

struct Shared {
    book: Mutex<Book>,
    changed: Condvar,
    wake: tokio::sync::Notify,
    stop: AtomicBool,
    settings: FarmSettings,
    /// The farm's node's console and /rosout.
    log: NodeLoggingHandle,
}

/// A GP's evaluations over its own cores and every evaluator on the domain.
pub struct Farm {
    shared: Arc<Shared>,
    runtime: Option<tokio::runtime::Runtime>,
    dispatch: Option<tokio::task::JoinHandle<()>>,
}

impl Farm {
    /// Starts the farm's node `name` (in the farm's namespace) on `context`
    /// and its discovery and dispatch on a runtime of its own (so it may be
    /// started from any thread, async or not).
    pub fn start(context: Context, name: &str, settings: FarmSettings) -> Result<Farm> {
        let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(1).enable_all().build()?;
        let node_name = NodeName::new(&settings.namespace, name)
            .map_err(|e| anyhow::anyhow!("node name {}/{name}: {e:?}", settings.namespace))?;
        let mut node = context.clone().new_node(node_name, NodeOptions::new().enable_rosout(true))?;
        runtime.spawn(node.spinner()?.spin());
        let shared = Arc::new(Shared {
            book: Mutex::new(Book {
                jobs: Vec::new(),
                next_job: 0,
                remotes: BTreeMap::new(),
                local_rate: Rate::default(),
                report: FarmReport::default(),
            }),
            changed: Condvar::new(),
            wake: tokio::sync::Notify::new(),
            stop: AtomicBool::new(false),
            settings,
            log: node.logging_handle(),
        });
        let dispatch = runtime.spawn(dispatch(node, context, shared.clone()));
        Ok(Farm { shared, runtime: Some(runtime), dispatch: Some(dispatch) })
    }

    /// Evaluators discovered and in use now (action names).
    pub fn evaluators(&self) -> Vec<String> {
        let book = self.shared.book.lock().expect("farm book");
        book.remotes.iter().filter(|(_, r)| r.seen).map(|(n, _)| n.clone()).collect()
    }

    pub fn report(&self) -> FarmReport {
        self.shared.book.lock().expect("farm book").report.clone()
    }

    /// Makes every waiting and later [`Farm::costs`] return `Stopped`.
    pub fn stop(&self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        self.shared.changed.notify_all();
        self.shared.wake.notify_one();
    }
}

impl Drop for Farm {
    fn drop(&mut self) {
        self.stop();
        // The dispatcher owns the node: it must drop it while the spinner
        // still runs (else ros2-client logs an error). A farm may be dropped
        // on an async thread, so the waiting happens on a thread of its own.
        if let (Some(rt), Some(dispatch)) = (self.runtime.take(), self.dispatch.take()) {
            let _ = std::thread::spawn(move || {
                let _ = rt.block_on(async { tokio::time::timeout(Duration::from_secs(2), dispatch).await });
                rt.shutdown_timeout(Duration::from_secs(1));
            })
            .join();
        }
    }
}

impl Evaluator for Farm {
    fn costs(&self, batch: &Batch<'_>) -> Result<Vec<f64>, EvaluationError> {
        let shared = &self.shared;
        let remote = !shared.settings.local || !self.evaluators().is_empty();
        let goal = remote.then(|| {
            let spec = Spec::of(batch.task, batch.set, batch.budget);
            Arc::new(EvaluateGoal {
                task: spec.task_yaml,
                primitives: spec.set_yaml,
                budget: batch.budget,
                trials: batch.task.trials,
                seed: batch.seed,
                programs: batch.programs.iter().map(|p| p.to_string()).collect(),
                digest: Spec::digest(batch.task, batch.set, batch.budget),
            })
        });
        let n = batch.programs.len();
        let id = {
            let mut book = shared.book.lock().expect("farm book");
            let id = book.next_job;
            book.next_job += 1;
            book.jobs.push(Job {
                id,
                goal,
                costs: vec![None; n],
                missing: n,
                unassigned: whole(n),
                failures: 0,
                error: None,
            });
            id
        };
        shared.wake.notify_one();
        let local = shared.settings.local;
        let threads = rayon::current_num_threads().max(1);
        let outcome = loop {
            let piece = {
                let mut book = shared.book.lock().expect("farm book");
                let pos =
                    book.jobs.iter().position(|j| j.id == id).expect("a job stays until its caller takes it");
                if shared.stop.load(Ordering::Relaxed) {
                    break Err(EvaluationError::Stopped("the farm is shutting down".into()));
                }
                if let Some(e) = book.jobs[pos].error.clone() {
                    break Err(EvaluationError::Stopped(e));
                }
                if book.jobs[pos].missing == 0 {
                    break Ok(book.jobs[pos].costs.iter().map(|c| c.expect("no cost missing")).collect());
                }
                let taken = local
                    .then(|| {
                        let (rate, share) = book.share(None, true);
                        let cap = match book.local_rate.0 {
                            Some(_) => (rate * shared.settings.batch_seconds) as usize,
                            None => threads * 2,
                        };
                        book.jobs[pos].take(share, cap.max(threads))
                    })
                    .flatten();
                if taken.is_none() {
                    let _ = shared.changed.wait_timeout(book, Duration::from_millis(50));
                }
                taken
            };
            let Some(range) = piece else { continue };
            let started = Instant::now();
            let part = Batch { programs: &batch.programs[range.clone()], ..*batch };
            let costs = match costs_here(&part, None) {
                Ok(c) => c,
                Err(e) => {
                    let mut book = shared.book.lock().expect("farm book");
                    book.jobs.retain(|j| j.id != id);
                    return Err(EvaluationError::Task(e));
                }
            };
            let mut book = shared.book.lock().expect("farm book");
            book.local_rate.observe(range.len(), started.elapsed());
            book.report.local.pieces += 1;
            book.report.local.programs += range.len() as u64;
            if let Some(job) = book.jobs.iter_mut().find(|j| j.id == id) {
                job.fill(range, &costs);
            }
            shared.changed.notify_all();
        };
        let mut book = shared.book.lock().expect("farm book");
        book.jobs.retain(|j| j.id != id);
        outcome
    }
}

/// What a goal came to.
enum Answer {
    /// The costs, and the result's size in CDR.
    Costs(Vec<f64>, usize),
    Refused,
    /// The evaluator answered that it could not evaluate the piece.
    Aborted(String),
    /// No usable answer: the exchange failed or timed out.
    Failed(String),
}

/// One goal to one evaluator, to its end (or `give_up`).
async fn send(client: Client, goal: EvaluateGoal, give_up: Duration) -> Answer {
    let n = goal.programs.len();
    let exchange = async {
        let (goal_id, response) =
            client.async_send_goal(goal).await.map_err(|e| format!("sending the goal: {e:?}"))?;
        if !response.accepted {
            return Ok(Answer::Refused);
        }
        let (status, result) = client
            .async_request_result(goal_id)
            .await
            .map_err(|e| format!("asking for the result: {e:?}"))?;
        if status != GoalStatusEnum::Succeeded || !result.error.is_empty() {
            return Ok(Answer::Aborted(format!("the goal ended {status:?}: {}", result.error)));
        }
        if result.costs.len() != n {
            return Err(format!("{} costs for {n} programs", result.costs.len()));
        }
        let bytes = telecube_msgs::encode(&result).map_or(0, |b| b.len());
        Ok(Answer::Costs(result.costs, bytes))
    };
    match tokio::time::timeout(give_up, exchange).await {
        Ok(Ok(answer)) => answer,
        Ok(Err(e)) => Answer::Failed(e),
        Err(_) => Answer::Failed(format!("no answer in {:.0} s", give_up.as_secs_f64())),
    }
}

/// The DDS type of an Evaluate action's goal requests.
const GOAL_REQUEST_TYPE: &str = "telecube_msgs::action::dds_::Evaluate_SendGoal_Request_";

/// The evaluators discovery sees under `namespace`: their action names.
fn discover(context: &Context, namespace: &str) -> Vec<String> {
    let prefix = format!("rq{}/", namespace.trim_end_matches('/'));
    let suffix = "/evaluate/_action/send_goalRequest";
    let mut found: Vec<String> = context
        .domain_participant()
        .discovered_readers()
        .iter()
        .filter(|r| r.subscription_topic_data.type_name().as_str() == GOAL_REQUEST_TYPE)
        .filter_map(|r| {
            let t = &r.subscription_topic_data.topic_name;
            let middle = t.strip_prefix(&prefix)?.strip_suffix(suffix)?;
            (!middle.is_empty()).then(|| format!("{}/{middle}/evaluate", namespace.trim_end_matches('/')))
        })
        .collect();
    found.sort();
    found.dedup();
    found
}

fn action_name(full: &str) -> Result<Name> {
    let (parent, base) = full.rsplit_once('/').ok_or_else(|| anyhow::anyhow!("{full} has no /"))?;
    Name::new(parent, base).map_err(|e| anyhow::anyhow!("action name {full}: {e:?}"))
}

/// Discovers evaluators, hands them pieces, and takes their answers.
async fn dispatch(mut node: Node, context: Context, shared: Arc<Shared>) {
    let settings = shared.settings.clone();
    let (answers_tx, mut answers) = tokio::sync::mpsc::unbounded_channel::<Delivery>();
    let mut last_discovery = Instant::now() - Duration::from_secs(60);
    loop {
        if shared.stop.load(Ordering::Relaxed) {
            return;
        }
        tokio::select! {
            _ = shared.wake.notified() => {}
            _ = tokio::time::sleep(Duration::from_millis(100)) => {}
            Some(delivery) = answers.recv() => {
                take_answer(&shared, delivery);
                while let Ok(delivery) = answers.try_recv() {
                    take_answer(&shared, delivery);
                }
            }
        }
        let now = Instant::now();
        if now.duration_since(last_discovery) > Duration::from_millis(500) {
            last_discovery = now;
            let found = discover(&context, &settings.namespace);
            let mut book = shared.book.lock().expect("farm book");
            for r in book.remotes.values_mut() {
                r.seen = false;
            }
            for name in found {
                if let Some(r) = book.remotes.get_mut(&name) {
                    r.seen = true;
                    continue;
                }
                let qos = || ActionClientQosPolicies {
                    goal_service: data_qos(10),
                    result_service: data_qos(10),
                    cancel_service: data_qos(10),
                    feedback_subscription: data_qos(10),
                    status_subscription: latched_qos(),
                };
                let slots = match action_name(&name).and_then(|n| {
                    (0..SLOTS)
                        .map(|_| {
                            node.create_action_client::<EvaluateGoal, EvaluateResult, EvaluateFeedback>(
                                ServiceMapping::Enhanced,
                                &n,
                                &action_type(),
                                qos(),
                            )
                            .map(|c| Slot { client: Arc::new(c), busy: Busy::Idle })
                            .map_err(|e| anyhow::anyhow!("{e:?}"))
                        })
                        .collect::<Result<Vec<_>>>()
                }) {
                    Ok(c) => c,
                    Err(e) => {
                        say(&shared.log, Level::Warn, &format!("cannot use evaluator {name}: {e:#}"));
                        continue;
                    }
                };
                say(&shared.log, Level::Info, &format!("found evaluator {name}"));
                book.remotes.insert(
                    name,
                    Remote {
                        slots,
                        ready_at: now + Duration::from_millis(500),
                        last_answer: None,
                        rate: Rate::default(),
                        refused: HashSet::new(),
                        seen: true,
                    },
                );
            }
        }
        let mut book = shared.book.lock().expect("farm book");
        expire(&mut book, &shared, now);
        assign(&mut book, &shared, now, &answers_tx);
    }
}

/// Pieces past their deadline go back to be taken again.
fn expire(book: &mut Book, shared: &Shared, now: Instant) {
    let mut resent = Vec::new();
    for (name, r) in book.remotes.iter_mut() {
        for slot in r.slots.iter_mut() {
            if let Busy::Working { job, range, deadline, expired, .. } = &mut slot.busy {
                if !*expired && now >= *deadline {
                    *expired = true;
                    resent.push((name.clone(), *job, range.clone()));
                }
            }
        }
    }
    for (name, job, range) in resent {
        if let Some(j) = book.jobs.iter_mut().find(|j| j.id == job) {
            if j.missing > 0 {
                say(
                    &shared.log,
                    Level::Warn,
                    &format!("evaluator {name} did not answer {} programs in time: sent again", range.len()),
                );
                j.give_back(range);
                book.report.resent += 1;
            }
        }
    }
    shared.changed.notify_all();
}

/// Idle evaluators get the next pieces.
fn assign(
    book: &mut Book,
    shared: &Shared,
    now: Instant,
    answers: &tokio::sync::mpsc::UnboundedSender<Delivery>,
) {
    let settings = &shared.settings;
    // An evaluator that has not answered in time gets nothing more until it does.
    let late = |r: &Remote| r.slots.iter().any(|s| matches!(s.busy, Busy::Working { expired: true, .. }));
    let free: Vec<(String, usize)> = book
        .remotes
        .iter()
        .filter(|(_, r)| r.seen && now >= r.ready_at && !late(r))
        .flat_map(|(n, r)| {
            // Before its first answer, one probe at a time.
            let slots = if r.rate.0.is_some() { SLOTS } else { 1 };
            (0..slots).filter(|&i| matches!(r.slots[i].busy, Busy::Idle)).map(move |i| (n.clone(), i))
        })
        .collect();
    for (name, slot) in free {
        let (rate, share) = book.share(Some(&name), settings.local);
        let known = book.remotes[&name].rate.0.is_some();
        let refused = &book.remotes[&name].refused;
        let Some((job, whole)) = book.jobs.iter_mut().find_map(|j| {
            let g = j.goal.clone()?;
            (!j.unassigned.is_empty() && !refused.contains(&g.digest)).then_some((j, g))
        }) else {
            continue;
        };
        // A first goal is a small probe: nothing is known of the evaluator yet.
        let cap = if known { (rate * settings.batch_seconds) as usize } else { 4 };
        let Some(range) = job.take(share, cap) else { continue };
        // The piece's programs only (cloning the whole goal would copy them all).
        let goal = EvaluateGoal {
            task: whole.task.clone(),
            primitives: whole.primitives.clone(),
            budget: whole.budget,
            trials: whole.trials,
            seed: whole.seed,
            programs: whole.programs[range.clone()].to_vec(),
            digest: whole.digest.clone(),
        };
        // Queued behind the goal in the other slot: up to twice its own time.
        let expected = if known { SLOTS as f64 * range.len() as f64 / rate } else { 0.0 };
        let deadline = now + settings.deadline + Duration::from_secs_f64(3.0 * expected);
        let give_up = 4 * (settings.deadline + Duration::from_secs_f64(3.0 * expected));
        let job_id = job.id;
        book.report.goal_bytes += telecube_msgs::encode(&goal).map_or(0, |b| b.len() as u64);
        let remote = book.remotes.get_mut(&name).expect("listed above");
        remote.slots[slot].busy =
            Busy::Working { job: job_id, range: range.clone(), sent: now, deadline, expired: false };
        let (client, tx, name2) = (remote.slots[slot].client.clone(), answers.clone(), name.clone());
        tokio::spawn(async move {
            let answer = send(client, goal, give_up).await;
            let _ = tx.send((name2, slot, job_id, range, answer));
        });
    }
}

/// An evaluator's answer: costs fill what is missing; a refusal or failure puts the piece back.
/// (An evaluator given up meanwhile still has its answers taken: costs fill,
/// and a piece not yet expired goes back.)
fn take_answer(shared: &Shared, (name, slot, job_id, range, answer): Delivery) {
    let name = name.as_str();
    let mut book = shared.book.lock().expect("farm book");
    let book = &mut *book;
    let now = Instant::now();
    let was = book.remotes.get_mut(name).map(|r| std::mem::replace(&mut r.slots[slot].busy, Busy::Idle));
    let (sent, expired) = match was {
        Some(Busy::Working { sent, expired, .. }) => (sent, expired),
        _ => (now, false),
    };
    let job = book.jobs.iter_mut().find(|j| j.id == job_id);
    let aborted = matches!(answer, Answer::Aborted(_));
    match answer {
        Answer::Costs(costs, bytes) => {
            if let Some(remote) = book.remotes.get_mut(name) {
                let from = remote.last_answer.map_or(sent, |last| last.max(sent));
                remote.rate.observe(range.len(), now.duration_since(from));
                remote.last_answer = Some(now);
            }
            book.report.result_bytes += bytes as u64;
            let tally = book.report.remote.entry(name.to_string()).or_default();
            tally.pieces += 1;
            tally.programs += range.len() as u64;
            let filled = job.map_or(0, |j| j.fill(range.clone(), &costs));
            if filled < range.len() {
                book.report.late += 1;
            }
        }
        Answer::Refused => {
            if let Some(job) = job {
                if let Some(remote) = book.remotes.get_mut(name) {
                    if let Some(g) = &job.goal {
                        remote.refused.insert(g.digest.clone());
                    }
                }
                say(&shared.log, Level::Warn, &format!(
                    "evaluator {name} refused a batch (it serves another task or primitive set, or the batch is over its limits): not used for this task"
                ));
                if !expired {
                    job.give_back(range);
                }
            }
            *book.report.refused.entry(name.to_string()).or_default() += 1;
        }
        Answer::Aborted(reason) | Answer::Failed(reason) => {
            say(
                &shared.log,
                Level::Warn,
                &format!("evaluator {name}: {reason}; its {} programs are sent again", range.len()),
            );
            if let Some(job) = job {
                if !expired {
                    if job.missing > 0 {
                        book.report.resent += 1;
                    }
                    job.give_back(range);
                }
                if aborted {
                    job.failures += 1;
                    if job.failures >= 3 && !shared.settings.local {
                        job.error = Some(format!("three evaluators failed a batch; the last said: {reason}"));
                    }
                }
            }
            if !aborted {
                // Given up: make the clients anew when discovery finds it again.
                book.remotes.remove(name);
            }
        }
    }
    shared.changed.notify_all();
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(n: usize) -> Job {
        Job {
            id: 0,
            goal: Some(Arc::new(EvaluateGoal::default())),
            costs: vec![None; n],
            missing: n,
            unassigned: whole(n),
            failures: 0,
            error: None,
        }
    }

    #[test]
    fn pieces_shrink_toward_the_end_and_cover_every_program_once() {
        let mut j = job(100);
        let mut sizes = Vec::new();
        while let Some(r) = j.take(0.5, 1000) {
            sizes.push(r.len());
            let costs: Vec<f64> = r.clone().map(|i| i as f64).collect();
            assert_eq!(j.fill(r, &costs), costs.len());
        }
        assert_eq!(j.missing, 0);
        assert_eq!(sizes.iter().sum::<usize>(), 100);
        assert!(sizes.windows(2).all(|w| w[0] >= w[1]), "{sizes:?}");
        assert_eq!(*sizes.last().unwrap(), 1);
        assert!(j.costs.iter().enumerate().all(|(i, c)| *c == Some(i as f64)));
    }

    #[test]
    fn a_piece_given_back_is_taken_again_and_a_late_answer_fills_nothing_twice() {
        let mut j = job(10);
        let a = j.take(1.0, 4).unwrap();
        assert_eq!(a, 0..4);
        let b = j.take(1.0, 4).unwrap();
        assert_eq!(b, 4..7, "half of what is left");
        j.fill(b.clone(), &[1.0; 3]);
        // a is lost: it goes back first in line, and is taken again.
        j.give_back(a.clone());
        let again = j.take(1.0, 4).unwrap();
        assert_eq!(again, a);
        assert_eq!(j.fill(again, &[2.0; 4]), 4);
        // The lost evaluator answers after all: nothing is missing there any more.
        assert_eq!(j.fill(a, &[9.0; 4]), 0);
        assert_eq!(j.costs[0], Some(2.0));
        // Only what is missing goes back: a piece half done elsewhere.
        let rest = j.take(1.0, 10).unwrap();
        assert_eq!(rest, 7..9);
        j.fill(8..9, &[3.0]);
        j.give_back(rest);
        assert_eq!(j.unassigned, VecDeque::from([7..8, 9..10]));
    }
}
