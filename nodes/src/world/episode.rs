//! [`Episode`]: the world being run and what the world node knows about its
//! swarm: which modules answer, whom their messages went to, the counts the
//! episode's summary reports. Everything here is pure (no DDS), so the tick's
//! bookkeeping is tested without a network.

use super::lockstep::Collected;
use super::summary::EpisodeSummary;
use crate::stamp::Stamp;
use anyhow::Result;
use telecube_msgs::protocol::{bodies_message, view_message, world_state_message};
use telecube_msgs::{WorldBodies, WorldState};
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
    /// Ticks each module has missed in a row (0: it answered the last one);
    /// a module that answered the tick before late counts 1 again.
    missed_run: Vec<u32>,
    /// Whether each module answered the last tick it was asked (for reporting changes).
    answering: Vec<bool>,
    /// Whether the next tick may wait `wait_for_swarm` (the first tick, and after a reset).
    pub first: bool,
    missed_total: u64,
    mismatches: u64,
    messages: u64,
}

/// Ticks in a row a module must miss before the world waits for it briefly only.
pub const SILENT_AFTER: u32 = 2;

/// Modules that stopped or started answering at a tick (one line each way,
/// however many modules: a swarm process that dies is one line, not 100).
#[derive(Debug, Clone, PartialEq)]
pub enum Liveness {
    Missed { modules: Vec<u32>, tick: u64 },
    Back { modules: Vec<u32>, tick: u64 },
}

/// Module ids as ranges: `[0, 1, 2, 5, 7, 8]` -> `0-2, 5, 7-8`.
pub fn module_ranges(ids: &[u32]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < ids.len() {
        let mut j = i;
        while j + 1 < ids.len() && ids[j + 1] == ids[j] + 1 {
            j += 1;
        }
        out.push(if i == j { ids[i].to_string() } else { format!("{}-{}", ids[i], ids[j]) });
        i = j + 1;
    }
    out.join(", ")
}

/// `module 5` or `modules 5-8` (`n of m` when many).
fn name_modules(ids: &[u32]) -> String {
    match ids {
        [one] => format!("module {one}"),
        _ => format!("modules {}", module_ranges(ids)),
    }
}

impl std::fmt::Display for Liveness {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Liveness::Missed { modules, tick } => {
                let they = if modules.len() == 1 { "it answers" } else { "they answer" };
                write!(
                    f,
                    "{} missed the deadline at tick {tick}: no action until {they}",
                    name_modules(modules)
                )
            }
            Liveness::Back { modules, tick } => {
                write!(f, "{} answers again at tick {tick}", name_modules(modules))
            }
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
            missed_run: vec![0; n],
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
        // Who was silent stays so across episodes of the same task (no
        // full deadlines again for modules nobody runs).
        let missed_run = if self.missed_run.len() == next.missed_run.len() {
            self.missed_run.clone()
        } else {
            next.missed_run.clone()
        };
        Ok(Episode { first: false, missed_run, ..next })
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

    /// Each term of the cost, weighted, as the task file orders them.
    pub fn cost_terms(&self) -> Vec<(String, f64)> {
        self.trial.goal.breakdown(&self.trial.world)
    }

    /// This tick's bodies with each module's own part, once for all modules.
    /// Modules silent for [`SILENT_AFTER`] ticks in a row (not one late
    /// answer since): the world waits for them briefly only (its
    /// collection), so a partial swarm keeps its rate. A module that misses
    /// once (a hiccup) still gets the full deadline, and one that answers
    /// again, even late, is waited for in full from the next tick.
    pub fn silent(&self) -> Vec<bool> {
        self.missed_run.iter().map(|&n| n >= SILENT_AFTER).collect()
    }

    pub fn views(&self) -> WorldBodies {
        let world = &self.trial.world;
        let silent = (0..self.modules() as u32).filter(|&m| self.missed[m as usize]).collect();
        let seed = trial_seed(self.seed, self.trial_index);
        let mut bodies = bodies_message(&world.bodies(), self.number, seed, &world.physics, silent);
        bodies.views = (0..self.modules() as u32)
            .filter_map(|id| view_message(world, id, self.number, self.message_from[id as usize].clone()))
            .collect();
        bodies
    }

    /// The world now, with its cost: what the trace, the state and the markers show.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot::with_goal(&self.trial.world, &self.trial.goal)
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
        let (mut missed, mut back) = (Vec::new(), Vec::new());
        for (id, d) in collected.decisions.iter().enumerate() {
            let answered = d.is_some();
            self.missed[id] = !answered;
            self.missed_run[id] = match (answered, collected.late.get(id) == Some(&true)) {
                (true, _) => 0,
                (false, true) => 1,
                (false, false) => self.missed_run[id].saturating_add(1),
            };
            self.missed_total += u64::from(!answered);
            if answered != self.answering[id] {
                self.answering[id] = answered;
                if answered { &mut back } else { &mut missed }.push(id as u32);
            }
        }
        let mut changes = Vec::new();
        if !missed.is_empty() {
            changes.push(Liveness::Missed { modules: missed, tick });
        }
        if !back.is_empty() {
            changes.push(Liveness::Back { modules: back, tick });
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
        assert_eq!(tick(&mut e, &[3], vec![]), vec![Liveness::Missed { modules: vec![3], tick: 1 }]);
        assert!(!e.silent()[3], "one miss: the next tick waits for it in full");
        assert!(tick(&mut e, &[3], vec![]).is_empty(), "said once");
        assert!(e.silent()[3] && !e.silent()[2], "two in a row: waited for briefly");
        let bodies = e.views();
        assert_eq!(bodies.silent, vec![3], "the others do not wait for it");
        assert_eq!(tick(&mut e, &[], vec![]), vec![Liveness::Back { modules: vec![3], tick: 3 }]);
        assert_eq!(module_ranges(&[0, 1, 2, 5, 7, 8]), "0-2, 5, 7-8");
        assert_eq!(module_ranges(&[]), "");
        let s = e.summary(10.0);
        assert_eq!((s.missed, s.mismatches, s.ticks), (2, 0, 5));
        assert_eq!(e.trial.world.tick, 4);
        assert!(!e.finished());
        tick(&mut e, &[], vec![]);
        assert!(e.finished());
        let many = tick(&mut e, &[1, 2, 3, 5], vec![]);
        assert_eq!(
            many,
            vec![Liveness::Missed { modules: vec![1, 2, 3, 5], tick: 5 }],
            "one line for them all"
        );
        assert_eq!(
            many[0].to_string(),
            "modules 1-3, 5 missed the deadline at tick 5: no action until they answer"
        );
    }

    #[test]
    fn receivers_are_told_the_accepted_senders() {
        let mut e = episode();
        tick(&mut e, &[], vec![1, 3]);
        let views = e.views().views;
        assert_eq!(views[1].message_from, vec![0]);
        assert_eq!(views[3].message_from, vec![0]);
        assert!(views[2].message_from.is_empty());
        assert_eq!(e.summary(0.0).messages, 2);
        tick(&mut e, &[0], vec![1]);
        let views = e.views().views;
        assert!(views[1].message_from.is_empty(), "a late sender's messages are dropped");
    }
}
