//! `lattice_world`: the Telecube world as a ROS 2 node.
//!
//! It owns the world (crates/world) and runs the tick loop: each tick it
//! publishes its bodies once on `<ns>/world/bodies` ([`WorldBodies`]: swarm
//! processes cut their modules' views from them) and every module its own
//! [`ModuleView`] on `<ns>/world/views` (one shared topic, demultiplexed by
//! module id), collects the modules' [`ModuleDecision`]s from
//! `<ns>/swarm/decisions` until all are in or the tick deadline passes (a module
//! that misses it does nothing that tick and is reported), arbitrates through
//! `World::step_decided`, and publishes `<ns>/world/state` (WorldState) and
//! `<ns>/world/cost` (std_msgs/Float64) and `<ns>/world/markers` (RViz2).
//! Neighbour messages and gradients never
//! pass through it. Views are re-sent every `resend_after` seconds while
//! decisions are missing: samples right after a DDS match can be lost, and a
//! module answers a repeated view with its cached answer.
//!
//! Episode `e` lays out trial `e` of the evaluation seeded `seed`, so a run's
//! trace (`trace` parameter) is line for line what `telecube run --seed S
//! --trials N --trace` writes for the same task and program.
//!
//! Services: `~/reset` (telecube_msgs/Reset), `~/pause` and `~/resume`
//! (std_srvs/Trigger), `~/step` (telecube_msgs/Step, while paused).
//! Parameters: see params/nodes/*.yaml.

use anyhow::{Context as _, Result};
use ros2_client::{
    ros2, rosout, MessageTypeName, Node, NodeOptions, ParameterValue, ServiceMapping, ServiceTypeName,
};
use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use telecube_msgs::protocol::{bodies_message, decision_from_message, view_message};
use telecube_msgs::{
    Float64, MarkerArray, ModuleDecision, ModuleState, ModuleView, ObjectState, ResetRequest, ResetResponse,
    StepRequest, StepResponse, TriggerRequest, TriggerResponse, WorldBodies, WorldState,
};
use telecube_nodes::{data_qos, run_main, shutdown_signal, NodeShell, Params, StartupParams};
use telecube_world::seeds::trial_seed;
use telecube_world::{Decision, Snapshot, TaskSpec, Trial};
use tokio::sync::{mpsc, oneshot};

const NODE: &str = "lattice_world";

struct Settings {
    task_file: String,
    task: TaskSpec,
    seed: u64,
    /// Episodes to run (0: until shut down).
    episodes: u32,
    /// Ticks per episode (0: the task's).
    ticks: u32,
    /// Ticks per second (0: as fast as the swarm answers).
    tick_rate: f64,
    deadline: Duration,
    wait_for_swarm: Duration,
    resend_after: Duration,
    trace: Option<String>,
    paused: bool,
    publish_state: bool,
    queue_depth: usize,
    frame_id: String,
}

fn load_task(file: &str) -> Result<TaskSpec> {
    let text = telecube_nodes::read_file(file)?;
    TaskSpec::from_yaml(&text).with_context(|| format!("task file {file}"))
}

fn settings(p: &Params) -> Result<Settings> {
    let task_file = p.text("task", "params/tasks/tunnel.yaml")?;
    let task = load_task(&task_file)?;
    let ticks = p.count("ticks", 0u32)?;
    let trace = p.text("trace", "")?;
    Ok(Settings {
        ticks,
        task_file,
        task,
        seed: p.count("seed", 1u64)?,
        episodes: p.count("episodes", 1u32)?,
        tick_rate: match p.number("tick_rate", 0.0, 0.0..=10_000.0)? {
            r if r > 0.0 && r < 0.001 => {
                anyhow::bail!("tick_rate must be 0 (as fast as the swarm answers) or at least 0.001 Hz")
            }
            r => r,
        },
        deadline: Duration::from_secs_f64(p.number("tick_deadline", 1.0, 0.001..=3600.0)?),
        wait_for_swarm: Duration::from_secs_f64(p.number("wait_for_swarm", 30.0, 0.0..=3600.0)?),
        resend_after: Duration::from_secs_f64(p.number("resend_after", 0.25, 0.01..=60.0)?),
        trace: (!trace.is_empty()).then_some(trace),
        paused: p.flag("start_paused", false)?,
        publish_state: p.flag("publish_state", true)?,
        queue_depth: p.count("queue_depth", 4096usize)?,
        frame_id: p.text("frame_id", "map")?,
    })
}

