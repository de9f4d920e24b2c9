//! What a module senses at the start of a tick: the one implementation, for the
//! in-process world and for a swarm process alike.
//!
//! [`Sensed`] borrows a tick's bodies (a lattice, each module's cell by id,
//! the objects) and one set of gradient levels, and answers every question a
//! [`Controller`](crate::Controller) asks ([`Surroundings`]). The world lends
//! it its own lattice ([`World::step`](crate::World::step)); a swarm process
//! lends it the lattice it indexed from the world's bodies
//! ([`SharedStart`](crate::SharedStart)). The gradient rule that moves a
//! level on from one tick to the next asks the same view,
//! so both the world's spread and a mind's own level come from here
//! ([`Sensed::level_after`]).
//!
//! How it answers depends on the swarm's size, never on who asks: up to
//! [`PAIRWISE_MAX`] modules it checks every module in id order; above, it scans
//! the lattice cube around the cell; where fields pay ([`Field::pays`]), it
//! answers gradient and crowding questions from one [`Field`] per sign and one
//! [`Census`], built by the first module that asks ([`SenseCache`]).

use crate::controller::{crowding_by_visiting, strongest_by_visiting, Physics, Surroundings};
use crate::lattice::{Cell, Lattice, Occupant};
use crate::neighbourhood::{Census, Field};
use std::sync::{Mutex, OnceLock};

/// Swarms up to this size find neighbours by checking every module; larger
/// ones scan the lattice cube around the cell (for radius 2, 125 cells).
pub const PAIRWISE_MAX: usize = 64;

/// The cell of a module a view does not hold: farther from every cell of any
/// world than any range (so no cube finds it), and no arithmetic on it overflows.
pub const ABSENT: Cell = [i32::MIN / 2; 3];

/// Whether a swarm of `modules` in a world of `size` answers gradient and
/// crowding questions from fields (dense) rather than by visiting modules.
pub fn dense(size: [i32; 3], modules: usize, gradient_range: i32) -> bool {
    modules > PAIRWISE_MAX && Field::pays(size, modules, gradient_range)
}

/// The fields and census of one tick's view, built on first demand (most
/// programs never follow gradients or normalise density). Kept between ticks
/// so their buffers are reused: [`SenseCache::clear`] before each new view.
#[derive(Debug, Default)]
pub struct SenseCache {
    fields: OnceLock<[Field; 2]>,
    census: OnceLock<Census>,
    /// Last view's buffers, for the next build to reuse.
    spare: Mutex<(Option<[Field; 2]>, Option<Census>)>,
}

impl SenseCache {
    /// Forgets what was built for the last view, keeping its buffers.
    pub fn clear(&mut self) {
        let spare = self.spare.get_mut().unwrap_or_else(|e| e.into_inner());
        if let Some(f) = self.fields.take() {
            spare.0 = Some(f);
        }
        if let Some(c) = self.census.take() {
            spare.1 = Some(c);
        }
    }

    fn spare(&self) -> std::sync::MutexGuard<'_, (Option<[Field; 2]>, Option<Census>)> {
        self.spare.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl Clone for SenseCache {
    /// A clone starts empty: what it would cache belongs to another view.
    fn clone(&self) -> Self {
        SenseCache::default()
    }
}

/// A tick's start with one set of gradient levels, as modules sense it.
#[derive(Clone, Copy, Debug)]
pub struct Sensed<'a> {
    pub lattice: &'a Lattice,
    /// Each module's cell, by id ([`ABSENT`]: a module this view does not
    /// hold). May be empty where the view never asks for it: a swarm above
    /// [`PAIRWISE_MAX`] that is not dense finds its modules in the lattice.
    pub cells: &'a [Cell],
    /// One past the largest module id.
    pub modules: usize,
    /// Each module's levels, by id: [positive, negative] (missing: 0).
    pub levels: &'a [[f64; 2]],
    /// Objects embedded in walls: (wall cell, object id).
    pub embedded: &'a [(Cell, u32)],
    /// Every object's value, sorted by object id.
    pub object_values: &'a [(u32, f64)],
    /// Whether gradient and crowding questions are answered from fields ([`dense`]).
    pub dense: bool,
    /// The radius the fields are built for (the physics' gradient range).
    pub gradient_range: i32,
    pub cache: &'a SenseCache,
}

