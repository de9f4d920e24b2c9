//! The world and its synchronous tick, in one file: decided here
//! ([`World::step`]) or by minds elsewhere ([`World::step_decided`]), then the
//! same phases.
//!
//! A tick: (1) every module, in id order, runs its program against the world as
//! it was at the start of the tick (the [`Sensed`] view both paths use),
//! producing an [`Intent`]; (2) moves are arbitrated: two claims on one cell
//! refuse both; (3) granted moves and pushes apply; (4) latches with nothing in
//! front of them open; (5) messages sent this tick become next tick's inboxes;
//! (6) gradients spread one hop and decay ([`Sensed::level_after`], the rule a mind
//! uses); (7) gravity moves every unsupported object one cell down.
//! docs/MODEL.md states each rule; docs/TICK.md the tick over DDS.

use crate::controller::{Controller, Intent, ModuleState, Physics};
use crate::lattice::{step, Cell, Lattice, Object, Occupant};
use crate::mind::Decision;
use crate::sensing::{SenseCache, Sensed};
use crate::start::Bodies;
use telecube_program::{Compiled, Dir, Interpreter, ModuleContext, Program};

pub use crate::seeds::module_rng;

/// The whole simulated swarm.
#[derive(Clone, Debug)]
pub struct World {
    pub physics: Physics,
    pub lattice: Lattice,
    pub modules: Vec<ModuleState>,
    pub objects: Vec<Object>,
    /// `registers[id * physics.registers ..][..physics.registers]`.
    pub registers: Vec<f64>,
    /// Messages received last tick, `inbox[(id * 6 + face) * message_types + kind]`
    /// (written by deliveries only: `delivered` lists what it holds). Empty
    /// until the first message: a swarm that never sends holds no inboxes.
    pub(crate) inbox: Vec<f64>,
    /// Gradient levels at the start of the tick: [positive, negative] per module.
    pub gradients: Vec<[f64; 2]>,
    pub tick: u64,
    pub(crate) intents: Vec<Intent>,
    /// The entries of `inbox` the last delivery wrote (the rest are 0): the
    /// next clears only those, not six faces of every module, and needs no
    /// second inbox (every module has read this one by then).
    delivered: Vec<usize>,
    next_gradients: Vec<[f64; 2]>,
    /// Every module's cell by id, refreshed for each [`Sensed`] view that asks
    /// for them (the modules themselves are being decided for while the view
    /// is asked); empty for a large sparse swarm.
    cells: Vec<Cell>,
    /// Embedded objects and every object's value, for the views.
    embedded: Vec<(Cell, u32)>,
    object_values: Vec<(u32, f64)>,
    /// What the views build on demand, for one view at a time: the start of
    /// the tick (HandleGradient, NormalizeDensity), then after the moves (the
    /// spread). One, so a dense swarm holds one set of fields.
    cache: SenseCache,
    /// Reused each tick by the arbitration.
    claims: Vec<u64>,
    refused: Vec<bool>,
    falling: Vec<u32>,
}

/// Everything the next tick depends on, copied (the lattice follows from the
/// modules and objects; the rest of a [`World`] is scratch or derived).
///
/// A tick is a pure function of this state: no rule reads the tick count, and
/// randomness lives in each module's stream, which is part of it. So a tick
/// that leaves it unchanged bit for bit ([`World::rests_as`]) is followed by
/// identical ticks for ever, and a run may stop simulating: the world "rests".
#[derive(Clone, Debug, Default)]
pub struct RestState {
    modules: Vec<ModuleState>,
    objects: Vec<Object>,
    registers: Vec<u64>,
    inbox: Vec<u64>,
    gradients: Vec<[u64; 2]>,
}

/// What happened in one tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TickReport {
    pub moves: u32,
    /// Moves refused because two bodies claimed one cell.
    pub conflicts: u32,
    /// Modules whose program ran out of evaluation budget.
    pub exhausted: u32,
    /// Objects that fell one cell.
    pub falls: u32,
}

