//! The strongest positive gradient level among the *other* modules of each
//! cell's neighbourhood cube, for every cell at once: what the gradient spread
//! (phase 6) and HandleGradient ask of every module. (Levels are never below
//! 0, and a level of 0 neither spreads nor attracts: only positive ones count.)
//!
//! Asked module by module, each question scans the (2r+1)^3 cube around it:
//! in a dense swarm that is every module times a thousand cells and more
//! (r = 5: 1,331). The cube is a product of three windows, so the answer is
//! three window passes, one per axis, each keeping the best two modules (by
//! level, then lowest id; two, so that a module can leave itself out). Every
//! module sits in one cell, so no pass sees one twice. The first pass (along
//! X) is written from the modules themselves, each into the 2r+1 cells of its
//! row it reaches; the other two slide over whole rows and planes at once,
//! cell by cell the same few max/min operations, which the compiler turns
//! into vector code. The result is exactly the scan's: `tests` compare both
//! on random swarms.

use crate::lattice::{Cell, Lattice, Occupant};

/// A module and its level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Strongest {
    pub level: f64,
    pub id: u32,
    pub cell: Cell,
}

/// A module as the passes compare it: the rank of its level among the build's
/// distinct levels (1 for the lowest) in the high bits, `mask - id` in the
/// low `id_bits`, so a larger key is a higher level or the same level and a
/// lower id; 0 is no module. Every module has its own key, so merges are max
/// and min, no branches and no lookups. Keys are 32 bits where the ranks fit
/// (vector lanes twice as many as 64 bits), else 64.
trait Key: Copy + Ord + Default + std::fmt::Debug {
    /// Bits a key may use (the sign bit stays clear: signed max and min are
    /// the vector instructions every x86-64 has).
    const BITS: u32;
    fn from_u64(v: u64) -> Self;
    fn to_u64(self) -> u64;
}

/// [`Key`] for a signed integer type: every bit but the sign's.
macro_rules! signed_key {
    ($t:ty) => {
        impl Key for $t {
            const BITS: u32 = <$t>::BITS - 1;
            fn from_u64(v: u64) -> Self {
                v as $t
            }
            fn to_u64(self) -> u64 {
                self as u64
            }
        }
    };
}
signed_key!(i32);
signed_key!(i64);

/// Distinct levels a build gathers one by one before it sorts them all instead.
const FEW_LEVELS: usize = 32;

/// Lanes one window pass slides at a time (its buffers hold this many per element).
const CHUNK: usize = 512;

/// The best two keys of every cell of a box (`a >= b`; 0 where there are
/// fewer), with the buffers the passes use.
#[derive(Clone, Debug, Default)]
struct Planes<K> {
    a: Vec<K>,
    b: Vec<K>,
    /// One chunk of lines' block prefixes and suffixes.
    pre: (Vec<K>, Vec<K>),
    suf: (Vec<K>, Vec<K>),
}

/// For one sign of level, the best two modules of every cell's cube, over the
/// box that holds every module (and its cube).
#[derive(Clone, Debug, Default)]
pub struct Field {
    origin: Cell,
    size: [i32; 3],
    /// No module has a positive level: every answer is none.
    empty: bool,
    /// Bits of a key that hold the module (the rest hold the level's rank).
    id_bits: u32,
    /// Which keys this build uses: 32 bits where the ranks fit, else 64.
    wide: bool,
    narrow_keys: Planes<i32>,
    wide_keys: Planes<i64>,
    ranks: Vec<u64>,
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
    /// `id`th, in `lattice`; a cell outside the lattice is a module the view
    /// lacks) with their levels (`levels[id][sign]`; missing: 0), for cubes of
    /// radius `r`. The field keeps no copy of either: answers name a module by id.
    pub fn build(&mut self, lattice: &Lattice, cells: &[Cell], levels: &[[f64; 2]], sign: usize, r: i32) {
        self.build_keyed(lattice, cells, levels, sign, r, false);
    }

