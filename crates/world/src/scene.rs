//! A task's scene as data: the world's size and walls, bodies of modules,
//! objects (where they start, their values per trial) — laid out into a
//! [`World`] per trial from the trial's seed. docs/MODEL.md, "Writing a task",
//! is the schema for people; this file is the schema for serde.
//!
//! Layout order is part of the meaning (it fixes module ids and random draws):
//! walls, then bodies in file order (each body's cells z-major, then y, then
//! x), then objects in file order, each drawing its cell, then its value.

use crate::controller::Physics;
use crate::lattice::Cell;
use crate::world::World;
use rand::Rng;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

/// Cells by shape: a block, a slab with holes, listed cells, or a picture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    /// Every cell of the box from `at` of `size` cells.
    Block { at: Cell, size: [i32; 3] },
    /// A block with holes: cell (x, y, layer), counted from `at`, is a hole
    /// when (x + y + layer) % hole_period == 0 (0: no holes), so no hole runs
    /// straight through when the period is 3.
    Slab { at: Cell, size: [i32; 3], hole_period: i32 },
    /// The cells listed.
    Cells(Vec<Cell>),
    /// A picture in the x-z plane at `at`'s y: rows from the top down, one
    /// character a cell along +x from `at`'s x, `#` a cell, anything else
    /// none; the last row is at `at`'s z.
    Picture { at: Cell, rows: Vec<String> },
}

impl Shape {
    /// How many cells it has at most, from its sizes alone (nothing enumerated).
    pub fn max_cells(&self) -> i64 {
        match self {
            Shape::Block { size, .. } | Shape::Slab { size, .. } => {
                size.iter().map(|&s| i64::from(s.max(0))).product()
            }
            Shape::Cells(cells) => cells.len() as i64,
            Shape::Picture { rows, .. } => rows.iter().map(|r| r.len() as i64).sum(),
        }
    }

    /// Its cells, z-major, then y, then x for blocks and slabs; in order for lists and pictures.
    pub fn cells(&self) -> Vec<Cell> {
        match self {
            Shape::Block { at, size } => boxed(*at, *size, |_| true),
            Shape::Slab { at, size, hole_period } => {
                boxed(*at, *size, |[x, y, layer]| !(*hole_period > 0 && (x + y + layer) % hole_period == 0))
            }
            Shape::Cells(cells) => cells.clone(),
            Shape::Picture { at, rows } => {
                let mut out = Vec::new();
                for (r, row) in rows.iter().rev().enumerate() {
                    for (i, ch) in row.chars().enumerate() {
                        if ch == '#' {
                            out.push([at[0] + i as i32, at[1], at[2] + r as i32]);
                        }
                    }
                }
                out
            }
        }
    }

    /// Checks its sizes; `what` names it in the error.
    fn check(&self, what: &str) -> Result<(), String> {
        match self {
            Shape::Block { size, .. } | Shape::Slab { size, .. } if size.iter().any(|&s| s < 1) => {
                Err(format!("{what}: every size must be at least 1, got {size:?}"))
            }
            Shape::Slab { hole_period, .. } if *hole_period < 0 => {
                Err(format!("{what}: hole_period must be at least 0 (0: no holes), got {hole_period}"))
            }
            Shape::Picture { rows, .. } if rows.iter().any(|r| !r.is_ascii()) => {
                Err(format!("{what}: picture rows are ASCII ('#' a cell, '.' none)"))
            }
            _ => Ok(()),
        }
    }
}

/// The cells of a box from `at` (z-major), kept where `keep` says so, given
/// their offsets from `at`.
fn boxed(at: Cell, size: [i32; 3], keep: impl Fn([i32; 3]) -> bool) -> Vec<Cell> {
    let mut out = Vec::new();
    for z in 0..size[2] {
        for y in 0..size[1] {
            for x in 0..size[0] {
                if keep([x, y, z]) {
                    out.push([at[0] + x, at[1] + y, at[2] + z]);
                }
            }
        }
    }
    out
}

/// Where an object starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Placement {
    /// A fixed cell.
    At(Cell),
    /// One of the cells listed, drawn uniformly.
    Among(Vec<Cell>),
    /// Embedded in one of the two walls across `axis` (a cell just outside
    /// the world, sensed by the modules next to it, never blocking them), at
    /// a uniform cell along the other two axes (drawn in axis order), the
    /// side drawn last, each with probability 1/2.
    InWall { axis: Axis },
    /// Resting on a module of the top layer of body `body` (from 0), drawn
    /// uniformly among its top cells away from the body's rim when the body
    /// is more than 2 cells across (else among all of them).
    OnTopOf { body: usize },
}

