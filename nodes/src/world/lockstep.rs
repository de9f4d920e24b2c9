//! [`Lockstep`]: collecting one tick's decisions, as they arrive from the
//! swarm processes in any order, any number of times.
//!
//! A decision counts once per module: a re-sent identical one is a repeat, a
//! different one for the same module and tick is a conflict (the module runs
//! in two processes, or two worlds share a namespace), one for another
//! episode or tick or an unknown module is not this tick's, and a malformed
//! one is refused. What is collected goes to `World::step_decided` with the
//! receivers of each module's neighbour messages.

use crate::stamp::Stamp;
use telecube_msgs::protocol::{decision_from_message, ProtocolError};
use telecube_msgs::ModuleDecision;
use telecube_world::Decision;

/// What became of one arriving decision.
#[derive(Debug, Clone, PartialEq)]
pub enum Offer {
    /// The module's decision for this tick, now collected.
    Taken,
    /// The same decision again (a re-send after a repeated view).
    Repeat,
    /// Another decision than the one collected for this module.
    Conflict(u32),
    /// For another episode or tick, or a module this world does not have.
    NotThisTick,
    Refused(ProtocolError),
}

/// One tick's decisions, by module id.
pub struct Lockstep {
    stamp: Stamp,
    decisions: Vec<Option<Decision>>,
    /// The receivers of each module's neighbour messages.
    message_to: Vec<Vec<u32>>,
    answered: usize,
    /// Modules whose answer to the tick before came during this one: alive,
    /// only slow (they get a full wait next tick).
    late: Vec<bool>,
    /// Modules waited for briefly only ([`Lockstep::with_silent`]), how
    /// many others there are, and how many of those are still to answer.
    silent: Vec<bool>,
    awake: usize,
    awake_missing: usize,
}

/// A finished collection: `None` for every module that did not answer.
pub struct Collected {
    pub decisions: Vec<Option<Decision>>,
    pub message_to: Vec<Vec<u32>>,
    /// Modules that answered the tick before late (during this one).
    pub late: Vec<bool>,
}

impl Lockstep {
    pub fn new(stamp: Stamp, modules: usize) -> Lockstep {
        Lockstep {
            stamp,
            decisions: vec![None; modules],
            message_to: vec![Vec::new(); modules],
            answered: 0,
            late: vec![false; modules],
            silent: vec![false; modules],
            awake: modules,
            awake_missing: modules,
        }
    }

    /// The same collection with `silent` modules (the episode's: silent for
    /// ticks on end) apart: [`Lockstep::complete_but_silent`] leaves them out.
    pub fn with_silent(mut self, silent: Vec<bool>) -> Lockstep {
        let n = self.decisions.len();
        self.silent = silent;
        self.silent.resize(n, false);
        self.awake = self.silent.iter().filter(|s| !**s).count();
        self.awake_missing = (0..n).filter(|&id| !self.silent[id] && self.decisions[id].is_none()).count();
        self
    }

    pub fn offer(&mut self, m: &ModuleDecision) -> Offer {
        let id = m.module_id as usize;
        let previous = self.stamp.previous();
        if previous == Some(Stamp::new(m.episode, m.tick)) && id < self.late.len() {
            self.late[id] = true;
        }
        if Stamp::new(m.episode, m.tick) != self.stamp || id >= self.decisions.len() {
            return Offer::NotThisTick;
        }
        let decision = match decision_from_message(m) {
            Ok(d) => d,
            Err(e) => return Offer::Refused(e),
        };
        match &self.decisions[id] {
            Some(first) if *first == decision && self.message_to[id] == m.message_to => Offer::Repeat,
            Some(_) => Offer::Conflict(m.module_id),
            None => {
                self.decisions[id] = Some(decision);
                self.message_to[id] = m.message_to.clone();
                self.answered += 1;
                if !self.silent[id] {
                    self.awake_missing -= 1;
                }
                Offer::Taken
            }
        }
    }

    pub fn answered(&self) -> usize {
        self.answered
    }

    /// The modules that have not answered yet.
    pub fn missing(&self) -> Vec<u32> {
        (0..self.decisions.len() as u32).filter(|&m| self.decisions[m as usize].is_none()).collect()
    }

    /// Whether every module not silent has answered, and there is one: the
    /// rest are waited for briefly only. Counted as decisions come (a tick
    /// of 10,000 modules asks it at every sample).
    pub fn complete_but_silent(&self) -> bool {
        self.awake_missing == 0 && self.awake > 0
    }

