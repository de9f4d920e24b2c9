//! The evaluation farm: a GP's batches split over its own cores and every
//! evaluator (telecube_msgs/action/Evaluate) it discovers on the domain.
//!
//! [`Farm`] is a [`telecube_evolve::Evaluator`]: the GP thread calls
//! [`Farm::costs`] with a batch and gets one cost per program, as from its own
//! cores. This file is the shell: the DDS clients, discovery and the tasks
//! that carry goals and answers. Every decision (who gets which piece, when it
//! expires, when an evaluator is given up, what a late answer fills) is the
//! pure [`Schedule`](crate::schedule::Schedule)'s, unit-tested there. The
//! calling thread evaluates pieces on this host's rayon pool (unless `local`
//! is off); a dispatcher task on the farm's own runtime sends pieces to
//! evaluators, up to two goals in flight per evaluator.
//!
//! Faults (schedule.rs says the rules): a piece not answered within its
//! deadline goes back and is taken again, by this host or another evaluator;
//! that evaluator gets nothing more until it answers or is given up and found
//! again by discovery. An evaluator that rejects a goal is not used for that
//! digest again. A late answer fills only the costs still missing, which are
//! the same numbers anyway: a cost is a pure function of the batch. So the
//! run's result is the local run's, whatever the number of evaluators and
//! whichever die.
//!
//! Answers are checked before they count (schedule.rs says how): a cost
//! that is not finite or is below 0, or an answer of the wrong length, drops
//! its evaluator for the run; so does a cost that differs, bit for bit, from
//! the same program evaluated again by a trusted taker (a share of every
//! evaluator's costs at random, and every batch's best before it is
//! answered). The dropped evaluator is named on stderr and /rosout, and what
//! it gave earlier batches is withdrawn ([`Farm::withdrawals`]): a run that
//! may have used it starts again, its other costs from the memo.
//!
//! A batch that starts while no evaluator is known is evaluated here alone
//! (its programs are not even printed to text); the next one goes out.
//!
//! Discovery: evaluators are the action servers under the farm's namespace
//! whose goal service is `<namespace>/<name>/evaluate` with the Evaluate
//! type, found in DDS discovery (as `ros2 action list` finds them).

use crate::schedule::{memo_key, Answer, Assignment, Event, Schedule, ScheduleSettings, Status, Work};
use anyhow::Result;
use ros2_client::action::{ActionClient, ActionClientQosPolicies};
use ros2_client::action_msgs::GoalStatusEnum;
use ros2_client::ros2::LogLevel as Level;
use ros2_client::{Context, Name, Node, NodeLoggingHandle, NodeName, NodeOptions, ServiceMapping};
use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};
use telecube_evolve::evaluate::costs_here;
use telecube_evolve::{Batch, EvaluationError, Evaluator, Spec};
use telecube_msgs::evaluate_action_type as action_type;
use telecube_msgs::{EvaluateFeedback, EvaluateGoal, EvaluateResult};
use telecube_ros::{data_qos, latched_qos, say};

pub use crate::schedule::{FarmReport, Tally};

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
    /// The chance each cost an evaluator answers (after its first piece,
    /// checked whole) is evaluated again by a trusted taker and compared.
    pub check_share: f64,
    /// Evaluators to wait for (up to a minute) before the first generation.
    pub wait_for: usize,
}

impl Default for FarmSettings {
    /// Every setting's default, from its one definition ([`crate::settings::SETTINGS`]).
    fn default() -> FarmSettings {
        FarmSettings::read("/telecube", |_| None)
            .expect("the farm settings' defaults are within their ranges")
    }
}

/// How often the dispatcher looks at the schedule when nothing wakes it.
const DISPATCH_PERIOD: Duration = Duration::from_millis(100);
/// How often discovery is asked for evaluators.
const DISCOVERY_PERIOD: Duration = Duration::from_millis(500);

type Client = Arc<ActionClient<EvaluateGoal, EvaluateResult, EvaluateFeedback>>;

/// An answer on its way back: the assignment it answers, and the answer.
type Delivery = (Assignment, Answer);

