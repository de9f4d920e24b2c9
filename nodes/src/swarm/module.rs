//! One module of the swarm as its own task: its [`ModuleMind`], driven by the
//! views the process hands it. A module's tick, on receiving its view:
//!
//! 1. [`ModuleTask::level`]: wait for its gradient neighbours' levels of the
//!    last tick, compute its own level for this tick and publish it;
//! 2. [`ModuleTask::gather`]: wait for its neighbours' levels of this tick and
//!    for the messages sent to it last tick by the senders the world accepted;
//! 3. [`ModuleTask::decide`]: run the program, publish the messages it sends,
//!    its decision and (with `module_topics`) its state.
//!
//! Waits are bounded by `wait_timeout`; neighbours the world reports silent
//! are not waited for, and a module that has just (re)started does not wait
//! for the previous tick. A repeated view gets the cached answers again.

use super::exchange::{Answer, Exchange};
use crate::stamp::Stamp;
use ros2_client::Publisher;
use std::collections::BTreeMap;
use std::sync::Arc;
use telecube_msgs::protocol::{decision_message, envelope_message, module_state_message};
use telecube_msgs::{Gradient, ModuleState};
use telecube_program::{Interpreter, Program, DEFAULT_BUDGET};
use telecube_world::trace::ModuleSnapshot;
use telecube_world::{Bodies, Envelope, LocalView, ModuleMind, Physics};
use tokio::sync::mpsc;

/// One tick's bodies, as every module of the process cuts its view from them.
pub struct TickBodies {
    pub episode: u32,
    pub seed: u64,
    pub bodies: Bodies,
    pub physics: Physics,
    /// Modules that missed the last deadline (sorted).
    pub silent: Vec<u32>,
}

impl TickBodies {
    pub fn stamp(&self) -> Stamp {
        Stamp::new(self.episode, self.bodies.tick)
    }
}

/// What a module task gets each tick.
pub struct Assignment {
    pub bodies: Arc<TickBodies>,
    pub view: LocalView,
    /// The sender of each message of last tick the world accepted.
    pub message_from: Vec<u32>,
    pub program: Arc<Program>,
}

/// One module's state between ticks.
pub struct ModuleTask {
    id: u32,
    exchange: Arc<Exchange>,
    state_topic: Option<Publisher<ModuleState>>,
    /// The mind, for the episode it belongs to.
    mind: Option<(u32, ModuleMind)>,
    /// The last two answers: a repeated view re-sends both, since what a
    /// neighbour may be missing is this tick's level or last tick's mail.
    last: Option<Answer>,
    before_last: Option<Answer>,
    waits_timed_out: bool,
    interp: Interpreter,
}

/// This tick's work in progress, from phase to phase.
struct Tick {
    stamp: Stamp,
    view: LocalView,
    /// The previous tick, when this one directly follows it (else nothing is waited for from it).
    previous: Option<Stamp>,
    neighbours: Vec<u32>,
    /// Neighbours that are not silent: the ones waited for.
    awaited: Vec<u32>,
    /// Messages expected from each accepted sender.
    expected: BTreeMap<u32, usize>,
    until: tokio::time::Instant,
    complete: bool,
}

impl ModuleTask {
    pub fn new(id: u32, exchange: Arc<Exchange>, state_topic: Option<Publisher<ModuleState>>) -> ModuleTask {
        ModuleTask {
            id,
            exchange,
            state_topic,
            mind: None,
            last: None,
            before_last: None,
            waits_timed_out: false,
            interp: Interpreter::new(DEFAULT_BUDGET),
        }
    }

    /// Runs views until the process stops sending them.
    pub async fn run(mut self, mut views: mpsc::UnboundedReceiver<Assignment>) {
        while let Some(mut a) = views.recv().await {
            // Fell behind (a slow tick, a restart): only the newest view matters.
            while let Ok(newer) = views.try_recv() {
                a = newer;
            }
            self.tick(a).await;
        }
    }

    async fn tick(&mut self, a: Assignment) {
        let stamp = Stamp::new(a.bodies.episode, a.view.tick);
        if let Some(last) = &self.last {
            if last.stamp == stamp {
                // A repeated view: the world (or a neighbour) lost something.
                if let Some(b) = self.before_last.as_ref().filter(|b| b.stamp.episode == stamp.episode) {
                    self.exchange.publish(b, true, false).await;
                }
                self.exchange.publish(last, true, true).await;
                return;
            }
            if last.stamp.episode == stamp.episode && last.stamp.tick > stamp.tick {
                return; // An old view.
            }
        }
        let fresh = self.last.as_ref().is_none_or(|l| !stamp.follows(l.stamp));
        if self.mind.as_ref().is_none_or(|(e, _)| *e != stamp.episode) {
            self.mind = Some((stamp.episode, ModuleMind::new(self.id, a.bodies.physics, a.bodies.seed)));
        }
        let Some((_, mind)) = self.mind.as_mut() else { return };
        if fresh {
            // Ticks were skipped: whatever it emitted then is long gone.
            mind.forget_emissions();
        }
        let neighbours: Vec<u32> = mind.gradient_neighbours(&a.view).collect();
        let mut expected: BTreeMap<u32, usize> = BTreeMap::new();
        for s in &a.message_from {
            *expected.entry(*s).or_default() += 1;
        }
        let mut t = Tick {
            stamp,
            previous: stamp.previous().filter(|_| !fresh),
            awaited: neighbours
                .iter()
                .copied()
                .filter(|n| a.bodies.silent.binary_search(n).is_err())
                .collect(),
            neighbours,
            expected,
            view: a.view,
            until: tokio::time::Instant::now() + self.exchange.wait,
            complete: true,
        };
        let gradient = self.level(&mut t).await;
        let mut arrived = self.gather(&mut t, &gradient).await;
        let answer = self.decide(&t, gradient, &mut arrived, &a.program);
        self.exchange.publish(&answer, false, true).await;
        if let (Some(p), Some(state)) = (&self.state_topic, &answer.state) {
            let _ = p.async_publish(state.clone()).await;
        }
        self.before_last = self.last.replace(answer);
    }

