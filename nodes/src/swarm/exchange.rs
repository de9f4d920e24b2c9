//! [`Exchange`]: what a swarm process shares between the task that reads
//! other processes' levels and mail and the conductor that waits for them:
//! the [`Board`] of what arrived, the wake-up when more arrives, and the
//! process's one writer per topic (one sample per tick for all its modules:
//! per-module endpoints and samples slow rustdds down sharply past a hundred
//! modules).

use super::board::Board;
use ros2_client::Publisher;
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;
use telecube_msgs::{Gradients, ModuleDecisions, NeighborMessages};
use tokio::sync::Notify;

pub struct Exchange {
    board: Mutex<Board>,
    /// Woken once per batch of arrivals.
    arrived: Notify,
    pub gradients: Publisher<Gradients>,
    pub messages: Publisher<NeighborMessages>,
    pub decisions: Publisher<ModuleDecisions>,
    /// How long a tick waits for other processes' levels and mail.
    pub wait: Duration,
}

/// A process's samples for one tick, sent again when the tick is repeated.
#[derive(Default)]
pub struct TickAnswer {
    pub gradients: Gradients,
    pub messages: NeighborMessages,
    pub decisions: ModuleDecisions,
}

impl Exchange {
    pub fn new(
        gradients: Publisher<Gradients>,
        messages: Publisher<NeighborMessages>,
        decisions: Publisher<ModuleDecisions>,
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

    /// Wakes the waiting conductor (after arrivals were put on the board).
    pub fn wake(&self) {
        self.arrived.notify_waiters();
    }

    /// Waits until `ready` holds for the board, or `until`; true if it held.
    pub async fn wait_until(&self, until: tokio::time::Instant, ready: impl Fn(&Board) -> bool) -> bool {
        loop {
            let notified = self.arrived.notified();
            if ready(&self.board()) {
                return true;
            }
            if tokio::time::timeout_at(until, notified).await.is_err() {
                return ready(&self.board());
            }
        }
    }

    /// Publishes a tick's levels, its mail (if any) and (`with_decisions`)
    /// its decisions; what other processes need before the world does. A
    /// full writer (a reader that stopped acknowledging) must not stop the
    /// swarm: a repeated tick sends again.
    pub async fn publish(&self, a: &TickAnswer, with_decisions: bool) {
        if let Err(e) = self.gradients.async_publish(a.gradients.clone()).await {
            log::warn!("publishing levels: {e:?}");
        }
        if !a.messages.messages.is_empty() {
            if let Err(e) = self.messages.async_publish(a.messages.clone()).await {
                log::warn!("publishing messages: {e:?}");
            }
        }
        if with_decisions {
            if let Err(e) = self.decisions.async_publish(a.decisions.clone()).await {
                log::warn!("publishing decisions: {e:?}");
            }
        }
    }
}