impl<'a> Sensed<'a> {
    /// A view of `lattice` with `modules` modules (their `cells`, where
    /// [`Sensed::needs_cells`]) and their `levels`, dense as [`dense`] says.
    #[allow(clippy::too_many_arguments)] // each is one part of a tick's start
    pub fn new(
        lattice: &'a Lattice,
        cells: &'a [Cell],
        modules: usize,
        levels: &'a [[f64; 2]],
        embedded: &'a [(Cell, u32)],
        object_values: &'a [(u32, f64)],
        physics: &Physics,
        cache: &'a SenseCache,
    ) -> Sensed<'a> {
        debug_assert!(
            cells.len() == modules
                || (cells.is_empty() && !Sensed::needs_cells(lattice.size(), modules, physics))
        );
        Sensed {
            lattice,
            cells,
            modules,
            levels,
            embedded,
            object_values,
            dense: dense(lattice.size(), modules, physics.gradient_range),
            gradient_range: physics.gradient_range,
            cache,
        }
    }

    /// Whether a view of `modules` modules in a world of `size` asks for their
    /// cells (pairwise search or fields); else it scans the lattice only.
    pub fn needs_cells(size: [i32; 3], modules: usize, physics: &Physics) -> bool {
        modules <= PAIRWISE_MAX || dense(size, modules, physics.gradient_range)
    }

    fn fields(&self) -> &'a [Field; 2] {
        self.cache.fields.get_or_init(|| {
            let mut fields = self.cache.spare().0.take().unwrap_or_default();
            // A module the view lacks ([`ABSENT`]) lies outside the lattice: the fields leave it out.
            for (sign, f) in fields.iter_mut().enumerate() {
                f.build(self.lattice, self.cells, self.levels, sign, self.gradient_range);
            }
            fields
        })
    }

    fn census(&self) -> &'a Census {
        self.cache.census.get_or_init(|| {
            let mut census = self.cache.spare().1.take().unwrap_or_default();
            census.build(self.cells.iter().copied().filter(|&c| c != ABSENT));
            census
        })
    }

    /// The gradient rule: the level module `id` in `cell` has next, this view
    /// holding the levels it moves on from (with the bodies where they are
    /// now) and `emitted` what it emitted: 1.0 where it emitted, else the
    /// strongest other module's level within the gradient range less the
    /// decay, never below 0. What the world's spread computes for every
    /// module, and a mind for itself ([`relayed_level`](crate::relayed_level)).
    pub fn level_after(&self, id: u32, cell: Cell, emitted: [bool; 2], physics: &Physics) -> [f64; 2] {
        let r = physics.gradient_range;
        // The strongest neighbour less the decay is the strongest of all
        // neighbours less the decay (rounding is monotone).
        let strongest: [f64; 2] = if self.dense && r == self.gradient_range {
            let fields = self.fields();
            std::array::from_fn(|sign| fields[sign].strongest_level_other(cell, id))
        } else if self.modules <= PAIRWISE_MAX && self.levels.len() >= self.cells.len() {
            // The pairwise visit of `for_each_module_near`, with each module's level beside its cell.
            let mut best = [0.0f64; 2];
            for (m, (c, g)) in self.cells.iter().zip(self.levels).enumerate() {
                if m as u32 != id && (0..3).all(|i| (c[i] - cell[i]).abs() <= r) {
                    best = [best[0].max(g[0]), best[1].max(g[1])];
                }
            }
            best
        } else {
            let mut best = [0.0f64; 2];
            self.for_each_module_near(cell, r, |m, _| {
                if m != id {
                    let g = self.gradient(m);
                    best = [best[0].max(g[0]), best[1].max(g[1])];
                }
            });
            best
        };
        Self::level_from(strongest, emitted, physics)
    }

    /// [`Sensed::level_after`] for every module of a view that holds every
    /// module's cell and level, at once: `cells[id]` is where module `id` is,
    /// `emitted(id)` what it emitted. The same rule and the same values
    /// (tested against `level_after`), a pair of modules compared once
    /// rather than twice where the swarm is checked pairwise.
    pub fn levels_after(
        &self,
        cells: &[Cell],
        emitted: impl Fn(usize) -> [bool; 2],
        physics: &Physics,
        out: &mut [[f64; 2]],
    ) {
        let r = physics.gradient_range;
        let pairwise = self.modules <= PAIRWISE_MAX && !self.dense && self.levels.len() >= cells.len();
        if !pairwise || out.len() != cells.len() {
            for (id, (cell, out)) in cells.iter().zip(out.iter_mut()).enumerate() {
                *out = self.level_after(id as u32, *cell, emitted(id), physics);
            }
            return;
        }
        // The strongest other level within range of each module: the range is
        // symmetric, and which of equal maxima is taken does not matter.
        out.fill([0.0; 2]);
        for i in 0..cells.len() {
            for j in i + 1..cells.len() {
                if (0..3).all(|a| (cells[i][a] - cells[j][a]).abs() <= r) {
                    let (gi, gj) = (self.levels[i], self.levels[j]);
                    out[i] = [out[i][0].max(gj[0]), out[i][1].max(gj[1])];
                    out[j] = [out[j][0].max(gi[0]), out[j][1].max(gi[1])];
                }
            }
        }
        for (id, level) in out.iter_mut().enumerate() {
            *level = Self::level_from(*level, emitted(id), physics);
        }
    }

    /// A module's next level from the strongest other level in its range and
    /// what it emitted: the strongest less the decay (when above 0), 1.0
    /// where it emitted, never below 0.
    fn level_from(strongest: [f64; 2], emitted: [bool; 2], physics: &Physics) -> [f64; 2] {
        let mut level = [0.0f64; 2];
        for (sign, l) in level.iter_mut().enumerate() {
            if strongest[sign] > 0.0 {
                *l = l.max(strongest[sign] - physics.gradient_decay);
            }
            if emitted[sign] {
                *l = 1.0;
            }
        }
        level.map(|l| l.max(0.0))
    }
}

