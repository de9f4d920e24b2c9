//! [`Conductor`]: takes a swarm process's modules through each tick the world
//! sends, so that waiting happens once per process and tick, not once per
//! module and phase, and the process answers with one sample per topic:
//!
//! 1. the tick's bodies arrive (one `world/bodies` sample with every module's
//!    view) and become one index all its modules read ([`SharedStart`]); the
//!    process waits, once, for what other processes sent at the end of the
//!    last tick that its modules need: the levels and emissions of their
//!    modules within twice the gradient range, and the mail the views name;
//! 2. the levels of the tick, by the gradient rule ([`relayed_level`]) from
//!    last tick's levels and emissions, here at once: its own modules' (each
//!    module task takes its own, as its mind would have worked it out) and
//!    those of other processes' modules that ours sense, so no process waits
//!    for another's levels in the middle of a tick, and each module task is
//!    asked once a tick;
//! 3. each module decides; the process's levels and emissions go out as one
//!    `swarm/gradients` sample, its mail as one `swarm/messages` sample and
//!    its decisions as one `swarm/decisions` sample, and onto its own board
//!    directly (intra-process delivery: the DDS copy that comes back changes
//!    nothing).
//!
//! Neighbours the world reports silent are not waited for, and a tick that
//! does not directly follow the last one the process ran waits for nothing of
//! the last tick. A repeated tick (the world or another process lost a
//! sample) gets this process's last two ticks' samples again.

use super::board::Heard;
use super::exchange::{Exchange, TickAnswer};
use super::module::{Ask, Reply, TickBodies};
use crate::stamp::Stamp;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;
use telecube_msgs::protocol::{bodies_from_message, own_part};
use telecube_msgs::{Gradient, ModuleView, WorldBodies};
use telecube_program::Runnable;
use telecube_ros::{RateLimit, Throttle};
use telecube_world::{relayed_level, Envelope, Levelled, SharedStart};
use tokio::sync::{mpsc, watch};

/// What a tick asks of a process, worked out once at its start.
struct TickPlan {
    /// This process's modules that the world sent a view, with it.
    mine: BTreeMap<u32, ModuleView>,
    /// Other processes' modules whose levels ours sense this tick (relayed here).
    sensed: Vec<u32>,
    /// Other processes' modules whose last-tick levels the relays need (not silent).
    awaited: Vec<u32>,
    /// Last tick's mail each of ours expects, by sender and count.
    expected: BTreeMap<u32, BTreeMap<u32, usize>>,
}

/// A module's own part of its view: its cell, and its arms' and latches' state.
type Part = (telecube_world::Cell, u8, u8);

/// Which tick a phase asks about.
#[derive(Clone, Copy)]
struct Asked {
    stamp: Stamp,
    /// The tick before, when this one follows it.
    previous: Option<Stamp>,
    follows: bool,
    phase: u64,
}

pub struct Conductor {
    /// The process's modules, by id.
    modules: BTreeMap<u32, mpsc::UnboundedSender<Ask>>,
    replies: mpsc::UnboundedReceiver<Reply>,
    exchange: Arc<Exchange>,
    programs: watch::Receiver<Arc<Runnable>>,
    /// Whether modules publish `mNNN/state`, and how often.
    module_topics: bool,
    state_rate: RateLimit,
    /// Tags asks, so a reply that comes after its phase gave up is not taken for the next's.
    phase: u64,
    /// The last two ticks run, newest last, with what they sent.
    answered: Vec<(Stamp, TickAnswer)>,
    /// Whether the last tick decided without something it waited for.
    waits_timed_out: bool,
    bad_bodies: Throttle,
    bad_views: Throttle,
    /// Set when the process runs every module of the world's task: new
    /// modules' tasks answer on this (a reset to a bigger task adds them).
    follow_world: Option<mpsc::UnboundedSender<Reply>>,
}

/// The most modules a process that follows the world runs (start more
/// processes, each with its `modules`, for bigger swarms).
pub const MAX_FOLLOWED: usize = 100_000;

