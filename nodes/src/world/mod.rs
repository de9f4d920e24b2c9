//! `lattice_world`: the Telecube world as a ROS 2 node.
//!
//! It owns the world (crates/world) and runs the tick loop of docs/TICK.md:
//! the tick's bodies out, the decisions in (`collect.rs`, [`Lockstep`]),
//! applied ([`Episode::apply`], `World::step_decided` re-checks every move),
//! then `<ns>/world/state` and `<ns>/world/markers` (RViz2; at most
//! `state_rate` a second) and `<ns>/world/cost` (std_msgs/Float64).
//!
//! Episode `e` lays out trial `e` of the evaluation seeded `seed`, so a run's
//! trace (`trace` parameter, [`TraceLine`]s) is line for line what `telecube
//! run --seed S --trials N --trace` writes for the same task and program. Each
//! episode ends with an [`EpisodeSummary`] line.
//!
//! Services ([`services::SERVICES`]): `~/reset`, `~/pause`, `~/resume`, `~/step`.
//! Parameters: [`PARAMS`].

mod collect;
mod episode;
mod guard;
mod live_view;
mod lockstep;
mod record;
mod services;
mod settings;
mod summary;

pub use episode::{Episode, Liveness};
pub use lockstep::{Collected, Lockstep, Offer};
pub use services::SERVICES;
pub use settings::{Settings, PARAMS};
pub use summary::{EpisodeSummary, NotASummary};

use crate::lifecycle::{Role, Stop};
use crate::stamp::Stamp;
use anyhow::{Context as _, Result};
use collect::{collect_decisions, pace, Said};
use guard::{one_world_per_namespace, OtherWorlds};
use live_view::{LiveView, ViewTopic};
use record::LiveRecording;
use ros2_client::{ros2, Node, Publisher, Subscription};
use services::Command;
use std::io::Write;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use telecube_msgs::recording::{world_qos, OfferedQos};
use telecube_msgs::standard::{Clock, Time};
use telecube_msgs::{
    Float64, MarkerArray, ModuleDecisions, ResetResponse, StepResponse, TriggerResponse, WorldBodies,
    WorldState,
};
use telecube_ros::params::{ParamTable, Values};
use telecube_ros::report::Report;
use telecube_ros::{data_qos, offered, publisher, say, subscription, NodeShell, RateLimit, Throttle};
use telecube_world::TraceLine;
use tokio::sync::oneshot;

pub const NODE: &str = "lattice_world";

/// The world node's endpoints, and the recording of what it publishes.
struct Endpoints {
    bodies: Publisher<WorldBodies>,
    decisions: Subscription<ModuleDecisions>,
    state: Publisher<WorldState>,
    markers: Publisher<MarkerArray>,
    cost: Publisher<Float64>,
    /// `/clock`, when the world publishes simulated time.
    clock: Option<Publisher<Clock>>,
    /// Full names of the published topics the recording writes.
    names: [String; 3],
    recording: Option<LiveRecording>,
    /// The Foxglove WebSocket server, with `foxglove_port`.
    live: Option<LiveView>,
    /// Simulated time now, in nanoseconds (the live view's clock).
    sim_ns: std::sync::atomic::AtomicU64,
}

const STATE: usize = 0;
const MARKERS: usize = 1;
const COST: usize = 2;

impl Endpoints {
    fn new(node: &mut Node, shell: &NodeShell, depth: usize, clock: bool) -> Result<Endpoints> {
        Ok(Endpoints {
            clock: if clock {
                Some(publisher(node, shell, "/clock", offered(world_qos::CLOCK))?)
            } else {
                None
            },
            bodies: publisher(node, shell, "world/bodies", data_qos(16))?,
            decisions: subscription(node, shell, "swarm/decisions", data_qos(depth))?,
            // "How things are now" is latched, as /map and /robot_description are.
            state: publisher(node, shell, "world/state", offered(world_qos::STATE))?,
            markers: publisher(node, shell, "world/markers", offered(world_qos::MARKERS))?,
            cost: publisher(node, shell, "world/cost", offered(world_qos::COST))?,
            names: [shell.topic("world/state")?, shell.topic("world/markers")?, shell.topic("world/cost")?]
                .map(|n| n.to_string()),
            recording: None,
            live: None,
            sim_ns: Default::default(),
        })
    }

