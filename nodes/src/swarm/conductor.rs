//! [`Conductor`]: takes a swarm process's modules through each tick the world
//! sends, phase by phase, so that waiting happens once per process, not once
//! per module, and each phase leaves the process as one sample:
//!
//! 1. the tick's bodies arrive (one `world/bodies` sample with every module's
//!    view) and become one index all its modules read ([`SharedStart`]);
//!    once other processes' levels of last tick that its modules need are in
//!    (within gradient range of one of them), each module task moves its
//!    level on;
//! 2. the process's levels go out as one `swarm/gradients` sample and onto the
//!    board directly (its own modules read them from there: intra-process
//!    delivery, the DDS copy that comes back changes nothing);
//! 3. once the levels of this tick and last tick's mail its modules wait for
//!    have arrived from other processes (or `wait_timeout` passed), each module
//!    decides; the mail goes out as one `swarm/messages` sample and the
//!    decisions as one `swarm/decisions` sample.
//!
//! Neighbours the world reports silent are not waited for, and a tick that
//! does not directly follow the last one the process ran waits for nothing of
//! the last tick. A repeated tick (the world or another process lost a
//! sample) gets this process's last two ticks' samples again.

use super::exchange::{Answer, Exchange};
use super::module::{Ask, Replied, Reply, TickBodies};
use crate::shell::{Rate, Throttle};
use crate::stamp::Stamp;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;
use telecube_msgs::protocol::bodies_from_message;
use telecube_msgs::{Gradients, ModuleDecisions, ModuleView, NeighborMessages, WorldBodies};
use telecube_program::Program;
use telecube_world::{Envelope, Levelled, SharedStart};
use tokio::sync::{mpsc, watch};

pub struct Conductor {
    /// The process's modules, by id.
    modules: BTreeMap<u32, mpsc::UnboundedSender<Ask>>,
    replies: mpsc::UnboundedReceiver<Reply>,
    exchange: Arc<Exchange>,
    programs: watch::Receiver<Arc<Program>>,
    /// Whether modules publish `mNNN/state`, and how often.
    module_topics: bool,
    state_rate: Rate,
    /// Tags asks, so a reply that comes after its phase gave up is not taken for the next's.
    phase: u64,
    /// The last two ticks run, newest last, with what they sent.
    answered: Vec<(Stamp, Answer)>,
    /// Whether the last tick decided without something it waited for.
    waits_timed_out: bool,
    bad_bodies: Throttle,
    bad_views: Throttle,
}

/// How long past the wait a phase waits for its own module tasks' replies
/// (they wait on nothing, so only a stopping process gets here).
const TASK_GRACE: Duration = Duration::from_secs(5);

impl Conductor {
    pub fn new(
        modules: BTreeMap<u32, mpsc::UnboundedSender<Ask>>,
        replies: mpsc::UnboundedReceiver<Reply>,
        exchange: Arc<Exchange>,
        programs: watch::Receiver<Arc<Program>>,
        module_topics: bool,
        state_rate: f64,
    ) -> Conductor {
        Conductor {
            modules,
            replies,
            exchange,
            programs,
            module_topics,
            state_rate: Rate::new(state_rate),
            phase: 0,
            answered: Vec::new(),
            waits_timed_out: false,
            bad_bodies: Throttle::default(),
            bad_views: Throttle::default(),
        }
    }

    /// Runs one tick of the world's bodies (or answers a repeated one again).
    pub async fn on_bodies(&mut self, b: WorldBodies) {
        let stamp = Stamp::new(b.episode, b.tick);
        if let Some(i) = self.answered.iter().position(|(s, _)| *s == stamp) {
            // A repeated tick: what a peer may be missing is this tick's
            // levels or decisions, or last tick's mail.
            if i > 0 {
                self.exchange.publish_decisions(&self.answered[i - 1].1).await;
            }
            let a = &self.answered[i].1;
            self.exchange.publish_levels(a).await;
            self.exchange.publish_decisions(a).await;
            return;
        }
        let last = self.answered.last().map(|(s, _)| *s);
        if last.is_some_and(|l| l.episode == stamp.episode && l.tick > stamp.tick) {
            return; // an old tick
        }
        let tick = match bodies_from_message(&b) {
            Ok((bodies, physics)) => {
                let mut silent = b.silent.clone();
                silent.sort_unstable();
                let start = Arc::new(SharedStart::new(&bodies, physics));
                Arc::new(TickBodies { episode: b.episode, seed: b.seed, start, silent })
            }
            Err(e) => {
                if let Some(also) = self.bad_bodies.may_say() {
                    log::warn!("refused: {e}{also}");
                }
                return;
            }
        };
        self.exchange.board().next_tick(stamp, tick.start.modules().max(1));
        let answer = self.run_tick(stamp, &tick, b.views, last.is_some_and(|l| stamp.follows(l))).await;
        self.answered.push((stamp, answer));
        if self.answered.len() > 2 {
            self.answered.remove(0);
        }
    }

