//! The start of a tick as a swarm process holds it for all its modules: one
//! read-only index shared by every module instead of a view cut for each.
//!
//! A cut view would copy every body within reach (13^3 cells at a gradient
//! range of 5), and a module would then scan it for its gradient neighbours:
//! in a dense swarm that is every module times a thousand cells, twice a tick
//! (what the swarm did before: 14.6 ticks/s at 1,000 modules, now 210). [`SharedStart`] holds the tick's bodies as a lattice and each
//! module's cell; [`Levelled`] adds one tick's gradient levels and answers
//! everything a module senses exactly as the world's own start-of-tick view
//! does (small swarms search their module list in id order, large ones the
//! lattice; dense ones answer gradient questions from a [`Field`] built once
//! for all modules). A module's mind runs on it through
//! [`ModuleMind::advance_level`] and [`ModuleMind::decide`]; the tests in
//! `remote.rs` step a world through them and require the in-process world.
//!
//! [`ModuleMind::advance_level`]: crate::ModuleMind::advance_level
//! [`ModuleMind::decide`]: crate::ModuleMind::decide

use crate::controller::{crowding_by_visiting, strongest_by_visiting, Physics, Surroundings};
use crate::lattice::{Cell, Lattice, Occupant};
use crate::neighbourhood::{Census, Field};
use crate::remote::Bodies;
use std::sync::{Arc, OnceLock};

/// Swarms up to this size find neighbours by checking every module (as the
/// world does, and in the same order).
const PAIRWISE_MAX: usize = 64;

/// One tick's bodies, indexed for every module of a process.
#[derive(Debug)]
pub struct SharedStart {
    pub tick: u64,
    pub size: [i32; 3],
    pub physics: Physics,
    lattice: Lattice,
    /// Each module's cell, by id (`None`: a module the bodies do not hold).
    cells: Vec<Option<Cell>>,
    embedded: Vec<(Cell, u32)>,
    /// By object id.
    object_values: Vec<(u32, f64)>,
    /// Whether gradient questions are answered from fields (see [`Field::pays`]).
    dense: bool,
}

impl SharedStart {
    /// Indexes `bodies` (sorted, as [`Bodies::sort`] leaves them). Module ids
    /// count from 0 up: an id beyond the number of modules the bodies hold is
    /// ignored (no real world has one, and it must not size anything).
    pub fn new(bodies: &Bodies, physics: Physics) -> SharedStart {
        let mut lattice = Lattice::new(bodies.size);
        let modules = bodies.cells.iter().filter(|(_, o)| matches!(o, Occupant::Module(_))).count();
        let mut cells = vec![None; modules];
        for &(c, o) in &bodies.cells {
            match o {
                Occupant::Module(id) if (id as usize) < modules => {
                    cells[id as usize] = Some(c);
                    lattice.set(c, o);
                }
                Occupant::Module(_) => {}
                _ => lattice.set(c, o),
            }
        }
        let dense = modules > PAIRWISE_MAX && Field::pays(bodies.size, modules, physics.gradient_range);
        SharedStart {
            tick: bodies.tick,
            size: bodies.size,
            physics,
            lattice,
            cells,
            embedded: bodies.embedded.clone(),
            object_values: bodies.object_values.clone(),
            dense,
        }
    }

    /// Where module `id` is (`None`: not in this tick's bodies).
    pub fn cell_of(&self, id: u32) -> Option<Cell> {
        self.cells.get(id as usize).copied().flatten()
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
        let counted: Vec<Cell> = (self.cells.iter().enumerate())
            .filter(|(id, _)| of.get(*id).copied().unwrap_or(false))
            .filter_map(|(_, c)| *c)
            .collect();
        let mut census = Census::default();
        census.build(&counted);
        self.cells
            .iter()
            .map(|c| c.is_some_and(|c| census.count(c.map(|v| v - r), c.map(|v| v + r)) > 0))
            .collect()
    }