    /// Starts the live view on `address:port`, serving the world's topics.
    async fn start_live_view(&mut self, name: &str, (address, port): &(String, u16)) -> Result<u16> {
        let [state, markers, cost] = self.names.clone();
        let topics = vec![
            ViewTopic::of::<WorldState>(&state),
            ViewTopic::of::<MarkerArray>(&markers),
            ViewTopic::of::<Float64>(&cost),
            ViewTopic::of::<Clock>("/clock"),
        ];
        let view = LiveView::start(name, address, *port, topics).await?;
        let port = view.port();
        self.live = Some(view);
        Ok(port)
    }

    /// Hands a message the world publishes to the recording and the live
    /// view, whichever run (each writes it under `topic` with `qos`).
    fn tap<M: telecube_msgs::schema::Schema>(&self, topic: &str, qos: OfferedQos, msg: &M) {
        if let Some(r) = &self.recording {
            r.write(topic, qos, msg);
        }
        if let Some(v) = &self.live {
            v.log(topic, self.sim_ns(), msg);
        }
    }

    /// Whether live-view clients subscribed to (state, markers).
    fn viewed(&self) -> (bool, bool) {
        match &self.live {
            Some(v) => (v.wants(&self.names[STATE]), v.wants(&self.names[MARKERS])),
            None => (false, false),
        }
    }

    fn sim_ns(&self) -> u64 {
        self.sim_ns.load(Ordering::Relaxed)
    }

    /// Who wants the state and the markers: (state, markers), each true while
    /// a reader is matched or the recording runs. Neither is built otherwise
    /// (the `get_subscription_count() > 0` idiom of rclcpp): a 10,000-module
    /// state and its markers are megabytes a tick.
    fn state_wanted(&self, node: &Node) -> (bool, bool) {
        let recording = self.recording.is_some();
        let (state_viewed, markers_viewed) = self.viewed();
        (
            recording || state_viewed || self.state.get_subscription_count(node) > 0,
            recording || markers_viewed || self.markers.get_subscription_count(node) > 0,
        )
    }

    /// The world's state (and its markers) as the tick left it.
    async fn publish_state(&self, state: Option<WorldState>, markers: Option<MarkerArray>) {
        if let Some(m) = &markers {
            self.tap(&self.names[MARKERS], world_qos::MARKERS, m);
        }
        if let Some(s) = &state {
            self.tap(&self.names[STATE], world_qos::STATE, s);
        }
        if let Some(m) = markers {
            if let Err(e) = self.markers.async_publish(m).await {
                log::warn!("publishing markers: {e:?}");
            }
        }
        if let Some(s) = state {
            if let Err(e) = self.state.async_publish(s).await {
                log::warn!("publishing the state: {e:?}");
            }
        }
    }

    /// The cost on world/cost; the recording also gets each term of it on
    /// world/cost/<term> (a recording's channels are made as they come; the
    /// DDS topics and the live view's are the node's fixed set).
    async fn publish_cost(&self, cost: f64, terms: &[(String, f64)]) {
        if let Some(r) = &self.recording {
            for (term, value) in terms {
                r.write(&format!("{}/{term}", self.names[COST]), world_qos::COST, &Float64 { data: *value });
            }
        }
        let cost = Float64 { data: cost };
        self.tap(&self.names[COST], world_qos::COST, &cost);
        if let Err(e) = self.cost.async_publish(cost).await {
            log::warn!("publishing the cost: {e:?}");
        }
    }

    /// The tick's bodies and views. A full writer (a reader that stopped
    /// acknowledging) must not stop the world: the sample is skipped and the
    /// re-send retries.
    async fn send_views(&self, bodies: &WorldBodies) {
        if let Err(e) = self.bodies.async_publish(bodies.clone()).await {
            log::warn!("publishing bodies: {e:?}");
        }
    }
}