/// Why a world could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    #[error("cell {0:?} is outside the world or already occupied")]
    Occupied(Cell),
    #[error("physics needs 1 to 256 registers, 1 to 255 message types, a sensor range of 1 to 8, a gradient range of 1 to 64 and a finite gradient_decay of at least 0")]
    BadPhysics,
    #[error(
        "world size must be 1 to 65536 cells in every dimension and at most 2^24 cells in all, got {0:?}"
    )]
    BadSize([i32; 3]),
}

pub use crate::limits::{MAX_CELLS, MAX_SIDE};

/// Objects embedded in walls, as (wall cell, object id): what views and bodies hold.
fn embedded_objects(objects: &[Object]) -> impl Iterator<Item = (Cell, u32)> + '_ {
    (objects.iter().enumerate()).filter(|(_, o)| o.embedded).map(|(i, o)| (o.cell, i as u32))
}

/// Every object's value, as (object id, value).
fn values_by_id(objects: &[Object]) -> impl Iterator<Item = (u32, f64)> + '_ {
    objects.iter().enumerate().map(|(i, o)| (i as u32, o.value))
}

impl World {
    /// An empty world of `size` cells.
    pub fn new(size: [i32; 3], physics: Physics) -> Result<World, WorldError> {
        let cells = size.iter().try_fold(1i64, |acc, &s| {
            if !(1..=MAX_SIDE).contains(&s) {
                None
            } else {
                acc.checked_mul(s as i64)
            }
        });
        if cells.is_none_or(|c| c > MAX_CELLS) {
            return Err(WorldError::BadSize(size));
        }
        if !physics.is_valid() {
            return Err(WorldError::BadPhysics);
        }
        Ok(World {
            physics,
            lattice: Lattice::new(size),
            modules: Vec::new(),
            objects: Vec::new(),
            registers: Vec::new(),
            inbox: Vec::new(),
            gradients: Vec::new(),
            tick: 0,
            intents: Vec::new(),
            delivered: Vec::new(),
            next_gradients: Vec::new(),
            cells: Vec::new(),
            embedded: Vec::new(),
            object_values: Vec::new(),
            cache: SenseCache::default(),
            claims: Vec::new(),
            refused: Vec::new(),
            falling: Vec::new(),
        })
    }

    /// Fills a cell with wall.
    pub fn add_wall(&mut self, c: Cell) -> Result<(), WorldError> {
        if self.lattice.get(c) != Occupant::Empty {
            return Err(WorldError::Occupied(c));
        }
        self.lattice.set(c, Occupant::Wall);
        Ok(())
    }

    /// Room for `more` modules beyond those there are, exactly (a swarm of a
    /// million otherwise holds up to twice the room it needs, in each array).
    pub fn reserve_modules(&mut self, more: usize) {
        self.modules.reserve_exact(more);
        self.registers.reserve_exact(more * self.physics.registers);
        self.gradients.reserve_exact(more);
        self.next_gradients.reserve_exact(more);
        self.intents.reserve_exact(more);
    }

    /// Adds a module with all arms retracted, no latches, zeroed memory; returns its id.
    pub fn add_module(&mut self, c: Cell, seed: u64) -> Result<u32, WorldError> {
        if self.lattice.get(c) != Occupant::Empty {
            return Err(WorldError::Occupied(c));
        }
        let id = self.modules.len() as u32;
        self.lattice.set(c, Occupant::Module(id));
        self.modules.push(ModuleState { cell: c, arms: 0, latches: 0, rng: module_rng(seed, id) });
        self.registers.extend(std::iter::repeat_n(0.0, self.physics.registers));
        if !self.inbox.is_empty() {
            self.inbox.extend(std::iter::repeat_n(0.0, 6 * self.physics.message_types));
        }
        self.gradients.push([0.0; 2]);
        self.next_gradients.push([0.0; 2]);
        self.intents.push(Intent::default());
        Ok(id)
    }

    /// Adds an object; an embedded one must sit in a wall cell, a free one in an empty cell.
    pub fn add_object(&mut self, c: Cell, value: f64, embedded: bool) -> Result<u32, WorldError> {
        let id = self.objects.len() as u32;
        match (embedded, self.lattice.get(c)) {
            (true, Occupant::Wall) => {}
            (false, Occupant::Empty) => self.lattice.set(c, Occupant::Object(id)),
            _ => return Err(WorldError::Occupied(c)),
        }
        self.objects.push(Object { cell: c, value, embedded });
        Ok(id)
    }

