//! `module_swarm`: Telecube modules as ROS 2 tasks.
//!
//! Runs the modules named by `modules` (`0-8`, `5-8,12`; empty: every module of
//! `task`), each as its own tokio task owning its [`ModuleMind`]. The process
//! cuts each module's view from the tick's bodies (`<ns>/world/bodies`, once
//! for all modules) and its part on `<ns>/world/views`. A module's tick, on
//! receiving its view:
//!
//! 1. wait for its gradient neighbours' levels of the last tick, compute its own
//!    level for this tick and publish it on `<ns>/swarm/gradients`;
//! 2. wait for its neighbours' levels of this tick and for the messages sent to
//!    it last tick (`<ns>/swarm/messages`; the view names the senders the world
//!    accepted, and only their messages are read);
//! 3. run the program, publish the messages it sends and its decision
//!    (`<ns>/swarm/decisions`), and (with `module_topics`) its state on
//!    `<ns>/mNNN/state`.
//!
//! Waits are bounded by `wait_timeout`; neighbours the world reports silent are
//! not waited for, and a module that has just (re)started does not wait for the
//! previous tick. A repeated view gets the cached answer again, so the world can
//! re-send what DDS lost right after matching. Each topic has one reader and one
//! writer per process, demultiplexed by module id (per-module endpoints slow
//! rustdds down sharply past a hundred modules).
//!
//! The program comes from the `program` or `program_file` parameter; setting
//! either (`ros2 param set /telecube/swarm program "(Move 0.8)"`) swaps it on
//! every module of the process at the next tick boundary, and a program that
//! does not parse is refused with the parse error. With `follow_winners` the
//! swarm deploys each new winner from `<ns>/gp/winner`.

use anyhow::{Context as _, Result};
use ros2_client::{ros2, rosout, MessageTypeName, Node, NodeOptions, ParameterValue, Publisher};
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use telecube_msgs::protocol::{
    bodies_from_message, decision_message, envelope_from_message, envelope_message, view_from_message,
};
use telecube_msgs::{
    Gradient, ModuleDecision, ModuleState, ModuleView, NeighborMessage, Winner, WorldBodies,
};
use telecube_nodes::{data_qos, latched_qos, run_main, shutdown_signal, NodeShell, Params, StartupParams};
use telecube_program::{Interpreter, ParseLimits, PrimitiveSet, Program, DEFAULT_BUDGET};
use telecube_world::{Bodies, Envelope, LocalView, ModuleMind, Physics, TaskSpec};
use tokio::sync::{mpsc, watch, Notify};

const NODE: &str = "swarm";

/// Reads program text against the swarm's primitive set; the error is the parse report.
fn parse_program(text: &str, set: &PrimitiveSet) -> Result<Program, String> {
    telecube_program::parse(text, set, ParseLimits::default()).map_err(|e| e.to_string())
}