/// A request from a service, answered once the world loop has acted on it.
enum Command {
    Pause(oneshot::Sender<TriggerResponse>),
    Resume(oneshot::Sender<TriggerResponse>),
    Step(u32, oneshot::Sender<StepResponse>),
    Reset(ResetRequest, oneshot::Sender<ResetResponse>),
}

/// Serves one service: each request becomes a [`Command`] and waits for its answer.
fn serve<Req, Resp>(
    node: &mut Node,
    name: ros2_client::Name,
    package: &str,
    service: &str,
    commands: mpsc::UnboundedSender<Command>,
    make: fn(Req, oneshot::Sender<Resp>) -> Command,
) -> Result<()>
where
    Req: ros2_client::Message + Clone + Send + Sync + 'static,
    Resp: ros2_client::Message + Send + Sync + 'static,
{
    let server = node
        .create_server::<Req, Resp>(
            ServiceMapping::Enhanced,
            &name,
            &ServiceTypeName::new(package, service),
            data_qos(10),
            data_qos(10),
        )
        .map_err(|e| anyhow::anyhow!("creating service {name}: {e:?}"))?;
    tokio::spawn(async move {
        loop {
            let Ok((id, request)) = server.async_receive_request().await else { continue };
            let (tx, rx) = oneshot::channel();
            if commands.send(make(request, tx)).is_err() {
                return;
            }
            if let Ok(response) = rx.await {
                let _ = server.async_send_response(id, response).await;
            }
        }
    });
    Ok(())
}

/// The world being run, and what the loop knows about its swarm.
struct Stage {
    spec: TaskSpec,
    seed: u64,
    /// Global episode number (modules start afresh when it changes) and trial index.
    episode: u32,
    trial_index: u32,
    trial: Trial,
    /// Ticks in this episode.
    ticks: u32,
    /// Messages each module was sent last tick (it waits for that many).
    message_from: Vec<Vec<u32>>,
    /// Modules that missed last tick's deadline.
    missed: Vec<bool>,
    /// Whether the next tick may wait `wait_for_swarm` (first tick, and after a reset).
    first: bool,
    missed_total: u64,
    mismatches: u64,
    /// Neighbour messages of accepted decisions (they travel module to module).
    messages: u64,
}

impl Stage {
    fn new(spec: TaskSpec, seed: u64, episode: u32, trial_index: u32, ticks: u32) -> Result<Stage> {
        let trial = spec.trial(trial_index, trial_seed(seed, trial_index))?;
        let n = trial.world.modules.len();
        Ok(Stage {
            ticks: if ticks == 0 { spec.ticks } else { ticks },
            spec,
            seed,
            episode,
            trial_index,
            trial,
            message_from: vec![Vec::new(); n],
            missed: vec![false; n],
            first: true,
            missed_total: 0,
            mismatches: 0,
            messages: 0,
        })
    }

    fn cost(&self) -> f64 {
        self.trial.goal.cost(&self.trial.world)
    }

    /// This tick's bodies (once for all modules) and each module's own part.
    fn views(&self) -> (WorldBodies, Vec<ModuleView>) {
        let world = &self.trial.world;
        let silent = (0..world.modules.len() as u32).filter(|&m| self.missed[m as usize]).collect();
        let seed = trial_seed(self.seed, self.trial_index);
        let bodies = bodies_message(&world.bodies(), self.episode, seed, &world.physics, silent);
        let views = (0..world.modules.len() as u32)
            .filter_map(|id| view_message(world, id, self.episode, self.message_from[id as usize].clone()))
            .collect();
        (bodies, views)
    }

    /// The world now, with its cost: what the trace, the state and the markers show.
    fn snapshot(&self) -> Snapshot {
        let mut snap = Snapshot::of(&self.trial.world);
        snap.cost = Some(self.cost());
        snap
    }

