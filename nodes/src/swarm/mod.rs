//! `module_swarm`: Telecube modules as ROS 2 tasks.
//!
//! Runs the modules named by `modules` (`0-8`, `5-8,12`; empty: every module of
//! `task`), each as its own tokio task owning its mind ([`ModuleTask`]: one
//! method per phase of a tick). The process cuts each module's view from the
//! tick's bodies ([`Dispatch`]), and its modules exchange gradient levels and
//! neighbour messages with every module over `<ns>/swarm/gradients` and
//! `<ns>/swarm/messages` through one [`Board`] per process; decisions go to
//! `<ns>/swarm/decisions`, states (with `module_topics`) to `<ns>/mNNN/state`.
//! Each topic has one reader and one writer per process, demultiplexed by
//! module id ([`Exchange`]).
//!
//! The program comes from the `program` or `program_file` parameter; setting
//! either (`ros2 param set /telecube/swarm program "(Move 0.8)"`) swaps it on
//! every module of the process at the next tick boundary, and a program that
//! does not parse is refused with the parse error ([`Programs`]). With
//! `follow_winners` the swarm deploys each new winner from `<ns>/gp/winner`.
//! Parameters: [`PARAMS`].

mod board;
mod dispatch;
mod exchange;
mod module;
mod programs;
mod settings;

pub use board::Board;
pub use dispatch::Dispatch;
pub use exchange::{Answer, Exchange};
pub use module::{Assignment, ModuleTask, TickBodies};
pub use programs::{Programs, Swap};
pub use settings::{module_list, parse_program, parse_program_file, Settings, PARAMS};

use crate::shell::{
    data_qos, latched_qos, publisher, say, shutdown_signal, start_node, subscription, topic, NodeShell,
    ParamHook,
};
use anyhow::Result;
use ros2_client::{ros2, ParameterValue};
use std::collections::HashMap;
use std::sync::Arc;
use telecube_msgs::{
    Gradient, ModuleDecision, ModuleState, ModuleView, NeighborMessage, Winner, WorldBodies,
};
use tokio::sync::{mpsc, watch};

/// The node's default name (the executable is `module_swarm`).
pub const NODE: &str = "swarm";

pub async fn run(shell: NodeShell) -> Result<()> {
    let values = PARAMS.read(&shell.args.params)?;
    crate::files::set_roots(&values.text("file_roots")?)?;
    let s = Settings::from(&values)?;
    // What it runs, as `ros2 param get` shows it: the module list and the program read.
    let values = values
        .with("modules", s.modules_text())
        .with("program", ParameterValue::String(s.program.to_string()))
        .with("program_source", ParameterValue::String(s.program_source.clone()));
    let set = Arc::new(s.set.clone());
    let (swap_tx, swap_rx) = mpsc::unbounded_channel::<Swap>();
    let validator_set = set.clone();
    let validate: ParamHook = Box::new(move |name, value| match (name, value) {
        ("program", ParameterValue::String(text)) => parse_program(text, &validator_set).map(|_| ()),
        ("program_file", ParameterValue::String(f)) if !f.is_empty() => {
            parse_program_file(f, &validator_set).map(|_| ())
        }
        _ => Ok(()),
    });
    let on_set: ParamHook = Box::new(move |name, value| {
        let swap = match (name, value) {
            ("program", ParameterValue::String(t)) => Swap::Text(t.clone()),
            ("program_file", ParameterValue::String(f)) if !f.is_empty() => Swap::File(f.clone()),
            ("follow_winners", ParameterValue::Boolean(b)) => Swap::Follow(*b),
            _ => return Ok(()),
        };
        let _ = swap_tx.send(swap);
        Ok(())
    });
    let mut node = start_node(&shell, PARAMS, &values, Some(validate), Some(on_set))?;

    let depth = s.queue_depth;
    let bodies_sub = subscription::<WorldBodies>(&mut node, &shell, "world/bodies", data_qos(16))?;
    let views_sub = subscription::<ModuleView>(&mut node, &shell, "world/views", data_qos(depth))?;
    // Levels and mail go to every module, local ones included: one topic, a writer and a reader.
    let gradients_topic = topic::<Gradient>(&node, &shell, "swarm/gradients", &data_qos(depth))?;
    let messages_topic = topic::<NeighborMessage>(&node, &shell, "swarm/messages", &data_qos(depth))?;
    let exchange = Arc::new(Exchange::new(
        node.create_publisher(&gradients_topic, None)?,
        node.create_publisher(&messages_topic, None)?,
        publisher::<ModuleDecision>(&mut node, &shell, "swarm/decisions", data_qos(depth))?,
        s.wait,
    ));
    let gradients_sub = node.create_subscription::<Gradient>(&gradients_topic, None)?;
    let messages_sub = node.create_subscription::<NeighborMessage>(&messages_topic, None)?;
    let winners = subscription::<Winner>(&mut node, &shell, "gp/winner", latched_qos())?;

    // One task per module.
    let mut routes = HashMap::new();
    for &id in &s.modules {
        let state_topic = if s.module_topics {
            Some(publisher::<ModuleState>(&mut node, &shell, &format!("m{id:03}/state"), data_qos(10))?)
        } else {
            None
        };
        let (tx, rx) = mpsc::unbounded_channel();
        routes.insert(id, tx);
        let task = tokio::spawn(ModuleTask::new(id, exchange.clone(), state_topic).run(rx));
        tokio::spawn(async move {
            if let Err(e) = task.await {
                log::error!("module {id}: its task ended: {e}");
            }
        });
    }
    let (program_tx, program_rx) = watch::channel(Arc::new(s.program.clone()));
    say(
        &node,
        ros2::LogLevel::Info,
        &format!(
            "{}: {} modules ({}..={}) running {}",
            shell.name,
            s.modules.len(),
            s.modules[0],
            s.modules[s.modules.len() - 1],
            s.program
        ),
    );

    // Levels and mail from every module. Everything that has arrived goes on
    // the board before the waiting modules are woken once.
    let feed = exchange.clone();
    tokio::spawn(async move {
        loop {
            tokio::select! {
                g = gradients_sub.async_take() => if let Ok((g, _)) = g {
                    feed.board().insert_level(&g);
                },
                m = messages_sub.async_take() => if let Ok((m, _)) = m {
                    feed.board().insert_mail(&m);
                },
            }
            {
                let mut b = feed.board();
                while let Ok(Some((g, _))) = gradients_sub.take() {
                    b.insert_level(&g);
                }
                while let Ok(Some((m, _))) = messages_sub.take() {
                    b.insert_mail(&m);
                }
            }
            feed.wake();
        }
    });

    // Views to their modules, with the program of the tick.
    let boards = exchange.clone();
    let mut dispatch = Dispatch::new(routes, program_rx);
    tokio::spawn(async move {
        loop {
            tokio::select! {
                b = bodies_sub.async_take() => if let Ok((b, _)) = b {
                    dispatch.on_bodies(b, &boards);
                },
                v = views_sub.async_take() => if let Ok((v, _)) = v {
                    dispatch.on_view(v);
                },
            }
        }
    });

    // Program swaps (parameters, winners) until shutdown.
    let programs = Programs {
        set,
        swaps: swap_rx,
        winners,
        to_modules: program_tx,
        follow: s.follow_winners,
        current: s.program.to_string(),
    };
    programs.serve(&node, &shell.name, shutdown_signal()).await;
    Ok(())
}