/// An axis of the lattice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn index(self) -> usize {
        self as usize
    }
}

/// An object's value: a number, an interval drawn uniformly, or one per trial class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ValueSpec {
    Fixed(f64),
    /// `"(a, b]"` (drawn as b - (b - a) u) or `"[a, b)"` (drawn as a + (b - a) u), u uniform in [0, 1).
    Drawn(Interval),
    /// Even trials (0, 2, ...) and odd trials draw from their own.
    ByTrial {
        even: Box<ValueSpec>,
        odd: Box<ValueSpec>,
    },
}

/// A half-open interval of values, written `"(a, b]"` or `"[a, b)"`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    pub low: f64,
    pub high: f64,
    /// `(a, b]`: open below; `[a, b)`: open above.
    pub open_below: bool,
}

impl Interval {
    fn draw(self, u: f64) -> f64 {
        if self.open_below {
            self.high - (self.high - self.low) * u
        } else {
            self.low + (self.high - self.low) * u
        }
    }
}

impl std::str::FromStr for Interval {
    type Err = String;

    fn from_str(s: &str) -> Result<Interval, String> {
        let bad = || format!("an interval is \"(a, b]\" or \"[a, b)\" with finite a <= b, got {s:?}");
        let t = s.trim();
        let open_below = match (t.chars().next(), t.chars().last()) {
            (Some('('), Some(']')) => true,
            (Some('['), Some(')')) => false,
            _ => return Err(bad()),
        };
        let (a, b) = t[1..t.len() - 1].split_once(',').ok_or_else(bad)?;
        let low: f64 = a.trim().parse().map_err(|_| bad())?;
        let high: f64 = b.trim().parse().map_err(|_| bad())?;
        if !low.is_finite() || !high.is_finite() || low > high {
            return Err(bad());
        }
        Ok(Interval { low, high, open_below })
    }
}

impl std::fmt::Display for Interval {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (l, r) = if self.open_below { ('(', ']') } else { ('[', ')') };
        write!(f, "{l}{:?}, {:?}{r}", self.low, self.high)
    }
}

impl Serialize for Interval {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Interval {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Interval, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

impl ValueSpec {
    /// The value of trial `k`; draws one number from `rng` unless fixed.
    fn value(&self, k: u32, rng: &mut Pcg64Mcg) -> f64 {
        match self {
            ValueSpec::Fixed(v) => *v,
            ValueSpec::Drawn(i) => i.draw(rng.random()),
            ValueSpec::ByTrial { even, odd } => {
                if k.is_multiple_of(2) {
                    even.value(k, rng)
                } else {
                    odd.value(k, rng)
                }
            }
        }
    }

    fn check(&self) -> Result<(), String> {
        match self {
            ValueSpec::Fixed(v) if !v.is_finite() => {
                Err(format!("an object's value must be finite, got {v}"))
            }
            ValueSpec::ByTrial { even, odd } => even.check().and(odd.check()),
            _ => Ok(()),
        }
    }
}

/// An object of the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    pub start: Placement,
    #[serde(default = "one")]
    pub value: ValueSpec,
}

fn one() -> ValueSpec {
    ValueSpec::Fixed(1.0)
}

/// What a trial's world is laid out from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Cells along x, y, z; everything outside is wall.
    pub size: [i32; 3],
    /// Interior walls.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub walls: Vec<Shape>,
    /// Bodies of modules.
    pub bodies: Vec<Shape>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub objects: Vec<ObjectSpec>,
}

impl Scene {
    /// The most modules a trial lays out, from the sizes alone.
    pub fn max_modules(&self) -> i64 {
        self.bodies.iter().map(Shape::max_cells).sum()
    }

