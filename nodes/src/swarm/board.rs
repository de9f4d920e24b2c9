//! [`Board`]: what a swarm process has heard from other modules (gradient
//! levels and neighbour messages, its own modules' included), kept for a few
//! ticks around the newest bodies, so it stays small whatever arrives: stray
//! samples, floods, a world restarted with other episode numbers.

use crate::stamp::Stamp;
use std::collections::{BTreeMap, HashMap};
use telecube_msgs::protocol::envelope_from_message;
use telecube_msgs::{Gradient, NeighborMessage};
use telecube_world::Envelope;

/// Whose mail of which tick.
pub type MailKey = (Stamp, u32);

/// What a module's `Gradient` of one tick said: its level at the start of the
/// tick, and whether it emits during it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Heard {
    pub level: [f64; 2],
    pub emits: [bool; 2],
}

/// The levels of one tick, by module id.
pub type TickLevels = Vec<Option<Heard>>;

/// The messages to one module in one tick, by (sender, seq).
pub type Mailbox = BTreeMap<(u32, u32), Envelope>;

/// Module ids beyond any world's, for levels that arrive before the first
/// bodies tell the real number.
pub use telecube_world::limits::MAX_MODULES;

/// Messages kept for one module in one tick.
pub const MAILBOX_MAX: usize = telecube_world::limits::MAX_MESSAGES_PER_TICK;

/// Ticks of this process an entry of the board is kept for.
pub const BOARD_TICKS: u64 = 4;

/// What arrived from other modules, each entry stamped with the process's tick
/// count when it arrived, so the board stays small whatever arrives (stray
/// samples, a world restarted with other episode numbers).
pub struct Board {
    /// Levels of one tick, indexed by module id: one hash per tick, not per module.
    levels: HashMap<Stamp, (TickLevels, u64)>,
    /// Messages to a module, by (sender, seq) so re-sends count once.
    mail: HashMap<MailKey, (Mailbox, u64)>,
    /// Bodies of new ticks seen by this process.
    clock: u64,
    /// The newest bodies' (episode, tick), and one past their largest module id.
    current: Option<Stamp>,
    module_limit: usize,
}

impl Default for Board {
    fn default() -> Board {
        Board::new()
    }
}

impl Board {
    pub fn new() -> Board {
        Board {
            levels: HashMap::new(),
            mail: HashMap::new(),
            clock: 0,
            current: None,
            module_limit: MAX_MODULES,
        }
    }

    /// Whether a sample of (episode, tick) can still matter: within two ticks
    /// of the newest bodies, or the start of a new episode. Anything else is
    /// stale or stray, and would only take memory.
    fn accepts(&self, s: Stamp) -> bool {
        match self.current {
            Some(c) if c.episode == s.episode => {
                s.tick.saturating_add(2) >= c.tick && s.tick <= c.tick.saturating_add(2)
            }
            _ => s.tick <= 2,
        }
    }

    pub fn insert_level(&mut self, g: &Gradient) {
        let id = g.module_id as usize;
        let stamp = Stamp::new(g.episode, g.tick);
        // A level is in [0, 1] by construction: anything else (NaN from the wire) is not one.
        let sane = |l: f64| (0.0..=1.0).contains(&l);
        if id >= self.module_limit || !self.accepts(stamp) || !sane(g.positive) || !sane(g.negative) {
            return;
        }
        let clock = self.clock;
        let (tick, _) = self.levels.entry(stamp).or_insert_with(|| (Vec::new(), clock));
        if tick.len() <= id {
            tick.resize(id + 1, None);
        }
        tick[id] =
            Some(Heard { level: [g.positive, g.negative], emits: [g.emits_positive, g.emits_negative] });
    }

    pub fn insert_mail(&mut self, m: &NeighborMessage) {
        let stamp = Stamp::new(m.episode, m.tick);
        if m.to_module as usize >= self.module_limit || !self.accepts(stamp) {
            return;
        }
        let e = envelope_from_message(m);
        let clock = self.clock;
        let entry = self.mail.entry((stamp, m.to_module)).or_insert_with(|| (Mailbox::new(), clock));
        if entry.0.len() < MAILBOX_MAX {
            entry.0.insert((e.from, e.seq), e);
        }
    }