    fn state_message(&self, snap: Snapshot) -> WorldState {
        WorldState {
            tick: snap.tick,
            task: self.spec.name.clone(),
            size: snap.size,
            modules: snap
                .modules
                .into_iter()
                .map(|m| ModuleState {
                    tick: snap.tick,
                    id: m.id,
                    cell: m.cell,
                    arms: m.arms,
                    latches: m.latches,
                    registers: m.registers,
                    gradient_positive: m.gradient[0],
                    gradient_negative: m.gradient[1],
                })
                .collect(),
            objects: snap
                .objects
                .into_iter()
                .map(|o| ObjectState { cell: o.cell, value: o.value, embedded: o.embedded })
                .collect(),
            cost: self.cost(),
        }
    }
}

/// Appends the `telecube run --trace` line for `snap`, a state of trial `trial`.
fn trace_line(out: &mut Option<std::fs::File>, trial: u32, snap: &Snapshot) -> Result<()> {
    if let Some(f) = out {
        let line = serde_json::json!({ "trial": trial, "state": snap });
        writeln!(f, "{line}").context("writing the trace")?;
    }
    Ok(())
}

async fn run_node(shell: NodeShell) -> Result<()> {
    let s = settings(&shell.params())?;
    let context = shell.context()?;
    let d = |v: Duration| ParameterValue::Double(v.as_secs_f64());
    let startup = StartupParams::default()
        .with("task", ParameterValue::String(s.task_file.clone()))
        .with("seed", ParameterValue::Integer(s.seed as i64))
        .with("episodes", ParameterValue::Integer(s.episodes as i64))
        .with("ticks", ParameterValue::Integer(s.ticks as i64))
        .with("tick_rate", ParameterValue::Double(s.tick_rate))
        .with("tick_deadline", d(s.deadline))
        .with("wait_for_swarm", d(s.wait_for_swarm))
        .with("resend_after", d(s.resend_after))
        .with("start_paused", ParameterValue::Boolean(s.paused))
        .with("publish_state", ParameterValue::Boolean(s.publish_state))
        .with("trace", ParameterValue::String(s.trace.clone().unwrap_or_default()))
        .with("frame_id", ParameterValue::String(s.frame_id.clone()))
        .with("queue_depth", ParameterValue::Integer(s.queue_depth as i64));
    let checker = startup.clone();
    let options = startup.declare(NodeOptions::new().enable_rosout(true)).parameter_validator(Box::new(
        move |name, value| {
            checker.check(
                name,
                value,
                "restart the node (~/reset lays out another task or seed, ~/pause and ~/resume stop and go)",
            )
        },
    ));
    let mut node = context.new_node(shell.node_name()?, options)?;
    tokio::spawn(node.spinner()?.spin());

    let depth = s.queue_depth;
    let topic = |node: &Node, name: &str, ty: &str, depth: usize| {
        node.create_topic(
            &shell.topic(name)?,
            MessageTypeName::new(ty.split('/').next().unwrap_or(ty), ty.rsplit('/').next().unwrap_or(ty)),
            &data_qos(depth),
        )
        .map_err(|e| anyhow::anyhow!("topic {name}: {e:?}"))
    };
    let bodies_pub = node.create_publisher::<WorldBodies>(
        &topic(&node, "world/bodies", "telecube_msgs/WorldBodies", 16)?,
        None,
    )?;
    let views_pub = node.create_publisher::<ModuleView>(
        &topic(&node, "world/views", "telecube_msgs/ModuleView", depth)?,
        None,
    )?;
    let decisions_sub = node.create_subscription::<ModuleDecision>(
        &topic(&node, "swarm/decisions", "telecube_msgs/ModuleDecision", depth)?,
        None,
    )?;
    let state_pub = node.create_publisher::<WorldState>(
        &topic(&node, "world/state", "telecube_msgs/WorldState", 10)?,
        None,
    )?;
    let markers_pub = node.create_publisher::<MarkerArray>(
        &topic(&node, "world/markers", "visualization_msgs/MarkerArray", 10)?,
        None,
    )?;
    let cost_pub =
        node.create_publisher::<Float64>(&topic(&node, "world/cost", "std_msgs/Float64", 10)?, None)?;

    let (commands, mut command_rx) = mpsc::unbounded_channel();
    serve::<TriggerRequest, TriggerResponse>(
        &mut node,
        shell.private("pause")?,
        "std_srvs",
        "Trigger",
        commands.clone(),
        |_, tx| Command::Pause(tx),
    )?;
    serve::<TriggerRequest, TriggerResponse>(
        &mut node,
        shell.private("resume")?,
        "std_srvs",
        "Trigger",
        commands.clone(),
        |_, tx| Command::Resume(tx),
    )?;
    serve::<StepRequest, StepResponse>(
        &mut node,
        shell.private("step")?,
        "telecube_msgs",
        "Step",
        commands.clone(),
        |r, tx| Command::Step(r.ticks.max(1), tx),
    )?;
    serve::<ResetRequest, ResetResponse>(
        &mut node,
        shell.private("reset")?,
        "telecube_msgs",
        "Reset",
        commands,
        Command::Reset,
    )?;

    let stopping = Arc::new(AtomicBool::new(false));
    {
        let stopping = stopping.clone();
        tokio::spawn(async move {
            shutdown_signal().await;
            stopping.store(true, Ordering::Relaxed);
        });
    }
    let mut trace = match &s.trace {
        Some(path) => {
            Some(std::fs::File::create(path).with_context(|| format!("cannot create trace {path}"))?)
        }
        None => None,
    };

    // Episode numbers start somewhere new for every run of the node, so a swarm
    // that outlives a world takes the new world's first view for a new episode
    // (not for a tick it has already answered).
    let first_episode =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u32)
            ^ std::process::id().rotate_left(16);
    let mut stage = Stage::new(s.task.clone(), s.seed, first_episode, 0, s.ticks)?;
    let n = stage.trial.world.modules.len();
    rosout!(
        node,
        ros2::LogLevel::Info,
        "task {} with {} modules, seed {}, {} ticks per episode",
        s.task.name,
        n,
        s.seed,
        stage.ticks
    );
    println!(
        "{}: task {} ({} modules), seed {}, {} ticks per episode; views on {}, decisions on {}",
        shell.name,
        s.task.name,
        n,
        s.seed,
        stage.ticks,
        shell.topic("world/views")?,
        shell.topic("swarm/decisions")?
    );
    trace_line(&mut trace, stage.trial_index, &stage.snapshot())?;

    let mut paused = s.paused;
    let mut stepping: Option<(u32, oneshot::Sender<StepResponse>)> = None;
    let mut next_tick_at = Instant::now();
    let mut episode_started = Instant::now();
    let mut episodes_done = 0u32;
    let mut alive = vec![true; n];
    let mut twice = std::collections::HashSet::new();
    while !stopping.load(Ordering::Relaxed) {
        // Commands between ticks; while paused, wait for one.
        loop {
            let command = if paused && stepping.is_none() {
                match tokio::time::timeout(Duration::from_millis(100), command_rx.recv()).await {
                    Ok(c) => c,
                    Err(_) if stopping.load(Ordering::Relaxed) => break,
                    Err(_) => continue,
                }
            } else {
                command_rx.try_recv().ok()
            };
            let Some(command) = command else { break };
            match command {
                Command::Pause(tx) => {
                    paused = true;
                    let _ = tx.send(TriggerResponse {
                        success: true,
                        message: format!("paused at tick {}", stage.trial.world.tick),
                    });
                }
                Command::Resume(tx) => {
                    paused = false;
                    let _ = tx.send(TriggerResponse {
                        success: true,
                        message: format!("resumed at tick {}", stage.trial.world.tick),
                    });
                }
                Command::Step(k, tx) if paused => stepping = Some((k, tx)),
                Command::Step(_, tx) => {
                    let _ = tx.send(StepResponse {
                        success: false,
                        tick: stage.trial.world.tick,
                        cost: stage.cost(),
                    });
                }
                Command::Reset(req, tx) => {
                    let spec = if req.task_file.is_empty() {
                        Ok(stage.spec.clone())
                    } else {
                        load_task(&req.task_file)
                    };
                    let reset = spec.and_then(|spec| {
                        Stage::new(spec, req.seed, stage.episode.wrapping_add(1), 0, s.ticks)
                    });
                    match reset {
                        Ok(new) => {
                            stage = new;
                            alive = vec![true; stage.trial.world.modules.len()];
                            episode_started = Instant::now();
                            trace_line(&mut trace, stage.trial_index, &stage.snapshot())?;
                            rosout!(
                                node,
                                ros2::LogLevel::Info,
                                "reset: task {} seed {}",
                                stage.spec.name,
                                stage.seed
                            );
                            let _ = tx.send(ResetResponse {
                                success: true,
                                message: format!("task {} seed {}", stage.spec.name, stage.seed),
                            });
                        }
                        Err(e) => {
                            let _ = tx.send(ResetResponse { success: false, message: format!("{e:#}") });
                        }
                    }
                }
            }
        }
        if stopping.load(Ordering::Relaxed) {
            break;
        }
        if s.tick_rate > 0.0 {
            while Instant::now() < next_tick_at && !stopping.load(Ordering::Relaxed) {
                tokio::time::sleep_until(
                    next_tick_at.min(Instant::now() + Duration::from_millis(100)).into(),
                )
                .await;
            }
            next_tick_at = next_tick_at.max(Instant::now() - Duration::from_secs(1))
                + Duration::from_secs_f64(1.0 / s.tick_rate);
        }

        // One tick: views out, decisions in, arbitration.
        let tick = stage.trial.world.tick;
        let (bodies, views) = stage.views();
        let n = views.len();
        let send_views = |views: &[ModuleView]| {
            let views = views.to_vec();
            let (publisher, bodies, bodies_pub) = (&views_pub, bodies.clone(), &bodies_pub);
            async move {
                // A full writer (a reader that stopped acknowledging) must not
                // stop the world: the sample is skipped, the re-send retries.
                if let Err(e) = bodies_pub.async_publish(bodies).await {
                    log::warn!("publishing bodies: {e:?}");
                }
                for v in views {
                    if let Err(e) = publisher.async_publish(v).await {
                        log::warn!("publishing a view: {e:?}");
                    }
                }
                Ok::<(), anyhow::Error>(())
            }
        };
        send_views(&views).await?;
        let wait = if stage.first { s.wait_for_swarm.max(s.deadline) } else { s.deadline };
        let deadline = Instant::now() + wait;
        let mut resend_every = s.resend_after;
        let mut resend_at = Instant::now() + resend_every;
        let mut decisions: Vec<Option<Decision>> = vec![None; n];
        let mut message_to: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut got = 0;
        while got < n && !stopping.load(Ordering::Relaxed) {
            match tokio::time::timeout_at(deadline.min(resend_at).into(), decisions_sub.async_take()).await {
                Ok(Ok((m, _))) => {
                    let id = m.module_id as usize;
                    if m.episode != stage.episode || m.tick != tick || id >= n {
                        continue;
                    }
                    if let Some(first) = &decisions[id] {
                        // A re-sent answer is identical; a different one means the
                        // module runs in two processes.
                        if decision_from_message(&m).is_ok_and(|d| d != *first) && twice.insert(id) {
                            println!("module {id} answered twice, differently: is it running in two swarm processes?");
                            rosout!(node, ros2::LogLevel::Warn, "module {id} answered twice, differently: is it running in two swarm processes?");
                        }
                        continue;
                    }
                    match decision_from_message(&m) {
                        Ok(d) => {
                            decisions[id] = Some(d);
                            message_to[id] = m.message_to;
                            got += 1;
                        }
                        Err(e) => log::warn!("refused: {e}"),
                    }
                }
                Ok(Err(e)) => log::warn!("reading decisions: {e:?}"),
                Err(_) if Instant::now() >= deadline => break,
                Err(_) => {
                    // Doubling: re-sends recover lost samples, but must not
                    // become the load of a slow tick.
                    resend_every = (resend_every * 2).min(Duration::from_secs(2));
                    resend_at = Instant::now() + resend_every;
                    send_views(&views).await?;
                }
            }
        }
        if stopping.load(Ordering::Relaxed) {
            break; // Shutting down mid-tick: the tick is not applied.
        }
        if stage.first && got > 0 {
            stage.first = false;
        }
        // Module-computed gradient levels against the world's own spreading.
        for d in decisions.iter().flatten() {
            if d.level != stage.trial.world.gradients[d.id as usize] {
                stage.mismatches += 1;
            }
        }
        for (id, d) in decisions.iter().enumerate() {
            let answered = d.is_some();
            stage.missed[id] = !answered;
            if !answered {
                stage.missed_total += 1;
            }
            if answered != alive[id] {
                alive[id] = answered;
                if answered {
                    println!("module {id} answers again at tick {tick}");
                    rosout!(node, ros2::LogLevel::Info, "module {id} answers again at tick {tick}");
                } else {
                    println!("module {id} missed the deadline at tick {tick}: no action until it answers");
                    rosout!(
                        node,
                        ros2::LogLevel::Warn,
                        "module {id} missed the deadline at tick {tick}: no action"
                    );
                }
            }
        }
        // Receivers wait for (and read) only messages from accepted senders.
        stage.message_from.iter_mut().for_each(Vec::clear);
        stage.messages += message_to.iter().map(|t| t.len() as u64).sum::<u64>();
        for (from, tos) in message_to.iter().enumerate() {
            for to in tos {
                if let Some(senders) = stage.message_from.get_mut(*to as usize) {
                    senders.push(from as u32);
                }
            }
        }
        stage.trial.world.step_decided(&decisions);
        if stage.trial.world.tick == 1 {
            // The rate leaves out tick 0, which includes discovery and start-up.
            episode_started = Instant::now();
        }
        // One snapshot for the trace, the markers and the state (it scans the lattice).
        if trace.is_some() || s.publish_state {
            let snap = stage.snapshot();
            trace_line(&mut trace, stage.trial_index, &snap)?;
            if s.publish_state {
                let markers = telecube_nodes::markers::world_markers(&snap, &s.frame_id);
                if let Err(e) = markers_pub.async_publish(markers).await {
                    log::warn!("publishing markers: {e:?}");
                }
                if let Err(e) = state_pub.async_publish(stage.state_message(snap)).await {
                    log::warn!("publishing the state: {e:?}");
                }
            }
        }
        if let Err(e) = cost_pub.async_publish(Float64 { data: stage.cost() }).await {
            log::warn!("publishing the cost: {e:?}");
        }
        if let Some((left, tx)) = stepping.take() {
            if left > 1 {
                stepping = Some((left - 1, tx));
            } else {
                let _ =
                    tx.send(StepResponse { success: true, tick: stage.trial.world.tick, cost: stage.cost() });
            }
        }

        if stage.trial.world.tick >= stage.ticks as u64 {
            let elapsed = episode_started.elapsed().as_secs_f64();
            let summary = format!(
                "trial {} (seed {}): cost {:.3} after {} ticks; {} missed decisions, {} gradient mismatches, {} neighbour messages; {:.1} ticks/s after tick 0",
                stage.trial_index,
                stage.seed,
                stage.cost(),
                stage.ticks,
                stage.missed_total,
                stage.mismatches,
                stage.messages,
                stage.ticks.saturating_sub(1) as f64 / elapsed.max(1e-9)
            );
            println!("{summary}");
            rosout!(node, ros2::LogLevel::Info, "{summary}");
            episodes_done += 1;
            if s.episodes > 0 && episodes_done >= s.episodes {
                break;
            }
            let next = Stage::new(
                stage.spec.clone(),
                stage.seed,
                stage.episode.wrapping_add(1),
                stage.trial_index + 1,
                s.ticks,
            )?;
            stage = Stage { first: false, ..next };
            episode_started = Instant::now();
            trace_line(&mut trace, stage.trial_index, &stage.snapshot())?;
        }
    }
    if let Some(f) = trace.as_mut() {
        f.flush()?;
    }
    // Let reliable delivery of the last samples finish before the writers go.
    tokio::time::sleep(Duration::from_millis(200)).await;
    Ok(())
}

fn main() -> ExitCode {
    run_main(NODE, run_node)
}