    /// Phase 1: this tick's level from the neighbours' levels of the last
    /// tick, put on the board and published.
    async fn level(&mut self, t: &mut Tick) -> Gradient {
        if let Some(p) = t.previous {
            t.complete &= self.exchange.wait_for_levels(&t.awaited, p, t.until).await;
        }
        let Some((_, mind)) = self.mind.as_mut() else { unreachable!("the mind is set before phase 1") };
        let level = {
            let b = self.exchange.board();
            let previous = t.previous.map_or(&[][..], |p| b.levels(p));
            mind.advance_level(&t.view, |n| previous.get(n as usize).copied().flatten().unwrap_or([0.0; 2]))
        };
        let gradient = Gradient {
            episode: t.stamp.episode,
            tick: t.stamp.tick,
            module_id: self.id,
            cell: t.view.cell,
            positive: level[0],
            negative: level[1],
        };
        self.exchange.board().insert_level(&gradient);
        self.exchange.wake();
        let _ = self.exchange.gradients.async_publish(gradient.clone()).await;
        gradient
    }

    /// Phase 2: the neighbours' levels of this tick into the view, and last
    /// tick's mail from the senders the world accepted (a late sender's
    /// messages are dropped with the rest of its action).
    async fn gather(&mut self, t: &mut Tick, own: &Gradient) -> Vec<Envelope> {
        let id = self.id;
        t.complete &= self.exchange.wait_for_levels(&t.awaited, t.stamp, t.until).await;
        if let Some(p) = t.previous {
            let expected = &t.expected;
            t.complete &= self
                .exchange
                .wait_until(t.until, |b| {
                    let mailbox = b.mail((p, id));
                    expected.iter().all(|(&from, &n)| {
                        mailbox.is_some_and(|m| m.range((from, 0)..=(from, u32::MAX)).count() >= n)
                    })
                })
                .await;
        }
        if t.complete == self.waits_timed_out {
            self.waits_timed_out = !t.complete;
            if self.waits_timed_out {
                log::warn!(
                    "module {id}: neighbours' levels or messages missing at tick {}; deciding without them",
                    t.stamp.tick
                );
            }
        }
        let own_level = [own.positive, own.negative];
        // The board is shared by every module of the process: take what is
        // needed and let go of it before sorting.
        let arrived = {
            let b = self.exchange.board();
            t.view.gradients = std::iter::once(id)
                .chain(t.neighbours.iter().copied())
                .map(|n| (n, if n == id { own_level } else { b.level(t.stamp, n).unwrap_or([0.0; 2]) }))
                .collect();
            t.previous
                .and_then(|p| b.mail((p, id)))
                .map(|m| m.values().filter(|e| t.expected.contains_key(&e.from)).copied().collect())
                .unwrap_or_default()
        };
        t.view.gradients.sort_by_key(|g| g.0);
        arrived
    }

    /// Phase 3: run the program; the answer for the world, the neighbours and observers.
    fn decide(
        &mut self,
        t: &Tick,
        gradient: Gradient,
        arrived: &mut [Envelope],
        program: &Program,
    ) -> Answer {
        let Some((_, mind)) = self.mind.as_mut() else { unreachable!("the mind is set before phase 1") };
        let (decision, sent) = mind.decide(&t.view, arrived, program, &mut self.interp);
        let messages: Vec<_> =
            sent.iter().map(|e| envelope_message(e, t.stamp.episode, t.stamp.tick)).collect();
        {
            let mut b = self.exchange.board();
            for m in &messages {
                b.insert_mail(m);
            }
        }
        self.exchange.wake();
        // Only for the module's own state topic (`module_topics`).
        let state = self.state_topic.as_ref().map(|_| {
            module_state_message(
                &ModuleSnapshot {
                    id: self.id,
                    cell: t.view.cell,
                    arms: decision.arms,
                    latches: decision.latches,
                    registers: decision.registers.clone(),
                    gradient: [gradient.positive, gradient.negative],
                },
                t.stamp.tick,
            )
        });
        Answer {
            stamp: t.stamp,
            decision: decision_message(
                &decision,
                t.stamp.episode,
                sent.iter().map(|e| e.message.to).collect(),
            ),
            gradient,
            messages,
            state,
        }
    }
}