    /// The levels of one tick (index: module id).
    pub fn levels(&self, s: Stamp) -> &[Option<Heard>] {
        self.levels.get(&s).map_or(&[], |l| &l.0)
    }

    pub fn heard(&self, s: Stamp, module: u32) -> Option<Heard> {
        self.levels(s).get(module as usize).copied().flatten()
    }

    pub fn level(&self, s: Stamp, module: u32) -> Option<[f64; 2]> {
        self.heard(s, module).map(|h| h.level)
    }

    pub fn mail(&self, key: MailKey) -> Option<&Mailbox> {
        self.mail.get(&key).map(|m| &m.0)
    }

    /// The bodies of a new tick reached the process: forget what is old.
    pub fn next_tick(&mut self, s: Stamp, module_limit: usize) {
        self.current = Some(s);
        self.module_limit = module_limit;
        self.clock += 1;
        let keep = self.clock.saturating_sub(BOARD_TICKS);
        self.levels.retain(|_, l| l.1 >= keep);
        self.mail.retain(|_, m| m.1 >= keep);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level(episode: u32, tick: u64, module_id: u32) -> Gradient {
        Gradient { episode, tick, module_id, positive: 0.5, ..Gradient::default() }
    }

    fn mail(tick: u64, from_module: u32, seq: u32) -> NeighborMessage {
        NeighborMessage { episode: 1, tick, from_module, to_module: 0, seq, ..NeighborMessage::default() }
    }

    #[test]
    fn the_board_keeps_what_is_near_the_current_tick_and_forgets_the_rest() {
        let mut b = Board::new();
        b.insert_level(&level(7, 0, 3));
        b.insert_level(&level(7, 50, 3)); // before any bodies: only an episode's start counts
        assert_eq!(b.level(Stamp::new(7, 0), 3), Some([0.5, 0.0]));
        assert_eq!(b.level(Stamp::new(7, 50), 3), None);
        b.next_tick(Stamp::new(7, 10), 9);
        for (tick, kept) in [(7, false), (8, true), (12, true), (13, false)] {
            b.insert_level(&level(7, tick, 1));
            assert_eq!(b.level(Stamp::new(7, tick), 1).is_some(), kept, "tick {tick}");
        }
        b.insert_level(&level(7, 10, 9)); // no module 9 in a world of 9
        assert_eq!(b.level(Stamp::new(7, 10), 9), None);
        for nonsense in [f64::NAN, -0.5, 7.0] {
            b.insert_level(&Gradient { positive: nonsense, ..level(7, 10, 2) });
            assert_eq!(b.level(Stamp::new(7, 10), 2), None, "level {nonsense} taken");
        }
        b.insert_level(&level(8, 1, 2)); // a new episode starting elsewhere first
        assert!(b.level(Stamp::new(8, 1), 2).is_some());
        // Kept for BOARD_TICKS more ticks, then gone.
        for t in 11..11 + BOARD_TICKS {
            b.next_tick(Stamp::new(7, t), 9);
        }
        assert!(b.level(Stamp::new(7, 12), 1).is_some());
        b.next_tick(Stamp::new(7, 11 + BOARD_TICKS), 9);
        assert!(b.levels.is_empty() && b.level(Stamp::new(8, 1), 2).is_none());
    }

    #[test]
    fn mailboxes_count_resends_once_and_are_capped() {
        let mut b = Board::new();
        b.next_tick(Stamp::new(1, 5), 10);
        b.insert_mail(&mail(4, 2, 0));
        b.insert_mail(&mail(4, 2, 0)); // the same message re-sent
        b.insert_mail(&mail(4, 3, 0));
        assert_eq!(b.mail((Stamp::new(1, 4), 0)).unwrap().len(), 2);
        for seq in 0..(MAILBOX_MAX as u32 + 10) {
            b.insert_mail(&mail(5, 1, seq));
        }
        assert_eq!(b.mail((Stamp::new(1, 5), 0)).unwrap().len(), MAILBOX_MAX);
    }
}