impl Endpoints {
    /// Simulated time `ticks x period` on `/clock`, if the world publishes it.
    async fn publish_clock(&self, ticks: u64, period: f64) {
        let ns = (ticks as f64 * period * 1e9).round() as u64;
        self.sim_ns.store(ns, Ordering::Relaxed);
        if let Some(v) = &self.live {
            v.time(ns);
        }
        if let Some(clock) = &self.clock {
            let now = Clock { clock: Time::from_seconds(ticks as f64 * period) };
            self.tap("/clock", world_qos::CLOCK, &now);
            if let Err(e) = clock.async_publish(now).await {
                log::warn!("publishing the clock: {e:?}");
            }
        }
    }
}

/// The node's time now (simulated when `use_sim_time` is true), as a message stamp.
fn node_time(node: &Node) -> Time {
    Time::from_nanos(node.time_now().to_nanos())
}

/// The trace: created at its path once the world has decided to run, and
/// written line by line (readers follow it as it grows).
type Trace = std::io::LineWriter<std::fs::File>;

/// Appends a trace line for the episode's state now.
fn trace(out: &mut Option<Trace>, episode: &Episode, state: &telecube_world::Snapshot) -> Result<()> {
    if let Some(t) = out {
        let line = TraceLine { trial: episode.trial_index, state: state.clone() };
        writeln!(t, "{}", line.to_line()).context("writing the trace")?;
    }
    Ok(())
}

/// Episode numbers start somewhere new for every run of the node, so a swarm
/// that outlives a world takes the new world's first view for a new episode
/// (not for a tick it has already answered).
fn first_episode_number() -> u32 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u32)
        ^ std::process::id().rotate_left(16)
}

/// The tick loop's state between ticks: pause, stepping, the episode.
struct Loop {
    s: Settings,
    episode: Episode,
    paused: bool,
    stepping: Option<(u32, oneshot::Sender<StepResponse>)>,
    episode_started: Instant,
    trace: Option<Trace>,
    /// An episode laid out and not yet shown: its start state is published
    /// before its first tick.
    fresh: bool,
    /// Refused resets, said at most once a second (the reply says each).
    refused_resets: Throttle,
    /// The tick whose state and markers were published last: both topics
    /// are latched (transient local, depth 1), and a paused world makes sure
    /// they show the tick it stands at, so a viewer that joins sees it.
    shown: Option<Stamp>,
    /// The time the latest markers were stamped with: with `use_sim_time`, a
    /// paused world stamps them again when `/clock` moves (rcl's time is 0
    /// until the first `/clock`), so the latched markers carry the time now.
    stamped: Option<Time>,
    /// Whether a live-view client wanted the state and the markers when last
    /// looked at (one that subscribes during a pause is sent them: the
    /// WebSocket server latches nothing).
    viewed: (bool, bool),
}

impl Loop {
    /// The loop at the start of `episode`, its start state traced.
    fn new(s: Settings, episode: Episode, trace_file: Option<Trace>) -> Result<Loop> {
        let mut w = Loop {
            fresh: true,
            refused_resets: Throttle::default(),
            shown: None,
            stamped: None,
            viewed: (false, false),
            paused: s.paused,
            s,
            episode,
            stepping: None,
            episode_started: Instant::now(),
            trace: trace_file,
        };
        trace(&mut w.trace, &w.episode, &w.episode.snapshot())?;
        Ok(w)
    }