    pub fn registers_of(&self, id: u32) -> &[f64] {
        let r = self.physics.registers;
        &self.registers[id as usize * r..][..r]
    }

    /// Copies the state the next tick depends on into `into` (its buffers are reused).
    pub fn capture(&self, into: &mut RestState) {
        fn bits(into: &mut Vec<u64>, from: &[f64]) {
            into.clear();
            into.extend(from.iter().map(|v| v.to_bits()));
        }
        into.modules.clone_from(&self.modules);
        into.objects.clone_from(&self.objects);
        bits(&mut into.registers, &self.registers);
        bits(&mut into.inbox, &self.inbox);
        into.gradients.clear();
        into.gradients.extend(self.gradients.iter().map(|g| g.map(f64::to_bits)));
    }

    /// Whether this world is, bit for bit, in the state `before` captured
    /// (values compared by their bits: 0.0 and -0.0 differ, a NaN equals itself).
    pub fn rests_as(&self, before: &RestState) -> bool {
        let same_values =
            |a: &[u64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| *x == y.to_bits());
        let same_modules = before.modules.len() == self.modules.len()
            && before.modules.iter().zip(&self.modules).all(|(a, b)| {
                a.cell == b.cell && a.arms == b.arms && a.latches == b.latches && a.rng == b.rng
            });
        let same_objects = before.objects.len() == self.objects.len()
            && before.objects.iter().zip(&self.objects).all(|(a, b)| {
                a.cell == b.cell && a.embedded == b.embedded && a.value.to_bits() == b.value.to_bits()
            });
        same_modules
            && same_objects
            && same_values(&before.registers, &self.registers)
            && same_values(&before.inbox, &self.inbox)
            && before.gradients.len() == self.gradients.len()
            && before.gradients.iter().zip(&self.gradients).all(|(a, b)| *a == b.map(f64::to_bits))
    }

    /// Runs one tick with every module executing `program`.
    pub fn step(&mut self, program: &Program, interp: &mut Interpreter) -> TickReport {
        self.step_inner(program, interp, None)
    }

    /// Like [`World::step`], and marks in `visited` every program node any module evaluated.
    pub fn step_covered(
        &mut self,
        program: &Program,
        interp: &mut Interpreter,
        visited: &mut Vec<bool>,
    ) -> TickReport {
        self.step_inner(program, interp, Some(visited))
    }

    /// Like [`World::step`], with the program compiled
    /// ([`Compiled::within`]: the same tick, faster; the budget cannot stop it).
    pub fn step_compiled(&mut self, program: &Compiled) -> TickReport {
        let mut report = TickReport::default();
        self.decide(&mut report, |ctx| {
            program.run(ctx);
            false
        });
        self.finish_tick(&mut report);
        report
    }

    fn step_inner(
        &mut self,
        program: &Program,
        interp: &mut Interpreter,
        mut visited: Option<&mut Vec<bool>>,
    ) -> TickReport {
        let mut report = TickReport::default();
        self.decide(&mut report, |ctx| match visited.as_deref_mut() {
            Some(v) => interp.run_covered(program, ctx, v).exhausted,
            None => interp.run(program, ctx).exhausted,
        });
        self.finish_tick(&mut report);
        report
    }

    /// Phases 2 to 7, once every module's intent is in.
    pub(crate) fn finish_tick(&mut self, report: &mut TickReport) {
        self.arbitrate_and_move(report);
        self.release_open_latches();
        self.deliver_messages();
        self.spread_gradients();
        report.falls = self.apply_gravity();
        self.tick += 1;
    }

    /// Refreshes the objects the views borrow, once a tick (moves and gravity
    /// change neither the embedded objects nor any value).
    fn refresh_objects(&mut self) {
        let World { objects, embedded, object_values, .. } = self;
        embedded.clear();
        embedded.extend(embedded_objects(objects));
        object_values.clear();
        object_values.extend(values_by_id(objects));
    }

