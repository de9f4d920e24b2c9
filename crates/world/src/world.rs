//! The world and its synchronous tick.
//!
//! A tick: (1) every module, in id order, runs its program against the world as
//! it was at the start of the tick, producing an [`Intent`]; (2) moves are
//! arbitrated: two claims on one cell refuse both; (3) granted moves and pushes
//! apply; (4) latches with nothing in front of them open; (5) messages sent this
//! tick become next tick's inboxes; (6) gradients spread one hop and decay;
//! (7) gravity moves every unsupported object one cell down.

use crate::controller::{Controller, Intent, ModuleState, Physics, Surroundings};
use crate::lattice::{step, Cell, Lattice, Object, Occupant};
use crate::neighbourhood::{Census, Field};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use telecube_program::{Dir, Interpreter, Program};

/// A module's random stream: a pure function of the run seed and the module id.
pub fn module_rng(seed: u64, id: u32) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(crate::seeds::mix(seed, 0x6d6f_6475_6c65 ^ id as u64))
}

/// The whole simulated swarm.
#[derive(Clone, Debug)]
pub struct World {
    pub physics: Physics,
    pub lattice: Lattice,
    pub modules: Vec<ModuleState>,
    pub objects: Vec<Object>,
    /// `registers[id * physics.registers ..][..physics.registers]`.
    pub registers: Vec<f64>,
    /// Messages received last tick, `inbox[(id * 6 + face) * message_types + kind]`.
    pub inbox: Vec<f64>,
    /// Gradient levels at the start of the tick: [positive, negative] per module.
    pub gradients: Vec<[f64; 2]>,
    pub tick: u64,
    pub(crate) intents: Vec<Intent>,
    next_inbox: Vec<f64>,
    next_gradients: Vec<[f64; 2]>,
    /// Module cells (small swarms only; empty otherwise), see [`modules_near`].
    cells: Vec<Cell>,
    /// Strongest levels per cube: at the start of the tick (HandleGradient)
    /// and after the moves (the spread), for dense swarms.
    start_fields: StartFields,
    spread_fields: [Field; 2],
    /// Module cells at the start of the tick, for the start fields (the
    /// modules themselves are being decided for while the fields are asked).
    start_cells: Vec<Cell>,
    /// Reused each tick by the arbitration.
    claims: Vec<(Cell, u32)>,
    refused: Vec<bool>,
    falling: Vec<u32>,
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

pub(crate) struct Start<'a> {
    lattice: &'a Lattice,
    objects: &'a [Object],
    gradients: &'a [[f64; 2]],
    /// Whether any object is embedded in a wall (most worlds have none to look for).
    any_embedded: bool,
    /// Module cells at the start of the tick, for small swarms (see [`modules_near`]).
    cells: &'a [Cell],
    /// Strongest levels of every cube, built on first demand (dense swarms only).
    strongest: Option<&'a StartFields>,
    /// The radius the fields are built for.
    gradient_range: i32,
    /// Every module's cell at the start of the tick (when `strongest` is set).
    start_cells: &'a [Cell],
}

/// The start-of-tick [`Field`]s of both signs, built the first time a module
/// asks this tick (most programs never follow gradients).
#[derive(Clone, Debug, Default)]
pub(crate) struct StartFields {
    built: std::cell::Cell<bool>,
    fields: std::cell::RefCell<[Field; 2]>,
    /// The modules counted, for NormalizeDensity, on first demand too.
    counted: std::cell::Cell<bool>,
    census: std::cell::RefCell<Census>,
}

pub use crate::limits::{MAX_CELLS, MAX_SIDE};

/// Swarms up to this size find neighbours by checking every module; larger ones
/// scan the lattice cube around the cell (for radius 2, 125 cells).
const PAIRWISE_MAX: usize = 64;

/// Calls `f` for every module within Chebyshev distance `r` of `c`: over the
/// module list when it is short (`cells`), else over the lattice cube, clipped to
/// the bounds (outside is wall, never a module).
fn modules_near(lattice: &Lattice, cells: &[Cell], c: Cell, r: i32, mut f: impl FnMut(u32, Cell)) {
    if !cells.is_empty() {
        for (id, m) in cells.iter().enumerate() {
            if (0..3).all(|i| (m[i] - c[i]).abs() <= r) {
                f(id as u32, *m);
            }
        }
        return;
    }
    let size = lattice.size();
    let lo: [i32; 3] = std::array::from_fn(|i| (c[i] - r).max(0));
    let hi: [i32; 3] = std::array::from_fn(|i| (c[i] + r).min(size[i] - 1));
    for z in lo[2]..=hi[2] {
        for y in lo[1]..=hi[1] {
            for x in lo[0]..=hi[0] {
                if let Occupant::Module(m) = lattice.get([x, y, z]) {
                    f(m, [x, y, z]);
                }
            }
        }
    }
}

