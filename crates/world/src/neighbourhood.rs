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

/// No module.
const NONE: u32 = u32::MAX;

/// The best two module ids of a set of cells, `NONE` where there are fewer.
/// Eight bytes: the passes move these, not levels and cells.
#[derive(Clone, Copy, Debug)]
struct Top2 {
    a: u32,
    b: u32,
}

/// `x` before `y`: a higher level, or the same level and a lower id (none last).
#[inline]
fn beats(level: &[f64], x: u32, y: u32) -> bool {
    if x == NONE {
        return false;
    }
    if y == NONE {
        return true;
    }
    let (lx, ly) = (level[x as usize], level[y as usize]);
    lx > ly || (lx == ly && x < y)
}

impl Top2 {
    const EMPTY: Top2 = Top2 { a: NONE, b: NONE };

    #[inline]
    fn merge(&mut self, o: Top2, level: &[f64]) {
        self.push(o.a, level);
        self.push(o.b, level);
    }

    #[inline]
    fn push(&mut self, e: u32, level: &[f64]) {
        if beats(level, e, self.a) {
            self.b = self.a;
            self.a = e;
        } else if beats(level, e, self.b) {
            self.b = e;
        }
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
    /// Each module's level of this sign, and its cell.
    level: Vec<f64>,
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
        for id in 0..self.cells.len() {
            if self.level[id] > 0.0 {
                let c = self.cells[id];
                debug_assert_eq!(lattice.get(c), Occupant::Module(id as u32));
                let i = self.index(c);
                self.top[i].a = id as u32;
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
                    &self.level,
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
        let e = if t.a == id { t.b } else { t.a };
        (e != NONE).then(|| Strongest { level: self.level[e as usize], id: e, cell: self.cells[e as usize] })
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
    level: &[f64],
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
        t.merge(at(j), level);
        prefix[j] = t;
    }
    for j in (0..padded).rev() {
        let mut t = if j % w == w - 1 || j == padded - 1 { Top2::EMPTY } else { suffix[j + 1] };
        t.merge(at(j), level);
        suffix[j] = t;
    }
    for k in 0..len {
        // Cell k's window is padded[k ..= k + 2r].
        let mut t = suffix[k];
        if k % w != 0 {
            t.merge(prefix[k + 2 * r], level);
        }
        out[start + k * step] = t;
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

    #[test]
    fn fields_pay_in_dense_swarms_only() {
        assert!(Field::pays([40, 20, 12], 1000, 5));
        assert!(!Field::pays([40, 20, 2], 100, 5));
        assert!(!Field::pays([40, 10, 2], 9, 5));
    }
}
