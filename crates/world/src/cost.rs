//! A task's cost as data: a sum of named, weighted terms, each read off the
//! world at the end of a trial. Every term is finite and at least 0 for any
//! world and any valid task file (weights are finite and at least 0), so the
//! evaluator contract ([`crate::task::is_valid_cost`]) holds whatever a
//! researcher writes. docs/MODEL.md, "Writing a task", gives each formula.
//!
//! The sum runs in file order from 0, each term times its weight: a task
//! whose terms are the paper's formulas in their order costs what the
//! formula costs, bit for bit.

use crate::lattice::{distance, Cell, Occupant};
use crate::scene::{Axis, Shape};
use crate::world::World;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;

/// One term of a cost.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "term", rename_all = "snake_case", deny_unknown_fields)]
pub enum Term {
    /// Σ over modules of the Euclidean distance (cells) from the module to
    /// object `object`'s cell at the end (an embedded object never moves).
    ModuleDistanceToObject {
        #[serde(default)]
        object: usize,
        #[serde(default = "one")]
        weight: f64,
    },
    /// Cells between object `object` and `region` (per axis, how far it is
    /// below the region's low bound or above its high bound, summed).
    ObjectOutside {
        #[serde(default)]
        object: usize,
        region: ByTrial<Region>,
        #[serde(default = "one")]
        weight: f64,
    },
    /// 1 while object `object` sits in `region` at the end, else 0.
    ObjectInRegion {
        #[serde(default)]
        object: usize,
        region: ByTrial<Region>,
        #[serde(default = "one")]
        weight: f64,
    },
    /// Pieces the swarm is in (modules touching face to face) beyond those it started in.
    ExtraPieces {
        #[serde(default = "one")]
        weight: f64,
    },
    /// Cells of `target` without a module.
    EmptyTargetCells {
        target: Shape,
        #[serde(default = "one")]
        weight: f64,
    },
    /// Modules not in a cell of `target`.
    ModulesOutsideTarget {
        target: Shape,
        #[serde(default = "one")]
        weight: f64,
    },
    /// Σ over modules of the Euclidean distance (cells) from the module to
    /// the nearest cell of `target` (0 for a module in it): a slope toward a
    /// shape where the counts above are flat.
    ModulesDistanceToTarget {
        target: Shape,
        #[serde(default = "one")]
        weight: f64,
    },
    /// How far the swarm's centroid is short of the plane `axis` = `at`:
    /// max(0, at - mean coordinate of the modules along `axis`).
    CentroidShortOf {
        axis: Axis,
        at: f64,
        #[serde(default = "one")]
        weight: f64,
    },
}

fn one() -> f64 {
    1.0
}

/// The term names, as a task file writes them (for error messages and docs).
pub const TERM_NAMES: [&str; 8] = [
    "module_distance_to_object",
    "object_outside",
    "object_in_region",
    "extra_pieces",
    "empty_target_cells",
    "modules_outside_target",
    "modules_distance_to_target",
    "centroid_short_of",
];

/// A box of cells: per axis an optional `[low, high]` (inclusive), either
/// bound `null` for none; an axis left out is unbounded.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<[Option<i32>; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<[Option<i32>; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<[Option<i32>; 2]>,
}

impl Region {
    fn bounds(&self) -> [[Option<i32>; 2]; 3] {
        [self.x, self.y, self.z].map(|b| b.unwrap_or([None, None]))
    }

    /// Cells from `c` to the region, summed over the axes (0 inside).
    pub fn cells_from(&self, c: Cell) -> i64 {
        let mut cells = 0i64;
        for (i, [lo, hi]) in self.bounds().into_iter().enumerate() {
            let v = i64::from(c[i]);
            if let Some(lo) = lo {
                cells += (i64::from(lo) - v).max(0);
            }
            if let Some(hi) = hi {
                cells += (v - i64::from(hi)).max(0);
            }
        }
        cells
    }

    fn check(&self) -> Result<(), String> {
        for (i, [lo, hi]) in self.bounds().into_iter().enumerate() {
            if let (Some(lo), Some(hi)) = (lo, hi) {
                if lo > hi {
                    return Err(format!(
                        "region: {} bounds [{lo}, {hi}] are the wrong way round",
                        ["x", "y", "z"][i]
                    ));
                }
            }
        }
        Ok(())
    }
}

/// One value for every trial, or one for even trials (0, 2, ...) and one for odd.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ByTrial<T> {
    Classes { even: T, odd: T },
    Same(T),
}

impl<T> ByTrial<T> {
    pub fn of(&self, k: u32) -> &T {
        match self {
            ByTrial::Same(t) => t,
            ByTrial::Classes { even, odd } => {
                if k.is_multiple_of(2) {
                    even
                } else {
                    odd
                }
            }
        }
    }