    /// Acts on a service request between ticks.
    fn command(&mut self, node: &Node, command: Command) -> Result<()> {
        let tick = self.episode.trial.world.tick;
        match command {
            Command::Pause(tx) => {
                self.paused = true;
                let _ = tx.send(TriggerResponse { success: true, message: format!("paused at tick {tick}") });
            }
            Command::Resume(tx) => {
                self.paused = false;
                let _ =
                    tx.send(TriggerResponse { success: true, message: format!("resumed at tick {tick}") });
            }
            Command::Step(k, tx) if self.paused => self.stepping = Some((k, tx)),
            Command::Step(_, tx) => {
                let _ = tx.send(StepResponse { success: false, tick, cost: self.episode.cost() });
            }
            Command::Reset(req, tx) => {
                let spec = if req.task_file.is_empty() {
                    Ok(self.episode.spec.clone())
                } else {
                    settings::load_task(&req.task_file)
                };
                let number = self.episode.number.wrapping_add(1);
                match spec.and_then(|spec| Episode::new(spec, req.seed, number, 0, self.s.ticks)) {
                    Ok(new) => {
                        self.episode = new;
                        self.episode_started = Instant::now();
                        self.fresh = true;
                        trace(&mut self.trace, &self.episode, &self.episode.snapshot())?;
                        let what = format!("task {} seed {}", self.episode.spec.name, self.episode.seed);
                        say(node, ros2::LogLevel::Info, &format!("reset: {what}"));
                        let _ = tx.send(ResetResponse { success: true, message: what });
                    }
                    Err(e) => {
                        let reason = format!("{e:#}");
                        if let Some(more) = self.refused_resets.may_say() {
                            say(node, ros2::LogLevel::Warn, &format!("reset refused: {reason}{more}"));
                        }
                        let _ = tx.send(ResetResponse { success: false, message: reason });
                    }
                }
            }
        }
        Ok(())
    }

    /// The state and markers of `snap`, published (and recorded).
    /// `wanted`: [`Endpoints::state_wanted`] (state, markers).
    async fn publish_state(
        &mut self,
        node: &Node,
        io: &Endpoints,
        snap: &telecube_world::Snapshot,
        (state, markers): (bool, bool),
    ) {
        let both = state && markers;
        let now = node_time(node);
        let markers =
            markers.then(|| telecube_msgs::markers::world_markers(snap, &self.s.frame_id, now.clone()));
        if markers.is_some() {
            self.stamped = Some(now);
        }
        io.publish_state(state.then(|| self.episode.state_message(snap)), markers).await;
        if both {
            self.shown = Some(self.episode.stamp());
        }
    }

    /// A new episode's start, before its first tick: viewers (and a paused
    /// world) show the layout.
    async fn show_start(&mut self, node: &Node, io: &Endpoints) {
        if self.s.publish_state {
            let snap = self.episode.snapshot();
            self.publish_state(node, io, &snap, io.state_wanted(node)).await;
        }
        io.publish_cost(self.episode.cost(), &self.episode.cost_terms()).await;
    }

    /// Paused: the latched state and markers show the tick the world stands
    /// at (built now if nobody wanted them when it got there), so RViz or
    /// Foxglove opened later shows the swarm.
    async fn show_where_it_stands(&mut self, node: &Node, io: &Endpoints) {
        let viewed = io.viewed();
        let new_viewer = (viewed.0 && !self.viewed.0) || (viewed.1 && !self.viewed.1);
        self.viewed = viewed;
        let clock_moved = self.s.sim_time && self.stamped.as_ref().is_some_and(|t| *t != node_time(node));
        if self.s.publish_state && (self.shown != Some(self.episode.stamp()) || new_viewer || clock_moved) {
            let snap = self.episode.snapshot();
            self.publish_state(node, io, &snap, (true, true)).await;
        }
    }

    /// A step request counts down one tick; the last one is answered.
    fn stepped(&mut self) {
        if let Some((left, tx)) = self.stepping.take() {
            if left > 1 {
                self.stepping = Some((left - 1, tx));
            } else {
                let e = &self.episode;
                let _ = tx.send(StepResponse { success: true, tick: e.trial.world.tick, cost: e.cost() });
            }
        }
    }
}

/// The world node: its endpoints, the tick loop's state, and what it keeps
/// across episodes.
pub struct World {
    io: Endpoints,
    commands: tokio::sync::mpsc::UnboundedReceiver<Command>,
    w: Loop,
    bodies_topic: String,
    /// Simulated time: every tick applied since the node started, across
    /// episodes and resets, so it never runs backwards.
    clock_ticks: u64,
    next_tick_at: Instant,
    episodes_done: u32,
    heard: Said,
    state_rate: RateLimit,
    others: OtherWorlds,
    /// Its episode summaries as JSON lines (`report_file`).
    report: Report,
}

