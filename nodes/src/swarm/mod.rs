//! `module_swarm`: Telecube modules as ROS 2 tasks.
//!
//! Runs the modules named by `modules` (`0-8`, `5-8,12`; empty: every module of
//! `task`, and every module of the world's task after a reset to a bigger
//! one: it follows the world), each as its own tokio task owning its mind ([`ModuleTask`]: one
//! method per phase of a tick). The process's [`Conductor`] takes them
//! through each tick of docs/TICK.md (the world's bodies in, levels and mail
//! exchanged through one [`Board`] and one [`Exchange`] per process,
//! decisions out); states (with `module_topics`, at most `state_rate` a
//! second) go to `<ns>/mNNN/state`.
//!
//! The program comes from the `program` or `program_file` parameter; setting
//! either (`ros2 param set /telecube/swarm program "(Move 0.8)"`) swaps it on
//! every module of the process at the next tick boundary, and a program that
//! does not parse is refused with the parse error ([`Programs`]). With
//! `follow_winners` the swarm deploys each new winner from `<ns>/gp/winner`.
//! Parameters: [`PARAMS`].

mod board;
mod conductor;
mod exchange;
mod module;
mod programs;
mod settings;

pub use board::Board;
pub use conductor::Conductor;
pub use exchange::{Exchange, TickAnswer};
pub use module::{Ask, ModuleTask, Reply, StateTopic, TickBodies};
pub use programs::{Programs, Swap};
pub use settings::{module_list, parse_program, parse_program_file, Settings, PARAMS};

use crate::lifecycle::{Declared, Role, Stop};
use anyhow::Result;
use ros2_client::{ros2, Node, ParameterValue, Subscription};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use telecube_msgs::{Gradients, ModuleDecisions, ModuleState, NeighborMessages, Winner, WorldBodies};
use telecube_ros::node::{topic, ParamHook};
use telecube_ros::params::{ParamTable, Values};
use telecube_ros::{data_qos, latched_qos, publisher, say, subscription, NodeShell};
use tokio::sync::{mpsc, watch};

/// The node's default name (the executable is `module_swarm`).
pub const NODE: &str = "swarm";

/// The swarm node: its modules' tasks run on their own; the node serves
/// program swaps until it stops.
pub struct Swarm {
    /// Taken by the loop, which serves them until the stop.
    programs: Option<Programs>,
    state_topics: Vec<StateTopic>,
}

/// The swarm's settings, with the channel its parameter sets swap programs by.
pub struct Setup {
    s: Settings,
    set: Arc<telecube_program::PrimitiveSet>,
    swaps: mpsc::UnboundedReceiver<Swap>,
    swap_tx: Option<mpsc::UnboundedSender<Swap>>,
}

impl Role for Swarm {
    type Settings = Setup;
    const PARAMS: ParamTable = PARAMS;

    const NAME: &'static str = NODE;

    fn settings(values: &Values, _shell: &NodeShell) -> Result<Setup> {
        let s = Settings::from(values)?;
        let (swap_tx, swaps) = mpsc::unbounded_channel::<Swap>();
        Ok(Setup { set: Arc::new(s.set.clone()), s, swaps, swap_tx: Some(swap_tx) })
    }