    fn both(&self) -> [&T; 2] {
        match self {
            ByTrial::Same(t) => [t, t],
            ByTrial::Classes { even, odd } => [even, odd],
        }
    }
}

impl Term {
    pub fn name(&self) -> &'static str {
        match self {
            Term::ModuleDistanceToObject { .. } => TERM_NAMES[0],
            Term::ObjectOutside { .. } => TERM_NAMES[1],
            Term::ObjectInRegion { .. } => TERM_NAMES[2],
            Term::ExtraPieces { .. } => TERM_NAMES[3],
            Term::EmptyTargetCells { .. } => TERM_NAMES[4],
            Term::ModulesOutsideTarget { .. } => TERM_NAMES[5],
            Term::ModulesDistanceToTarget { .. } => TERM_NAMES[6],
            Term::CentroidShortOf { .. } => TERM_NAMES[7],
        }
    }

    pub fn weight(&self) -> f64 {
        match *self {
            Term::ModuleDistanceToObject { weight, .. }
            | Term::ObjectOutside { weight, .. }
            | Term::ObjectInRegion { weight, .. }
            | Term::ExtraPieces { weight }
            | Term::EmptyTargetCells { weight, .. }
            | Term::ModulesOutsideTarget { weight, .. }
            | Term::ModulesDistanceToTarget { weight, .. }
            | Term::CentroidShortOf { weight, .. } => weight,
        }
    }

    /// Checks the term against a scene with `objects` objects; the error names term `i`.
    pub fn check(&self, i: usize, objects: usize) -> Result<(), String> {
        let what = format!("cost term {i} ({})", self.name());
        let w = self.weight();
        let most = crate::limits::MAX_TERM_WEIGHT;
        if !(0.0..=most).contains(&w) {
            return Err(format!(
                "{what}: weight must be between 0 and {most:e} (no cost is below 0, none overflows), got {w}"
            ));
        }
        match self {
            Term::ModuleDistanceToObject { object, .. }
            | Term::ObjectOutside { object, .. }
            | Term::ObjectInRegion { object, .. }
                if *object >= objects =>
            {
                Err(format!("{what}: object {object}, but the scene has {objects} objects (from 0)"))
            }
            Term::ObjectOutside { region, .. } | Term::ObjectInRegion { region, .. } => {
                region.both().iter().try_for_each(|r| r.check()).map_err(|e| format!("{what}: {e}"))
            }
            Term::EmptyTargetCells { target, .. }
            | Term::ModulesOutsideTarget { target, .. }
            | Term::ModulesDistanceToTarget { target, .. } => {
                if target.max_cells() > crate::limits::MAX_CELLS {
                    return Err(format!(
                        "{what}: the target has more cells than the limit of {}",
                        crate::limits::MAX_CELLS
                    ));
                }
                if target.cells().is_empty() {
                    return Err(format!("{what}: the target shape has no cells"));
                }
                Ok(())
            }
            Term::CentroidShortOf { at, .. }
                if !(-f64::from(crate::limits::MAX_SIDE)..=f64::from(crate::limits::MAX_SIDE))
                    .contains(at) =>
            {
                Err(format!("{what}: `at` must be a coordinate within {}, got {at}", crate::limits::MAX_SIDE))
            }
            _ => Ok(()),
        }
    }

    /// The term for trial `k` of a world as laid out.
    fn resolve(&self, k: u32, world: &World) -> Resolved {
        let weight = self.weight();
        let kind = match self {
            Term::ModuleDistanceToObject { object, .. } => Kind::DistanceTo(*object),
            Term::ObjectOutside { object, region, .. } => Kind::Outside(*object, region.of(k).clone()),
            Term::ObjectInRegion { object, region, .. } => Kind::Inside(*object, region.of(k).clone()),
            Term::ExtraPieces { .. } => Kind::ExtraPieces(world.components()),
            Term::EmptyTargetCells { target, .. } => Kind::EmptyTarget(target.cells()),
            Term::ModulesOutsideTarget { target, .. } => {
                Kind::OutsideTarget(target.cells().into_iter().collect())
            }
            Term::ModulesDistanceToTarget { target, .. } => Kind::DistanceToTarget(target.cells()),
            Term::CentroidShortOf { axis, at, .. } => Kind::CentroidShortOf(axis.index(), *at),
        };
        Resolved { label: self.name().to_string(), weight, kind }
    }
}

/// A term fixed for one trial.
#[derive(Clone, Debug, PartialEq)]
struct Resolved {
    /// The term's name, with `_<index>` when the cost names it more than once.
    label: String,
    weight: f64,
    kind: Kind,
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    DistanceTo(usize),
    Outside(usize, Region),
    Inside(usize, Region),
    /// The pieces the swarm started in.
    ExtraPieces(usize),
    EmptyTarget(Vec<Cell>),
    OutsideTarget(HashSet<Cell>),
    DistanceToTarget(Vec<Cell>),
    CentroidShortOf(usize, f64),
}

