//! One module's view of the world during a tick, and what it decides.
//!
//! A [`Controller`] implements the language's [`ModuleContext`] for one module:
//! sensing reads the world as it was at the start of the tick (through
//! [`Surroundings`]), the module's own changes (registers, arms, latches, its
//! tentative cell) apply at once, and everything that touches other bodies
//! (a move, a push, messages, gradient emissions) is written into an [`Intent`]
//! for the world to arbitrate after every module has run.
//!
//! The split is what lets a module run anywhere: in-process, the surroundings are
//! the world itself; over DDS, they are the sensing message a module receives.

use crate::lattice::{step, Cell, Occupant};
use rand::Rng;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};
use telecube_program::{Dir, ModuleContext};

/// What a module can sense: the world as it was at the start of the tick.
pub trait Surroundings {
    /// The occupant of a cell (outside the world is wall).
    fn occupant(&self, c: Cell) -> Occupant;
    /// The object embedded in the wall cell `c`, if any.
    fn embedded_object(&self, c: Cell) -> Option<u32>;
    /// Value attribute of an object.
    fn object_value(&self, object: u32) -> f64;
    /// A module's gradient levels at the start of the tick: [positive, negative].
    fn gradient(&self, module: u32) -> [f64; 2];
    /// Calls `f(module, cell)` for every module within Chebyshev distance `r` of
    /// `c` (the cube of side 2r+1 around it), `c` itself included.
    fn for_each_module_near<F: FnMut(u32, Cell)>(&self, c: Cell, r: i32, f: F);
    /// Per sign, the module other than `module` with the highest positive level
    /// within `r` of `c` (ties: the lowest id): its level, id and cell. A world
    /// may answer it for every module at once ([`crate::neighbourhood`]).
    fn strongest_near(&self, module: u32, c: Cell, r: i32) -> [Option<(f64, u32, Cell)>; 2] {
        strongest_by_visiting(self, module, c, r)
    }
    /// By face, the modules other than `module` in the half of the cube of
    /// radius `r` around `c` beyond that face, for the horizontal faces (the
    /// vertical ones count 0): NormalizeDensity's question. A world may
    /// answer it from one count for every module ([`crate::neighbourhood::Census`]).
    fn crowding(&self, module: u32, c: Cell, r: i32) -> [u32; 6] {
        crowding_by_visiting(self, module, c, r)
    }
}

/// [`Surroundings::crowding`] by visiting every module of the cube.
pub fn crowding_by_visiting<S: Surroundings + ?Sized>(s: &S, module: u32, c: Cell, r: i32) -> [u32; 6] {
    let mut counts = [0u32; 6];
    s.for_each_module_near(c, r, |m, at| {
        if m == module {
            return;
        }
        let (dx, dy) = (at[0] - c[0], at[1] - c[1]);
        counts[Dir::PY.index()] += u32::from(dy > 0);
        counts[Dir::NY.index()] += u32::from(dy < 0);
        counts[Dir::PX.index()] += u32::from(dx > 0);
        counts[Dir::NX.index()] += u32::from(dx < 0);
    });
    counts
}

/// [`Surroundings::strongest_near`] by visiting every module of the cube.
pub fn strongest_by_visiting<S: Surroundings + ?Sized>(
    s: &S,
    module: u32,
    c: Cell,
    r: i32,
) -> [Option<(f64, u32, Cell)>; 2] {
    let mut best: [Option<(f64, u32, Cell)>; 2] = [None, None];
    s.for_each_module_near(c, r, |m, at| {
        if m == module {
            return;
        }
        let g = s.gradient(m);
        for sign in 0..2 {
            if g[sign] > 0.0 && best[sign].is_none_or(|(b, id, _)| g[sign] > b || (g[sign] == b && m < id)) {
                best[sign] = Some((g[sign], m, at));
            }
        }
    });
    best
}

/// Constants of the physics that programs see.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Physics {
    /// Registers per module.
    pub registers: usize,
    /// Message types.
    pub message_types: usize,
    /// How far sensors, messages and gradients reach along a face (cells).
    pub sensor_range: i32,
    /// Gradient strength lost per hop (a source emits 1.0).
    pub gradient_decay: f64,
    /// How far a gradient hop reaches (Chebyshev distance, cells); the
    /// neighbourhood HandleGradient looks in.
    pub gradient_range: i32,
}

impl Physics {
    /// Within the limits every world accepts (see [`WorldError::BadPhysics`](crate::WorldError)).
    pub fn is_valid(&self) -> bool {
        (1..=256).contains(&self.registers)
            && (1..=255).contains(&self.message_types)
            && (1..=8).contains(&self.sensor_range)
            && (1..=64).contains(&self.gradient_range)
            && self.gradient_decay.is_finite()
            && self.gradient_decay >= 0.0
    }
}