    pub fn complete(&self) -> bool {
        self.answered == self.decisions.len()
    }

    pub fn finish(self) -> Collected {
        Collected { decisions: self.decisions, message_to: self.message_to, late: self.late }
    }
}

impl Collected {
    /// For each module, the senders of the messages it was sent (in sender
    /// order): what it waits for and reads next tick.
    pub fn senders_to(&self, modules: usize) -> Vec<Vec<u32>> {
        let mut from = vec![Vec::new(); modules];
        for (sender, receivers) in self.message_to.iter().enumerate() {
            for &to in receivers {
                if let Some(senders) = from.get_mut(to as usize) {
                    senders.push(sender as u32);
                }
            }
        }
        from
    }

    pub fn messages(&self) -> u64 {
        self.message_to.iter().map(|t| t.len() as u64).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use telecube_msgs::protocol::decision_message;

    fn decision(id: u32, tick: u64, arms: u8, to: Vec<u32>) -> ModuleDecision {
        let d = Decision { tick, id, arms, registers: vec![0.0; 4], ..Default::default() };
        decision_message(&d, 5, to)
    }

    #[test]
    fn each_module_counts_once_and_conflicts_are_told() {
        let mut l = Lockstep::new(Stamp::new(5, 2), 3);
        assert_eq!(l.offer(&decision(0, 2, 0, vec![1])), Offer::Taken);
        assert_eq!(l.offer(&decision(0, 2, 0, vec![1])), Offer::Repeat);
        assert_eq!(l.offer(&decision(0, 2, 1, vec![1])), Offer::Conflict(0), "other arms");
        assert_eq!(l.offer(&decision(0, 2, 0, vec![2])), Offer::Conflict(0), "other receivers");
        assert_eq!(l.answered(), 1);
        assert_eq!(l.offer(&decision(1, 1, 0, vec![])), Offer::NotThisTick, "late");
        assert_eq!(l.offer(&decision(1, 3, 0, vec![])), Offer::NotThisTick, "early");
        assert_eq!(l.offer(&decision(9, 2, 0, vec![])), Offer::NotThisTick, "no such module");
        let other_episode = ModuleDecision { episode: 4, ..decision(1, 2, 0, vec![]) };
        assert_eq!(l.offer(&other_episode), Offer::NotThisTick);
        let malformed = ModuleDecision { moved_dir: 9, ..decision(1, 2, 0, vec![]) };
        assert!(matches!(l.offer(&malformed), Offer::Refused(_)));
        assert!(!l.complete());
        assert_eq!(l.missing(), vec![1, 2]);
        assert_eq!(l.offer(&decision(2, 2, 0, vec![0, 1])), Offer::Taken);
        assert_eq!(l.offer(&decision(1, 2, 0, vec![0])), Offer::Taken);
        assert!(l.complete());
    }

    #[test]
    fn a_tick_is_complete_but_the_silent_once_every_other_module_answered() {
        let mut l = Lockstep::new(Stamp::new(5, 2), 3).with_silent(vec![false, true, false]);
        assert!(!l.complete_but_silent());
        l.offer(&decision(0, 2, 0, vec![]));
        assert!(!l.complete_but_silent());
        l.offer(&decision(2, 2, 0, vec![]));
        assert!(l.complete_but_silent() && !l.complete());
        let all_silent = Lockstep::new(Stamp::new(5, 2), 2).with_silent(vec![true, true]);
        assert!(!all_silent.complete_but_silent(), "all silent: wait for them");
        // An answer to the tick before, coming now: alive, only late.
        assert_eq!(l.offer(&decision(1, 1, 0, vec![])), Offer::NotThisTick);
        assert_eq!(l.finish().late, vec![false, true, false]);
    }

    #[test]
    fn missed_modules_are_none_and_messages_go_to_their_receivers() {
        let mut l = Lockstep::new(Stamp::new(5, 0), 4);
        l.offer(&decision(0, 0, 0, vec![1, 2]));
        l.offer(&decision(2, 0, 0, vec![1, 7]));
        l.offer(&decision(3, 0, 0, vec![]));
        let c = l.finish();
        assert!(c.decisions[1].is_none(), "module 1 missed the deadline");
        assert!(c.decisions[0].is_some() && c.decisions[2].is_some());
        assert_eq!(
            c.senders_to(4),
            vec![vec![], vec![0, 2], vec![0], vec![]],
            "receiver 7 is not in the world"
        );
        assert_eq!(c.messages(), 4);
    }
}