impl Resolved {
    /// The term's value (before its weight) on `world`.
    fn value(&self, world: &World) -> f64 {
        let object = |o: usize| world.objects.get(o).map(|o| o.cell).unwrap_or([0, 0, 0]);
        match &self.kind {
            Kind::DistanceTo(o) => {
                let cell = object(*o);
                world.modules.iter().map(|m| distance(m.cell, cell)).sum()
            }
            Kind::Outside(o, region) => region.cells_from(object(*o)) as f64,
            Kind::Inside(o, region) => {
                if region.cells_from(object(*o)) == 0 {
                    1.0
                } else {
                    0.0
                }
            }
            Kind::ExtraPieces(pieces) => world.components().saturating_sub(*pieces) as f64,
            Kind::EmptyTarget(cells) => {
                cells.iter().filter(|&&c| !matches!(world.lattice.get(c), Occupant::Module(_))).count() as f64
            }
            Kind::OutsideTarget(cells) => {
                world.modules.iter().filter(|m| !cells.contains(&m.cell)).count() as f64
            }
            Kind::DistanceToTarget(cells) => world
                .modules
                .iter()
                .map(|m| cells.iter().map(|&c| distance(m.cell, c)).fold(f64::INFINITY, f64::min))
                .sum(),
            Kind::CentroidShortOf(axis, at) => {
                let n = world.modules.len();
                if n == 0 {
                    return at.max(0.0);
                }
                let mean = world.modules.iter().map(|m| f64::from(m.cell[*axis])).sum::<f64>() / n as f64;
                (at - mean).max(0.0)
            }
        }
    }
}

/// What a trial must achieve: the cost's terms fixed when it is laid out.
#[derive(Clone, Debug, PartialEq)]
pub struct Goal {
    terms: Vec<Resolved>,
}

impl Goal {
    /// The terms of `cost` for trial `k` of `world` as laid out.
    pub fn resolve(cost: &[Term], k: u32, world: &World) -> Goal {
        let mut terms: Vec<Resolved> = cost.iter().map(|t| t.resolve(k, world)).collect();
        for (i, t) in cost.iter().enumerate() {
            if cost.iter().filter(|u| u.name() == t.name()).count() > 1 {
                terms[i].label = format!("{}_{i}", t.name());
            }
        }
        Goal { terms }
    }

    /// The cost of a world against this goal (lower is better): the weighted
    /// terms summed in order from 0.
    pub fn cost(&self, world: &World) -> f64 {
        let mut total = 0.0;
        for t in &self.terms {
            total += t.weight * t.value(world);
        }
        total
    }

    /// Each term's weighted share of the cost, in order, by label (its name,
    /// with `_<index>` when the cost names a term twice).
    pub fn breakdown(&self, world: &World) -> Vec<(String, f64)> {
        self.terms.iter().map(|t| (t.label.clone(), t.weight * t.value(world))).collect()
    }

    /// The labels [`Goal::breakdown`] gives, in order.
    pub fn labels(&self) -> impl Iterator<Item = &str> {
        self.terms.iter().map(|t| t.label.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_count_cells_to_their_bounds() {
        let below: Region = serde_yaml_ng::from_str("z: [null, 1]").unwrap();
        assert_eq!(below.cells_from([3, 3, 5]), 4);
        assert_eq!(below.cells_from([3, 3, 0]), 0);
        let column: Region = serde_yaml_ng::from_str("x: [7, 7]").unwrap();
        assert_eq!(column.cells_from([2, 0, 9]), 5);
        let per: ByTrial<Region> = serde_yaml_ng::from_str("{even: {x: [7, 7]}, odd: {x: [0, 0]}}").unwrap();
        assert_eq!(per.of(2).cells_from([2, 0, 0]), 5);
        assert_eq!(per.of(1).cells_from([2, 0, 0]), 2);
        let wrong: Region = serde_yaml_ng::from_str("y: [4, 2]").unwrap();
        assert!(wrong.check().unwrap_err().contains("wrong way round"));
    }

    #[test]
    fn unknown_terms_are_refused_with_the_names_there_are() {
        let e = serde_yaml_ng::from_str::<Term>("term: distance\n").unwrap_err().to_string();
        for name in TERM_NAMES {
            assert!(e.contains(name), "{e}");
        }
        let e = serde_yaml_ng::from_str::<Term>("term: extra_pieces\npenalty: 5\n").unwrap_err().to_string();
        assert!(e.contains("penalty"), "{e}");
    }
}