impl Default for Physics {
    fn default() -> Self {
        Physics { registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1, gradient_range: 2 }
    }
}

/// A module's own state.
#[derive(Clone, Debug)]
pub struct ModuleState {
    pub cell: Cell,
    /// Bit `d` set when the arm on face `d` is extended.
    pub arms: u8,
    /// Bit `d` set when the latch on face `d` holds a neighbour.
    pub latches: u8,
    pub rng: Pcg64Mcg,
}

/// A neighbour message in flight: it arrives at the start of the next tick.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Message {
    pub to: u32,
    /// The face of the receiver it arrives on.
    pub face: u8,
    pub kind: u8,
    pub value: f64,
}

/// What a module wants to do to the world this tick.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Intent {
    /// The cell the module started the tick in, when it moved.
    pub moved_from: Option<Cell>,
    pub moved_dir: Option<Dir>,
    /// The object pushed ahead by the move.
    pub pushed: Option<u32>,
    /// Latches as they were before the move (restored if the move is refused).
    pub latches_before: u8,
    pub messages: Vec<Message>,
    /// Gradient emissions: [positive, negative].
    pub emit: [bool; 2],
}

impl Intent {
    pub fn clear(&mut self) {
        self.moved_from = None;
        self.moved_dir = None;
        self.pushed = None;
        self.messages.clear();
        self.emit = [false; 2];
    }
}

/// The module being evaluated, over surroundings `S`.
pub struct Controller<'a, S: Surroundings> {
    pub world: &'a S,
    pub id: u32,
    pub physics: &'a Physics,
    pub state: &'a mut ModuleState,
    pub registers: &'a mut [f64],
    /// Messages received last tick: `inbox[face * message_types + kind]`.
    pub inbox: &'a [f64],
    pub intent: &'a mut Intent,
    memo: Memo,
}

/// The first body along a face within range.
#[derive(Clone, Copy)]
enum Body {
    Module(u32),
    Object(u32),
}

/// What the module sensed so far this tick, from the cell it is in. Every
/// answer reads the start-of-tick world, so asking again gives the same
/// answer until the module moves (the only thing that changes the question):
/// a move forgets them. Evolved programs ask the same thing many times a tick.
#[derive(Default)]
struct Memo {
    /// Per face: the first body within sensor range.
    rays: [Option<Option<(i32, Body)>>; 6],
    crowding: Option<[u32; 6]>,
    strongest: Option<[Option<(f64, u32, Cell)>; 2]>,
    /// Bit `d`: a move along `d` was refused (the rules read the start of the tick).
    refused: u8,
}

impl<'a, S: Surroundings> Controller<'a, S> {
    /// Module `id` deciding its tick in `world`: its state, registers and
    /// inbox, and the intent it fills.
    pub fn new(
        world: &'a S,
        id: u32,
        physics: &'a Physics,
        state: &'a mut ModuleState,
        registers: &'a mut [f64],
        inbox: &'a [f64],
        intent: &'a mut Intent,
    ) -> Self {
        Controller { world, id, physics, state, registers, inbox, intent, memo: Memo::default() }
    }
}

