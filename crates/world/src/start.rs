//! A tick's start as a swarm process holds it: the world's [`Bodies`] indexed
//! once for all the process's modules ([`SharedStart`]), and with one tick's
//! gradient levels ([`Levelled`]), sensed through the same [`Sensed`] view the
//! in-process world lends its own lattice to (`sensing.rs`).
//!
//! A view cut per module would copy every body within reach (13^3 cells at a
//! gradient range of 5) for each; one index per process is shared read-only by
//! all its module tasks. docs/TICK.md tells the tick protocol around it.

use crate::controller::{Physics, Surroundings};
use crate::lattice::{Cell, Lattice, Occupant};
use crate::neighbourhood::Census;
use crate::sensing::{dense, SenseCache, Sensed, ABSENT};
use std::sync::Arc;

/// Bodies are sorted z, then y, then x (the lattice's scan order).
fn cell_order(c: Cell) -> [i32; 3] {
    [c[2], c[1], c[0]]
}

/// Every body of the world at the start of a tick, as the world sends it once
/// per tick for all modules ([`World::bodies`](crate::World::bodies)).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bodies {
    pub tick: u64,
    pub size: [i32; 3],
    /// Every non-empty cell inside the bounds, sorted z, then y, then x.
    pub cells: Vec<(Cell, Occupant)>,
    /// Objects embedded in walls.
    pub embedded: Vec<(Cell, u32)>,
    /// Value of every object, by id.
    pub object_values: Vec<(u32, f64)>,
}

impl Bodies {
    /// Sorts what arrived in any order (z, then y, then x), one body a cell.
    pub fn sort(&mut self) {
        self.cells.sort_by_key(|(c, _)| cell_order(*c));
        self.cells.dedup_by_key(|(c, _)| *c);
        self.object_values.sort_by_key(|v| v.0);
    }

    /// The value of an object (0 if it is not known).
    pub fn value_of(&self, object: u32) -> f64 {
        self.object_values.binary_search_by_key(&object, |v| v.0).map_or(0.0, |i| self.object_values[i].1)
    }
}

/// One tick's bodies, indexed for every module of a process.
#[derive(Debug)]
pub struct SharedStart {
    pub tick: u64,
    pub size: [i32; 3],
    pub physics: Physics,
    lattice: Lattice,
    /// Each module's cell, by id ([`ABSENT`]: a module the bodies do not hold).
    cells: Vec<Cell>,
    embedded: Vec<(Cell, u32)>,
    /// By object id.
    object_values: Vec<(u32, f64)>,
    /// Whether gradient questions are answered from fields (see [`dense`]).
    dense: bool,
}

impl SharedStart {
    /// Indexes `bodies` (sorted, as [`Bodies::sort`] leaves them). Module ids
    /// count from 0 up: an id beyond the number of modules the bodies hold is
    /// ignored (no real world has one, and it must not size anything).
    pub fn new(bodies: &Bodies, physics: Physics) -> SharedStart {
        let mut lattice = Lattice::new(bodies.size);
        let modules = bodies.cells.iter().filter(|(_, o)| matches!(o, Occupant::Module(_))).count();
        let mut cells = vec![ABSENT; modules];
        for &(c, o) in &bodies.cells {
            match o {
                Occupant::Module(id) if (id as usize) < modules => {
                    cells[id as usize] = c;
                    lattice.set(c, o);
                }
                Occupant::Module(_) => {}
                _ => lattice.set(c, o),
            }
        }
        SharedStart {
            tick: bodies.tick,
            size: bodies.size,
            physics,
            lattice,
            cells,
            embedded: bodies.embedded.clone(),
            object_values: bodies.object_values.clone(),
            dense: dense(bodies.size, modules, physics.gradient_range),
        }
    }

    /// Where module `id` is (`None`: not in this tick's bodies).
    pub fn cell_of(&self, id: u32) -> Option<Cell> {
        self.cells.get(id as usize).copied().filter(|&c| c != ABSENT)
    }

    /// One past the largest module id.
    pub fn modules(&self) -> usize {
        self.cells.len()
    }

    /// `near[id]`: whether module `id` is within Chebyshev distance `r` of
    /// any module `of` holds (`of[id]` true); what a process waits for from
    /// others. One [`Census`] of those modules, then a box count per module,
    /// not a cube scan per module.
    pub fn near_any(&self, of: &[bool], r: i32) -> Vec<bool> {
        let counted = (self.cells.iter().enumerate())
            .filter(|(id, _)| of.get(*id).copied().unwrap_or(false))
            .map(|(_, c)| *c)
            .filter(|&c| c != ABSENT);
        let mut census = Census::default();
        census.build(counted);
        self.cells
            .iter()
            .map(|&c| c != ABSENT && census.count(c.map(|v| v - r), c.map(|v| v + r)) > 0)
            .collect()
    }
}