    fn for_each_module_near<F: FnMut(u32, Cell)>(&self, c: Cell, r: i32, mut f: F) {
        if self.cells.len() <= PAIRWISE_MAX {
            for (id, m) in self.cells.iter().enumerate() {
                if let Some(m) = m.filter(|m| (0..3).all(|i| (m[i] - c[i]).abs() <= r)) {
                    f(id as u32, m);
                }
            }
            return;
        }
        let lo: [i32; 3] = std::array::from_fn(|i| (c[i] - r).max(0));
        let hi: [i32; 3] = std::array::from_fn(|i| (c[i] + r).min(self.size[i] - 1));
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
}

/// A tick's start with one tick's gradient levels: what modules sense (with
/// this tick's levels) or move their level on from (with last tick's).
#[derive(Debug)]
pub struct Levelled {
    start: Arc<SharedStart>,
    /// By module id; a level that did not arrive is 0.
    levels: Vec<[f64; 2]>,
    /// Both signs' fields, built by the first module that asks (dense swarms).
    fields: OnceLock<[Field; 2]>,
    /// The modules counted, for NormalizeDensity (dense swarms, on first demand).
    census: OnceLock<Census>,
}

impl Levelled {
    /// `levels[id]` for module `id`: `None` (not arrived) counts as 0, as a
    /// missing neighbour's level does.
    pub fn new(start: Arc<SharedStart>, levels: &[Option<[f64; 2]>]) -> Levelled {
        let n = start.modules();
        let levels = (0..n).map(|id| levels.get(id).copied().flatten().unwrap_or([0.0; 2])).collect();
        Levelled { start, levels, fields: OnceLock::new(), census: OnceLock::new() }
    }

    pub fn start(&self) -> &SharedStart {
        &self.start
    }

    fn fields(&self) -> &[Field; 2] {
        self.fields.get_or_init(|| {
            let s = &self.start;
            // A module the bodies lack stands where the first one is, with no level.
            let anywhere = s.cells.iter().flatten().next().copied().unwrap_or([0; 3]);
            let cells = || s.cells.iter().map(|c| c.unwrap_or(anywhere));
            let mut levels = self.levels.clone();
            for (id, c) in s.cells.iter().enumerate() {
                if c.is_none() {
                    levels[id] = [0.0; 2];
                }
            }
            std::array::from_fn(|sign| {
                let mut f = Field::default();
                f.build(&s.lattice, cells(), &levels, sign, s.physics.gradient_range);
                f
            })
        })
    }
}

impl Surroundings for Levelled {
    fn occupant(&self, c: Cell) -> Occupant {
        self.start.lattice.get(c)
    }
    fn embedded_object(&self, c: Cell) -> Option<u32> {
        self.start.embedded.iter().find(|(e, _)| *e == c).map(|(_, o)| *o)
    }
    fn object_value(&self, object: u32) -> f64 {
        let values = &self.start.object_values;
        values.binary_search_by_key(&object, |v| v.0).map_or(0.0, |i| values[i].1)
    }
    fn gradient(&self, module: u32) -> [f64; 2] {
        self.levels.get(module as usize).copied().unwrap_or([0.0; 2])
    }
    fn for_each_module_near<F: FnMut(u32, Cell)>(&self, c: Cell, r: i32, f: F) {
        self.start.for_each_module_near(c, r, f)
    }
    fn strongest_near(&self, module: u32, c: Cell, r: i32) -> [Option<(f64, u32, Cell)>; 2] {
        if !self.start.dense || r != self.start.physics.gradient_range {
            return strongest_by_visiting(self, module, c, r);
        }
        let fields = self.fields();
        std::array::from_fn(|sign| fields[sign].strongest_other(c, module).map(|e| (e.level, e.id, e.cell)))
    }
    fn crowding(&self, module: u32, c: Cell, r: i32) -> [u32; 6] {
        if !self.start.dense {
            return crowding_by_visiting(self, module, c, r);
        }
        let census = self.census.get_or_init(|| {
            let mut census = Census::default();
            let cells: Vec<Cell> = self.start.cells.iter().flatten().copied().collect();
            census.build(&cells);
            census
        });
        census.crowding(c, r)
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
