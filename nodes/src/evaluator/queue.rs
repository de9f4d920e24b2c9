//! The evaluator's waiting goals, shared fairly between clients, with no DDS
//! in it: each client (a DDS participant) has its own line, and the lines
//! are served in turn, one goal each, so a client that sends many goals
//! delays another client's by at most one goal per turn. A client may hold
//! at most [`MAX_GOALS_PER_CLIENT`] goals (waiting and executing), and all
//! clients together [`MAX_QUEUED_GOALS`] waiting ones; what is over is
//! refused as busy, before any parsing.

use std::collections::{BTreeMap, VecDeque};
use telecube_world::limits::{MAX_GOALS_PER_CLIENT, MAX_QUEUED_GOALS};

/// Goals `W` waiting, by client `C`, served in turn.
#[derive(Debug)]
pub struct FairQueue<C, W> {
    lines: BTreeMap<C, VecDeque<W>>,
    /// Clients with a goal waiting, in the order they are served.
    turn: VecDeque<C>,
    /// Goals executing, by client (taken from the queue, not yet finished).
    executing: BTreeMap<C, usize>,
    waiting: usize,
}

impl<C: Ord + Clone, W> Default for FairQueue<C, W> {
    fn default() -> Self {
        FairQueue { lines: BTreeMap::new(), turn: VecDeque::new(), executing: BTreeMap::new(), waiting: 0 }
    }
}

impl<C: Ord + Clone, W> FairQueue<C, W> {
    /// Why a new goal of `client` is refused now, if it is.
    pub fn refusal(&self, client: &C) -> Option<String> {
        let held = self.lines.get(client).map_or(0, VecDeque::len)
            + self.executing.get(client).copied().unwrap_or(0);
        if held >= MAX_GOALS_PER_CLIENT {
            return Some(format!(
                "busy: this client has {held} goals here already (at most {MAX_GOALS_PER_CLIENT})"
            ));
        }
        if self.waiting >= MAX_QUEUED_GOALS {
            return Some(format!("busy: {MAX_QUEUED_GOALS} goals wait already"));
        }
        None
    }

    /// Puts `work` at the end of `client`'s line.
    pub fn push(&mut self, client: C, work: W) {
        let line = self.lines.entry(client.clone()).or_default();
        if line.is_empty() {
            self.turn.push_back(client);
        }
        line.push_back(work);
        self.waiting += 1;
    }

    /// The next goal: the first of the line whose turn it is (that client
    /// goes to the back). It counts as executing until [`FairQueue::finished`].
    pub fn pop(&mut self) -> Option<(C, W)> {
        let client = self.turn.pop_front()?;
        let line = self.lines.get_mut(&client).expect("a client in turn has a line");
        let work = line.pop_front().expect("a client in turn has a goal");
        if line.is_empty() {
            self.lines.remove(&client);
        } else {
            self.turn.push_back(client.clone());
        }
        self.waiting -= 1;
        *self.executing.entry(client.clone()).or_default() += 1;
        Some((client, work))
    }

    /// A goal of `client` taken by [`FairQueue::pop`] has ended.
    pub fn finished(&mut self, client: &C) {
        if let Some(n) = self.executing.get_mut(client) {
            *n -= 1;
            if *n == 0 {
                self.executing.remove(client);
            }
        }
    }

    /// Goals waiting, all clients together.
    pub fn waiting(&self) -> usize {
        self.waiting
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clients_are_served_in_turn_whatever_order_their_goals_came_in() {
        let mut q = FairQueue::default();
        for g in 0..3 {
            q.push('a', ('a', g));
        }
        q.push('b', ('b', 0));
        q.push('c', ('c', 0));
        q.push('b', ('b', 1));
        let order: Vec<_> = std::iter::from_fn(|| q.pop().map(|(_, w)| w)).collect();
        assert_eq!(order, [('a', 0), ('b', 0), ('c', 0), ('a', 1), ('b', 1), ('a', 2)]);
        assert_eq!(q.waiting(), 0);
    }

    #[test]
    fn one_client_cannot_hold_more_than_its_share_and_all_cannot_hold_more_than_the_queue() {
        let mut q = FairQueue::default();
        for g in 0..MAX_GOALS_PER_CLIENT {
            assert_eq!(q.refusal(&0), None, "goal {g}");
            q.push(0, g);
        }
        assert!(q.refusal(&0).unwrap().contains("this client has"));
        // Executing goals count against their client until they finish.
        let (c, _) = q.pop().unwrap();
        assert!(q.refusal(&0).is_some());
        q.finished(&c);
        assert_eq!(q.refusal(&0), None);
        let mut client = 1;
        while q.waiting() < MAX_QUEUED_GOALS {
            q.push(client, 0);
            client += 1;
        }
        assert!(q.refusal(&client).unwrap().contains("goals wait already"));
        assert_eq!(q.refusal(&client), q.refusal(&(client + 1)));
    }
}
