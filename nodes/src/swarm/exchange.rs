//! [`Exchange`]: what every module task of a swarm process shares: the
//! [`Board`] of what arrived, the wake-up when more arrives, and the
//! process's one writer per topic (per-module endpoints slow rustdds down
//! sharply past a hundred modules).

use super::board::Board;
use crate::stamp::Stamp;
use ros2_client::Publisher;
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;
use telecube_msgs::{Gradient, ModuleDecision, ModuleState, NeighborMessage};
use tokio::sync::Notify;

pub struct Exchange {
    board: Mutex<Board>,
    /// Woken once per batch of arrivals (and by a local module's level or mail).
    arrived: Notify,
    pub gradients: Publisher<Gradient>,
    pub messages: Publisher<NeighborMessage>,
    pub decisions: Publisher<ModuleDecision>,
    /// How long a module waits for its neighbours each tick.
    pub wait: Duration,
}

/// A module's answer for one tick, sent again when its view is repeated.
pub struct Answer {
    pub stamp: Stamp,
    pub gradient: Gradient,
    pub messages: Vec<NeighborMessage>,
    pub decision: ModuleDecision,
    /// For `mNNN/state`, when the module publishes one.
    pub state: Option<ModuleState>,
}

impl Exchange {
    pub fn new(
        gradients: Publisher<Gradient>,
        messages: Publisher<NeighborMessage>,
        decisions: Publisher<ModuleDecision>,
        wait: Duration,
    ) -> Exchange {
        Exchange {
            board: Mutex::new(Board::new()),
            arrived: Notify::new(),
            gradients,
            messages,
            decisions,
            wait,
        }
    }

    pub fn board(&self) -> MutexGuard<'_, Board> {
        self.board.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Wakes the waiting modules (after arrivals were put on the board).
    pub fn wake(&self) {
        self.arrived.notify_waiters();
    }

    /// Waits until the board has the level of every module of `wanted` for
    /// `stamp`, or `until`; true when nothing is missing. Each wake-up only
    /// looks at what is still missing.
    pub async fn wait_for_levels(&self, wanted: &[u32], stamp: Stamp, until: tokio::time::Instant) -> bool {
        let mut missing = wanted.to_vec();
        loop {
            let notified = self.arrived.notified();
            {
                let b = self.board();
                let levels = b.levels(stamp);
                missing.retain(|&n| levels.get(n as usize).is_none_or(|l| l.is_none()));
            }
            if missing.is_empty() {
                return true;
            }
            if tokio::time::timeout_at(until, notified).await.is_err() {
                return false;
            }
        }
    }

    /// Waits until `ready` holds for the board, or `until`; true if it held.
    pub async fn wait_until(&self, until: tokio::time::Instant, ready: impl Fn(&Board) -> bool) -> bool {
        loop {
            let notified = self.arrived.notified();
            if ready(&self.board()) {
                return true;
            }
            if tokio::time::timeout_at(until, notified).await.is_err() {
                return false;
            }
        }
    }

    /// Publishes an answer again (or, without the gradient, for the first
    /// time: the level goes out earlier, in phase 1). Failures are not retried
    /// here: a repeated view asks again.
    pub async fn publish(&self, a: &Answer, with_gradient: bool, with_decision: bool) {
        if with_gradient {
            let _ = self.gradients.async_publish(a.gradient.clone()).await;
        }
        for m in &a.messages {
            let _ = self.messages.async_publish(m.clone()).await;
        }
        if with_decision {
            let _ = self.decisions.async_publish(a.decision.clone()).await;
        }
    }
}