/// How long past the wait a phase waits for its own module tasks' replies
/// (they wait on nothing, so only a stopping process gets here).
const TASK_GRACE: Duration = Duration::from_secs(5);

impl Conductor {
    pub fn new(
        modules: BTreeMap<u32, mpsc::UnboundedSender<Ask>>,
        replies: mpsc::UnboundedReceiver<Reply>,
        exchange: Arc<Exchange>,
        programs: watch::Receiver<Arc<Runnable>>,
        module_topics: bool,
        state_rate: f64,
    ) -> Conductor {
        Conductor {
            modules,
            replies,
            exchange,
            programs,
            module_topics,
            state_rate: RateLimit::new(state_rate),
            phase: 0,
            answered: Vec::new(),
            waits_timed_out: false,
            bad_bodies: Throttle::default(),
            bad_views: Throttle::default(),
            follow_world: None,
        }
    }

    /// The process runs every module the world's bodies have: at the start
    /// of each episode (a reset to a bigger or smaller task), a module the
    /// world added gets a task, without an `mNNN/state` topic (those are
    /// made at start-up), and one it no longer has is let go.
    pub fn following_the_world(mut self, replies: mpsc::UnboundedSender<Reply>) -> Conductor {
        self.follow_world = Some(replies);
        self
    }

    /// Runs modules `0..modules` (the episode's), when it follows the world:
    /// only at an episode's first tick (a sample mid-episode changes
    /// nothing) and at most [`MAX_FOLLOWED`] (a sample claiming millions of
    /// modules does not start millions of tasks).
    fn follow(&mut self, stamp: Stamp, modules: usize) {
        let Some(replies) = &self.follow_world else { return };
        // A repeated tick 0 (a re-send) was answered again before this.
        if stamp.tick != 0 {
            return;
        }
        let wanted = modules.min(MAX_FOLLOWED) as u32;
        let before = self.modules.len();
        self.modules.retain(|&id, _| id < wanted);
        for id in 0..wanted {
            self.modules.entry(id).or_insert_with(|| super::spawn_module(id, replies.clone(), None));
        }
        if self.modules.len() != before {
            log::info!("following the world's task: {} modules now (were {before})", self.modules.len());
        }
        if (wanted as usize) < modules {
            log::warn!("the world has {modules} modules; a swarm process follows {MAX_FOLLOWED} at most");
        }
    }