impl Surroundings for Start<'_> {
    fn occupant(&self, c: Cell) -> Occupant {
        self.lattice.get(c)
    }
    fn embedded_object(&self, c: Cell) -> Option<u32> {
        if !self.any_embedded {
            return None;
        }
        self.objects.iter().position(|o| o.embedded && o.cell == c).map(|i| i as u32)
    }
    fn object_value(&self, object: u32) -> f64 {
        self.objects[object as usize].value
    }
    fn gradient(&self, module: u32) -> [f64; 2] {
        self.gradients[module as usize]
    }
    fn for_each_module_near<F: FnMut(u32, Cell)>(&self, c: Cell, r: i32, f: F) {
        modules_near(self.lattice, self.cells, c, r, f)
    }

    fn strongest_near(&self, module: u32, c: Cell, r: i32) -> [Option<(f64, u32, Cell)>; 2] {
        let Some(cache) = self.strongest.filter(|_| r == self.gradient_range) else {
            return crate::controller::strongest_by_visiting(self, module, c, r);
        };
        if !cache.built.get() {
            let mut fields = cache.fields.borrow_mut();
            for (sign, f) in fields.iter_mut().enumerate() {
                f.build(self.lattice, self.start_cells.iter().copied(), self.gradients, sign, r);
            }
            cache.built.set(true);
        }
        let fields = cache.fields.borrow();
        std::array::from_fn(|sign| fields[sign].strongest_other(c, module).map(|e| (e.level, e.id, e.cell)))
    }

    fn crowding(&self, module: u32, c: Cell, r: i32) -> [u32; 6] {
        let Some(cache) = self.strongest else {
            return crate::controller::crowding_by_visiting(self, module, c, r);
        };
        if !cache.counted.get() {
            cache.census.borrow_mut().build(self.start_cells);
            cache.counted.set(true);
        }
        cache.census.borrow().crowding(c, r)
    }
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
            next_inbox: Vec::new(),
            next_gradients: Vec::new(),
            cells: Vec::new(),
            start_fields: StartFields::default(),
            spread_fields: Default::default(),
            start_cells: Vec::new(),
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

    /// Adds a module with all arms retracted, no latches, zeroed memory; returns its id.
    pub fn add_module(&mut self, c: Cell, seed: u64) -> Result<u32, WorldError> {
        if self.lattice.get(c) != Occupant::Empty {
            return Err(WorldError::Occupied(c));
        }
        let id = self.modules.len() as u32;
        self.lattice.set(c, Occupant::Module(id));
        self.modules.push(ModuleState { cell: c, arms: 0, latches: 0, rng: module_rng(seed, id) });
        self.registers.extend(std::iter::repeat_n(0.0, self.physics.registers));
        let inbox = 6 * self.physics.message_types;
        self.inbox.extend(std::iter::repeat_n(0.0, inbox));
        self.next_inbox.extend(std::iter::repeat_n(0.0, inbox));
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

    fn step_inner(
        &mut self,
        program: &Program,
        interp: &mut Interpreter,
        visited: Option<&mut Vec<bool>>,
    ) -> TickReport {
        let mut report = TickReport::default();
        self.decide(program, interp, visited, &mut report);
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

    /// The start-of-tick world as modules sense it (call [`World::small_swarm_cells`] first).
    pub(crate) fn start_view(&self) -> Start<'_> {
        Start {
            lattice: &self.lattice,
            objects: &self.objects,
            gradients: &self.gradients,
            any_embedded: self.objects.iter().any(|o| o.embedded),
            cells: &self.cells,
            strongest: None,
            gradient_range: self.physics.gradient_range,
            start_cells: &[],
        }
    }

    /// Refreshes the module-cell list that small swarms search instead of the lattice.
    pub(crate) fn small_swarm_cells(&mut self) {
        self.cells.clear();
        if self.modules.len() <= PAIRWISE_MAX {
            self.cells.extend(self.modules.iter().map(|m| m.cell));
        }
    }

    /// Phase 1: every module evaluates against the start-of-tick world.
    fn decide(
        &mut self,
        program: &Program,
        interp: &mut Interpreter,
        mut visited: Option<&mut Vec<bool>>,
        report: &mut TickReport,
    ) {
        self.small_swarm_cells();
        self.start_fields.built.set(false);
        self.start_fields.counted.set(false);
        let dense = self.cells.is_empty()
            && Field::pays(self.lattice.size(), self.modules.len(), self.physics.gradient_range);
        self.start_cells.clear();
        if dense {
            self.start_cells.extend(self.modules.iter().map(|m| m.cell));
        }
        let start = Start {
            lattice: &self.lattice,
            objects: &self.objects,
            gradients: &self.gradients,
            any_embedded: self.objects.iter().any(|o| o.embedded),
            cells: &self.cells,
            strongest: dense.then_some(&self.start_fields),
            gradient_range: self.physics.gradient_range,
            start_cells: &self.start_cells,
        };
        let r = self.physics.registers;
        let inbox_len = 6 * self.physics.message_types;
        for (id, ((state, intent), registers)) in
            self.modules.iter_mut().zip(self.intents.iter_mut()).zip(self.registers.chunks_mut(r)).enumerate()
        {
            intent.clear();
            let mut ctx = Controller {
                world: &start,
                id: id as u32,
                physics: &self.physics,
                state,
                registers,
                inbox: &self.inbox[id * inbox_len..][..inbox_len],
                intent,
            };
            let outcome = match visited.as_deref_mut() {
                Some(v) => interp.run_covered(program, &mut ctx, v),
                None => interp.run(program, &mut ctx),
            };
            if outcome.exhausted {
                report.exhausted += 1;
            }
        }
    }

    /// Phases 2 and 3: refuse every move whose target cell (or pushed object's
    /// target) is claimed twice, then apply the rest.
    fn arbitrate_and_move(&mut self, report: &mut TickReport) {
        let claims = &mut self.claims;
        claims.clear();
        for (id, (m, intent)) in self.modules.iter().zip(&self.intents).enumerate() {
            if let (Some(_), Some(d)) = (intent.moved_from, intent.moved_dir) {
                claims.push((m.cell, id as u32));
                if intent.pushed.is_some() {
                    claims.push((step(m.cell, d, 1), id as u32));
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
        for group in claims.chunk_by(|a, b| a.0 == b.0) {
            if group.len() > 1 {
                for &(_, id) in group {
                    refused[id as usize] = true;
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
        self.next_inbox.fill(0.0);
        for intent in &self.intents {
            for msg in &intent.messages {
                let i = (msg.to as usize * 6 + msg.face as usize) * t + msg.kind as usize;
                self.next_inbox[i] = msg.value;
            }
        }
        std::mem::swap(&mut self.inbox, &mut self.next_inbox);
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
    /// around it, after this tick's moves) minus the decay, never below 0.
    fn spread_gradients(&mut self) {
        let emitted = self.intents.iter().any(|i| i.emit[0] || i.emit[1]);
        if !emitted && self.gradients.iter().all(|g| g[0] <= 0.0 && g[1] <= 0.0) {
            return; // No gradient anywhere: nothing to spread (the common case).
        }
        let decay = self.physics.gradient_decay;
        let r = self.physics.gradient_range;
        self.small_swarm_cells();
        // Dense: every module's strongest neighbour from three passes (the same
        // answer as the scan below, which small and sparse swarms keep).
        let dense = self.cells.is_empty() && Field::pays(self.lattice.size(), self.modules.len(), r);
        if dense {
            for (sign, f) in self.spread_fields.iter_mut().enumerate() {
                f.build(&self.lattice, self.modules.iter().map(|m| m.cell), &self.gradients, sign, r);
            }
        }
        for (id, m) in self.modules.iter().enumerate() {
            let mut level = [0.0f64; 2];
            if dense {
                for (sign, l) in level.iter_mut().enumerate() {
                    if let Some(e) = self.spread_fields[sign].strongest_other(m.cell, id as u32) {
                        *l = l.max(e.level - decay);
                    }
                }
            } else {
                let gradients = &self.gradients;
                modules_near(&self.lattice, &self.cells, m.cell, r, |n, _| {
                    if n as usize != id {
                        let g = gradients[n as usize];
                        level = [level[0].max(g[0] - decay), level[1].max(g[1] - decay)];
                    }
                });
            }
            for (s, l) in level.iter_mut().enumerate() {
                if self.intents[id].emit[s] {
                    *l = 1.0;
                }
            }
            self.next_gradients[id] = level.map(|l| l.max(0.0));
        }
        std::mem::swap(&mut self.gradients, &mut self.next_gradients);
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
