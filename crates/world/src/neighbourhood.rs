//! The strongest positive gradient level among the *other* modules of each
//! cell's neighbourhood cube, for every cell at once: what the gradient spread
//! (phase 6) and HandleGradient ask of every module. (Levels are never below
//! 0, and a level of 0 neither spreads nor attracts: only positive ones count.)
//!
//! Asked module by module, each question scans the (2r+1)^3 cube around it:
//! in a dense swarm that is every module times a thousand cells and more
//! (r = 5: 1,331). The cube is a product of three windows, so the answer is
//! three sliding-window passes over the lattice, one per axis, each keeping
//! the best two modules (by level, then lowest id; two, so that a module can
//! leave itself out). Every module sits in one cell, so no pass sees one twice.
//! The result is exactly the scan's: `tests` compare both on random swarms.

use crate::lattice::{Cell, Lattice, Occupant};

/// A module and its level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Strongest {
    pub level: f64,
    pub id: u32,
    pub cell: Cell,
}

/// A module as the passes compare it: the rank of its level among this
/// build's distinct levels (1 for the lowest) above, `u32::MAX - id` below,
/// so a larger key is a higher level or the same level and a lower id; 0 is
/// no module. Every module has its own key, so merges are max and min, no
/// branches and no lookups.
type Key = u64;

/// No module.
const NONE: Key = 0;

fn id_of(k: Key) -> u32 {
    u32::MAX - k as u32
}

/// The best two modules of a set of cells (`a >= b`), `NONE` where there are fewer.
#[derive(Clone, Copy, Debug)]
struct Top2 {
    a: Key,
    b: Key,
}

impl Top2 {
    const EMPTY: Top2 = Top2 { a: NONE, b: NONE };

    /// The best two of both (each module is in one of them at most).
    #[inline]
    fn merge(&mut self, o: Top2) {
        let (hi, lo) = (self.a.max(o.a), self.a.min(o.a));
        self.b = lo.max(self.b.max(o.b));
        self.a = hi;
    }
}

/// For one sign of level, the best two modules of every cell's cube, over the
/// box that holds every module (and its cube).
#[derive(Clone, Debug, Default)]
pub struct Field {
    origin: Cell,
    size: [i32; 3],
    /// No module has a positive level: every answer is none.
    empty: bool,
    /// Each module's level of this sign, its key, and its cell.
    level: Vec<f64>,
    key: Vec<Key>,
    cells: Vec<Cell>,
    top: Vec<Top2>,
    scratch: Vec<Top2>,
    /// One line's block prefixes and suffixes.
    prefix: Vec<Top2>,
    suffix: Vec<Top2>,
}

impl Field {
    /// Whether building fields beats scanning each module's cube: the passes
    /// cost about `cells x (window sides)`, the scans `modules x (window volume)`.
    pub fn pays(size: [i32; 3], modules: usize, r: i32) -> bool {
        let side = |i: usize| i64::from((2 * r + 1).min(size[i]));
        let cells: i64 = size.iter().map(|&s| i64::from(s)).product();
        let passes = cells * (side(0) + side(1) + side(2));
        let scans = modules as i64 * side(0) * side(1) * side(2);
        2 * passes < scans
    }

    /// Fills the field from the modules at `cells` (module `id`'s cell is the
    /// `id`th, in `lattice`) with their levels (`levels[id][sign]`), for cubes
    /// of radius `r`.
    pub fn build(
        &mut self,
        lattice: &Lattice,
        cells: impl Iterator<Item = Cell>,
        levels: &[[f64; 2]],
        sign: usize,
        r: i32,
    ) {
        self.empty = !levels.iter().any(|l| l[sign] > 0.0);
        if self.empty {
            return;
        }
        self.level.clear();
        self.level.extend(levels.iter().map(|l| l[sign]));
        self.cells.clear();
        self.cells.extend(cells);
        self.fill(lattice, r);
    }

