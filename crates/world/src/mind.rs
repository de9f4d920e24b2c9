//! A module's mind, run away from the world: what it keeps between ticks
//! ([`ModuleMind`]: registers, random stream, inbox, gradient level), what it
//! answers ([`Decision`]) and the messages it sends ([`Envelope`]).
//!
//! The world owns the physical state (cells, arms, latches, objects) and
//! arbitrates ([`World::step_decided`](crate::World::step_decided)); a mind
//! decides on its process's [`Levelled`] start through the same
//! [`Controller`] and [`Sensed`](crate::Sensed) view the in-process world runs
//! ([`World::step`](crate::World::step)), and moves its level on by the same
//! rule ([`Sensed::level_after`](crate::Sensed::level_after)). Neighbour messages and levels do not pass through
//! the world: however they travel, with everything delivered the result is
//! exactly the in-process tick (tested below for every task). docs/TICK.md
//! tells the tick protocol over DDS.

use crate::controller::{Controller, Intent, Message, ModuleState, Physics};
use crate::lattice::Cell;
use crate::seeds::module_rng;
use crate::start::Levelled;
use telecube_program::{Dir, Interpreter, Runnable};

/// A module's answer for one tick.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Decision {
    pub tick: u64,
    pub id: u32,
    pub arms: u8,
    pub latches: u8,
    /// The slide it made, and the object pushed ahead.
    pub moved: Option<(Dir, Option<u32>)>,
    /// Latches before the slide (restored if the world refuses it).
    pub latches_before: u8,
    /// Gradient emissions: [positive, negative].
    pub emit: [bool; 2],
    /// The program ran out of evaluation budget.
    pub exhausted: bool,
    /// Registers after the tick.
    pub registers: Vec<f64>,
    /// The gradient level it started the tick with.
    pub level: [f64; 2],
}

/// What a module keeps between ticks.
#[derive(Clone, Debug)]
pub struct ModuleMind {
    pub id: u32,
    physics: Physics,
    state: ModuleState,
    registers: Vec<f64>,
    /// `inbox[face * message_types + kind]`: what arrived from the last tick.
    inbox: Vec<f64>,
    /// Level at the start of the current tick, and last tick's emissions.
    level: [f64; 2],
    emitted: [bool; 2],
    intent: Intent,
}

/// The level module `id` in `cell` starts this tick with, `previous` holding
/// last tick's levels and `emitted` whether it emitted then: 1.0 where it
/// emitted, else the strongest of its neighbours' levels less the decay (never
/// below 0; 0 at tick 0). What its own mind computes, and what another process
/// computes for it to sense it without waiting for its level.
pub fn relayed_level(
    previous: &Levelled,
    id: u32,
    cell: Cell,
    emitted: [bool; 2],
    physics: &Physics,
) -> [f64; 2] {
    if previous.start().tick == 0 {
        return [0.0; 2];
    }
    previous.sensed().level_after(id, cell, emitted, physics)
}

/// A message as it travels: its sender and its place in the sender's sends of the tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Envelope {
    pub from: u32,
    pub seq: u32,
    pub message: Message,
}

impl ModuleMind {
    /// A fresh module of a run seeded `seed` (zeroed memory, its own random stream).
    pub fn new(id: u32, physics: Physics, seed: u64) -> ModuleMind {
        ModuleMind {
            id,
            physics,
            state: ModuleState { cell: [0; 3], arms: 0, latches: 0, rng: module_rng(seed, id) },
            registers: vec![0.0; physics.registers],
            inbox: vec![0.0; 6 * physics.message_types],
            level: [0.0; 2],
            emitted: [false; 2],
            intent: Intent::default(),
        }
    }

    pub fn registers(&self) -> &[f64] {
        &self.registers
    }

    /// Forgets last tick's emissions: for a module that skipped ticks (it was
    /// late, or has just rejoined), what it emitted then no longer counts.
    pub fn forget_emissions(&mut self) {
        self.emitted = [false; 2];
    }

    /// Moves the gradient on to the start of this tick ([`relayed_level`]):
    /// `previous` holds last tick's levels on this tick's start, `cell` is
    /// where the module starts it. Call once per tick, before
    /// [`ModuleMind::decide`].
    pub fn advance_level(&mut self, previous: &Levelled, cell: Cell) -> [f64; 2] {
        self.level = relayed_level(previous, self.id, cell, self.emitted, &self.physics);
        self.level
    }

    /// Takes `level` as its level of this tick: what [`ModuleMind::advance_level`]
    /// computes, worked out by its process for all its modules at once with
    /// the same rule ([`relayed_level`], with [`ModuleMind::emitted`]). Call
    /// once per tick, before [`ModuleMind::decide`].
    pub fn adopt_level(&mut self, level: [f64; 2]) {
        self.level = level;
    }