impl<S: Surroundings> Controller<'_, S> {
    /// The occupant of a cell as this module sees it (its own start cell looks empty).
    fn occupant(&self, c: Cell) -> Occupant {
        match self.world.occupant(c) {
            Occupant::Module(m) if m == self.id => Occupant::Empty,
            o => o,
        }
    }

    fn solid(&self, c: Cell) -> bool {
        matches!(self.occupant(c), Occupant::Wall | Occupant::Module(_))
    }

    /// The first body along face `d` within sensor range, and its distance.
    fn ray(&mut self, d: Dir) -> Option<(i32, Body)> {
        if let Some(seen) = self.memo.rays[d.index()] {
            return seen;
        }
        let seen = self.cast(d);
        self.memo.rays[d.index()] = Some(seen);
        seen
    }

    fn cast(&self, d: Dir) -> Option<(i32, Body)> {
        for k in 1..=self.physics.sensor_range {
            let c = step(self.state.cell, d, k);
            match self.occupant(c) {
                Occupant::Empty => continue,
                // Embedded objects sit in wall cells: only a wall can hold one.
                Occupant::Wall => return self.world.embedded_object(c).map(|o| (k, Body::Object(o))),
                Occupant::Module(m) => return Some((k, Body::Module(m))),
                Occupant::Object(o) => return Some((k, Body::Object(o))),
            }
        }
        None
    }

    /// 1.0 adjacent, falling linearly to 1/range at the edge of range.
    fn nearness(&self, k: i32) -> f64 {
        let r = self.physics.sensor_range as f64;
        (r - k as f64 + 1.0) / r
    }

    fn neighbour(&mut self, d: Dir) -> Option<u32> {
        match self.ray(d) {
            Some((_, Body::Module(m))) => Some(m),
            _ => None,
        }
    }

    /// The sliding-cube rule: a move from `from` along `d` needs a solid body
    /// (wall or module) beside both the start and the end cell on the same side.
    fn can_slide(&self, from: Cell, d: Dir) -> bool {
        let to = step(from, d, 1);
        d.perpendicular().any(|p| self.solid(step(from, p, 1)) && self.solid(step(to, p, 1)))
    }

    /// Moves one cell along `d` if the rules allow; pushes an object ahead when
    /// the cell beyond it is free. At most one move per tick.
    fn try_move(&mut self, d: Dir) -> bool {
        if self.intent.moved_from.is_some() || self.memo.refused & Self::bit(d) != 0 {
            return false;
        }
        let from = self.state.cell;
        let to = step(from, d, 1);
        let pushed = match self.occupant(to) {
            Occupant::Empty => None,
            Occupant::Object(o) if self.occupant(step(to, d, 1)) == Occupant::Empty => Some(o),
            _ => {
                self.memo.refused |= Self::bit(d);
                return false;
            }
        };
        if !self.can_slide(from, d) {
            self.memo.refused |= Self::bit(d);
            return false;
        }
        self.intent.moved_from = Some(from);
        self.intent.moved_dir = Some(d);
        self.intent.pushed = pushed;
        self.intent.latches_before = self.state.latches;
        self.state.cell = to;
        self.memo = Memo::default();
        // Sliding releases every latch; the world re-checks them after the tick.
        self.state.latches = 0;
        true
    }

    fn bit(d: Dir) -> u8 {
        1 << d.index()
    }

    /// Horizontal direction toward the clearly less crowded side, if any.
    fn sparser_side(&mut self) -> Option<Dir> {
        // counts[d] = modules in the half of the neighbourhood beyond face d.
        let counts = match self.memo.crowding {
            Some(c) => c,
            None => *self.memo.crowding.insert(self.world.crowding(
                self.id,
                self.state.cell,
                self.physics.sensor_range,
            )),
        };
        Dir::HORIZONTAL
            .into_iter()
            .filter(|d| counts[d.opposite().index()] >= counts[d.index()] + 2)
            .min_by_key(|d| counts[d.index()])
    }
}