impl Role for World {
    type Settings = Settings;
    const PARAMS: ParamTable = PARAMS;

    const NAME: &'static str = NODE;

    fn settings(values: &Values, _shell: &NodeShell) -> Result<Settings> {
        Settings::from(values)
    }

    async fn start(node: &mut Node, shell: &NodeShell, s: Settings) -> Result<World> {
        let mut io = Endpoints::new(node, shell, s.queue_depth, s.publish_clock)?;
        let commands = services::serve_all(node, shell)?;
        // Outputs are checked now (an existing file, a FIFO, a path outside
        // file_roots is refused before anything runs). The recording goes to a
        // temporary file (renamed when complete) and starts now, so it misses
        // nothing of the others' first samples; the trace is created once this
        // world has decided to run. A world refused below leaves every file as
        // it found it.
        if let Some(path) = &s.trace {
            telecube_ros::roots::check_output(path, s.overwrite).context("trace")?;
        }
        let recording_file =
            s.record.as_deref().map(|path| telecube_ros::roots::output(path, s.overwrite)).transpose();
        let recording_file = recording_file.context("record")?;
        let episode = Episode::new(s.task.clone(), s.seed, first_episode_number(), 0, s.ticks)?;
        let bodies_topic = shell.topic("world/bodies")?.to_string();
        let decisions_topic = shell.topic("swarm/decisions")?;
        let (task, modules, ticks) = (&s.task.name, episode.modules(), episode.ticks);
        say(
            node,
            ros2::LogLevel::Info,
            &format!(
                "{}: task {task} ({modules} modules), seed {}, {ticks} ticks per episode; bodies and views on {bodies_topic}, decisions on {decisions_topic}",
                shell.name, s.seed
            ),
        );
        if let (Some(path), Some(file)) = (&s.record, recording_file) {
            io.recording =
                Some(LiveRecording::start(node, shell, path, file, modules as u32, s.queue_depth)?);
        }
        one_world_per_namespace(node, &bodies_topic).await?;
        if let Some(at) = &s.foxglove {
            let port = io.start_live_view(&shell.name, at).await?;
            let text = format!(
                "{}: live view on ws://{}:{port} (Foxglove, Lichtblick: open a WebSocket connection)",
                shell.name, at.0
            );
            say(node, ros2::LogLevel::Info, &text);
        }
        let trace_file = match &s.trace {
            Some(path) => {
                Some(Trace::new(telecube_ros::roots::output_stream(path, s.overwrite).context("trace")?))
            }
            None => None,
        };
        let report = Report::open(&s.report_file, s.overwrite)?;
        let state_rate = RateLimit::new(s.state_rate);
        let w = Loop::new(s, episode, trace_file)?;
        io.publish_clock(0, w.s.tick_period).await;
        Ok(World {
            io,
            commands,
            w,
            bodies_topic,
            clock_ticks: 0,
            next_tick_at: Instant::now(),
            episodes_done: 0,
            heard: Said::default(),
            state_rate,
            others: OtherWorlds::new(),
            report,
        })
    }

    async fn run(&mut self, node: &mut Node, shell: &NodeShell, stop: &Stop) -> Result<()> {
        while !stop.is_set() {
            if std::mem::take(&mut self.w.fresh) {
                self.w.show_start(node, &self.io).await;
                if let Some(r) = self.io.recording.as_mut() {
                    r.follow_modules(node, shell, self.w.episode.modules() as u32)?;
                }
            }
            self.between_ticks(node, stop).await?;
            if stop.is_set() {
                break;
            }
            if self.w.fresh {
                continue; // a reset: show its start first
            }
            pace(&mut self.next_tick_at, self.w.s.tick_rate, stop).await;
            // One tick: views out, decisions in, arbitration.
            let lockstep = collect_decisions(node, &self.io, &self.w, stop, &mut self.heard).await;
            if stop.is_set() {
                break; // Shutting down mid-tick: the tick is not applied.
            }
            if self.tick(node, lockstep).await? == Episodes::AllDone {
                break;
            }
        }
        Ok(())
    }