    /// [`Field::build`], with 64-bit keys if `wide` even where 32 would do.
    fn build_keyed(
        &mut self,
        lattice: &Lattice,
        cells: &[Cell],
        levels: &[[f64; 2]],
        sign: usize,
        r: i32,
        wide: bool,
    ) {
        let level = |id: usize| levels.get(id).map_or(0.0, |l| l[sign]);
        let present = || cells.iter().enumerate().filter(|(_, &c)| lattice.contains(c));
        self.empty = !present().any(|(id, _)| level(id) > 0.0);
        if self.empty {
            return;
        }
        // The box of every module, grown by r and clipped to the world: queries
        // and contributions both lie inside it.
        let world = lattice.size();
        let (mut lo, mut hi) = (world, [0; 3]);
        for (_, c) in present() {
            for i in 0..3 {
                lo[i] = lo[i].min(c[i]);
                hi[i] = hi[i].max(c[i]);
            }
        }
        let lo: Cell = std::array::from_fn(|i| (lo[i] - r).max(0));
        let hi: Cell = std::array::from_fn(|i| (hi[i] + r).min(world[i] - 1));
        self.origin = lo;
        self.size = std::array::from_fn(|i| hi[i] - lo[i] + 1);
        // Ranks of the distinct positive levels (positive floats order as their
        // bits). Gradients have few (one per hop): gather them in a short
        // sorted list, and sort every level only where they turn out many.
        self.ranks.clear();
        let positive = || present().map(|(id, _)| level(id)).filter(|&l| l > 0.0);
        let mut last = None;
        for l in positive() {
            let bits = l.to_bits();
            if last == Some(bits) {
                continue;
            }
            last = Some(bits);
            if let Err(i) = self.ranks.binary_search(&bits) {
                if self.ranks.len() == FEW_LEVELS {
                    self.ranks.clear();
                    self.ranks.extend(positive().map(f64::to_bits));
                    self.ranks.sort_unstable();
                    self.ranks.dedup();
                    break;
                }
                self.ranks.insert(i, bits);
            }
        }
        self.id_bits = u64::BITS - (cells.len() as u64).leading_zeros();
        let rank_bits = u64::BITS - (self.ranks.len() as u64).leading_zeros();
        self.wide = wide || self.id_bits + rank_bits > <i32 as Key>::BITS;
        let r = r.max(0) as usize;
        let modules = present().map(|(id, &c)| (id, c, level(id)));
        if self.wide {
            let mut planes = std::mem::take(&mut self.wide_keys);
            self.fill_planes(&mut planes, lattice, modules, r);
            self.wide_keys = planes;
        } else {
            let mut planes = std::mem::take(&mut self.narrow_keys);
            self.fill_planes(&mut planes, lattice, modules, r);
            self.narrow_keys = planes;
        }
    }

    /// Fills `p` from `modules` (id, cell, level), the box and ranks set.
    fn fill_planes<K: Key>(
        &self,
        p: &mut Planes<K>,
        lattice: &Lattice,
        modules: impl Iterator<Item = (usize, Cell, f64)>,
        r: usize,
    ) {
        let [sx, sy, sz] = self.size.map(|s| s as usize);
        let n = sx * sy * sz;
        let mask = (1u64 << self.id_bits) - 1;
        for v in [&mut p.a, &mut p.b] {
            v.clear();
            v.resize(n, K::default());
        }
        // Along X, from the modules: each reaches the cells of its row within r.
        for (id, c, level) in modules {
            if level <= 0.0 {
                continue;
            }
            debug_assert_eq!(lattice.get(c), Occupant::Module(id as u32));
            let bits = level.to_bits();
            let below = if self.ranks.len() <= FEW_LEVELS {
                self.ranks.iter().filter(|&&r| r < bits).count()
            } else {
                self.ranks.partition_point(|&r| r < bits)
            };
            let key = K::from_u64(((below as u64 + 1) << self.id_bits) | (mask - id as u64));
            let row = self.index([self.origin[0], c[1], c[2]]);
            let x = (c[0] - self.origin[0]) as usize;
            let reach = row + x.saturating_sub(r)..=row + (x + r).min(sx - 1);
            for (a, b) in p.a[reach.clone()].iter_mut().zip(&mut p.b[reach]) {
                // The best two of these and one more module.
                (*a, *b) = ((*a).max(key), (*b).max((*a).min(key)));
            }
        }
        // Along Y, plane by plane (a line's elements are rows); then along Z
        // over the whole box (elements are planes); each in place.
        for z in 0..sz {
            let lines = Lines { base: z * sx * sy, step: sx, len: sy, lanes: sx, r };
            lines.window((&mut p.a, &mut p.b), &mut p.pre, &mut p.suf);
        }
        let lines = Lines { base: 0, step: sx * sy, len: sz, lanes: sx * sy, r };
        lines.window((&mut p.a, &mut p.b), &mut p.pre, &mut p.suf);
    }

    #[inline]
    fn index(&self, c: Cell) -> usize {
        let d: [usize; 3] = std::array::from_fn(|i| (c[i] - self.origin[i]) as usize);
        (d[2] * self.size[1] as usize + d[1]) * self.size[0] as usize + d[0]
    }