    /// [`Field::build`] once `level` and `cells` hold this build's modules.
    fn fill(&mut self, lattice: &Lattice, r: i32) {
        let cells = &self.cells;
        // The box of every module, grown by r and clipped to the world: queries
        // and contributions both lie inside it.
        let world = lattice.size();
        let (mut lo, mut hi) = (cells[0], cells[0]);
        for c in cells {
            for i in 0..3 {
                lo[i] = lo[i].min(c[i]);
                hi[i] = hi[i].max(c[i]);
            }
        }
        let lo: Cell = std::array::from_fn(|i| (lo[i] - r).max(0));
        let hi: Cell = std::array::from_fn(|i| (hi[i] + r).min(world[i] - 1));
        let size: [i32; 3] = std::array::from_fn(|i| hi[i] - lo[i] + 1);
        self.origin = lo;
        self.size = size;
        let n = size.iter().map(|&s| s as usize).product();
        self.top.clear();
        self.top.resize(n, Top2::EMPTY);
        self.scratch.clear();
        self.scratch.resize(n, Top2::EMPTY);
        // Ranks of the distinct positive levels (positive floats order as their bits).
        let mut ranks: Vec<u64> = self.level.iter().filter(|&&l| l > 0.0).map(|l| l.to_bits()).collect();
        ranks.sort_unstable();
        ranks.dedup();
        self.key.clear();
        self.key.extend(self.level.iter().enumerate().map(
            |(id, l)| match ranks.binary_search(&l.to_bits()) {
                Ok(rank) if *l > 0.0 => ((rank as u64 + 1) << 32) | u64::from(u32::MAX - id as u32),
                _ => NONE,
            },
        ));
        for id in 0..self.cells.len() {
            if self.key[id] != NONE {
                let c = self.cells[id];
                debug_assert_eq!(lattice.get(c), Occupant::Module(id as u32));
                let i = self.index(c);
                self.top[i].a = self.key[id];
            }
        }
        let stride = [1usize, size[0] as usize, (size[0] * size[1]) as usize];
        let r = r.max(0) as usize;
        for axis in 0..3 {
            let (len, step) = (size[axis] as usize, stride[axis]);
            // Every line along `axis`: its first cell has coordinate 0 on that axis.
            for start in (0..n).filter(|s| (s / step) % len == 0) {
                window_line(
                    &self.top,
                    &mut self.scratch,
                    &mut self.prefix,
                    &mut self.suffix,
                    [start, step, len, r],
                );
            }
            std::mem::swap(&mut self.top, &mut self.scratch);
        }
    }

    #[inline]
    fn index(&self, c: Cell) -> usize {
        let d: [usize; 3] = std::array::from_fn(|i| (c[i] - self.origin[i]) as usize);
        (d[2] * self.size[1] as usize + d[1]) * self.size[0] as usize + d[0]
    }

    /// The strongest module with a positive level, other than `id`, within the
    /// cube around `c` (the cell of a module the field was built with).
    #[inline]
    pub fn strongest_other(&self, c: Cell, id: u32) -> Option<Strongest> {
        if self.empty {
            return None;
        }
        let t = self.top[self.index(c)];
        let k = if t.a != NONE && id_of(t.a) == id { t.b } else { t.a };
        (k != NONE).then(|| {
            let e = id_of(k) as usize;
            Strongest { level: self.level[e], id: e as u32, cell: self.cells[e] }
        })
    }
}

/// One line's windows of `w = 2r + 1` cells, from `top` into `out` (van Herk /
/// Gil-Werman): the line padded with r empty cells each side is cut into blocks
/// of w; a window is the suffix of one block and the prefix of the next, two
/// disjoint runs, so no module is counted twice and each cell costs a few
/// merges whatever r is. `line` is `[start, step, len, r]`.
fn window_line(
    top: &[Top2],
    out: &mut [Top2],
    prefix: &mut Vec<Top2>,
    suffix: &mut Vec<Top2>,
    [start, step, len, r]: [usize; 4],
) {
    let (w, padded) = (2 * r + 1, len + 2 * r);
    let at = |j: usize| if j < r || j >= r + len { Top2::EMPTY } else { top[start + (j - r) * step] };
    prefix.clear();
    prefix.resize(padded, Top2::EMPTY);
    suffix.clear();
    suffix.resize(padded, Top2::EMPTY);
    for j in 0..padded {
        let mut t = if j % w == 0 { Top2::EMPTY } else { prefix[j - 1] };
        t.merge(at(j));
        prefix[j] = t;
    }
    for j in (0..padded).rev() {
        let mut t = if j % w == w - 1 || j == padded - 1 { Top2::EMPTY } else { suffix[j + 1] };
        t.merge(at(j));
        suffix[j] = t;
    }
    for k in 0..len {
        // Cell k's window is padded[k ..= k + 2r].
        let mut t = suffix[k];
        if k % w != 0 {
            t.merge(prefix[k + 2 * r]);
        }
        out[start + k * step] = t;
    }
}

