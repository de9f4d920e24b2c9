//! The lattice: a bounded 3-D grid of cells, each empty, wall, a module or an
//! object. Everything outside the bounds is wall. Objects "in" a wall (the
//! tunnel's) are not in the grid: they sit in a wall cell, can be sensed, and
//! never block anything.

use serde::{Deserialize, Serialize};
use telecube_program::Dir;

/// A cell coordinate.
pub type Cell = [i32; 3];

/// `c` moved `k` steps along `d`.
#[inline]
pub fn step(c: Cell, d: Dir, k: i32) -> Cell {
    let o = d.offset();
    [c[0] + o[0] * k, c[1] + o[1] * k, c[2] + o[2] * k]
}

/// Euclidean distance between cell centres.
pub fn distance(a: Cell, b: Cell) -> f64 {
    let d: [f64; 3] = std::array::from_fn(|i| (a[i] - b[i]) as f64);
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// What occupies a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Occupant {
    Empty,
    Wall,
    Module(u32),
    Object(u32),
}

/// An object: a body with a value attribute that gravity pulls down.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Object {
    pub cell: Cell,
    pub value: f64,
    /// Sits in a wall: sensed by adjacent modules, never blocks or falls.
    pub embedded: bool,
}

/// The grid of cells inside the world's bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct Lattice {
    size: [i32; 3],
    /// Each cell's occupant in four bytes ([`Packed`]): dense swarms read the
    /// lattice at random, and half the bytes keep twice the cells in cache.
    cells: Vec<Packed>,
}

/// An [`Occupant`] in 32 bits: 0 empty, 1 wall, `2 + 2 id` module `id`,
/// `3 + 2 id` object `id` (ids below 2^31 - 1; a world has fewer than 2^24 cells).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Packed(u32);

impl Packed {
    #[inline]
    fn pack(o: Occupant) -> Packed {
        Packed(match o {
            Occupant::Empty => 0,
            Occupant::Wall => 1,
            Occupant::Module(id) => 2 + 2 * id,
            Occupant::Object(id) => 3 + 2 * id,
        })
    }

    #[inline]
    fn unpack(self) -> Occupant {
        match self.0 {
            0 => Occupant::Empty,
            1 => Occupant::Wall,
            v if v & 1 == 0 => Occupant::Module((v - 2) / 2),
            v => Occupant::Object((v - 3) / 2),
        }
    }
}

impl Lattice {
    /// An empty lattice of `size` cells (each dimension at least 1).
    pub fn new(size: [i32; 3]) -> Lattice {
        let n = size.iter().map(|&s| s.max(1) as usize).product();
        Lattice { size: size.map(|s| s.max(1)), cells: vec![Packed::pack(Occupant::Empty); n] }
    }

    pub fn size(&self) -> [i32; 3] {
        self.size
    }

    #[inline]
    pub fn contains(&self, c: Cell) -> bool {
        // One unsigned comparison per axis: a negative coordinate wraps past every size.
        (c[0] as u32) < self.size[0] as u32
            && (c[1] as u32) < self.size[1] as u32
            && (c[2] as u32) < self.size[2] as u32
    }

    #[inline]
    fn index(&self, c: Cell) -> usize {
        (c[2] as usize * self.size[1] as usize + c[1] as usize) * self.size[0] as usize + c[0] as usize
    }

    /// The occupant of a cell; outside the bounds is wall.
    #[inline]
    pub fn get(&self, c: Cell) -> Occupant {
        if self.contains(c) {
            self.cells[self.index(c)].unpack()
        } else {
            Occupant::Wall
        }
    }

    /// Sets a cell inside the bounds; cells outside are ignored (they are wall).
    pub fn set(&mut self, c: Cell, o: Occupant) {
        if self.contains(c) {
            debug_assert!(!matches!(o, Occupant::Module(id) | Occupant::Object(id) if id >= i32::MAX as u32));
            let i = self.index(c);
            self.cells[i] = Packed::pack(o);
        }
    }

    /// Every cell inside the bounds, in index order.
    pub fn cells(&self) -> impl Iterator<Item = (Cell, Occupant)> + '_ {
        let [sx, sy, _] = self.size;
        self.cells.iter().enumerate().map(move |(i, o)| {
            let i = i as i32;
            ([i % sx, (i / sx) % sy, i / (sx * sy)], o.unpack())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outside_is_wall_and_index_round_trips() {
        let mut l = Lattice::new([4, 3, 2]);
        assert_eq!(l.get([-1, 0, 0]), Occupant::Wall);
        assert_eq!(l.get([0, 3, 0]), Occupant::Wall);
        l.set([3, 2, 1], Occupant::Module(7));
        assert_eq!(l.get([3, 2, 1]), Occupant::Module(7));
        let found: Vec<_> = l.cells().filter(|(_, o)| *o != Occupant::Empty).collect();
        assert_eq!(found, vec![([3, 2, 1], Occupant::Module(7))]);
        assert_eq!(step([1, 1, 1], Dir::NZ, 2), [1, 1, -1]);
    }

    #[test]
    fn occupants_pack_and_unpack() {
        for o in [
            Occupant::Empty,
            Occupant::Wall,
            Occupant::Module(0),
            Occupant::Object(0),
            Occupant::Module(1 << 21),
            Occupant::Object(i32::MAX as u32 - 1),
        ] {
            assert_eq!(Packed::pack(o).unpack(), o);
        }
    }
}