    /// Refreshes the module cells the views borrow: at the start of a tick and
    /// after its moves. A large sparse swarm finds its modules in the lattice:
    /// no copy of a million cells a tick.
    fn refresh_cells(&mut self) {
        self.cells.clear();
        if Sensed::needs_cells(self.lattice.size(), self.modules.len(), &self.physics) {
            self.cells.extend(self.modules.iter().map(|m| m.cell));
        }
    }

    /// The world as modules sense it, with `levels` (after [`World::refresh_cells`]
    /// and [`World::refresh_objects`]).
    fn sensed<'a>(&'a self, levels: &'a [[f64; 2]], cache: &'a SenseCache) -> Sensed<'a> {
        Sensed::new(
            &self.lattice,
            &self.cells,
            self.modules.len(),
            levels,
            &self.embedded,
            &self.object_values,
            &self.physics,
            cache,
        )
    }

    /// Phase 1: every module evaluates against the start-of-tick world;
    /// `run` runs the program for one module and says whether its budget ran out.
    fn decide(
        &mut self,
        report: &mut TickReport,
        mut run: impl FnMut(&mut Controller<'_, Sensed<'_>>) -> bool,
    ) {
        self.refresh_cells();
        self.refresh_objects();
        self.cache.clear();
        let World {
            physics,
            lattice,
            modules,
            registers,
            inbox,
            gradients,
            intents,
            cells,
            embedded,
            object_values,
            cache,
            ..
        } = self;
        let n = modules.len();
        let start = Sensed::new(lattice, cells, n, gradients, embedded, object_values, physics, cache);
        let r = physics.registers;
        let inbox_len = 6 * physics.message_types;
        for (id, ((state, intent), registers)) in
            modules.iter_mut().zip(intents.iter_mut()).zip(registers.chunks_mut(r)).enumerate()
        {
            intent.clear();
            let inbox = inbox.get(id * inbox_len..(id + 1) * inbox_len).unwrap_or_default();
            let mut ctx = Controller::new(&start, id as u32, physics, state, registers, inbox, intent);
            if run(&mut ctx) {
                report.exhausted += 1;
            }
        }
    }

    /// Every body of the world now: what the world node sends a swarm once per tick.
    pub fn bodies(&self) -> Bodies {
        let mut bodies = Bodies {
            tick: self.tick,
            size: self.lattice.size(),
            cells: self.lattice.cells().filter(|(_, o)| *o != Occupant::Empty).collect(),
            embedded: embedded_objects(&self.objects).collect(),
            object_values: values_by_id(&self.objects).collect(),
        };
        bodies.sort();
        bodies
    }

    /// Phase 1 decided elsewhere: `decisions[id]` for module `id`, `None`
    /// (missed, or for another tick) meaning no action. A decision the rules do
    /// not allow (a slide into an occupied cell, say) loses its slide; the rest
    /// become the intents phases 2 to 7 apply, as [`World::step`]'s do.
    pub fn step_decided(&mut self, decisions: &[Option<Decision>]) -> TickReport {
        let mut report = TickReport::default();
        self.refresh_cells();
        self.refresh_objects();
        self.cache.clear();
        for id in 0..self.modules.len() {
            self.intents[id].clear();
            let Some(d) = decisions.get(id).and_then(|d| d.as_ref()).filter(|d| d.tick == self.tick) else {
                continue;
            };
            report.exhausted += u32::from(d.exhausted);
            let (state, intent) = self.checked_intent(id, d);
            let r = self.physics.registers;
            if d.registers.len() == r {
                self.registers[id * r..][..r].copy_from_slice(&d.registers);
            }
            self.modules[id] = state;
            self.intents[id] = intent;
        }
        self.finish_tick(&mut report);
        report
    }

    /// Module `id`'s state and intent after decision `d`: its arms and latches,
    /// and its slide if the rules allow it: replayed against the start-of-tick
    /// world with the rule the module applied, so an honest decision always passes.
    fn checked_intent(&mut self, id: usize, d: &Decision) -> (ModuleState, Intent) {
        let mut state = self.modules[id].clone();
        state.arms = d.arms & 0x3f;
        state.latches = d.latches & 0x3f;
        let mut intent = std::mem::take(&mut self.intents[id]);
        intent.emit = d.emit;
        let Some((dir, pushed)) = d.moved else { return (state, intent) };
        state.latches = d.latches_before & 0x3f;
        let start = self.sensed(&self.gradients, &self.cache);
        let mut check = Intent::default();
        let mut ctx = Controller::new(&start, id as u32, &self.physics, &mut state, &mut [], &[], &mut check);
        if ctx.slide(dir) && check.pushed == pushed {
            state.latches = d.latches & 0x3f;
            intent.moved_from = check.moved_from;
            intent.moved_dir = check.moved_dir;
            intent.pushed = check.pushed;
            intent.latches_before = d.latches_before & 0x3f;
        } else {
            state.cell = self.modules[id].cell;
        }
        (state, intent)
    }

    /// Phases 2 and 3: refuse every move whose target cell (or pushed object's
    /// target) is claimed twice, then apply the rest.
    fn arbitrate_and_move(&mut self, report: &mut TickReport) {
        // A claim is one number, the claimed cell's index in the lattice grown
        // by one cell each side (claims lie inside it) above the module's id:
        // sorting plain integers is several times cheaper than sorting cells.
        let [sx, sy, _] = self.lattice.size().map(|s| u64::from(s as u32) + 2);
        let claim = |c: Cell, id: usize| {
            let [x, y, z] = c.map(|v| (v + 1) as u32 as u64);
            ((z * sy + y) * sx + x) << 32 | id as u64
        };
        let claims = &mut self.claims;
        claims.clear();
        for (id, (m, intent)) in self.modules.iter().zip(&self.intents).enumerate() {
            if let (Some(_), Some(d)) = (intent.moved_from, intent.moved_dir) {
                claims.push(claim(m.cell, id));
                if intent.pushed.is_some() {
                    claims.push(claim(step(m.cell, d, 1), id));
                }
            }
        }
        if claims.is_empty() {
            return;
        }
        claims.sort_unstable();
        let refused = &mut self.refused;
        refused.clear();
        refused.resize(self.modules.len(), false);
        for group in claims.chunk_by(|a, b| a >> 32 == b >> 32) {
            if group.len() > 1 {
                for &c in group {
                    refused[c as u32 as usize] = true;
                }
            }
        }
        // Clear every vacated cell first, then fill the new ones: chains of moves
        // into just-vacated cells are not possible (targets were empty at the start).
        for (id, intent) in self.intents.iter_mut().enumerate() {
            let Some(from) = intent.moved_from else { continue };
            let m = &mut self.modules[id];
            if refused[id] {
                m.cell = from;
                m.latches = intent.latches_before;
                intent.moved_from = None;
                intent.moved_dir = None;
                intent.pushed = None;
                report.conflicts += 1;
                continue;
            }
            self.lattice.set(from, Occupant::Empty);
            if let Some(o) = intent.pushed {
                self.lattice.set(self.objects[o as usize].cell, Occupant::Empty);
            }
        }
        for (id, intent) in self.intents.iter().enumerate() {
            let (Some(_), Some(d)) = (intent.moved_from, intent.moved_dir) else { continue };
            let cell = self.modules[id].cell;
            self.lattice.set(cell, Occupant::Module(id as u32));
            if let Some(o) = intent.pushed {
                let to = step(cell, d, 1);
                self.objects[o as usize].cell = to;
                self.lattice.set(to, Occupant::Object(o));
            }
            report.moves += 1;
        }
    }

    /// Phase 4: a latch with no module in front of it opens.
    fn release_open_latches(&mut self) {
        for m in &mut self.modules {
            if m.latches == 0 {
                continue;
            }
            for d in Dir::ALL {
                if m.latches & (1 << d.index()) != 0
                    && !matches!(self.lattice.get(step(m.cell, d, 1)), Occupant::Module(_))
                {
                    m.latches &= !(1 << d.index());
                }
            }
        }
    }

    /// Phase 5: messages sent this tick are what modules read next tick.
    fn deliver_messages(&mut self) {
        let t = self.physics.message_types;
        let World { inbox, delivered, intents, modules, .. } = self;
        for &i in delivered.iter() {
            inbox[i] = 0.0;
        }
        delivered.clear();
        for msg in intents.iter().flat_map(|i| &i.messages) {
            if inbox.is_empty() {
                // The first message of the run: from now on every module has an inbox.
                *inbox = vec![0.0; modules.len() * 6 * t];
            }
            let i = (msg.to as usize * 6 + msg.face as usize) * t + msg.kind as usize;
            inbox[i] = msg.value;
            delivered.push(i);
        }
    }

    /// The first module along face `d` of `c` within sensor range, with nothing between.
    pub fn neighbour(&self, c: Cell, d: Dir) -> Option<u32> {
        for k in 1..=self.physics.sensor_range {
            match self.lattice.get(step(c, d, k)) {
                Occupant::Empty => continue,
                Occupant::Module(m) => return Some(m),
                _ => return None,
            }
        }
        None
    }

    /// Phase 6: a module's new level is 1.0 if it emitted, else the strongest level
    /// among the modules of its gradient neighbourhood (the cube of gradient range
    /// around it, after this tick's moves) minus the decay, never below 0:
    /// [`Sensed::level_after`] on the bodies after the moves, with this tick's levels.
    fn spread_gradients(&mut self) {
        let emitted = self.intents.iter().any(|i| i.emit[0] || i.emit[1]);
        if !emitted && self.gradients.iter().all(|g| g[0] <= 0.0 && g[1] <= 0.0) {
            return; // No gradient anywhere: nothing to spread (the common case).
        }
        self.refresh_cells();
        self.cache.clear();
        let World { physics, lattice, modules, gradients, intents, cells, embedded, object_values, .. } =
            self;
        let (cache, next) = (&self.cache, &mut self.next_gradients);
        let after_moves =
            Sensed::new(lattice, cells, modules.len(), gradients, embedded, object_values, physics, cache);
        if cells.len() == modules.len() {
            after_moves.levels_after(cells, |id| intents[id].emit, physics, next);
        } else {
            for (id, (m, next)) in modules.iter().zip(next.iter_mut()).enumerate() {
                *next = after_moves.level_after(id as u32, m.cell, intents[id].emit, physics);
            }
        }
        std::mem::swap(&mut self.gradients, &mut self.next_gradients);
        // What was built belongs to the view after the moves: no later view may find it.
        self.cache.clear();
    }

    /// Phase 7: every free object with an empty cell below falls one cell, lowest first.
    fn apply_gravity(&mut self) -> u32 {
        let mut order = std::mem::take(&mut self.falling);
        order.clear();
        order.extend((0..self.objects.len() as u32).filter(|&o| !self.objects[o as usize].embedded));
        order.sort_by_key(|&o| (self.objects[o as usize].cell[2], o));
        let mut falls = 0;
        for &o in &order {
            let c = self.objects[o as usize].cell;
            let below = step(c, Dir::NZ, 1);
            if self.lattice.contains(below) && self.lattice.get(below) == Occupant::Empty {
                self.lattice.set(c, Occupant::Empty);
                self.lattice.set(below, Occupant::Object(o));
                self.objects[o as usize].cell = below;
                falls += 1;
            }
        }
        self.falling = order;
        falls
    }

    /// Number of groups of face-adjacent modules (1 when the swarm is in one piece).
    pub fn components(&self) -> usize {
        let n = self.modules.len();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn find(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                p[x as usize] = p[p[x as usize] as usize];
                x = p[x as usize];
            }
            x
        }
        for (id, m) in self.modules.iter().enumerate() {
            for d in [Dir::PX, Dir::PY, Dir::PZ] {
                if let Occupant::Module(other) = self.lattice.get(step(m.cell, d, 1)) {
                    let (a, b) = (find(&mut parent, id as u32), find(&mut parent, other));
                    if a != b {
                        parent[a as usize] = b;
                    }
                }
            }
        }
        (0..n as u32).filter(|&x| find(&mut parent, x) == x).count()
    }
}