    /// The key of the strongest module with a positive level, other than `id`,
    /// within the cube around `c` (the cell of a module the field was built
    /// with); 0 for none.
    #[inline]
    fn strongest_key(&self, c: Cell, id: u32) -> u64 {
        if self.empty {
            return 0;
        }
        let i = self.index(c);
        let (a, b) = if self.wide {
            (self.wide_keys.a[i].to_u64(), self.wide_keys.b[i].to_u64())
        } else {
            (self.narrow_keys.a[i].to_u64(), self.narrow_keys.b[i].to_u64())
        };
        if a != 0 && self.id_of(a) == id {
            b
        } else {
            a
        }
    }

    #[inline]
    fn id_of(&self, key: u64) -> u32 {
        let mask = (1u64 << self.id_bits) - 1;
        (mask - (key & mask)) as u32
    }

    /// The strongest module with a positive level, other than `id`, within the
    /// cube around `c` (the cell of a module the field was built with).
    /// `cells` are those the field was built from.
    #[inline]
    pub fn strongest_other(&self, c: Cell, id: u32, cells: &[Cell]) -> Option<Strongest> {
        let k = self.strongest_key(c, id);
        (k != 0).then(|| {
            let e = self.id_of(k);
            Strongest { level: self.level_of(k), id: e, cell: cells[e as usize] }
        })
    }

    /// The level a key stands for (0 for none).
    #[inline]
    fn level_of(&self, key: u64) -> f64 {
        match (key >> self.id_bits) as usize {
            0 => 0.0,
            rank => f64::from_bits(self.ranks[rank - 1]),
        }
    }

    /// The level of [`Field::strongest_other`] (0 for none), read from the
    /// key's rank: no lookup by module, which in a large swarm is a cache miss.
    #[inline]
    pub fn strongest_level_other(&self, c: Cell, id: u32) -> f64 {
        self.level_of(self.strongest_key(c, id))
    }
}

/// A set of parallel lines through a box: line `l` (of `lanes`) has `len`
/// elements, element `j` at `base + j * step + l`; the lanes of one element
/// lie side by side, so each step below is the same operation over a run of
/// lanes.
struct Lines {
    base: usize,
    step: usize,
    len: usize,
    lanes: usize,
    r: usize,
}

impl Lines {
    /// Every line's windows of `w = 2r + 1` elements, in place in `keys`
    /// (van Herk / Gil-Werman): the line padded with r empty elements each side
    /// is cut into blocks of w; a window is the suffix of one block and the
    /// prefix of the next, two disjoint runs, so no module is counted twice and
    /// each element costs three merges whatever r is. Lanes go `CHUNK` at a time.
    fn window<K: Key>(
        &self,
        keys: (&mut [K], &mut [K]),
        pre: &mut (Vec<K>, Vec<K>),
        suf: &mut (Vec<K>, Vec<K>),
    ) {
        let Lines { base, step, len, lanes, r } = *self;
        let w = 2 * r + 1;
        // Element j of a line is padded element j + r. Only the real elements'
        // prefixes and suffixes are kept: a padding element adds nothing, so
        // a suffix read in the leading padding is element 0's, and a prefix
        // read in the trailing padding is the last element's (or none, past
        // the last element's block).
        let block_start = |j: usize| (j + r) / w;
        let (ka, kb) = keys;
        for from in (0..lanes).step_by(CHUNK) {
            let width = CHUNK.min(lanes - from);
            // Every element of these is written before it is read.
            for v in [&mut pre.0, &mut pre.1, &mut suf.0, &mut suf.1] {
                v.resize(v.len().max(len * width), K::default());
            }
            {
                let (ka, kb) = (&*ka, &*kb);
                let element = |j: usize| {
                    let at = base + j * step + from;
                    Some((&ka[at..at + width], &kb[at..at + width]))
                };
                for j in 0..len {
                    let ((head_a, row_a), (head_b, row_b)) =
                        (pre.0.split_at_mut(j * width), pre.1.split_at_mut(j * width));
                    let out = (&mut row_a[..width], &mut row_b[..width]);
                    let before = (j > 0 && (j + r) % w != 0)
                        .then(|| (&head_a[(j - 1) * width..], &head_b[(j - 1) * width..]));
                    combine(before, element(j), out);
                }
                for j in (0..len).rev() {
                    let ((row_a, tail_a), (row_b, tail_b)) =
                        (suf.0.split_at_mut((j + 1) * width), suf.1.split_at_mut((j + 1) * width));
                    let out = (&mut row_a[j * width..], &mut row_b[j * width..]);
                    let after =
                        (j + 1 < len && (j + r) % w != w - 1).then(|| (&tail_a[..width], &tail_b[..width]));
                    combine(after, element(j), out);
                }
            }
            // The chunk's elements are all in the prefixes and suffixes now:
            // its windows overwrite them in place.
            for k in 0..len {
                // Element k's window is padded elements k ..= k + 2r: the
                // suffix of the block padded k is in, and unless that block
                // starts at k, the prefix of the next up to padded k + 2r
                // (element k + r).
                let at = base + k * step + from;
                let out = (&mut ka[at..at + width], &mut kb[at..at + width]);
                let left = row(suf, k.saturating_sub(r), width);
                let right = match k + r {
                    _ if k % w == 0 => None,
                    j if j < len => Some(row(pre, j, width)),
                    j if block_start(len - 1) == block_start(j) => Some(row(pre, len - 1, width)),
                    _ => None,
                };
                combine(Some(left), right, out);
            }
        }
    }
}