    /// Whether it emitted last tick (what, with last tick's levels, decides
    /// its level now: [`relayed_level`]).
    pub fn emitted(&self) -> [bool; 2] {
        self.emitted
    }

    /// Runs `program` (compiled where it can be: the same results) for one tick on the process's shared start, `now`
    /// holding this tick's levels; the module starts the tick in `cell` with
    /// `arms` and `latches` and reads `arrived`, the messages sent to it last
    /// tick. Returns the decision for the world and the messages to send.
    pub fn decide(
        &mut self,
        now: &Levelled,
        (cell, arms, latches): (Cell, u8, u8),
        arrived: &mut [Envelope],
        program: &Runnable,
        interp: &mut Interpreter,
    ) -> (Decision, Vec<Envelope>) {
        let tick = now.start().tick;
        // Senders in id order, each in its own order: the in-process delivery order.
        arrived.sort_by_key(|e| (e.from, e.seq));
        let t = self.physics.message_types;
        self.inbox.fill(0.0);
        for e in arrived.iter() {
            let (face, kind) = (e.message.face as usize, e.message.kind as usize);
            if face < 6 && kind < t {
                self.inbox[face * t + kind] = e.message.value;
            }
        }
        self.state.cell = cell;
        self.state.arms = arms;
        self.state.latches = latches;
        self.intent.clear();
        let exhausted = {
            let view = now.sensed();
            let mut ctx = Controller::new(
                &view,
                self.id,
                &self.physics,
                &mut self.state,
                &mut self.registers,
                &self.inbox,
                &mut self.intent,
            );
            program.run(&mut ctx, interp)
        };
        self.emitted = self.intent.emit;
        let decision = Decision {
            tick,
            id: self.id,
            arms: self.state.arms,
            latches: self.state.latches,
            moved: self.intent.moved_dir.map(|d| (d, self.intent.pushed)),
            latches_before: self.intent.latches_before,
            emit: self.intent.emit,
            exhausted,
            registers: self.registers.clone(),
            level: self.level,
        };
        let sent = self
            .intent
            .messages
            .iter()
            .enumerate()
            .map(|(seq, m)| Envelope { from: self.id, seq: seq as u32, message: *m })
            .collect();
        (decision, sent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::TaskSpec;
    use std::collections::HashMap;
    use telecube_program::{PrimitiveSet, Program};

    fn root(path: &str) -> String {
        std::fs::read_to_string(format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
    }

    /// Steps one world in-process and a twin through a swarm process's shared
    /// start, minds and decisions, routing messages and levels between minds
    /// as a transport would, and requires identical worlds after every tick.
    fn lockstep(task: &str, program: &Program, seed: u64, ticks: u32) -> u32 {
        let spec = TaskSpec::from_yaml(task).unwrap();
        let trial = spec.trial(0, seed).unwrap();
        let (mut world, mut twin) = (trial.world.clone(), trial.world);
        let n = twin.modules.len();
        let mut minds: Vec<ModuleMind> =
            (0..n as u32).map(|id| ModuleMind::new(id, twin.physics, seed)).collect();
        let mut interp = Interpreter::new(telecube_program::DEFAULT_BUDGET);
        // The minds run it compiled (where it can be), the world by the tree walk.
        let runnable = Runnable::new(program.clone(), telecube_program::DEFAULT_BUDGET);
        let mut levels: Vec<Option<[f64; 2]>> = Vec::new();
        let mut mail: HashMap<u32, Vec<Envelope>> = HashMap::new();
        let mut moves = 0;
        for _ in 0..ticks {
            let start = std::sync::Arc::new(crate::SharedStart::new(&twin.bodies(), twin.physics));
            let previous = Levelled::new(start.clone(), &levels);
            let now: Vec<_> = (0..n)
                .map(|id| {
                    // What another process computes for this module, from what it published.
                    let cell = twin.modules[id].cell;
                    let relayed =
                        relayed_level(&previous, id as u32, cell, minds[id].emitted(), &twin.physics);
                    let level = minds[id].advance_level(&previous, cell);
                    assert_eq!(relayed, level);
                    assert_eq!(level, twin.gradients[id], "module {id}'s level at tick {}", twin.tick);
                    Some(level)
                })
                .collect();
            let current = Levelled::new(start, &now);
            let mut next_mail: HashMap<u32, Vec<Envelope>> = HashMap::new();
            let mut decisions = Vec::new();
            for (id, mind) in minds.iter_mut().enumerate() {
                let m = &twin.modules[id];
                let mut arrived = mail.remove(&(id as u32)).unwrap_or_default();
                let (d, sent) =
                    mind.decide(&current, (m.cell, m.arms, m.latches), &mut arrived, &runnable, &mut interp);
                for e in sent {
                    next_mail.entry(e.message.to).or_default().push(e);
                }
                decisions.push(Some(d));
            }
            levels = now;
            mail = next_mail;
            moves += world.step(program, &mut interp).moves;
            twin.step_decided(&decisions);
            assert_eq!(crate::Snapshot::of(&world), crate::Snapshot::of(&twin), "tick {}", world.tick);
            for (id, mind) in minds.iter().enumerate() {
                assert_eq!(mind.registers(), world.registers_of(id as u32));
            }
        }
        moves
    }

    #[test]
    fn reference_programs_run_identically_through_the_shared_start() {
        for (task, program, set) in [
            ("params/tasks/tunnel.yaml", "params/programs/tunnel-gradient.sexp", "tunnel-gradient"),
            ("params/tasks/tunnel.yaml", "params/programs/tunnel-nocomm.sexp", "tunnel-nocomm"),
            ("params/tasks/tunnel.yaml", "params/programs/tunnel-messaging.sexp", "tunnel-messaging"),
            ("params/tasks/filter.yaml", "params/programs/paper-filter.sexp", "membrane-shouldpass"),
            ("params/tasks/sort.yaml", "params/programs/sort-push.sexp", "sort"),
            ("params/tasks/tunnel.yaml", "params/programs/counter.sexp", "all"),
        ] {
            let set = PrimitiveSet::from_yaml(&root(&format!("params/primitives/{set}.yaml"))).unwrap();
            let program = telecube_program::parse(&root(program), &set, Default::default()).unwrap();
            for seed in [1, 7] {
                let moves = lockstep(&root(task), &program, seed, 60);
                assert!(
                    moves > 0 || set.name == "all",
                    "{task} seed {seed}: nothing moved, the test proves little"
                );
            }
        }
    }

    /// A dense block: modules past the pairwise search, gradients answered by fields.
    #[test]
    fn a_dense_block_runs_identically_through_the_shared_start() {
        let task = "name: block\nticks: 20\ntrials: 1\n\
            physics: { registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1, gradient_range: 5 }\n\
            scene: {size: [24, 12, 10], bodies: [{block: {at: [0, 0, 0], size: [8, 8, 8]}}], objects: [{start: {in_wall: {axis: y}}}]}\ncost: [{term: module_distance_to_object}]\n";
        for (program, set) in
            [("tunnel-gradient", "tunnel-gradient"), ("tunnel-messaging", "tunnel-messaging")]
        {
            let set = PrimitiveSet::from_yaml(&root(&format!("params/primitives/{set}.yaml"))).unwrap();
            let text = root(&format!("params/programs/{program}.sexp"));
            let program = telecube_program::parse(&text, &set, Default::default()).unwrap();
            assert!(lockstep(task, &program, 3, 12) > 0, "nothing moved");
        }
    }

    #[test]
    fn random_programs_run_identically_through_the_shared_start() {
        use rand::SeedableRng;
        let set = PrimitiveSet::from_yaml(&root("params/primitives/all.yaml")).unwrap();
        let generator = telecube_program::Generator::new(&set);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        for (i, task) in ["params/tasks/tunnel.yaml", "params/tasks/filter.yaml", "params/tasks/sort.yaml"]
            .iter()
            .cycle()
            .take(30)
            .enumerate()
        {
            let method =
                if i % 2 == 0 { telecube_program::Method::Grow } else { telecube_program::Method::Full };
            let program = generator.tree(&mut rng, 5, method);
            lockstep(&root(task), &program, i as u64, 25);
        }
    }

    #[test]
    fn illegal_and_missing_decisions_change_nothing_but_time() {
        let spec = TaskSpec::from_yaml(&root("params/tasks/tunnel.yaml")).unwrap();
        let mut world = spec.trial(0, 3).unwrap().world;
        let before = crate::Snapshot::of(&world);
        // Module 0 sits in the corner: sliding -X leaves the world; module 4 is
        // surrounded; a decision for another tick counts as missing.
        let bad = |id, dir| Decision { tick: 0, id, moved: Some((dir, None)), ..Decision::default() };
        let mut stale = bad(1, Dir::PX);
        stale.tick = 9;
        world.step_decided(&[Some(bad(0, Dir::NX)), Some(stale), None, None, Some(bad(4, Dir::PX))]);
        let after = crate::Snapshot::of(&world);
        assert_eq!(after.tick, 1);
        assert_eq!(
            before.modules.iter().map(|m| m.cell).collect::<Vec<_>>(),
            after.modules.iter().map(|m| m.cell).collect::<Vec<_>>()
        );
    }
}