    /// Checks what the sizes alone can tell (before anything is enumerated).
    pub fn check_sizes(&self) -> Result<(), String> {
        if self.size.iter().any(|&s| s < 1) {
            return Err(format!("scene size: every side must be at least 1, got {:?}", self.size));
        }
        let cells = self.size.iter().map(|&s| i64::from(s)).product::<i64>();
        if self.size.iter().any(|&s| s > crate::limits::MAX_SIDE) || cells > crate::limits::MAX_CELLS {
            return Err(format!(
                "a world of {cells} cells is larger than the limit of {} (sides at most {})",
                crate::limits::MAX_CELLS,
                crate::limits::MAX_SIDE
            ));
        }
        if self.bodies.is_empty() {
            return Err("the scene has no bodies: a task needs modules".into());
        }
        for (i, s) in self.bodies.iter().enumerate() {
            s.check(&format!("body {i}"))?;
            if s.max_cells() > cells {
                return Err(format!("body {i} has more cells than the world ({cells})"));
            }
        }
        for (i, s) in self.walls.iter().enumerate() {
            s.check(&format!("wall {i}"))?;
            if s.max_cells() > cells {
                return Err(format!("wall {i} has more cells than the world ({cells})"));
            }
        }
        let modules = self.max_modules();
        if modules > crate::limits::MAX_MODULES as i64 {
            return Err(format!(
                "up to {modules} modules is more than the limit of {}",
                crate::limits::MAX_MODULES
            ));
        }
        for (i, o) in self.objects.iter().enumerate() {
            o.value.check().map_err(|e| format!("object {i}: {e}"))?;
            match &o.start {
                Placement::OnTopOf { body } if *body >= self.bodies.len() => {
                    return Err(format!(
                        "object {i}: on_top_of body {body}, but the scene has {} bodies (from 0)",
                        self.bodies.len()
                    ))
                }
                Placement::Among(cells) if cells.is_empty() => {
                    return Err(format!("object {i}: `among` lists no cell"))
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Lays out trial `k`: walls, bodies, then objects, drawing from `rng`.
    /// `room`: modules to reserve. Errors name the wall, body or object.
    pub fn lay_out(
        &self,
        physics: &Physics,
        k: u32,
        seed: u64,
        rng: &mut Pcg64Mcg,
        room: usize,
    ) -> Result<World, String> {
        let mut world = self.lay_out_bodies(physics, seed, room)?;
        for (i, o) in self.objects.iter().enumerate() {
            let (cell, embedded) = self.place(&o.start, rng).map_err(|e| format!("object {i}: {e}"))?;
            let value = o.value.value(k, rng);
            world.add_object(cell, value, embedded).map_err(|_| {
                let why = if embedded { "is not a wall cell just outside the world" } else { "is not empty" };
                format!("object {i}: its cell {cell:?} {why}")
            })?;
        }
        Ok(world)
    }

    /// Checks that every cell any trial could start an object in is free:
    /// inside the world, not a wall or a module, and no two free objects'
    /// possible cells shared (a draw that collides would refuse that trial
    /// only, long after the file was accepted).
    pub fn check_object_starts(&self, physics: &Physics) -> Result<(), String> {
        let world = self.lay_out_bodies(physics, 0, 0)?;
        let mut taken: std::collections::HashMap<Cell, usize> = std::collections::HashMap::new();
        for (i, o) in self.objects.iter().enumerate() {
            let cells = match &o.start {
                Placement::At(c) => vec![*c],
                Placement::Among(cells) => cells.clone(),
                // Always just outside the world, in the wall: embedded objects share cells freely.
                Placement::InWall { .. } => continue,
                Placement::OnTopOf { body } => self.columns_on_top(*body)?,
            };
            for c in cells {
                if world.lattice.get(c) != crate::lattice::Occupant::Empty || !world.lattice.contains(c) {
                    return Err(format!(
                        "object {i} may start in cell {c:?}, which is not an empty cell of the world"
                    ));
                }
                if let Some(j) = taken.insert(c, i).filter(|&j| j != i) {
                    return Err(format!("objects {j} and {i} may both start in cell {c:?}"));
                }
            }
        }
        Ok(())
    }

    /// The world with its walls and bodies, no objects.
    fn lay_out_bodies(&self, physics: &Physics, seed: u64, room: usize) -> Result<World, String> {
        let mut world = World::new(self.size, *physics).map_err(|e| e.to_string())?;
        let inside = |c: Cell| (0..3).all(|i| (0..self.size[i]).contains(&c[i]));
        for (i, wall) in self.walls.iter().enumerate() {
            for c in wall.cells() {
                if !inside(c) {
                    return Err(format!("wall {i}: cell {c:?} is outside the world {:?}", self.size));
                }
                // A wall over a wall is the same wall.
                if world.lattice.get(c) == crate::lattice::Occupant::Empty {
                    world.add_wall(c).map_err(|e| format!("wall {i}: {e}"))?;
                }
            }
        }
        world.reserve_modules(room);
        for (i, body) in self.bodies.iter().enumerate() {
            for c in body.cells() {
                if !inside(c) {
                    return Err(format!("body {i}: cell {c:?} is outside the world {:?}", self.size));
                }
                if let Err(e) = world.add_module(c, seed) {
                    let what = match world.lattice.get(c) {
                        crate::lattice::Occupant::Wall => "a wall".to_string(),
                        crate::lattice::Occupant::Module(id) => format!("body {}", self.body_of(id)),
                        _ => e.to_string(),
                    };
                    return Err(format!("body {i}: cell {c:?} overlaps {what}"));
                }
            }
        }
        Ok(world)
    }

    /// The body module `id` belongs to (ids are given in body order).
    fn body_of(&self, id: u32) -> usize {
        let mut first = 0u64;
        for (i, b) in self.bodies.iter().enumerate() {
            first += b.cells().len() as u64;
            if u64::from(id) < first {
                return i;
            }
        }
        self.bodies.len()
    }

    /// The cells just above body `body`'s top layer an object may rest in:
    /// away from the body's rim when it is more than 2 cells across,
    /// y-major; an error when there is none.
    fn columns_on_top(&self, body: usize) -> Result<Vec<Cell>, String> {
        let cells = self.bodies[body].cells();
        let top = cells.iter().map(|c| c[2]).max().ok_or_else(|| format!("body {body} has no cells"))?;
        // The body's extent along x and y, less its rim when wider than 2.
        let inner = |i: usize| {
            let lo = cells.iter().map(|c| c[i]).min().unwrap_or(0);
            let hi = cells.iter().map(|c| c[i]).max().unwrap_or(0) + 1;
            if hi - lo > 2 {
                (lo + 1, hi - 1)
            } else {
                (lo, hi)
            }
        };
        let ((x0, x1), (y0, y1)) = (inner(0), inner(1));
        let on_top: std::collections::HashSet<(i32, i32)> =
            cells.iter().filter(|c| c[2] == top).map(|c| (c[0], c[1])).collect();
        let columns: Vec<Cell> = (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|xy| on_top.contains(xy))
            .map(|(x, y)| [x, y, top + 1])
            .collect();
        if columns.is_empty() {
            return Err(format!("body {body}'s top layer has no module to rest an object on"));
        }
        Ok(columns)
    }

    /// The cell an object starts in and whether it is embedded in a wall.
    fn place(&self, p: &Placement, rng: &mut Pcg64Mcg) -> Result<(Cell, bool), String> {
        match p {
            Placement::At(c) => Ok((*c, false)),
            Placement::Among(cells) => Ok((cells[rng.random_range(0..cells.len())], false)),
            Placement::InWall { axis } => {
                let a = axis.index();
                let mut c = [0; 3];
                for (i, v) in c.iter_mut().enumerate() {
                    if i != a {
                        *v = rng.random_range(0..self.size[i]);
                    }
                }
                c[a] = if rng.random_bool(0.5) { -1 } else { self.size[a] };
                Ok((c, true))
            }
            Placement::OnTopOf { body } => {
                let columns = self.columns_on_top(*body)?;
                Ok((columns[rng.random_range(0..columns.len())], false))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_enumerate_their_cells() {
        let slab = Shape::Slab { at: [0, 0, 2], size: [3, 3, 1], hole_period: 3 };
        // (x + y) % 3 == 0 are holes: (0,0), (2,1), (1,2).
        assert_eq!(slab.cells().len(), 6);
        assert!(!slab.cells().contains(&[0, 0, 2]));
        let arch = Shape::Picture { at: [1, 0, 0], rows: vec!["###".into(), "#.#".into()] };
        assert_eq!(arch.cells(), vec![[1, 0, 0], [3, 0, 0], [1, 0, 1], [2, 0, 1], [3, 0, 1]]);
        assert_eq!(arch.max_cells(), 6);
    }

    #[test]
    fn intervals_read_and_draw_at_their_closed_end() {
        let a: Interval = "(0.5, 1.0]".parse().unwrap();
        assert_eq!((a.draw(0.0), a.to_string()), (1.0, "(0.5, 1.0]".to_string()));
        let b: Interval = "[0.0, 0.5)".parse().unwrap();
        assert_eq!(b.draw(0.0), 0.0);
        for bad in ["0.5, 1.0", "(1.0, 0.5]", "[0, inf)", "(a, 1]", "(0.5 1.0]"] {
            assert!(bad.parse::<Interval>().is_err(), "{bad}");
        }
    }
}
