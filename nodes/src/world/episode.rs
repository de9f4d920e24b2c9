//! [`Episode`]: the world being run and what the world node knows about its
//! swarm: which modules answer, whom their messages went to, the counts the
//! episode's summary reports. Everything here is pure (no DDS), so the tick's
//! bookkeeping is tested without a network.

use super::lockstep::Collected;
use super::summary::EpisodeSummary;
use crate::stamp::Stamp;
use anyhow::Result;
use telecube_msgs::protocol::{bodies_message, view_message, world_state_message};
use telecube_msgs::{ModuleView, WorldBodies, WorldState};
use telecube_world::seeds::trial_seed;
use telecube_world::{Snapshot, TaskSpec, Trial};

pub struct Episode {
    pub spec: TaskSpec,
    pub seed: u64,
    /// The node's episode number (modules start afresh when it changes) and the task's trial index.
    pub number: u32,
    pub trial_index: u32,
    pub trial: Trial,
    /// Ticks in this episode.
    pub ticks: u32,
    /// The senders of the messages each module was sent last tick (it waits for those).
    message_from: Vec<Vec<u32>>,
    /// Modules that missed last tick's deadline (others do not wait for them).
    missed: Vec<bool>,
    /// Whether each module answered the last tick it was asked (for reporting changes).
    answering: Vec<bool>,
    /// Whether the next tick may wait `wait_for_swarm` (the first tick, and after a reset).
    pub first: bool,
    missed_total: u64,
    mismatches: u64,
    messages: u64,
}

/// A module stopped or started answering.
#[derive(Debug, Clone, PartialEq)]
pub enum Liveness {
    Missed { module: u32, tick: u64 },
    Back { module: u32, tick: u64 },
}

impl std::fmt::Display for Liveness {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Liveness::Missed { module, tick } => {
                write!(f, "module {module} missed the deadline at tick {tick}: no action until it answers")
            }
            Liveness::Back { module, tick } => write!(f, "module {module} answers again at tick {tick}"),
        }
    }
}

impl Episode {
    /// Trial `trial_index` of the evaluation seeded `seed`; `ticks` 0 takes the task's.
    pub fn new(spec: TaskSpec, seed: u64, number: u32, trial_index: u32, ticks: u32) -> Result<Episode> {
        let trial = spec.trial(trial_index, trial_seed(seed, trial_index))?;
        let n = trial.world.modules.len();
        Ok(Episode {
            ticks: if ticks == 0 { spec.ticks } else { ticks },
            spec,
            seed,
            number,
            trial_index,
            trial,
            message_from: vec![Vec::new(); n],
            missed: vec![false; n],
            answering: vec![true; n],
            first: true,
            missed_total: 0,
            mismatches: 0,
            messages: 0,
        })
    }

    /// The next trial of the same task and seed, under the next episode number.
    pub fn next(&self, ticks: u32) -> Result<Episode> {
        let next = Episode::new(
            self.spec.clone(),
            self.seed,
            self.number.wrapping_add(1),
            self.trial_index + 1,
            ticks,
        )?;
        Ok(Episode { first: false, ..next })
    }

    pub fn modules(&self) -> usize {
        self.trial.world.modules.len()
    }

    pub fn stamp(&self) -> Stamp {
        Stamp::new(self.number, self.trial.world.tick)
    }

    pub fn finished(&self) -> bool {
        self.trial.world.tick >= self.ticks as u64
    }

    pub fn cost(&self) -> f64 {
        self.trial.goal.cost(&self.trial.world)
    }

    /// This tick's bodies (once for all modules) and each module's own part.
    pub fn views(&self) -> (WorldBodies, Vec<ModuleView>) {
        let world = &self.trial.world;
        let silent = (0..self.modules() as u32).filter(|&m| self.missed[m as usize]).collect();
        let seed = trial_seed(self.seed, self.trial_index);
        let bodies = bodies_message(&world.bodies(), self.number, seed, &world.physics, silent);
        let views = (0..self.modules() as u32)
            .filter_map(|id| view_message(world, id, self.number, self.message_from[id as usize].clone()))
            .collect();
        (bodies, views)
    }