    async fn finish(mut self, node: &Node, _shell: &NodeShell) -> Result<()> {
        if let Some(t) = self.w.trace.as_mut() {
            t.flush().context("writing the trace")?;
        }
        // Let reliable delivery of the last samples finish before the writers go
        // (and the recording take the swarm's last samples).
        tokio::time::sleep(Duration::from_millis(200)).await;
        if let Some(r) = self.io.recording.take() {
            say(node, ros2::LogLevel::Info, &r.finish()?);
        }
        if let Some(v) = self.io.live.take() {
            v.stop().await;
        }
        Ok(())
    }
}

/// Whether the world runs on after an episode.
#[derive(PartialEq)]
enum Episodes {
    More,
    AllDone,
}

impl World {
    /// Commands between ticks; while paused, it waits for one (or the stop).
    async fn between_ticks(&mut self, node: &Node, stop: &Stop) -> Result<()> {
        while !self.w.fresh {
            let command = if self.w.paused && self.w.stepping.is_none() {
                self.w.show_where_it_stands(node, &self.io).await;
                match tokio::time::timeout(Duration::from_millis(100), self.commands.recv()).await {
                    Ok(c) => c,
                    Err(_) if stop.is_set() => return Ok(()),
                    Err(_) => continue,
                }
            } else {
                self.commands.try_recv().ok()
            };
            let Some(command) = command else { return Ok(()) };
            self.w.command(node, command)?;
        }
        Ok(())
    }

    /// Applies a tick's decisions and publishes what it changed; at an
    /// episode's end, says its summary and lays out the next.
    async fn tick(&mut self, node: &Node, lockstep: Lockstep) -> Result<Episodes> {
        let w = &mut self.w;
        if w.episode.first && lockstep.answered() > 0 {
            w.episode.first = false;
        }
        for change in w.episode.apply(lockstep.finish()) {
            let level = match change {
                Liveness::Missed { .. } => ros2::LogLevel::Warn,
                Liveness::Back { .. } => ros2::LogLevel::Info,
            };
            say(node, level, &change.to_string());
        }
        if w.episode.trial.world.tick == 1 {
            // The rate leaves out tick 0, which includes discovery and start-up.
            w.episode_started = Instant::now();
        }
        // One snapshot for the trace, the markers and the state (it scans the lattice).
        let wanted = (w.s.publish_state && self.state_rate.due()).then(|| self.io.state_wanted(node));
        let show = wanted.is_some_and(|wanted| wanted != (false, false));
        if w.trace.is_some() || show {
            let snap = w.episode.snapshot();
            trace(&mut w.trace, &w.episode, &snap)?;
            if show {
                w.publish_state(node, &self.io, &snap, wanted.unwrap_or_default()).await;
            }
        }
        self.io.publish_cost(w.episode.cost(), &w.episode.cost_terms()).await;
        self.clock_ticks += 1;
        self.io.publish_clock(self.clock_ticks, w.s.tick_period).await;
        self.others.check(node, &self.bodies_topic);
        w.stepped();
        if !w.episode.finished() {
            return Ok(Episodes::More);
        }
        let elapsed = w.episode_started.elapsed().as_secs_f64();
        let rate = w.episode.ticks.saturating_sub(1) as f64 / elapsed.max(1e-9);
        let summary = w.episode.summary(rate);
        say(node, ros2::LogLevel::Info, &summary.to_string());
        self.report.write("episode", &summary);
        self.episodes_done += 1;
        if w.s.episodes > 0 && self.episodes_done >= w.s.episodes {
            return Ok(Episodes::AllDone);
        }
        w.episode = w.episode.next(w.s.ticks)?;
        w.episode_started = Instant::now();
        w.fresh = true;
        trace(&mut w.trace, &w.episode, &w.episode.snapshot())?;
        Ok(Episodes::More)
    }
}