    /// Runs one tick of the world's bodies (or answers a repeated one again).
    pub async fn on_bodies(&mut self, b: WorldBodies) {
        let stamp = Stamp::new(b.episode, b.tick);
        if let Some(i) = self.answered.iter().position(|(s, _)| *s == stamp) {
            // A repeated tick: what a peer may be missing is this tick's
            // samples, or last tick's levels and mail.
            if i > 0 {
                self.exchange.publish(&self.answered[i - 1].1, false).await;
            }
            self.exchange.publish(&self.answered[i].1, true).await;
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
        self.follow(stamp, tick.start.modules());
        self.exchange.board().next_tick(stamp, tick.start.modules().max(1));
        let answer = self.run_tick(stamp, &tick, b.views, last.is_some_and(|l| stamp.follows(l))).await;
        self.exchange.publish(&answer, true).await;
        self.answered.push((stamp, answer));
        if self.answered.len() > 2 {
            self.answered.remove(0);
        }
    }

    /// Who this process serves in a tick and what it needs from others.
    fn plan(&self, tick: &TickBodies, views: Vec<ModuleView>) -> TickPlan {
        // This process's modules in this tick: those the world sent a view (the first, if more).
        let mut mine: BTreeMap<u32, ModuleView> = BTreeMap::new();
        for v in views {
            if self.modules.contains_key(&v.module_id) {
                mine.entry(v.module_id).or_insert(v);
            }
        }
        let start = &tick.start;
        let r = start.physics.gradient_range;
        // Other processes' modules whose levels this tick ours sense (within
        // gradient range of one of ours): this process relays them itself
        // from last tick's levels (those within twice the range) and emissions,
        // so it waits for nothing in the middle of the tick.
        let n = start.modules() as u32;
        let ours: Vec<bool> = (0..n).map(|id| self.modules.contains_key(&id)).collect();
        let (sensed, relayed_from): (Vec<u32>, Vec<u32>) = if ours.iter().all(|&o| o) {
            (Vec::new(), Vec::new())
        } else {
            let others = |near: Vec<bool>| -> Vec<u32> {
                (0..n).filter(|&id| near[id as usize] && !ours[id as usize]).collect()
            };
            (others(start.near_any(&ours, r)), others(start.near_any(&ours, 2 * r)))
        };
        let awaited: Vec<u32> =
            relayed_from.iter().copied().filter(|id| tick.silent.binary_search(id).is_err()).collect();
        // Last tick's mail each module expects, by sender.
        let expected: BTreeMap<u32, BTreeMap<u32, usize>> = mine
            .iter()
            .map(|(id, v)| {
                let mut from = BTreeMap::new();
                for s in &v.message_from {
                    *from.entry(*s).or_default() += 1;
                }
                (*id, from)
            })
            .filter(|(_, from)| !from.is_empty())
            .collect();
        TickPlan { mine, sensed, awaited, expected }
    }

    /// Waits (until `until`) for the levels of last tick `p` that this tick's
    /// relays need and the mail its modules expect; says once when a wait
    /// times out (and once when they arrive in time again).
    async fn wait_for_last_tick(
        &mut self,
        stamp: Stamp,
        p: Stamp,
        awaited: &[u32],
        expected: &BTreeMap<u32, BTreeMap<u32, usize>>,
        until: tokio::time::Instant,
    ) {
        let complete = self
            .exchange
            .wait_until(until, |b| {
                awaited.iter().all(|&m| b.heard(p, m).is_some())
                    && expected.iter().all(|(&id, from)| {
                        let mailbox = b.mail((p, id));
                        from.iter().all(|(&s, &n)| {
                            mailbox.is_some_and(|m| m.range((s, 0)..=(s, u32::MAX)).count() >= n)
                        })
                    })
            })
            .await;
        if complete == self.waits_timed_out {
            self.waits_timed_out = !complete;
            if self.waits_timed_out {
                log::warn!(
                    "tick {}: neighbours' levels or messages of the last tick missing; its modules decide \
                     without them",
                    stamp.tick
                );
            }
        }
    }

    /// One tick of this process's modules: last tick's levels and mail
    /// waited for, this tick's levels worked out, every module asked, the
    /// answers gathered.
    async fn run_tick(
        &mut self,
        stamp: Stamp,
        tick: &Arc<TickBodies>,
        views: Vec<ModuleView>,
        follows: bool,
    ) -> TickAnswer {
        let until = tokio::time::Instant::now() + self.exchange.wait;
        let previous = stamp.previous().filter(|_| follows);
        let plan = self.plan(tick, views);
        if let Some(p) = previous {
            self.wait_for_last_tick(stamp, p, &plan.awaited, &plan.expected, until).await;
        }
        let heard: Vec<Option<Heard>> =
            previous.map_or_else(Vec::new, |p| self.exchange.board().levels(p).to_vec());
        let (parts, now) = self.levels_now(tick, &plan, &heard);
        let phase = self.next_phase();
        let asked = Asked { stamp, previous, follows, phase };
        let levels = self.ask_modules(tick, &plan, &parts, now, asked);
        self.gather(phase, levels, until).await
    }

    /// Every module's level of this tick, by the gradient rule from last
    /// tick's levels and emissions: ours and the others' that ours sense,
    /// here at once (each of ours takes its own, as its mind would work it
    /// out). Also each of ours' own part of its view (refused views said).
    fn levels_now(
        &mut self,
        tick: &TickBodies,
        plan: &TickPlan,
        heard: &[Option<Heard>],
    ) -> (BTreeMap<u32, Part>, Vec<Option<[f64; 2]>>) {
        let start = &tick.start;
        let before =
            Levelled::new(start.clone(), &heard.iter().map(|h| h.map(|h| h.level)).collect::<Vec<_>>());
        let mut now: Vec<Option<[f64; 2]>> = vec![None; start.modules()];
        let mut parts = BTreeMap::new();
        for (&id, view) in &plan.mine {
            match own_part(view, start) {
                Ok(part) => {
                    parts.insert(id, part);
                }
                Err(e) => {
                    if let Some(also) = self.bad_views.may_say() {
                        log::warn!("refused: {e}{also}");
                    }
                }
            }
        }
        let emitted = |id: u32| heard.get(id as usize).copied().flatten().map_or([false; 2], |h| h.emits);
        let ours = parts.iter().map(|(&id, part)| (id, part.0));
        let theirs = plan.sensed.iter().filter_map(|&id| start.cell_of(id).map(|cell| (id, cell)));
        for (id, cell) in ours.chain(theirs) {
            now[id as usize] = Some(relayed_level(&before, id, cell, emitted(id), &start.physics));
        }
        (parts, now)
    }

    /// Asks each of ours to decide, with this tick's levels and last tick's
    /// mail from the senders the world accepted (a late sender's messages
    /// are dropped with the rest of its action). Returns each one's level,
    /// its emissions to be filled in once it has decided.
    fn ask_modules(
        &mut self,
        tick: &Arc<TickBodies>,
        plan: &TickPlan,
        parts: &BTreeMap<u32, Part>,
        now: Vec<Option<[f64; 2]>>,
        asked: Asked,
    ) -> BTreeMap<u32, Gradient> {
        let program = self.programs.borrow().clone();
        let publish_state = self.module_topics && self.state_rate.due();
        let now_levels = Arc::new(Levelled::new(tick.start.clone(), &now));
        let mut levels = BTreeMap::new();
        for (&id, &part) in parts {
            let mail: Vec<Envelope> = match (asked.previous, plan.expected.get(&id)) {
                (Some(p), Some(from)) => self
                    .exchange
                    .board()
                    .mail((p, id))
                    .map(|m| m.values().filter(|e| from.contains_key(&e.from)).copied().collect())
                    .unwrap_or_default(),
                _ => Vec::new(),
            };
            let level = now[id as usize].unwrap_or_default();
            let gradient = Gradient {
                episode: asked.stamp.episode,
                tick: asked.stamp.tick,
                module_id: id,
                cell: plan.mine[&id].cell,
                positive: level[0],
                negative: level[1],
                // What it emits this tick is known once it has decided.
                emits_positive: false,
                emits_negative: false,
            };
            levels.insert(id, gradient);
            let (tick, now, program) = (tick.clone(), now_levels.clone(), program.clone());
            let follows = asked.follows;
            let ask =
                Ask { phase: asked.phase, tick, part, level, follows, now, mail, program, publish_state };
            self.ask(id, ask);
        }
        levels
    }

    /// The decisions of `phase`, on the board and in the process's answer.
    async fn gather(
        &mut self,
        phase: u64,
        mut levels: BTreeMap<u32, Gradient>,
        until: tokio::time::Instant,
    ) -> TickAnswer {
        let mut decided = BTreeMap::new();
        for reply in self.collect(phase, levels.len(), until).await {
            decided.insert(reply.id, (reply.messages, reply.decision));
        }
        let mut answer = TickAnswer::default();
        let mut b = self.exchange.board();
        for (id, (messages, decision)) in decided {
            let Some(mut g) = levels.remove(&id) else { continue };
            g.emits_positive = decision.emit_positive;
            g.emits_negative = decision.emit_negative;
            b.insert_level(&g);
            for m in &messages {
                b.insert_mail(m);
            }
            answer.gradients.levels.push(g);
            answer.messages.messages.extend(messages);
            answer.decisions.decisions.push(decision);
        }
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