/// A tick's start with one tick's gradient levels: what modules sense (with
/// this tick's levels) or move their level on from (with last tick's).
#[derive(Debug)]
pub struct Levelled {
    start: Arc<SharedStart>,
    /// By module id; a level that did not arrive is 0.
    levels: Vec<[f64; 2]>,
    /// Fields and census, built by the first module that asks (dense swarms).
    cache: SenseCache,
}

impl Levelled {
    /// `levels[id]` for module `id`: `None` (not arrived) counts as 0, as a
    /// missing neighbour's level does.
    pub fn new(start: Arc<SharedStart>, levels: &[Option<[f64; 2]>]) -> Levelled {
        let n = start.modules();
        let levels = (0..n).map(|id| levels.get(id).copied().flatten().unwrap_or([0.0; 2])).collect();
        Levelled { start, levels, cache: SenseCache::default() }
    }

    pub fn start(&self) -> &SharedStart {
        &self.start
    }

    /// What a module of this process senses: the one [`Sensed`] view.
    pub fn sensed(&self) -> Sensed<'_> {
        let s = &*self.start;
        Sensed {
            lattice: &s.lattice,
            cells: &s.cells,
            modules: s.cells.len(),
            levels: &self.levels,
            embedded: &s.embedded,
            object_values: &s.object_values,
            dense: s.dense,
            gradient_range: s.physics.gradient_range,
            cache: &self.cache,
        }
    }
}

/// Answers as [`Levelled::sensed`] does (for callers holding a `Levelled`).
impl Surroundings for Levelled {
    fn occupant(&self, c: Cell) -> Occupant {
        self.sensed().occupant(c)
    }
    fn embedded_object(&self, c: Cell) -> Option<u32> {
        self.sensed().embedded_object(c)
    }
    fn object_value(&self, object: u32) -> f64 {
        self.sensed().object_value(object)
    }
    fn gradient(&self, module: u32) -> [f64; 2] {
        self.sensed().gradient(module)
    }
    fn for_each_module_near<F: FnMut(u32, Cell)>(&self, c: Cell, r: i32, f: F) {
        self.sensed().for_each_module_near(c, r, f)
    }
    fn strongest_near(&self, module: u32, c: Cell, r: i32) -> [Option<(f64, u32, Cell)>; 2] {
        self.sensed().strongest_near(module, c, r)
    }
    fn crowding(&self, module: u32, c: Cell, r: i32) -> [u32; 6] {
        self.sensed().crowding(module, c, r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::TaskSpec;

    fn world(task: &str) -> crate::World {
        let text = std::fs::read_to_string(format!("{}/../../{task}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        TaskSpec::from_yaml(&text).unwrap().trial(0, 3).unwrap().world
    }

    #[test]
    fn near_any_agrees_with_checking_every_pair() {
        let w = world("params/tasks/tunnel.yaml");
        let start = SharedStart::new(&w.bodies(), w.physics);
        let n = start.modules();
        for r in [0, 1, 2, 5] {
            let of: Vec<bool> = (0..n).map(|id| id % 3 == 0).collect();
            let expected: Vec<bool> = (0..n as u32)
                .map(|m| {
                    let c = start.cell_of(m).unwrap();
                    (0..n as u32).any(|o| {
                        of[o as usize] && {
                            let d = start.cell_of(o).unwrap();
                            (0..3).all(|i| (c[i] - d[i]).abs() <= r)
                        }
                    })
                })
                .collect();
            assert_eq!(start.near_any(&of, r), expected, "r = {r}");
        }
    }

    #[test]
    fn module_ids_past_the_module_count_size_nothing() {
        let mut b = world("params/tasks/tunnel.yaml").bodies();
        let n = b.cells.iter().filter(|(_, o)| matches!(o, Occupant::Module(_))).count();
        for (_, o) in b.cells.iter_mut() {
            if let Occupant::Module(id) = o {
                if *id == 0 {
                    *id = u32::MAX;
                }
            }
        }
        let start = SharedStart::new(&b, crate::Physics::default());
        assert_eq!(start.modules(), n);
        assert_eq!(start.cell_of(0), None);
        assert_eq!(start.cell_of(u32::MAX), None);
    }
}
