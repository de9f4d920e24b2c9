//! One module of the swarm as its own task: its [`ModuleMind`] (registers,
//! random stream, inbox, gradient level) and interpreter, driven through each
//! tick by what its process's [`Conductor`](super::Conductor) asks:
//!
//! 1. [`Ask::Start`]: move its level on from its neighbours' levels of the
//!    last tick;
//! 2. [`Ask::Decide`]: with its neighbours' levels of this tick and the mail
//!    sent to it last tick, run the program; answer the decision and the
//!    messages it sends, and (when asked, and a reader is matched) publish
//!    its own `mNNN/state`.
//!
//! The module reads only what it is handed: the tick's bodies and levels come
//! as one read-only index the process shares with all its modules
//! ([`SharedStart`], [`Levelled`]), so no module copies, waits on or locks
//! anything another module touches.

use crate::stamp::Stamp;
use ros2_client::Publisher;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use telecube_msgs::protocol::{decision_message, envelope_message, module_state_message, own_part};
use telecube_msgs::{Gradient, ModuleDecision, ModuleState, ModuleView, NeighborMessage};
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

/// What the process asks of a module; `phase` comes back in the reply.
pub enum Ask {
    /// A new tick: move the level on from last tick's levels in `previous`
    /// (on this tick's start; none if this tick does not directly follow the
    /// last one the process ran).
    Start { phase: u64, tick: Arc<TickBodies>, view: ModuleView, follows: bool, previous: Arc<Levelled> },
    /// Decide, with this tick's levels in `now` and the mail sent to it last tick.
    Decide {
        phase: u64,
        now: Arc<Levelled>,
        mail: Vec<Envelope>,
        program: Arc<Runnable>,
        publish_state: bool,
    },
}

/// A module's answer to an [`Ask`].
pub struct Reply {
    pub phase: u64,
    pub id: u32,
    pub what: Replied,
}

pub enum Replied {
    /// Its view was refused (for another tick, or a cell outside the world):
    /// it sits this tick out.
    Refused(String),
    Started(Gradient),
    Decided {
        messages: Vec<NeighborMessage>,
        decision: ModuleDecision,
    },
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
    /// This tick, between its start and its decision.
    tick: Option<Tick>,
    interp: Interpreter,
}

/// The tick in progress: where the module starts it, and its level.
struct Tick {
    stamp: Stamp,
    part: (Cell, u8, u8),
    level: Gradient,
}

impl ModuleTask {
    pub fn new(
        id: u32,
        replies: mpsc::UnboundedSender<Reply>,
        state_topic: Option<StateTopic>,
    ) -> ModuleTask {
        ModuleTask {
            id,
            replies,
            state_topic,
            mind: None,
            tick: None,
            interp: Interpreter::new(DEFAULT_BUDGET),
        }
    }

    /// Answers asks until the process stops asking.
    pub async fn run(mut self, mut asks: mpsc::UnboundedReceiver<Ask>) {
        while let Some(ask) = asks.recv().await {
            let (phase, what) = match ask {
                Ask::Start { phase, tick, view, follows, previous } => {
                    (phase, self.start(&tick, &view, follows, &previous))
                }
                Ask::Decide { phase, now, mail, program, publish_state } => {
                    match self.decide(&now, mail, &program, publish_state).await {
                        Some((messages, decision)) => (phase, Replied::Decided { messages, decision }),
                        None => continue, // no tick in progress: nothing to answer
                    }
                }
            };
            if self.replies.send(Reply { phase, id: self.id, what }).is_err() {
                return; // the process is stopping
            }
        }
    }

    /// Phase 1: this tick's level from the neighbours' levels of the last tick.
    fn start(&mut self, tick: &TickBodies, view: &ModuleView, follows: bool, previous: &Levelled) -> Replied {
        self.tick = None;
        let start = &tick.start;
        let part = match own_part(view, start) {
            Ok(part) => part,
            Err(e) => return Replied::Refused(e.to_string()),
        };
        let stamp = tick.stamp();
        if self.mind.as_ref().is_none_or(|(e, _)| *e != stamp.episode) {
            self.mind = Some((stamp.episode, ModuleMind::new(self.id, start.physics, tick.seed)));
        }
        let Some((_, mind)) = self.mind.as_mut() else { unreachable!("the mind was just set") };
        if !follows {
            // Ticks were skipped: whatever it emitted then is long gone.
            mind.forget_emissions();
        }
        let level = mind.advance_level(previous, part.0);
        let level = Gradient {
            episode: stamp.episode,
            tick: stamp.tick,
            module_id: self.id,
            cell: view.cell,
            positive: level[0],
            negative: level[1],
            // What it emits this tick is known once it has decided.
            emits_positive: false,
            emits_negative: false,
        };
        self.tick = Some(Tick { stamp, part, level: level.clone() });
        Replied::Started(level)
    }

    /// Phase 2: runs the program with this tick's levels and its mail;
    /// publishes its state when asked.
    async fn decide(
        &mut self,
        now: &Levelled,
        mut mail: Vec<Envelope>,
        program: &Runnable,
        publish_state: bool,
    ) -> Option<(Vec<NeighborMessage>, ModuleDecision)> {
        let t = self.tick.take()?;
        let (_, mind) = self.mind.as_mut()?;
        let (decision, sent) = mind.decide(now, t.part, &mut mail, program, &mut self.interp);
        let messages: Vec<_> =
            sent.iter().map(|e| envelope_message(e, t.stamp.episode, t.stamp.tick)).collect();
        let watched = self.state_topic.as_ref().filter(|t| t.watched.load(Ordering::Relaxed));
        if let (true, Some(StateTopic { publisher: p, .. })) = (publish_state, watched) {
            let state = module_state_message(
                &ModuleSnapshot {
                    id: self.id,
                    cell: t.part.0,
                    arms: decision.arms,
                    latches: decision.latches,
                    registers: decision.registers.clone(),
                    gradient: [t.level.positive, t.level.negative],
                },
                t.stamp.tick,
            );
            let _ = p.async_publish(state).await;
        }
        let decision =
            decision_message(&decision, t.stamp.episode, sent.iter().map(|e| e.message.to).collect());
        Some((messages, decision))
    }
}