    /// What it runs, as `ros2 param get` shows it: the module list and the
    /// program read; a set of `program` or `program_file` is parsed before it
    /// is accepted, then swapped in.
    fn declare(setup: &mut Setup, values: Values) -> Declared {
        let s = &setup.s;
        // Following the world, it says so as given (a dumped file follows too).
        let modules = if s.follows_world { ParameterValue::String(String::new()) } else { s.modules_text() };
        let values = values
            .with("modules", modules)
            .with("program", ParameterValue::String(s.program.to_string()))
            .with("program_source", ParameterValue::String(s.program_source.clone()));
        let set = setup.set.clone();
        let validate: ParamHook = Box::new(move |name, value| match (name, value) {
            ("program", ParameterValue::String(text)) => parse_program(text, &set).map(|_| ()),
            ("program_file", ParameterValue::String(f)) if !f.is_empty() => {
                parse_program_file(f, &set).map(|_| ())
            }
            _ => Ok(()),
        });
        let swap_tx = setup.swap_tx.take();
        let on_set: ParamHook = Box::new(move |name, value| {
            let swap = match (name, value) {
                ("program", ParameterValue::String(t)) => Swap::Text(t.clone()),
                ("program_file", ParameterValue::String(f)) if !f.is_empty() => Swap::File(f.clone()),
                ("follow_winners", ParameterValue::Boolean(b)) => Swap::Follow(*b),
                _ => return Ok(()),
            };
            if let Some(tx) = &swap_tx {
                let _ = tx.send(swap);
            }
            Ok(())
        });
        Declared { values, validate: Some(validate), on_set: Some(on_set) }
    }

    async fn start(node: &mut Node, shell: &NodeShell, setup: Setup) -> Result<Swarm> {
        let Setup { s, set, swaps, .. } = setup;
        let depth = s.queue_depth;
        let bodies_sub = subscription::<WorldBodies>(node, shell, "world/bodies", data_qos(16))?;
        // Levels and mail go to every process, this one included: one topic, a writer and a reader.
        let gradients_topic = topic::<Gradients>(node, shell, "swarm/gradients", &data_qos(depth))?;
        let messages_topic = topic::<NeighborMessages>(node, shell, "swarm/messages", &data_qos(depth))?;
        let exchange = Arc::new(Exchange::new(
            node.create_publisher(&gradients_topic, None)?,
            node.create_publisher(&messages_topic, None)?,
            publisher::<ModuleDecisions>(node, shell, "swarm/decisions", data_qos(depth))?,
            s.wait,
        ));
        let gradients_sub = node.create_subscription::<Gradients>(&gradients_topic, None)?;
        let messages_sub = node.create_subscription::<NeighborMessages>(&messages_topic, None)?;
        let winners = subscription::<Winner>(node, shell, "gp/winner", latched_qos())?;
        let (routes, replies_tx, replies, state_topics) = spawn_modules(node, shell, &s)?;
        let first = telecube_program::Runnable::new(s.program.clone(), telecube_program::DEFAULT_BUDGET);
        let (program_tx, program_rx) = watch::channel(Arc::new(first));
        let (n, first, last) = (s.modules.len(), s.modules[0], s.modules[s.modules.len() - 1]);
        let text = format!("{}: {n} modules ({first}..={last}) running {}", shell.name, s.program);
        say(node, ros2::LogLevel::Info, &text);
        tokio::spawn(feed_the_board(exchange.clone(), gradients_sub, messages_sub));
        let mut conductor =
            Conductor::new(routes, replies, exchange.clone(), program_rx, s.module_topics, s.state_rate);
        if s.follows_world {
            conductor = conductor.following_the_world(replies_tx);
        }
        tokio::spawn(follow_the_ticks(conductor, bodies_sub));
        let programs = Programs {
            set,
            swaps,
            winners,
            to_modules: program_tx,
            follow: s.follow_winners,
            current: s.program.to_string(),
            report: telecube_ros::report::Report::open(&s.report_file, false)?,
        };
        Ok(Swarm { programs: Some(programs), state_topics })
    }

    /// Program swaps (parameters, winners) until the stop.
    async fn run(&mut self, node: &mut Node, shell: &NodeShell, stop: &Stop) -> Result<()> {
        let Some(programs) = self.programs.take() else { return Ok(()) };
        tokio::select! {
            _ = programs.serve(node, &shell.name, stop.wait()) => {}
            _ = watch_state_readers(node, &self.state_topics) => {}
        }
        Ok(())
    }

    async fn finish(self, _node: &Node, _shell: &NodeShell) -> Result<()> {
        Ok(())
    }
}