    async fn run_tick(
        &mut self,
        stamp: Stamp,
        tick: &Arc<TickBodies>,
        views: Vec<ModuleView>,
        follows: bool,
    ) -> Answer {
        let until = tokio::time::Instant::now() + self.exchange.wait;
        let previous = stamp.previous().filter(|_| follows);
        let program = self.programs.borrow().clone();
        // This process's modules in this tick: those the world sent a view (the first, if more).
        let mut mine: BTreeMap<u32, ModuleView> = BTreeMap::new();
        for v in views {
            if self.modules.contains_key(&v.module_id) {
                mine.entry(v.module_id).or_insert(v);
            }
        }
        let start = &tick.start;
        // Other processes' modules within gradient range of one of ours (and
        // not silent): whose levels this process waits for.
        let ours: Vec<bool> = (0..start.modules() as u32).map(|id| self.modules.contains_key(&id)).collect();
        let needed: Vec<u32> = if ours.iter().all(|&o| o) {
            Vec::new()
        } else {
            let near = start.near_any(&ours, start.physics.gradient_range);
            (0..start.modules() as u32)
                .filter(|&id| {
                    near[id as usize] && !ours[id as usize] && tick.silent.binary_search(&id).is_err()
                })
                .collect()
        };
        let mut complete = true;

        // Phase 1: levels moved on from last tick's.
        if let Some(p) = previous {
            complete &=
                self.exchange.wait_until(until, |b| needed.iter().all(|&n| b.level(p, n).is_some())).await;
        }
        let phase = self.next_phase();
        let before = Arc::new(Levelled::new(start.clone(), &levels_of(&self.exchange, previous)));
        for (id, view) in &mine {
            self.ask(
                *id,
                Ask::Start {
                    phase,
                    tick: tick.clone(),
                    view: view.clone(),
                    follows,
                    previous: before.clone(),
                },
            );
        }
        let mut levels = BTreeMap::new();
        for reply in self.collect(phase, mine.len(), until).await {
            match reply.what {
                Replied::Started(g) => {
                    levels.insert(reply.id, g);
                }
                Replied::Refused(e) => {
                    if let Some(also) = self.bad_views.may_say() {
                        log::warn!("refused: {e}{also}");
                    }
                }
                Replied::Decided { .. } => {}
            }
        }
        let gradients = Gradients { levels: levels.into_values().collect() };
        {
            let mut b = self.exchange.board();
            for g in &gradients.levels {
                b.insert_level(g);
            }
        }
        let mut answer = Answer {
            gradients,
            messages: NeighborMessages::default(),
            decisions: ModuleDecisions::default(),
        };
        self.exchange.publish_levels(&answer).await;

        // Phase 2: other processes' levels of this tick, last tick's mail, decisions.
        let deciding: Vec<u32> = answer.gradients.levels.iter().map(|g| g.module_id).collect();
        let expected: BTreeMap<u32, BTreeMap<u32, usize>> = deciding
            .iter()
            .map(|id| {
                let mut from = BTreeMap::new();
                for s in &mine[id].message_from {
                    *from.entry(*s).or_default() += 1;
                }
                (*id, from)
            })
            .filter(|(_, from)| !from.is_empty())
            .collect();
        complete &= self
            .exchange
            .wait_until(until, |b| {
                needed.iter().all(|&n| b.level(stamp, n).is_some())
                    && previous.is_none_or(|p| {
                        expected.iter().all(|(&id, from)| {
                            let mailbox = b.mail((p, id));
                            from.iter().all(|(&s, &n)| {
                                mailbox.is_some_and(|m| m.range((s, 0)..=(s, u32::MAX)).count() >= n)
                            })
                        })
                    })
            })
            .await;
        if complete == self.waits_timed_out {
            self.waits_timed_out = !complete;
            if self.waits_timed_out {
                log::warn!(
                    "tick {}: neighbours' levels or messages missing; its modules decide without them",
                    stamp.tick
                );
            }
        }
        let phase = self.next_phase();
        let now = Arc::new(Levelled::new(start.clone(), &levels_of(&self.exchange, Some(stamp))));
        let publish_state = self.module_topics && self.state_rate.due();
        for id in &deciding {
            // Last tick's mail from the senders the world accepted (a late
            // sender's messages are dropped with the rest of its action).
            let mail: Vec<Envelope> = match (previous, expected.get(id)) {
                (Some(p), Some(from)) => self
                    .exchange
                    .board()
                    .mail((p, *id))
                    .map(|m| m.values().filter(|e| from.contains_key(&e.from)).copied().collect())
                    .unwrap_or_default(),
                _ => Vec::new(),
            };
            self.ask(
                *id,
                Ask::Decide { phase, now: now.clone(), mail, program: program.clone(), publish_state },
            );
        }
        let mut decided = BTreeMap::new();
        for reply in self.collect(phase, deciding.len(), until).await {
            if let Replied::Decided { messages, decision } = reply.what {
                decided.insert(reply.id, (messages, decision));
            }
        }
        {
            let mut b = self.exchange.board();
            for (messages, decision) in decided.into_values() {
                for m in &messages {
                    b.insert_mail(m);
                }
                answer.messages.messages.extend(messages);
                answer.decisions.decisions.push(decision);
            }
        }
        self.exchange.publish_decisions(&answer).await;
        answer
    }

    fn next_phase(&mut self) -> u64 {
        self.phase += 1;
        self.phase
    }

    fn ask(&self, id: u32, ask: Ask) {
        if let Some(m) = self.modules.get(&id) {
            let _ = m.send(ask);
        }
    }

    /// The replies of `phase` from `n` modules (fewer if the process is stopping).
    async fn collect(&mut self, phase: u64, n: usize, until: tokio::time::Instant) -> Vec<Reply> {
        let give_up = until.max(tokio::time::Instant::now()) + TASK_GRACE;
        let mut got = Vec::with_capacity(n);
        while got.len() < n {
            match tokio::time::timeout_at(give_up, self.replies.recv()).await {
                Ok(Some(r)) if r.phase == phase => got.push(r),
                Ok(Some(_)) => {} // a reply to a phase given up on
                Ok(None) | Err(_) => {
                    log::error!("{} module tasks did not answer", n - got.len());
                    break;
                }
            }
        }
        got
    }
}

/// The levels of one tick as they are on the board now (none for no tick).
fn levels_of(exchange: &Exchange, tick: Option<Stamp>) -> Vec<Option<[f64; 2]>> {
    tick.map_or_else(Vec::new, |s| exchange.board().levels(s).to_vec())
}