/// The schedule and what the shell keeps beside it.
struct Book {
    schedule: Schedule,
    /// Each batch as evaluators get it (only batches that go out have one).
    goals: HashMap<u64, Arc<EvaluateGoal>>,
    /// Per evaluator, one client per slot: a client's responses are read by
    /// whoever waits on it, so concurrent goals on one client would take each
    /// other's answers.
    clients: BTreeMap<String, Vec<Client>>,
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

impl Shared {
    fn book(&self) -> std::sync::MutexGuard<'_, Book> {
        // A panic elsewhere while holding the book leaves it as it was: go on.
        self.book.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Tells the user what the schedule did.
    fn tell(&self, event: Event) {
        let text = match event {
            Event::Expired { evaluator, programs } => {
                format!("evaluator {evaluator} did not answer {programs} programs in time: sent again")
            }
            Event::Refused { evaluator } => format!(
                "evaluator {evaluator} refused a batch (it serves another task or primitive set, or the batch is over its limits): not used for this task"
            ),
            Event::Failed { evaluator, reason, programs } => {
                format!("evaluator {evaluator}: {reason}; its {programs} programs are sent again")
            }
            Event::Speculated { evaluator, programs, left } => format!(
                "evaluator {evaluator} is slow (about {:.0} s left for its {programs} programs): they are evaluated again elsewhere, the first answer counts",
                left.as_secs_f64()
            ),
            Event::Dropped { evaluator, reason, withdrawn } => {
                let earlier = match withdrawn {
                    0 => String::new(),
                    n => format!(
                        "; the {n} costs it gave earlier batches are withdrawn, and a run that used them starts again"
                    ),
                };
                let text = format!(
                    "evaluator {evaluator} is dropped for this run: {reason}; its costs are evaluated again elsewhere{earlier}"
                );
                return say(&self.log, Level::Error, &text);
            }
        };
        say(&self.log, Level::Warn, &text);
    }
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
        let schedule = Schedule::new(ScheduleSettings {
            local: settings.local,
            deadline: settings.deadline,
            batch_seconds: settings.batch_seconds,
            check_share: settings.check_share,
        });
        let shared = Arc::new(Shared {
            book: Mutex::new(Book { schedule, goals: HashMap::new(), clients: BTreeMap::new() }),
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
        self.shared.book().schedule.evaluators()
    }

    /// Waits until `n` evaluators are found and ready for goals (at most `within`).
    pub fn wait_for(&self, n: usize, within: Duration) -> Result<()> {
        let waited = Instant::now();
        while self.evaluators().len() < n {
            anyhow::ensure!(
                waited.elapsed() < within,
                "found {} of the {n} evaluators asked for within {:.0} s",
                self.evaluators().len(),
                within.as_secs_f64()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        if n > 0 {
            std::thread::sleep(crate::schedule::READY_AFTER_DISCOVERY);
        }
        Ok(())
    }

    pub fn report(&self) -> FarmReport {
        self.shared.book().schedule.report().clone()
    }

    /// How many times costs already answered were withdrawn (see [`Evaluator::withdrawals`]).
    pub fn withdrawals(&self) -> u64 {
        self.shared.book().schedule.withdrawals()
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
    fn withdrawals(&self) -> u64 {
        Farm::withdrawals(self)
    }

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
        let keys = goal.as_ref().map_or(Vec::new(), |g| {
            g.programs.iter().map(|p| memo_key(&g.digest, g.seed, g.trials, p)).collect()
        });
        let id = {
            let mut book = shared.book();
            let digest = goal.as_ref().map(|g| g.digest.clone());
            let id = book.schedule.submit(batch.programs.len(), digest, keys, batch.confirm);
            if let Some(g) = goal {
                book.goals.insert(id, g);
            }
            id
        };
        shared.wake.notify_one();
        let threads = rayon::current_num_threads().max(1);
        let outcome = loop {
            let work = {
                let mut book = shared.book();
                if shared.stop.load(Ordering::Relaxed) {
                    break Err(EvaluationError::Stopped("the farm is shutting down".into()));
                }
                match book.schedule.status(id) {
                    Status::Done(costs) => break Ok(costs),
                    Status::Failed(e) => break Err(EvaluationError::Stopped(e)),
                    Status::Pending => {}
                }
                let taken = book.schedule.take_local(id, threads);
                if taken.is_none() {
                    let _ = shared.changed.wait_timeout(book, Duration::from_millis(50));
                }
                taken
            };
            let Some(work) = work else { continue };
            let started = Instant::now();
            let costs = match &work {
                Work::Piece(range) => {
                    costs_here(&Batch { programs: &batch.programs[range.clone()], ..*batch }, None)
                }
                Work::Check(_, indices) => {
                    let programs: Vec<_> = indices.iter().map(|&i| batch.programs[i].clone()).collect();
                    costs_here(&Batch { programs: &programs, ..*batch }, None)
                }
            };
            let costs = match costs {
                Ok(c) => c,
                Err(e) => break Err(EvaluationError::Task(e)),
            };
            let events = shared.book().schedule.local_done(id, work, &costs, started.elapsed());
            for e in events {
                shared.tell(e);
            }
            shared.changed.notify_all();
        };
        let mut book = shared.book();
        book.schedule.remove(id);
        book.goals.remove(&id);
        outcome
    }
}

/// One goal to one evaluator, to its end (or `give_up`).
async fn send(client: Client, goal: EvaluateGoal, give_up: Duration) -> Answer {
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
        // The schedule checks the costs (their count, each value) before they count.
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

/// The clients for a newly found evaluator, one per slot.
fn clients_for(node: &mut Node, name: &str) -> Result<Vec<Client>> {
    let action = action_name(name)?;
    let qos = || ActionClientQosPolicies {
        goal_service: data_qos(10),
        result_service: data_qos(10),
        cancel_service: data_qos(10),
        feedback_subscription: data_qos(10),
        status_subscription: latched_qos(),
    };
    (0..crate::schedule::SLOTS)
        .map(|_| {
            node.create_action_client::<EvaluateGoal, EvaluateResult, EvaluateFeedback>(
                ServiceMapping::Enhanced,
                &action,
                &action_type(),
                qos(),
            )
            .map(Arc::new)
            .map_err(|e| anyhow::anyhow!("{e:?}"))
        })
        .collect()
}

/// Discovers evaluators, hands them pieces, and takes their answers.
async fn dispatch(mut node: Node, context: Context, shared: Arc<Shared>) {
    let (answers_tx, mut answers) = tokio::sync::mpsc::unbounded_channel::<Delivery>();
    let mut last_discovery = Instant::now() - Duration::from_secs(60);
    loop {
        if shared.stop.load(Ordering::Relaxed) {
            return;
        }
        tokio::select! {
            _ = shared.wake.notified() => {}
            _ = tokio::time::sleep(DISPATCH_PERIOD) => {}
            Some(delivery) = answers.recv() => {
                take_answer(&shared, delivery);
                while let Ok(delivery) = answers.try_recv() {
                    take_answer(&shared, delivery);
                }
            }
        }
        let now = Instant::now();
        if now.duration_since(last_discovery) > DISCOVERY_PERIOD {
            last_discovery = now;
            let found = discover(&context, &shared.settings.namespace);
            let new = shared.book().schedule.discovered(&found);
            for name in new {
                match clients_for(&mut node, &name) {
                    Ok(clients) => {
                        say(&shared.log, Level::Info, &format!("found evaluator {name}"));
                        let mut book = shared.book();
                        book.clients.insert(name.clone(), clients);
                        book.schedule.add(&name, now);
                    }
                    Err(e) => say(&shared.log, Level::Warn, &format!("cannot use evaluator {name}: {e:#}")),
                }
            }
        }
        let (events, sends) = {
            let mut book = shared.book();
            let mut events = book.schedule.expire(now);
            events.extend(book.schedule.speculate(now));
            let assignments = book.schedule.assign(now);
            let mut sends = Vec::new();
            for a in assignments {
                let (Some(whole), Some(client)) = (
                    book.goals.get(&a.job).cloned(),
                    book.clients.get(&a.evaluator).map(|c| c[a.slot].clone()),
                ) else {
                    continue;
                };
                let goal = piece_of(&whole, &a.work.indices());
                book.schedule.sent_bytes(telecube_msgs::encode(&goal).map_or(0, |b| b.len()));
                sends.push((a, client, goal));
            }
            (events, sends)
        };
        for e in events {
            shared.tell(e);
        }
        shared.changed.notify_all();
        for (a, client, goal) in sends {
            let tx = answers_tx.clone();
            tokio::spawn(async move {
                let answer = send(client, goal, a.give_up).await;
                let _ = tx.send((a, answer));
            });
        }
    }
}

/// The goal for some programs of a batch: those only (cloning the whole goal would copy them all).
fn piece_of(whole: &EvaluateGoal, indices: &[usize]) -> EvaluateGoal {
    EvaluateGoal {
        task: whole.task.clone(),
        primitives: whole.primitives.clone(),
        budget: whole.budget,
        trials: whole.trials,
        seed: whole.seed,
        programs: indices.iter().map(|&i| whole.programs[i].clone()).collect(),
        digest: whole.digest.clone(),
    }
}

/// An evaluator's answer, into the schedule; an evaluator it gives up loses its clients.
fn take_answer(shared: &Shared, (a, answer): Delivery) {
    let events = {
        let mut book = shared.book();
        let events = book.schedule.answer(&a.evaluator, a.slot, a.job, a.work, answer, Instant::now());
        let Book { schedule, clients, .. } = &mut *book;
        clients.retain(|name, _| schedule.knows(name));
        events
    };
    for e in events {
        shared.tell(e);
    }
    shared.changed.notify_all();
}