impl<S: Surroundings> ModuleContext for Controller<'_, S> {
    fn registers(&mut self) -> &mut [f64] {
        self.registers
    }

    fn message_types(&self) -> usize {
        self.physics.message_types
    }

    fn random_direction(&mut self) -> Dir {
        Dir::from_index(self.state.rng.random_range(0..6)).expect("in range")
    }

    fn position(&self) -> [i32; 3] {
        self.state.cell
    }

    /// Extends an arm; extending against a body (wall or module) pushes the module
    /// one cell the other way, when nothing is latched across that slide and the
    /// sliding rule holds. True when the arm moved.
    fn extend_arm(&mut self, d: Dir) -> bool {
        if self.state.arms & Self::bit(d) != 0 {
            return false;
        }
        self.state.arms |= Self::bit(d);
        let here = self.state.cell;
        let back = d.opposite();
        let perpendicular_latched = d.perpendicular().any(|p| self.state.latches & Self::bit(p) != 0);
        if self.solid(step(here, d, 1))
            && !perpendicular_latched
            && self.occupant(step(here, back, 1)) == Occupant::Empty
        {
            let latches = self.state.latches;
            if self.try_move(back) {
                // A push keeps the latch on the pushing face only if nothing is left there.
                self.state.latches = latches & !Self::bit(d);
            }
        }
        true
    }

    fn retract_arm(&mut self, d: Dir) -> bool {
        if self.state.arms & Self::bit(d) == 0 {
            return false;
        }
        self.state.arms &= !Self::bit(d);
        self.state.latches &= !Self::bit(d);
        true
    }

    fn connect(&mut self, d: Dir) -> bool {
        if let Occupant::Module(_) = self.occupant(step(self.state.cell, d, 1)) {
            self.state.latches |= Self::bit(d);
            true
        } else {
            false
        }
    }

    fn disconnect(&mut self, d: Dir) -> bool {
        let was = self.state.latches & Self::bit(d) != 0;
        self.state.latches &= !Self::bit(d);
        was
    }

    fn send_message(&mut self, d: Dir, kind: usize, value: f64) -> bool {
        match self.neighbour(d) {
            Some(to) => {
                let face = d.opposite().index() as u8;
                self.intent.messages.push(Message { to, face, kind: kind as u8, value });
                true
            }
            None => false,
        }
    }

    fn get_message(&mut self, d: Dir, kind: usize) -> f64 {
        self.inbox.get(d.index() * self.physics.message_types + kind).copied().unwrap_or(0.0)
    }

    fn has_neighbor(&mut self, d: Dir) -> bool {
        matches!(self.occupant(step(self.state.cell, d, 1)), Occupant::Module(_))
    }

    fn neighbor_nearness(&mut self, d: Dir) -> f64 {
        match self.ray(d) {
            Some((k, Body::Module(_))) => self.nearness(k),
            _ => 0.0,
        }
    }

    fn object_nearness(&mut self, d: Dir) -> f64 {
        match self.ray(d) {
            Some((k, Body::Object(_))) => self.nearness(k),
            _ => 0.0,
        }
    }

    fn object_value(&mut self, d: Dir) -> f64 {
        match self.ray(d) {
            Some((_, Body::Object(o))) => self.world.object_value(o),
            _ => 0.0,
        }
    }

    fn is_object(&mut self, d: Dir) -> bool {
        matches!(self.ray(d), Some((1, Body::Object(_))))
    }

    fn slide(&mut self, d: Dir) -> bool {
        self.try_move(d)
    }

    fn send_gradient(&mut self, positive: bool) -> bool {
        self.intent.emit[usize::from(!positive)] = true;
        true
    }

    /// Follows the gradients: toward the strongest positive level above its own
    /// among the modules of its neighbourhood (ties: the lowest module id), else
    /// away from the strongest negative one. It tries the face directions that bring it closer (or farther), larger
    /// offset first; true when it moved.
    fn handle_gradient(&mut self) -> bool {
        if self.intent.moved_from.is_some() {
            return false; // it could only answer by moving again
        }
        let own = self.world.gradient(self.id);
        let here = self.state.cell;
        // Per sign, the strongest other module (ties go to the lower id, so the
        // order the neighbourhood is visited in never matters), if above our own.
        let strongest = match self.memo.strongest {
            Some(s) => s,
            None => *self.memo.strongest.insert(self.world.strongest_near(
                self.id,
                here,
                self.physics.gradient_range,
            )),
        };
        let best: [Option<(f64, u32, [i32; 3])>; 2] = std::array::from_fn(|sign| {
            strongest[sign]
                .filter(|&(g, _, _)| g > own[sign])
                .map(|(g, m, at)| (g, m, [at[0] - here[0], at[1] - here[1], at[2] - here[2]]))
        });
        let (offset, toward) = match best {
            [Some((_, _, o)), _] => (o, true),
            [None, Some((_, _, o))] => (o, false),
            [None, None] => return false,
        };
        // Axes by decreasing |offset|; the stable sort keeps X, Y, Z order on ties.
        let mut axes = [0usize, 1, 2];
        axes.sort_by_key(|&a| std::cmp::Reverse(offset[a].abs()));
        for a in axes {
            if offset[a] == 0 {
                continue;
            }
            let positive = (offset[a] > 0) == toward;
            let d = match (a, positive) {
                (0, true) => Dir::PX,
                (0, false) => Dir::NX,
                (1, true) => Dir::PY,
                (1, false) => Dir::NY,
                (_, true) => Dir::PZ,
                (_, false) => Dir::NZ,
            };
            if self.try_move(d) {
                return true;
            }
        }
        false
    }

    /// With an object resting on top, moves out from under it (-X, +X, -Y, +Y in
    /// turn); otherwise NormalizeDensity. The paper's Drop is its evolved filter
    /// program with ReadSensorShouldPass replaced by ReadSensorIsObject; this is
    /// a hand-coded primitive in that spirit, not a transcription of it.
    fn drop_object(&mut self) -> bool {
        if self.intent.moved_from.is_some() {
            return false; // it could only answer by moving again
        }
        if self.is_object(Dir::PZ) {
            [Dir::NX, Dir::PX, Dir::NY, Dir::PY].into_iter().any(|d| self.try_move(d))
        } else {
            self.normalize_density()
        }
    }

    /// Counts modules in the neighbourhood (the cube of sensor range around the
    /// module) on each horizontal side and moves toward the side with the fewest,
    /// when it has at least two fewer than the opposite side.
    fn normalize_density(&mut self) -> bool {
        if self.intent.moved_from.is_some() {
            return false; // it could only answer by moving again
        }
        match self.sparser_side() {
            Some(d) => self.try_move(d),
            None => false,
        }
    }
}