impl Surroundings for Sensed<'_> {
    fn occupant(&self, c: Cell) -> Occupant {
        self.lattice.get(c)
    }

    fn embedded_object(&self, c: Cell) -> Option<u32> {
        self.embedded.iter().find(|(e, _)| *e == c).map(|(_, o)| *o)
    }

    fn object_value(&self, object: u32) -> f64 {
        let values = self.object_values;
        // Ids count from 0 in a world: look there first.
        match values.get(object as usize) {
            Some(&(id, v)) if id == object => v,
            _ => values.binary_search_by_key(&object, |v| v.0).map_or(0.0, |i| values[i].1),
        }
    }

    fn gradient(&self, module: u32) -> [f64; 2] {
        self.levels.get(module as usize).copied().unwrap_or([0.0; 2])
    }

    fn for_each_module_near<F: FnMut(u32, Cell)>(&self, c: Cell, r: i32, mut f: F) {
        if self.modules <= PAIRWISE_MAX {
            for (id, m) in self.cells.iter().enumerate() {
                if (0..3).all(|i| (m[i] - c[i]).abs() <= r) {
                    f(id as u32, *m);
                }
            }
            return;
        }
        let size = self.lattice.size();
        let lo: [i32; 3] = std::array::from_fn(|i| (c[i] - r).max(0));
        let hi: [i32; 3] = std::array::from_fn(|i| (c[i] + r).min(size[i] - 1));
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    if let Occupant::Module(m) = self.lattice.get([x, y, z]) {
                        f(m, [x, y, z]);
                    }
                }
            }
        }
    }

    fn strongest_near(&self, module: u32, c: Cell, r: i32) -> [Option<(f64, u32, Cell)>; 2] {
        if !self.dense || r != self.gradient_range {
            return strongest_by_visiting(self, module, c, r);
        }
        let fields = self.fields();
        std::array::from_fn(|sign| {
            fields[sign].strongest_other(c, module, self.cells).map(|e| (e.level, e.id, e.cell))
        })
    }

    fn crowding(&self, module: u32, c: Cell, r: i32) -> [u32; 6] {
        if !self.dense {
            return crowding_by_visiting(self, module, c, r);
        }
        self.census().crowding(c, r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(500))]

        /// The gradient rule for all modules at once is the rule for each, bit for bit.
        #[test]
        fn levels_after_all_is_level_after_each(
            spots in proptest::collection::btree_set((0i32..12, 0i32..12, 0i32..4), 1..64),
            picks in proptest::collection::vec((0usize..6, any::<bool>(), any::<bool>()), 64),
            range in 1i32..7,
        ) {
            let mut lattice = Lattice::new([12, 12, 4]);
            let cells: Vec<Cell> = spots.iter().map(|&(x, y, z)| [x, y, z]).collect();
            for (id, &c) in cells.iter().enumerate() {
                lattice.set(c, Occupant::Module(id as u32));
            }
            let choice = [0.0, -0.0, 0.3, 0.9, 1.0, 0.55];
            let levels: Vec<[f64; 2]> =
                (0..cells.len()).map(|i| [choice[picks[i].0], choice[(picks[i].0 + i) % 6]]).collect();
            let physics = Physics { gradient_range: range, ..Physics::default() };
            let cache = SenseCache::default();
            let view = Sensed::new(&lattice, &cells, cells.len(), &levels, &[], &[], &physics, &cache);
            let emitted = |id: usize| [picks[id].1, picks[id].2];
            let mut all = vec![[0.0; 2]; cells.len()];
            view.levels_after(&cells, emitted, &physics, &mut all);
            for (id, got) in all.iter().enumerate() {
                let one = view.level_after(id as u32, cells[id], emitted(id), &physics);
                prop_assert_eq!(got.map(f64::to_bits), one.map(f64::to_bits), "module {}", id);
            }
        }
    }
}