/// How many modules lie in any box, from a summed-area table over the box
/// that holds every module: what NormalizeDensity asks of every module (the
/// modules in each half of its sensing cube), in eight lookups instead of a
/// scan of the (2r+1)^3 cube. Counts are integers: exactly the scan's.
#[derive(Clone, Debug, Default)]
pub struct Census {
    origin: Cell,
    size: [i32; 3],
    /// `sums[(z * (sy + 1) + y) * (sx + 1) + x]`: modules in `origin ..< origin + (x, y, z)`.
    sums: Vec<u32>,
}

impl Census {
    /// Counts the modules at `cells`.
    pub fn build(&mut self, cells: impl Iterator<Item = Cell> + Clone) {
        let Some(first) = cells.clone().next() else {
            self.size = [0; 3];
            return;
        };
        let (mut lo, mut hi) = (first, first);
        for c in cells.clone() {
            for i in 0..3 {
                lo[i] = lo[i].min(c[i]);
                hi[i] = hi[i].max(c[i]);
            }
        }
        self.origin = lo;
        self.size = std::array::from_fn(|i| hi[i] - lo[i] + 1);
        let [sx, sy, sz] = self.size.map(|s| s as usize + 1);
        self.sums.clear();
        self.sums.resize(sx * sy * sz, 0);
        for c in cells {
            let d: [usize; 3] = std::array::from_fn(|i| (c[i] - lo[i]) as usize + 1);
            self.sums[(d[2] * sy + d[1]) * sx + d[0]] += 1;
        }
        // Prefix sums along each axis in turn (in index order, so the cell one
        // step back along the axis is already summed).
        let (sides, strides) = ([sx, sy, sz], [1, sx, sx * sy]);
        for axis in 0..3 {
            let step = strides[axis];
            for i in 0..self.sums.len() {
                if (i / step) % sides[axis] != 0 {
                    self.sums[i] += self.sums[i - step];
                }
            }
        }
    }

    /// Modules in the box `lo ..= hi` (any box: what lies outside the
    /// modules' box holds none).
    pub fn count(&self, lo: Cell, hi: Cell) -> u32 {
        let [sx, sy, _] = self.size.map(|s| s as usize + 1);
        let mut a = [0usize; 3];
        let mut b = [0usize; 3];
        for i in 0..3 {
            // Prefix coordinates: [a, b) in cells of the modules' box.
            let l = (lo[i] - self.origin[i]).clamp(0, self.size[i]);
            let h = (hi[i] - self.origin[i] + 1).clamp(0, self.size[i]);
            if h <= l {
                return 0;
            }
            (a[i], b[i]) = (l as usize, h as usize);
        }
        let at = |x: usize, y: usize, z: usize| i64::from(self.sums[(z * sy + y) * sx + x]);
        let n = at(b[0], b[1], b[2]) - at(a[0], b[1], b[2]) - at(b[0], a[1], b[2]) - at(b[0], b[1], a[2])
            + at(a[0], a[1], b[2])
            + at(a[0], b[1], a[2])
            + at(b[0], a[1], a[2])
            - at(a[0], a[1], a[2]);
        n as u32
    }

    /// The modules in each horizontal half of the cube of radius `r` around
    /// `c`, by face (+Y, -Y, +X, -X; the vertical faces count 0): what
    /// [`crate::Surroundings::crowding`] answers.
    pub fn crowding(&self, c: Cell, r: i32) -> [u32; 6] {
        let (lo, hi) = (c.map(|v| v - r), c.map(|v| v + r));
        let mut counts = [0u32; 6];
        let with = |i: usize, from: i32, to: i32| {
            let (mut l, mut h) = (lo, hi);
            (l[i], h[i]) = (from, to);
            (l, h)
        };
        for (face, (l, h)) in [
            (telecube_program::Dir::PY, with(1, c[1] + 1, hi[1])),
            (telecube_program::Dir::NY, with(1, lo[1], c[1] - 1)),
            (telecube_program::Dir::PX, with(0, c[0] + 1, hi[0])),
            (telecube_program::Dir::NX, with(0, lo[0], c[0] - 1)),
        ] {
            counts[face.index()] = self.count(l, h);
        }
        counts
    }
}

