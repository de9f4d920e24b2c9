//! One tick's decisions collected: the tick's bodies sent (and sent again,
//! with doubling back-off, while decisions are missing), the modules'
//! decisions taken as they come until all are in or the deadline passes
//! (docs/TICK.md), and the pace between ticks.

use super::{episode, Endpoints, Loop};
use super::{Lockstep, Offer};
use crate::lifecycle::Stop;
use ros2_client::{ros2, Node};
use std::time::{Duration, Instant};
use telecube_ros::{say, Throttle};

/// Refused decisions, said at most once a second (with how many more), so a
/// flood of malformed samples cannot flood the log.
#[derive(Default)]
struct Refusals(Throttle);

impl Refusals {
    fn refused(&mut self, node: &Node, reason: &str) {
        if let Some(also) = self.0.may_say() {
            say(node, ros2::LogLevel::Warn, &format!("decision refused: {reason}{also}"));
        }
    }
}

/// What the world has already said about decisions, so it says each once (or
/// once a second).
#[derive(Default)]
pub(super) struct Said {
    /// Modules reported for answering twice, differently.
    conflicts: std::collections::HashSet<u32>,
    refusals: Refusals,
}

/// The least a tick waits for silent modules once the others have answered.
const SILENT_WAIT: Duration = Duration::from_millis(20);

/// Sends the tick's bodies and collects the modules' decisions until every
/// module has answered (those silent for ticks on end: briefly), the tick's
/// deadline passes or the node stops. The bodies are sent again, with
/// doubling back-off, while decisions are missing (samples right after a DDS
/// match can be lost).
pub(super) async fn collect_decisions(
    node: &Node,
    io: &Endpoints,
    w: &Loop,
    stop: &Stop,
    heard: &mut Said,
) -> Lockstep {
    let stamp = w.episode.stamp();
    let bodies = w.episode.views();
    io.send_views(&bodies).await;
    let wait = if w.episode.first { w.s.wait_for_swarm.max(w.s.deadline) } else { w.s.deadline };
    let started = Instant::now();
    let mut deadline = started + wait;
    // Modules silent for ticks on end (no swarm runs them, a process died:
    // Episode::silent) are waited for briefly once the others have
    // answered: as long again as those took, at least SILENT_WAIT. A partial
    // swarm keeps its tick rate; a module that answers again, even late, is
    // waited for in full from the next tick.
    let mut waiting_for_silent = false;
    let mut resend_every = w.s.resend_after;
    let mut resend_at = Instant::now() + resend_every;
    let mut lockstep = Lockstep::new(stamp, bodies.views.len()).with_silent(w.episode.silent());
    // A long first wait says within a second whom it waits for (a reset to
    // a bigger task than the swarm serves, a swarm not started yet).
    let mut tell_at =
        (w.episode.first && wait > Duration::from_secs(1)).then(|| Instant::now() + Duration::from_secs(1));
    while !lockstep.complete() && !stop.is_set() {
        if !waiting_for_silent && !w.episode.first && lockstep.complete_but_silent() {
            waiting_for_silent = true;
            deadline = deadline.min(Instant::now() + started.elapsed().max(SILENT_WAIT));
        }
        if tell_at.is_some_and(|t| Instant::now() >= t) {
            tell_at = None;
            let missing = lockstep.missing();
            say(
                node,
                ros2::LogLevel::Warn,
                &format!(
                    "tick {}: waiting up to {:.0} s for modules {} ({} of {}): is a swarm running them?",
                    stamp.tick,
                    wait.as_secs_f64(),
                    episode::module_ranges(&missing),
                    missing.len(),
                    bodies.views.len()
                ),
            );
        }
        let wake = tell_at.map_or(deadline.min(resend_at), |t| deadline.min(resend_at).min(t));
        match tokio::time::timeout_at(wake.into(), io.decisions.async_take()).await {
            Ok(Ok((batch, _))) => {
                for m in &batch.decisions {
                    match lockstep.offer(m) {
                        Offer::Conflict(id) if heard.conflicts.insert(id) => say(
                            node,
                            ros2::LogLevel::Warn,
                            &format!(
                                "module {id} answered twice, differently: is it running in two swarm processes?"
                            ),
                        ),
                        Offer::Refused(e) => heard.refusals.refused(node, &e.to_string()),
                        _ => {}
                    }
                }
            }
            Ok(Err(e)) => log::warn!("reading decisions: {e:?}"),
            Err(_) if Instant::now() >= deadline => break,
            Err(_) if Instant::now() < resend_at => {} // time to tell whom it waits for
            Err(_) => {
                // Doubling: re-sends recover lost samples, but must not
                // become the load of a slow tick.
                resend_every = (resend_every * 2).min(Duration::from_secs(2));
                resend_at = Instant::now() + resend_every;
                io.send_views(&bodies).await;
            }
        }
    }
    lockstep
}

/// Waits for the next tick's slot at `tick_rate` ticks a second (0: no
/// waiting); a world late by more than a second does not race to catch up.
pub(super) async fn pace(next_tick_at: &mut Instant, tick_rate: f64, stop: &Stop) {
    if tick_rate <= 0.0 {
        return;
    }
    while Instant::now() < *next_tick_at && !stop.is_set() {
        tokio::time::sleep_until((*next_tick_at).min(Instant::now() + Duration::from_millis(100)).into())
            .await;
    }
    *next_tick_at = (*next_tick_at).max(Instant::now() - Duration::from_secs(1))
        + Duration::from_secs_f64(1.0 / tick_rate);
}
