//! One module of the swarm as its own task: its [`ModuleMind`] (registers,
//! random stream, inbox, gradient level) and interpreter, driven through each
//! tick by one [`Ask`] of its process's [`Conductor`](super::Conductor): with
//! its part of the tick's bodies, its level of this tick (moved on by the
//! gradient rule, [`relayed_level`](telecube_world::relayed_level), which its
//! process applies to all its modules at once), its neighbours' levels of this
//! tick and the mail sent to it last tick, it runs the program and answers
//! the decision and the messages it sends, and (when asked, and a reader is
//! matched) publishes its own `mNNN/state`.
//!
//! The module reads only what it is handed: the tick's bodies and levels come
//! as one read-only index the process shares with all its modules
//! ([`SharedStart`], [`Levelled`]), so no module copies, waits on or locks
//! anything another module touches.

use crate::stamp::Stamp;
use ros2_client::Publisher;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use telecube_msgs::protocol::{decision_message, envelope_message, module_state_message};
use telecube_msgs::{ModuleDecision, ModuleState, NeighborMessage};
use telecube_program::{Interpreter, Runnable, DEFAULT_BUDGET};
use telecube_world::trace::ModuleSnapshot;
use telecube_world::{Cell, Envelope, Levelled, ModuleMind, SharedStart};
use tokio::sync::mpsc;

/// One tick as every module of the process reads it.
pub struct TickBodies {
    pub episode: u32,
    pub seed: u64,
    pub start: Arc<SharedStart>,
    /// Modules that missed the last deadline (sorted): nobody waits for them.
    pub silent: Vec<u32>,
}

impl TickBodies {
    pub fn stamp(&self) -> Stamp {
        Stamp::new(self.episode, self.start.tick)
    }
}

/// What the process asks of a module each tick; `phase` comes back in the reply.
pub struct Ask {
    pub phase: u64,
    pub tick: Arc<TickBodies>,
    /// Its cell, arms and latches at the start of the tick (its view, checked).
    pub part: (Cell, u8, u8),
    /// Its level of this tick: [positive, negative].
    pub level: [f64; 2],
    /// Whether this tick directly follows the last one the process ran.
    pub follows: bool,
    /// This tick's levels of every module it may sense.
    pub now: Arc<Levelled>,
    /// The mail sent to it last tick, from senders the world accepted.
    pub mail: Vec<Envelope>,
    pub program: Arc<Runnable>,
    pub publish_state: bool,
}

/// A module's answer to an [`Ask`].
pub struct Reply {
    pub phase: u64,
    pub id: u32,
    pub messages: Vec<NeighborMessage>,
    pub decision: ModuleDecision,
}

/// A module's `mNNN/state` writer, and whether a reader is matched.
#[derive(Clone)]
pub struct StateTopic {
    pub publisher: Arc<Publisher<ModuleState>>,
    pub watched: Arc<AtomicBool>,
}

/// One module's state between ticks.
pub struct ModuleTask {
    id: u32,
    replies: mpsc::UnboundedSender<Reply>,
    state_topic: Option<StateTopic>,
    /// The mind, for the episode it belongs to.
    mind: Option<(u32, ModuleMind)>,
    interp: Interpreter,
}

impl ModuleTask {
    pub fn new(
        id: u32,
        replies: mpsc::UnboundedSender<Reply>,
        state_topic: Option<StateTopic>,
    ) -> ModuleTask {
        ModuleTask { id, replies, state_topic, mind: None, interp: Interpreter::new(DEFAULT_BUDGET) }
    }

    /// Answers asks until the process stops asking.
    pub async fn run(mut self, mut asks: mpsc::UnboundedReceiver<Ask>) {
        while let Some(ask) = asks.recv().await {
            let phase = ask.phase;
            let (messages, decision) = self.decide(ask).await;
            if self.replies.send(Reply { phase, id: self.id, messages, decision }).is_err() {
                return; // the process is stopping
            }
        }
    }

    /// Takes this tick's level, runs the program with its neighbours' levels
    /// and its mail; publishes its state when asked.
    async fn decide(&mut self, ask: Ask) -> (Vec<NeighborMessage>, ModuleDecision) {
        let Ask { tick, part, level, follows, now, mut mail, program, publish_state, .. } = ask;
        let stamp = tick.stamp();
        let start = &tick.start;
        if self.mind.as_ref().is_none_or(|(e, _)| *e != stamp.episode) {
            self.mind = Some((stamp.episode, ModuleMind::new(self.id, start.physics, tick.seed)));
        }
        let Some((_, mind)) = self.mind.as_mut() else { unreachable!("the mind was just set") };
        if !follows {
            // Ticks were skipped: whatever it emitted then is long gone.
            mind.forget_emissions();
        }
        mind.adopt_level(level);
        let (decision, sent) = mind.decide(&now, part, &mut mail, &program, &mut self.interp);
        let messages: Vec<_> = sent.iter().map(|e| envelope_message(e, stamp.episode, stamp.tick)).collect();
        let watched = self.state_topic.as_ref().filter(|t| t.watched.load(Ordering::Relaxed));
        if let (true, Some(StateTopic { publisher: p, .. })) = (publish_state, watched) {
            let state = module_state_message(
                &ModuleSnapshot {
                    id: self.id,
                    cell: part.0,
                    arms: decision.arms,
                    latches: decision.latches,
                    registers: decision.registers.clone(),
                    gradient: level,
                },
                stamp.tick,
            );
            let _ = p.async_publish(state).await;
        }
        let decision =
            decision_message(&decision, stamp.episode, sent.iter().map(|e| e.message.to).collect());
        (messages, decision)
    }
}