/// The both-present case of [`combine`], in the widest vector instructions
/// the machine has (chosen once, at run time).
#[multiversion::multiversion(targets("x86_64+avx2", "x86_64+sse4.1"))]
fn merge_lanes<K: Key>((xa, xb): (&[K], &[K]), (ya, yb): (&[K], &[K]), (oa, ob): (&mut [K], &mut [K])) {
    let n = oa.len();
    let (xa, xb, ya, yb, ob) = (&xa[..n], &xb[..n], &ya[..n], &yb[..n], &mut ob[..n]);
    for i in 0..n {
        // Each module is in one of them at most.
        let (hi, lo) = (xa[i].max(ya[i]), xa[i].min(ya[i]));
        ob[i] = lo.max(xb[i].max(yb[i]));
        oa[i] = hi;
    }
}

/// Element `j`'s lanes in a chunk's prefixes or suffixes.
fn row<K>(v: &(Vec<K>, Vec<K>), j: usize, width: usize) -> (&[K], &[K]) {
    (&v.0[j * width..][..width], &v.1[j * width..][..width])
}

/// `out` = the best two of `x` and `y` lane by lane (none: no modules).
#[inline]
fn combine<K: Key>(x: Option<(&[K], &[K])>, y: Option<(&[K], &[K])>, out: (&mut [K], &mut [K])) {
    let (oa, ob) = out;
    match (x, y) {
        (Some(x), Some(y)) => merge_lanes(x, y, (oa, ob)),
        (Some((a, b)), None) | (None, Some((a, b))) => {
            oa.copy_from_slice(&a[..oa.len()]);
            ob.copy_from_slice(&b[..ob.len()]);
        }
        (None, None) => {
            oa.fill(K::default());
            ob.fill(K::default());
        }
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
        // Prefix sums along each axis in turn: along X within each row, then
        // each row adds the one before it, then each plane the one before.
        for row in self.sums.chunks_exact_mut(sx) {
            for x in 1..sx {
                row[x] += row[x - 1];
            }
        }
        for plane in self.sums.chunks_exact_mut(sx * sy) {
            add_each_to_next(plane, sx);
        }
        add_each_to_next(&mut self.sums, sx * sy);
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

/// `v` as runs of `run` values, each run (after the first) plus the one before it.
fn add_each_to_next(v: &mut [u32], run: usize) {
    for at in (run..v.len()).step_by(run) {
        let (before, this) = v.split_at_mut(at);
        for (t, b) in this[..run].iter_mut().zip(&before[at - run..]) {
            *t += *b;
        }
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
            // Every sixth is wide enough that a plane is more than one chunk of lanes.
            let size = if trial % 6 == 0 {
                [rng.random_range(20..40), rng.random_range(26..30), rng.random_range(1..4)]
            } else {
                [rng.random_range(1..14), rng.random_range(1..10), rng.random_range(1..8)]
            };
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
            // Every fifth with levels of every value (more than FEW_LEVELS distinct).
            let levels: Vec<[f64; 2]> = cells
                .iter()
                .map(|_| match trial % 5 {
                    1 => [rng.random_range(0.0..1.0), rng.random_range(-0.5..1.0f64).max(0.0)],
                    _ => [rng.random_range(0..4) as f64 * 0.25, rng.random_range(0..3) as f64 * 0.5],
                })
                .collect();
            let r = rng.random_range(1..6);
            for (sign, wide) in [(0, false), (1, false), (0, true), (1, true)] {
                let mut field = Field::default();
                field.build_keyed(&lattice, &cells, &levels, sign, r, wide);
                assert!(field.empty || field.wide == wide);
                for (id, &c) in cells.iter().enumerate() {
                    let id = id as u32;
                    assert_eq!(
                        field.strongest_level_other(c, id).to_bits(),
                        field.strongest_other(c, id, &cells).map_or(0.0, |s| s.level).to_bits()
                    );
                    assert_eq!(
                        field.strongest_other(c, id, &cells),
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