/// `0-8,12` -> [0..=8, 12].
fn module_list(spec: &str) -> Result<Vec<u32>> {
    let mut out = Vec::new();
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (a, b) = part.split_once('-').unwrap_or((part, part));
        let (a, b): (u32, u32) = (
            a.trim().parse().with_context(|| format!("modules: {part:?} is not a number or range"))?,
            b.trim().parse().with_context(|| format!("modules: {part:?} is not a number or range"))?,
        );
        anyhow::ensure!(a <= b && b - a < 1_000_000, "modules: bad range {part:?}");
        out.extend(a..=b);
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// (episode, tick, module): whose level, or whose mail, of which tick.
type Key = (u32, u64, u32);

/// The levels of one tick, by module id.
type TickLevels = Vec<Option<[f64; 2]>>;

/// The messages to one module in one tick, by (sender, seq).
type Mailbox = BTreeMap<(u32, u32), Envelope>;

/// Module ids beyond any world's (2^26 cells at most, so far fewer modules),
/// for levels that arrive before the first bodies tell the real number.
const MAX_MODULES: usize = 1 << 22;

/// Messages kept for one module in one tick.
const MAILBOX_MAX: usize = 4096;

/// Ticks of this process an entry of the board is kept for.
const BOARD_TICKS: u64 = 4;

/// What arrived from other modules, each entry stamped with the process's tick
/// count when it arrived, so the board stays small whatever arrives (stray
/// samples, a world restarted with other episode numbers).
struct Board {
    /// Levels of one tick, indexed by module id: one hash per tick, not per module.
    levels: HashMap<(u32, u64), (TickLevels, u64)>,
    /// Messages to a module, by (sender, seq) so re-sends count once.
    mail: HashMap<Key, (Mailbox, u64)>,
    /// Bodies of new ticks seen by this process.
    clock: u64,
    /// The newest bodies' (episode, tick), and one past their largest module id.
    current: Option<(u32, u64)>,
    module_limit: usize,
}

impl Board {
    fn new() -> Board {
        Board {
            levels: HashMap::new(),
            mail: HashMap::new(),
            clock: 0,
            current: None,
            module_limit: MAX_MODULES,
        }
    }

    /// Whether a sample of (episode, tick) can still matter: within two ticks
    /// of the newest bodies, or the start of a new episode. Anything else is
    /// stale or stray, and would only take memory.
    fn accepts(&self, episode: u32, tick: u64) -> bool {
        match self.current {
            Some((e, t)) if e == episode => tick.saturating_add(2) >= t && tick <= t.saturating_add(2),
            _ => tick <= 2,
        }
    }

    fn insert_level(&mut self, g: &Gradient) {
        let id = g.module_id as usize;
        if id >= self.module_limit || !self.accepts(g.episode, g.tick) {
            return;
        }
        let clock = self.clock;
        let (tick, _) = self.levels.entry((g.episode, g.tick)).or_insert_with(|| (Vec::new(), clock));
        if tick.len() <= id {
            tick.resize(id + 1, None);
        }
        tick[id] = Some([g.positive, g.negative]);
    }

    fn insert_mail(&mut self, m: &NeighborMessage) {
        if m.to_module as usize >= self.module_limit || !self.accepts(m.episode, m.tick) {
            return;
        }
        let e = envelope_from_message(m);
        let clock = self.clock;
        let entry =
            self.mail.entry((m.episode, m.tick, m.to_module)).or_insert_with(|| (Mailbox::new(), clock));
        if entry.0.len() < MAILBOX_MAX {
            entry.0.insert((e.from, e.seq), e);
        }
    }

    /// The levels of one tick (index: module id).
    fn levels(&self, episode: u32, tick: u64) -> &[Option<[f64; 2]>] {
        self.levels.get(&(episode, tick)).map_or(&[], |l| &l.0)
    }

    fn level(&self, episode: u32, tick: u64, module: u32) -> Option<[f64; 2]> {
        self.levels(episode, tick).get(module as usize).copied().flatten()
    }

    fn mail(&self, key: Key) -> Option<&Mailbox> {
        self.mail.get(&key).map(|m| &m.0)
    }

    /// The bodies of a new tick reached the process: forget what is old.
    fn next_tick(&mut self, episode: u32, tick: u64, module_limit: usize) {
        self.current = Some((episode, tick));
        self.module_limit = module_limit;
        self.clock += 1;
        let keep = self.clock.saturating_sub(BOARD_TICKS);
        self.levels.retain(|_, l| l.1 >= keep);
        self.mail.retain(|_, m| m.1 >= keep);
    }
}

/// What every module task of the process shares.
struct Shared {
    board: Mutex<Board>,
    arrived: Notify,
    gradients: Publisher<Gradient>,
    messages: Publisher<NeighborMessage>,
    decisions: Publisher<ModuleDecision>,
    wait: Duration,
}

impl Shared {
    fn board(&self) -> std::sync::MutexGuard<'_, Board> {
        self.board.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Waits until the board has the level of every module of `wanted` for
    /// (episode, tick), or `until`; true when nothing is missing. Each wake-up
    /// only looks at what is still missing.
    async fn wait_for_levels(
        &self,
        wanted: &[u32],
        episode: u32,
        tick: u64,
        until: tokio::time::Instant,
    ) -> bool {
        let mut missing = wanted.to_vec();
        loop {
            let notified = self.arrived.notified();
            {
                let b = self.board();
                let levels = b.levels(episode, tick);
                missing.retain(|&n| levels.get(n as usize).is_none_or(|l| l.is_none()));
            }
            if missing.is_empty() {
                return true;
            }
            if tokio::time::timeout_at(until, notified).await.is_err() {
                return false;
            }
        }
    }

    /// Waits until `ready` holds for the board, or `until`; true if it held.
    async fn wait_until(&self, until: tokio::time::Instant, ready: impl Fn(&Board) -> bool) -> bool {
        loop {
            let notified = self.arrived.notified();
            if ready(&self.board()) {
                return true;
            }
            if tokio::time::timeout_at(until, notified).await.is_err() {
                return false;
            }
        }
    }
}

/// One tick's bodies, as every module of the process cuts its view from them.
struct Frame {
    episode: u32,
    seed: u64,
    bodies: Bodies,
    physics: Physics,
    /// Modules that missed the last deadline.
    silent: Vec<u32>,
}

/// What a module task gets each tick.
struct Assignment {
    frame: Arc<Frame>,
    view: LocalView,
    /// The sender of each message of last tick the world accepted.
    message_from: Vec<u32>,
}

/// A module's answer for one tick, sent again when its view is repeated.
struct Answer {
    episode: u32,
    tick: u64,
    gradient: Gradient,
    messages: Vec<NeighborMessage>,
    decision: ModuleDecision,
}

/// Publishes an answer again (or, without the gradient, for the first time:
/// the level goes out earlier, in phase 1). Failures are not retried here: a
/// repeated view asks again.
async fn publish_answer(shared: &Shared, a: &Answer, with_gradient: bool, with_decision: bool) {
    if with_gradient {
        let _ = shared.gradients.async_publish(a.gradient.clone()).await;
    }
    for m in &a.messages {
        let _ = shared.messages.async_publish(m.clone()).await;
    }
    if with_decision {
        let _ = shared.decisions.async_publish(a.decision.clone()).await;
    }
}

/// One module: its mind, driven by its views.
async fn module_task(
    id: u32,
    mut views: mpsc::UnboundedReceiver<(Assignment, Arc<Program>)>,
    shared: Arc<Shared>,
    state_pub: Option<Publisher<ModuleState>>,
) {
    let mut mind: Option<(u32, ModuleMind)> = None;
    // The last two answers: a repeated view re-sends both, since what a
    // neighbour may be missing is this tick's level or last tick's mail.
    let mut last: Option<Answer> = None;
    let mut before_last: Option<Answer> = None;
    let mut waits_timed_out = false;
    let mut interp = Interpreter::new(DEFAULT_BUDGET);
    while let Some((mut assignment, mut program)) = views.recv().await {
        // Fell behind (a slow tick, a restart): only the newest view matters.
        while let Ok(newer) = views.try_recv() {
            (assignment, program) = newer;
        }
        let Assignment { frame, mut view, message_from } = assignment;
        // Messages expected from each accepted sender.
        let mut expected: BTreeMap<u32, usize> = BTreeMap::new();
        for s in &message_from {
            *expected.entry(*s).or_default() += 1;
        }
        let (episode, tick) = (frame.episode, view.tick);
        if let Some(a) = &last {
            if (a.episode, a.tick) == (episode, tick) {
                if let Some(b) = before_last.as_ref().filter(|b| b.episode == episode) {
                    publish_answer(&shared, b, true, false).await;
                }
                publish_answer(&shared, a, true, true).await;
                continue;
            }
            if a.episode == episode && a.tick > tick {
                continue;
            }
        }
        let until = tokio::time::Instant::now() + shared.wait;
        let fresh = last.as_ref().is_none_or(|a| a.episode != episode || a.tick.checked_add(1) != Some(tick));
        if mind.as_ref().is_none_or(|(e, _)| *e != episode) {
            mind = Some((episode, ModuleMind::new(id, frame.physics, frame.seed)));
        }
        let Some((_, mind)) = mind.as_mut() else { continue };
        if fresh {
            // Ticks were skipped: whatever it emitted then is long gone.
            mind.forget_emissions();
        }
        let neighbours: Vec<u32> = mind.gradient_neighbours(&view).collect();
        let awaited: Vec<u32> =
            neighbours.iter().copied().filter(|n| frame.silent.binary_search(n).is_err()).collect();
        let previous_tick = tick.checked_sub(1).filter(|_| !fresh);

        // Phase 1: this tick's level from the neighbours' levels of the last tick.
        let mut complete = true;
        if let Some(t) = previous_tick {
            complete &= shared.wait_for_levels(&awaited, episode, t, until).await;
        }
        let level = {
            let b = shared.board();
            let previous = previous_tick.map_or(&[][..], |t| b.levels(episode, t));
            mind.advance_level(&view, |n| previous.get(n as usize).copied().flatten().unwrap_or([0.0; 2]))
        };
        let gradient = Gradient {
            episode,
            tick,
            module_id: id,
            cell: view.cell,
            positive: level[0],
            negative: level[1],
        };
        shared.board().insert_level(&gradient);
        shared.arrived.notify_waiters();
        let _ = shared.gradients.async_publish(gradient.clone()).await;

        // Phase 2: the neighbours' levels of this tick, and last tick's mail.
        complete &= shared.wait_for_levels(&awaited, episode, tick, until).await;
        if let Some(t) = previous_tick {
            complete &= shared
                .wait_until(until, |b| {
                    let mailbox = b.mail((episode, t, id));
                    expected.iter().all(|(&from, &n)| {
                        mailbox.is_some_and(|m| m.range((from, 0)..=(from, u32::MAX)).count() >= n)
                    })
                })
                .await;
        }
        if complete == waits_timed_out {
            waits_timed_out = !complete;
            if waits_timed_out {
                log::warn!("module {id}: neighbours' levels or messages missing at tick {tick}; deciding without them");
            }
        }
        let mut arrived: Vec<Envelope> = {
            let b = shared.board();
            view.gradients = std::iter::once(id)
                .chain(neighbours.iter().copied())
                .map(|n| (n, if n == id { level } else { b.level(episode, tick, n).unwrap_or([0.0; 2]) }))
                .collect();
            // Only what the world accepted: a late sender's messages are dropped
            // with the rest of its action.
            previous_tick
                .and_then(|t| b.mail((episode, t, id)))
                .map(|m| m.values().filter(|e| expected.contains_key(&e.from)).copied().collect())
                .unwrap_or_default()
        };
        view.gradients.sort_by_key(|g| g.0);

        // Phase 3: decide, tell the neighbours and the world.
        let (decision, sent) = mind.decide(&view, &mut arrived, &program, &mut interp);
        let messages: Vec<NeighborMessage> =
            sent.iter().map(|e| envelope_message(e, episode, tick)).collect();
        {
            let mut b = shared.board();
            for m in &messages {
                b.insert_mail(m);
            }
        }
        shared.arrived.notify_waiters();
        let answer = Answer {
            episode,
            tick,
            gradient,
            decision: decision_message(&decision, episode, sent.iter().map(|e| e.message.to).collect()),
            messages,
        };
        publish_answer(&shared, &answer, false, true).await;
        if let Some(p) = &state_pub {
            let _ = p
                .async_publish(ModuleState {
                    tick,
                    id,
                    cell: view.cell,
                    arms: decision.arms,
                    latches: decision.latches,
                    registers: decision.registers.clone(),
                    gradient_positive: level[0],
                    gradient_negative: level[1],
                })
                .await;
        }
        before_last = last.replace(answer);
    }
}

struct Settings {
    modules: Vec<u32>,
    set_file: String,
    set: PrimitiveSet,
    program: Program,
    program_text: String,
    program_file: String,
    follow_winners: bool,
    wait: Duration,
    module_topics: bool,
    queue_depth: usize,
}

fn settings(p: &Params) -> Result<Settings> {
    let set_file = p.text("primitives", "params/primitives/all.yaml")?;
    let set =
        PrimitiveSet::from_yaml(&telecube_nodes::read_file(&set_file)?).with_context(|| set_file.clone())?;
    let program_file = p.text("program_file", "")?;
    let mut program_text = p.scalar_text("program", "");
    if !program_file.is_empty() {
        program_text = telecube_nodes::read_file(&program_file)?;
    }
    if program_text.trim().is_empty() {
        program_text = "0.0".to_string();
    }
    let program = parse_program(&program_text, &set).map_err(|e| anyhow::anyhow!("program: {e}"))?;
    let modules_spec = p.text("modules", "")?;
    let modules = if modules_spec.trim().is_empty() {
        let task_file = p.text("task", "params/tasks/tunnel.yaml")?;
        let text = telecube_nodes::read_file(&task_file)?;
        let n = TaskSpec::from_yaml(&text).with_context(|| task_file.clone())?.modules() as u32;
        (0..n).collect()
    } else {
        module_list(&modules_spec)?
    };
    anyhow::ensure!(!modules.is_empty(), "no modules to run");
    Ok(Settings {
        modules,
        set_file,
        set,
        program,
        program_text,
        program_file,
        follow_winners: p.flag("follow_winners", false)?,
        wait: Duration::from_secs_f64(p.number("wait_timeout", 0.5, 0.0..=3600.0)?),
        module_topics: p.flag("module_topics", true)?,
        queue_depth: p.count("queue_depth", 4096usize)?,
    })
}

/// A program change from a parameter or a winner.
enum Swap {
    Text(String, &'static str),
    File(String),
    Follow(bool),
}

async fn run_node(shell: NodeShell) -> Result<()> {
    let s = settings(&shell.params())?;
    let set = Arc::new(s.set.clone());
    let (swap_tx, mut swap_rx) = mpsc::unbounded_channel::<Swap>();
    let validator_set = set.clone();
    let modules_text = s.modules.iter().map(|m| m.to_string()).collect::<Vec<_>>().join(",");
    let startup = StartupParams::default()
        .with("primitives", ParameterValue::String(s.set_file.clone()))
        .with("modules", ParameterValue::String(modules_text))
        .with("wait_timeout", ParameterValue::Double(s.wait.as_secs_f64()))
        .with("module_topics", ParameterValue::Boolean(s.module_topics))
        .with("queue_depth", ParameterValue::Integer(s.queue_depth as i64));
    let checker = startup.clone();
    let options = startup
        .declare(NodeOptions::new().enable_rosout(true))
        .declare_parameter("program", ParameterValue::String(s.program_text.clone()))
        .declare_parameter("program_file", ParameterValue::String(s.program_file.clone()))
        .declare_parameter("follow_winners", ParameterValue::Boolean(s.follow_winners))
        .parameter_validator(Box::new(move |name, value| match (name, value) {
            ("program", ParameterValue::String(text)) => parse_program(text, &validator_set).map(|_| ()),
            ("program_file", ParameterValue::String(f)) if f.is_empty() => Ok(()),
            ("program_file", ParameterValue::String(f)) => {
                let text = telecube_nodes::read_file(f).map_err(|e| format!("{e:#}"))?;
                parse_program(&text, &validator_set).map(|_| ())
            }
            ("program" | "program_file", _) => Err(format!("{name} must be a string")),
            ("follow_winners", ParameterValue::Boolean(_)) => Ok(()),
            ("follow_winners", _) => Err("follow_winners must be true or false".into()),
            _ => checker.check(name, value, "restart the swarm to change it"),
        }))
        .parameter_set_action(Box::new(move |name, value| {
            let swap = match (name, value) {
                ("program", ParameterValue::String(t)) => Swap::Text(t.clone(), "parameter program"),
                ("program_file", ParameterValue::String(f)) if !f.is_empty() => Swap::File(f.clone()),
                ("follow_winners", ParameterValue::Boolean(b)) => Swap::Follow(*b),
                _ => return Ok(()),
            };
            let _ = swap_tx.send(swap);
            Ok(())
        }));
    let context = shell.context()?;
    let mut node = context.new_node(shell.node_name()?, options)?;
    tokio::spawn(node.spinner()?.spin());

    let depth = s.queue_depth;
    let topic = |node: &Node, name: &str, ty: &str, qos: ros2_client::QosProfile| {
        let name = shell.topic(name)?;
        node.create_topic(&name, MessageTypeName::new("telecube_msgs", ty), &qos)
            .map_err(|e| anyhow::anyhow!("topic {name}: {e:?}"))
    };
    let bodies_sub = node.create_subscription::<WorldBodies>(
        &topic(&node, "world/bodies", "WorldBodies", data_qos(16))?,
        None,
    )?;
    let views_sub = node.create_subscription::<ModuleView>(
        &topic(&node, "world/views", "ModuleView", data_qos(depth))?,
        None,
    )?;
    let gradients_topic = topic(&node, "swarm/gradients", "Gradient", data_qos(depth))?;
    let messages_topic = topic(&node, "swarm/messages", "NeighborMessage", data_qos(depth))?;
    let shared = Arc::new(Shared {
        board: Mutex::new(Board::new()),
        arrived: Notify::new(),
        gradients: node.create_publisher(&gradients_topic, None)?,
        messages: node.create_publisher(&messages_topic, None)?,
        decisions: node
            .create_publisher(&topic(&node, "swarm/decisions", "ModuleDecision", data_qos(depth))?, None)?,
        wait: s.wait,
    });
    let gradients_sub = node.create_subscription::<Gradient>(&gradients_topic, None)?;
    let messages_sub = node.create_subscription::<NeighborMessage>(&messages_topic, None)?;
    let winners_sub =
        node.create_subscription::<Winner>(&topic(&node, "gp/winner", "Winner", latched_qos())?, None)?;

    // One task per module.
    let mut routes: HashMap<u32, mpsc::UnboundedSender<(Assignment, Arc<Program>)>> = HashMap::new();
    for &id in &s.modules {
        let state_pub = if s.module_topics {
            let t = topic(&node, &format!("m{id:03}/state"), "ModuleState", data_qos(10))?;
            Some(node.create_publisher::<ModuleState>(&t, None)?)
        } else {
            None
        };
        let (tx, rx) = mpsc::unbounded_channel();
        routes.insert(id, tx);
        let task = tokio::spawn(module_task(id, rx, shared.clone(), state_pub));
        tokio::spawn(async move {
            if let Err(e) = task.await {
                eprintln!("module {id}: its task ended: {e}");
            }
        });
    }
    let max_pending = routes.len().max(16);
    let (program_tx, program_rx) = watch::channel(Arc::new(s.program.clone()));
    println!(
        "{}: {} modules ({}..={}) running {}",
        shell.name,
        s.modules.len(),
        s.modules[0],
        s.modules[s.modules.len() - 1],
        s.program
    );
    rosout!(node, ros2::LogLevel::Info, "{} modules, program {}", s.modules.len(), s.program);

    // Levels and mail from every module, local ones included. Everything that
    // has arrived goes on the board before the waiting modules are woken once.
    let board_feed = {
        let shared = shared.clone();
        async move {
            loop {
                tokio::select! {
                    g = gradients_sub.async_take() => if let Ok((g, _)) = g {
                        shared.board().insert_level(&g);
                    },
                    m = messages_sub.async_take() => if let Ok((m, _)) = m {
                        shared.board().insert_mail(&m);
                    },
                }
                {
                    let mut b = shared.board();
                    while let Ok(Some((g, _))) = gradients_sub.take() {
                        b.insert_level(&g);
                    }
                    while let Ok(Some((m, _))) = messages_sub.take() {
                        b.insert_mail(&m);
                    }
                }
                shared.arrived.notify_waiters();
            }
        }
    };
    tokio::spawn(board_feed);

    // Views to their modules, with the program of the tick: a swap applies to
    // every module at the first view of a new tick.
    let board = shared.clone();
    let dispatch = async move {
        let mut key = (u32::MAX, u64::MAX);
        let mut program = program_rx.borrow().clone();
        // The bodies of the last few ticks, and views that came before theirs.
        let mut frames: VecDeque<Arc<Frame>> = VecDeque::new();
        let mut pending: Vec<ModuleView> = Vec::new();
        let board = &board;
        let mut deliver = |view: ModuleView, frame: &Arc<Frame>| {
            let Some(route) = routes.get(&view.module_id) else { return };
            if (view.episode, view.tick) != key {
                key = (view.episode, view.tick);
                program = program_rx.borrow().clone();
            }
            match view_from_message(&view, &frame.bodies, &frame.physics) {
                Ok(local) => {
                    let _ = route.send((
                        Assignment { frame: frame.clone(), view: local, message_from: view.message_from },
                        program.clone(),
                    ));
                }
                Err(e) => log::warn!("{e}"),
            }
        };
        loop {
            tokio::select! {
                b = bodies_sub.async_take() => {
                    let Ok((b, _)) = b else { continue };
                    let frame = match bodies_from_message(&b) {
                        Ok((bodies, physics)) => {
                            let mut silent = b.silent;
                            silent.sort_unstable();
                            Arc::new(Frame { episode: b.episode, seed: b.seed, bodies, physics, silent })
                        }
                        Err(e) => { log::warn!("{e}"); continue }
                    };
                    let frame_key = (frame.episode, frame.bodies.tick);
                    if !frames.iter().any(|f| (f.episode, f.bodies.tick) == frame_key) {
                        let modules = frame.bodies.cells.iter().filter_map(|(_, o)| match o {
                            telecube_world::Occupant::Module(m) => Some(*m as usize + 1),
                            _ => None,
                        });
                        board.board().next_tick(frame.episode, frame.bodies.tick, modules.max().unwrap_or(1));
                    }
                    frames.retain(|f| (f.episode, f.bodies.tick) != frame_key);
                    frames.push_back(frame.clone());
                    if frames.len() > 3 {
                        frames.pop_front();
                    }
                    let (ready, waiting): (Vec<_>, Vec<_>) = pending.drain(..).partition(|v| (v.episode, v.tick) == (frame.episode, frame.bodies.tick));
                    pending = waiting;
                    for v in ready {
                        deliver(v, &frame);
                    }
                }
                v = views_sub.async_take() => {
                    let Ok((v, _)) = v else { continue };
                    match frames.iter().rev().find(|f| (f.episode, f.bodies.tick) == (v.episode, v.tick)) {
                        Some(frame) => { let frame = frame.clone(); deliver(v, &frame) }
                        None if routes.contains_key(&v.module_id) => {
                            // Its bodies are on the way (another topic): hold it,
                            // within reason (the newest tick's views come first).
                            if pending.len() >= 4 * max_pending {
                                let newest = (v.episode, v.tick);
                                pending.retain(|p| (p.episode, p.tick) == newest);
                            }
                            pending.push(v);
                        }
                        None => {}
                    }
                }
            }
        }
    };
    tokio::spawn(dispatch);

    // Program swaps (parameters, winners) until shutdown.
    let follow = AtomicBool::new(s.follow_winners);
    let mut current = s.program_text.clone();
    let mut latest_winner: Option<(String, String)> = None;
    let mut shutdown = Box::pin(shutdown_signal());
    loop {
        let (text, source) = tokio::select! {
            _ = &mut shutdown => break,
            swap = swap_rx.recv() => match swap {
                Some(Swap::Text(t, source)) => (t, source.to_string()),
                Some(Swap::File(f)) => match telecube_nodes::read_file(&f) {
                    Ok(t) => (t, format!("program_file {f}")),
                    Err(e) => { log::warn!("cannot read {f}: {e}"); continue }
                },
                Some(Swap::Follow(b)) => {
                    let was = follow.swap(b, Ordering::Relaxed);
                    // Turned on: deploy the winner already published.
                    match latest_winner.clone() {
                        Some(w) if b && !was => w,
                        _ => continue,
                    }
                }
                None => break,
            },
            w = winners_sub.async_take() => match w {
                Ok((w, _)) => {
                    let source = format!("winner of generation {} (cost {:.3})", w.generation, w.cost);
                    latest_winner = Some((w.program.clone(), source.clone()));
                    if !follow.load(Ordering::Relaxed) {
                        continue;
                    }
                    (w.program, source)
                }
                Err(_) => continue,
            },
        };
        if text == current {
            continue;
        }
        match parse_program(&text, &set) {
            Ok(p) => {
                rosout!(node, ros2::LogLevel::Info, "new program from {source}: {p}");
                println!("{}: new program from {source}: {p}", shell.name);
                let _ = program_tx.send(Arc::new(p));
                current = text;
            }
            Err(e) => rosout!(node, ros2::LogLevel::Warn, "program from {source} refused: {e}"),
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    run_main(NODE, run_node)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level(episode: u32, tick: u64, module_id: u32) -> Gradient {
        Gradient { episode, tick, module_id, positive: 0.5, ..Gradient::default() }
    }

    fn mail(tick: u64, from_module: u32, seq: u32) -> NeighborMessage {
        NeighborMessage { episode: 1, tick, from_module, to_module: 0, seq, ..NeighborMessage::default() }
    }

    #[test]
    fn the_board_keeps_what_is_near_the_current_tick_and_forgets_the_rest() {
        let mut b = Board::new();
        b.insert_level(&level(7, 0, 3));
        b.insert_level(&level(7, 50, 3)); // before any bodies: only an episode's start counts
        assert_eq!(b.level(7, 0, 3), Some([0.5, 0.0]));
        assert_eq!(b.level(7, 50, 3), None);
        b.next_tick(7, 10, 9);
        for (tick, kept) in [(7, false), (8, true), (12, true), (13, false)] {
            b.insert_level(&level(7, tick, 1));
            assert_eq!(b.level(7, tick, 1).is_some(), kept, "tick {tick}");
        }
        b.insert_level(&level(7, 10, 9)); // no module 9 in a world of 9
        assert_eq!(b.level(7, 10, 9), None);
        b.insert_level(&level(8, 1, 2)); // a new episode starting elsewhere first
        assert!(b.level(8, 1, 2).is_some());
        // Kept for BOARD_TICKS more ticks, then gone.
        for t in 11..11 + BOARD_TICKS {
            b.next_tick(7, t, 9);
        }
        assert!(b.level(7, 12, 1).is_some());
        b.next_tick(7, 11 + BOARD_TICKS, 9);
        assert!(b.levels.is_empty() && b.level(8, 1, 2).is_none());
    }

    #[test]
    fn mailboxes_count_resends_once_and_are_capped() {
        let mut b = Board::new();
        b.next_tick(1, 5, 10);
        b.insert_mail(&mail(4, 2, 0));
        b.insert_mail(&mail(4, 2, 0)); // the same message re-sent
        b.insert_mail(&mail(4, 3, 0));
        assert_eq!(b.mail((1, 4, 0)).unwrap().len(), 2);
        for seq in 0..(MAILBOX_MAX as u32 + 10) {
            b.insert_mail(&mail(5, 1, seq));
        }
        assert_eq!(b.mail((1, 5, 0)).unwrap().len(), MAILBOX_MAX);
    }

    #[test]
    fn module_lists_read_ranges_and_refuse_nonsense() {
        assert_eq!(module_list("0-2, 5,4").unwrap(), vec![0, 1, 2, 4, 5]);
        assert!(module_list("3-1").is_err());
        assert!(module_list("a").is_err());
        assert!(module_list("").unwrap().is_empty());
    }
}