/// The same question answered by scanning the cube, module by module: the
/// definition the field must agree with (levels of 0 do not count).
pub fn strongest_other_by_scan(
    lattice: &Lattice,
    levels: &[[f64; 2]],
    sign: usize,
    c: Cell,
    id: u32,
    r: i32,
) -> Option<Strongest> {
    let size = lattice.size();
    let mut best: Option<Strongest> = None;
    for z in (c[2] - r).max(0)..=(c[2] + r).min(size[2] - 1) {
        for y in (c[1] - r).max(0)..=(c[1] + r).min(size[1] - 1) {
            for x in (c[0] - r).max(0)..=(c[0] + r).min(size[0] - 1) {
                if let Occupant::Module(m) = lattice.get([x, y, z]) {
                    let level = levels[m as usize][sign];
                    let better = best.is_none_or(|b| level > b.level || (level == b.level && m < b.id));
                    if m != id && level > 0.0 && better {
                        best = Some(Strongest { level, id: m, cell: [x, y, z] });
                    }
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Random swarms (dense and sparse), levels on a coarse grid so that ties
    /// are common: the field answers every module as the scan does.
    #[test]
    fn the_field_agrees_with_the_scan() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        for trial in 0..60 {
            let size = [rng.random_range(1..14), rng.random_range(1..10), rng.random_range(1..8)];
            let mut lattice = Lattice::new(size);
            let density = rng.random_range(0.05..1.0);
            let mut cells = Vec::new();
            for z in 0..size[2] {
                for y in 0..size[1] {
                    for x in 0..size[0] {
                        if rng.random_bool(density) {
                            lattice.set([x, y, z], Occupant::Module(cells.len() as u32));
                            cells.push([x, y, z]);
                        } else if rng.random_bool(0.1) {
                            lattice.set([x, y, z], Occupant::Wall);
                        }
                    }
                }
            }
            let levels: Vec<[f64; 2]> = cells
                .iter()
                .map(|_| [rng.random_range(0..4) as f64 * 0.25, rng.random_range(0..3) as f64 * 0.5])
                .collect();
            let r = rng.random_range(1..6);
            for sign in 0..2 {
                let mut field = Field::default();
                field.build(&lattice, cells.iter().copied(), &levels, sign, r);
                for (id, &c) in cells.iter().enumerate() {
                    let id = id as u32;
                    assert_eq!(
                        field.strongest_other(c, id),
                        strongest_other_by_scan(&lattice, &levels, sign, c, id, r),
                        "trial {trial}: size {size:?}, r {r}, module {id} at {c:?}, sign {sign}"
                    );
                }
            }
        }
    }

    /// Random swarms: the census counts each half of every module's cube (and
    /// of cells beside the swarm, past the world's edges) as a scan does.
    #[test]
    fn the_census_agrees_with_the_scan() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
        for trial in 0..60 {
            let size = [rng.random_range(1..14), rng.random_range(1..10), rng.random_range(1..8)];
            let density = rng.random_range(0.05..1.0);
            let mut cells = Vec::new();
            for z in 0..size[2] {
                for y in 0..size[1] {
                    for x in 0..size[0] {
                        if rng.random_bool(density) {
                            cells.push([x, y, z]);
                        }
                    }
                }
            }
            let mut census = Census::default();
            census.build(cells.iter().copied());
            let r = rng.random_range(1..5);
            for _ in 0..40 {
                let c = [
                    rng.random_range(-2..size[0] + 2),
                    rng.random_range(-2..size[1] + 2),
                    rng.random_range(-2..size[2] + 2),
                ];
                let mut expected = [0u32; 6];
                for m in cells.iter().filter(|m| (0..3).all(|i| (m[i] - c[i]).abs() <= r)) {
                    let (dx, dy) = (m[0] - c[0], m[1] - c[1]);
                    expected[telecube_program::Dir::PY.index()] += u32::from(dy > 0);
                    expected[telecube_program::Dir::NY.index()] += u32::from(dy < 0);
                    expected[telecube_program::Dir::PX.index()] += u32::from(dx > 0);
                    expected[telecube_program::Dir::NX.index()] += u32::from(dx < 0);
                }
                assert_eq!(
                    census.crowding(c, r),
                    expected,
                    "trial {trial}: size {size:?}, r {r}, cell {c:?}"
                );
            }
        }
        let mut none = Census::default();
        none.build(std::iter::empty());
        assert_eq!(none.crowding([0; 3], 2), [0; 6]);
    }

    #[test]
    fn fields_pay_in_dense_swarms_only() {
        assert!(Field::pays([40, 20, 12], 1000, 5));
        assert!(!Field::pays([40, 20, 2], 100, 5));
        assert!(!Field::pays([40, 10, 2], 9, 5));
    }
}