    /// The world now, with its cost: what the trace, the state and the markers show.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot::with_cost(&self.trial.world, self.cost())
    }

    pub fn state_message(&self, snap: &Snapshot) -> WorldState {
        world_state_message(snap, &self.spec.name)
    }

    /// Applies a tick's collected decisions: counts gradient mismatches and
    /// missed deadlines, routes the accepted senders' messages, steps the
    /// world. Returns the modules that stopped or started answering.
    pub fn apply(&mut self, collected: Collected) -> Vec<Liveness> {
        let tick = self.trial.world.tick;
        // Module-computed gradient levels against the world's own spreading.
        for d in collected.decisions.iter().flatten() {
            if self.trial.world.gradients.get(d.id as usize) != Some(&d.level) {
                self.mismatches += 1;
            }
        }
        let mut changes = Vec::new();
        for (id, d) in collected.decisions.iter().enumerate() {
            let answered = d.is_some();
            self.missed[id] = !answered;
            self.missed_total += u64::from(!answered);
            if answered != self.answering[id] {
                self.answering[id] = answered;
                let module = id as u32;
                changes.push(if answered {
                    Liveness::Back { module, tick }
                } else {
                    Liveness::Missed { module, tick }
                });
            }
        }
        // Receivers wait for (and read) only messages from accepted senders.
        self.message_from = collected.senders_to(self.modules());
        self.messages += collected.messages();
        self.trial.world.step_decided(&collected.decisions);
        changes
    }

    /// The episode's summary line, at `ticks_per_second` after tick 0.
    pub fn summary(&self, ticks_per_second: f64) -> EpisodeSummary {
        EpisodeSummary {
            trial: self.trial_index,
            seed: self.seed,
            cost: self.cost(),
            ticks: self.ticks,
            missed: self.missed_total,
            mismatches: self.mismatches,
            messages: self.messages,
            ticks_per_second,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::lockstep::Lockstep;
    use super::*;
    use telecube_msgs::protocol::decision_message;
    use telecube_world::Decision;

    fn episode() -> Episode {
        let path = format!("{}/../params/tasks/tunnel.yaml", env!("CARGO_MANIFEST_DIR"));
        let spec = TaskSpec::from_yaml(&std::fs::read_to_string(path).unwrap()).unwrap();
        Episode::new(spec, 1, 40, 0, 5).unwrap()
    }

    /// Every module but `absent` answers "nothing" (keeping its level), module 0 messaging `to`.
    fn tick(e: &mut Episode, absent: &[u32], to: Vec<u32>) -> Vec<Liveness> {
        let stamp = e.stamp();
        let mut l = Lockstep::new(stamp, e.modules());
        for id in (0..e.modules() as u32).filter(|m| !absent.contains(m)) {
            let d = Decision {
                tick: stamp.tick,
                id,
                registers: vec![0.0; e.trial.world.physics.registers],
                level: e.trial.world.gradients[id as usize],
                ..Default::default()
            };
            l.offer(&decision_message(&d, stamp.episode, if id == 0 { to.clone() } else { vec![] }));
        }
        e.apply(l.finish())
    }

    #[test]
    fn missed_modules_are_reported_once_silenced_and_counted() {
        let mut e = episode();
        assert!(tick(&mut e, &[], vec![]).is_empty());
        assert_eq!(tick(&mut e, &[3], vec![]), vec![Liveness::Missed { module: 3, tick: 1 }]);
        assert!(tick(&mut e, &[3], vec![]).is_empty(), "said once");
        let (bodies, _) = e.views();
        assert_eq!(bodies.silent, vec![3], "the others do not wait for it");
        assert_eq!(tick(&mut e, &[], vec![]), vec![Liveness::Back { module: 3, tick: 3 }]);
        let s = e.summary(10.0);
        assert_eq!((s.missed, s.mismatches, s.ticks), (2, 0, 5));
        assert_eq!(e.trial.world.tick, 4);
        assert!(!e.finished());
        tick(&mut e, &[], vec![]);
        assert!(e.finished());
    }

    #[test]
    fn receivers_are_told_the_accepted_senders() {
        let mut e = episode();
        tick(&mut e, &[], vec![1, 3]);
        let (_, views) = e.views();
        assert_eq!(views[1].message_from, vec![0]);
        assert_eq!(views[3].message_from, vec![0]);
        assert!(views[2].message_from.is_empty());
        assert_eq!(e.summary(0.0).messages, 2);
        tick(&mut e, &[0], vec![1]);
        let (_, views) = e.views();
        assert!(views[1].message_from.is_empty(), "a late sender's messages are dropped");
    }
}