/// The module routes, the replies' channel and the state topics.
type Modules = (
    BTreeMap<u32, mpsc::UnboundedSender<Ask>>,
    mpsc::UnboundedSender<module::Reply>,
    mpsc::UnboundedReceiver<module::Reply>,
    Vec<StateTopic>,
);

/// One task per module (each with its `mNNN/state` writer, with `module_topics`).
fn spawn_modules(node: &mut Node, shell: &NodeShell, s: &Settings) -> Result<Modules> {
    let mut routes = BTreeMap::new();
    let (replies_tx, replies) = mpsc::unbounded_channel();
    let mut state_topics = Vec::new();
    for &id in &s.modules {
        let state_topic = if s.module_topics {
            let p = publisher::<ModuleState>(node, shell, &format!("m{id:03}/state"), data_qos(10))?;
            let topic = StateTopic { publisher: Arc::new(p), watched: Arc::new(AtomicBool::new(false)) };
            state_topics.push(topic.clone());
            Some(topic)
        } else {
            None
        };
        routes.insert(id, spawn_module(id, replies_tx.clone(), state_topic));
    }
    Ok((routes, replies_tx, replies, state_topics))
}

/// Levels and mail from every process. Everything that has arrived goes on
/// the board before the waiting conductor is woken once.
async fn feed_the_board(
    feed: Arc<Exchange>,
    gradients_sub: Subscription<Gradients>,
    messages_sub: Subscription<NeighborMessages>,
) {
    loop {
        let (mut levels, mut mail) = (Vec::new(), Vec::new());
        tokio::select! {
            g = gradients_sub.async_take() => if let Ok((g, _)) = g { levels.push(g) },
            m = messages_sub.async_take() => if let Ok((m, _)) = m { mail.push(m) },
        }
        while let Ok(Some((g, _))) = gradients_sub.take() {
            levels.push(g);
        }
        while let Ok(Some((m, _))) = messages_sub.take() {
            mail.push(m);
        }
        {
            let mut b = feed.board();
            for g in levels.iter().flat_map(|batch| &batch.levels) {
                b.insert_level(g);
            }
            for m in mail.iter().flat_map(|batch| &batch.messages) {
                b.insert_mail(m);
            }
        }
        feed.wake();
    }
}

/// The world's ticks, one at a time; a tick that fell behind gives way to
/// the newest (a slow tick, a restart).
async fn follow_the_ticks(mut conductor: Conductor, bodies_sub: Subscription<WorldBodies>) {
    loop {
        let Ok((mut b, _)) = bodies_sub.async_take().await else { continue };
        while let Ok(Some((newer, _))) = bodies_sub.take() {
            if !(newer.episode == b.episode && newer.tick < b.tick) {
                b = newer;
            }
        }
        conductor.on_bodies(b).await;
    }
}

/// Starts module `id`'s task; the sender takes it through each tick.
pub fn spawn_module(
    id: u32,
    replies: mpsc::UnboundedSender<module::Reply>,
    state_topic: Option<StateTopic>,
) -> mpsc::UnboundedSender<Ask> {
    let (tx, rx) = mpsc::unbounded_channel();
    let task = tokio::spawn(ModuleTask::new(id, replies, state_topic).run(rx));
    tokio::spawn(async move {
        if let Err(e) = task.await {
            log::error!("module {id}: its task ended: {e}");
        }
    });
    tx
}

/// Keeps each `mNNN/state` writer's `watched` flag true while a reader is
/// matched, checked five times a second: a module publishes its state only
/// then (the `get_subscription_count() > 0` idiom of rclcpp), so 10,000
/// writers nobody reads cost nothing, and a viewer that subscribes gets
/// samples within 0.2 s of matching.
async fn watch_state_readers(node: &ros2_client::Node, topics: &[StateTopic]) {
    let mut every = tokio::time::interval(std::time::Duration::from_millis(200));
    loop {
        every.tick().await;
        for t in topics {
            t.watched.store(t.publisher.get_subscription_count(node) > 0, Ordering::Relaxed);
        }
    }
}
