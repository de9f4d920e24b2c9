//! Snapshots of the world, one per tick: what `--trace` writes as JSON lines and
//! what `telecube render` draws.
//!
//! A trace is one [`TraceLine`] per line: `{"trial":K,"state":{...}}`, tick 0
//! (as laid out) and then the end of every tick of trial K. `telecube run
//! --trace`, the world node's `trace` parameter and the tests all write it with
//! [`TraceLine::to_line`] and read it with [`TraceLine::parse`], so a trace of
//! a DDS run and one of the simulation compare byte for byte.

use crate::cost::Goal;
use crate::lattice::{Cell, Occupant};
use crate::world::World;
use serde::{Deserialize, Deserializer, Serialize};

/// JSON has no inf or NaN: serde_json writes them as null. Read null back as NaN
/// so a trace with a non-finite register stays readable.
fn nullable<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn nullable_vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

fn nullable_pair<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    let [a, b] = <[Option<f64>; 2]>::deserialize(d)?;
    Ok([a.unwrap_or(f64::NAN), b.unwrap_or(f64::NAN)])
}

/// One module as drawn and traced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModuleSnapshot {
    pub id: u32,
    pub cell: Cell,
    /// Bit d: arm on face d extended (0:+Z 1:-Z 2:+Y 3:-Y 4:+X 5:-X).
    pub arms: u8,
    /// Bit d: latch on face d engaged.
    pub latches: u8,
    #[serde(deserialize_with = "nullable_vec")]
    pub registers: Vec<f64>,
    /// [positive, negative] gradient levels.
    #[serde(deserialize_with = "nullable_pair")]
    pub gradient: [f64; 2],
}

/// One object as drawn and traced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectSnapshot {
    pub cell: Cell,
    #[serde(deserialize_with = "nullable")]
    pub value: f64,
    pub embedded: bool,
}

/// The world at the end of a tick (tick 0: as laid out).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub tick: u64,
    pub size: [i32; 3],
    pub modules: Vec<ModuleSnapshot>,
    pub objects: Vec<ObjectSnapshot>,
    /// Wall cells inside the bounds (the bounds themselves are always wall).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub walls: Vec<Cell>,
    /// Cost against the trial's goal, when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cost: Option<f64>,
    /// The cost's terms, weighted, in the task file's order (they sum to `cost`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub terms: Vec<TermCost>,
}

/// One term's weighted share of a cost, by its label (the term's name, with
/// `_<index>` when the task names one term twice).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TermCost {
    pub term: String,
    pub cost: f64,
}

/// One line of a trace: the state of trial `trial` at the end of a tick.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceLine {
    pub trial: u32,
    pub state: Snapshot,
}

/// A trace line that is not one.
#[derive(Debug, thiserror::Error)]
#[error("not a trace line: {0}")]
pub struct TraceError(#[from] serde_json::Error);

impl TraceLine {
    /// The line as JSON, without the newline. Non-finite numbers become null.
    pub fn to_line(&self) -> String {
        serde_json::to_string(self).expect("a snapshot always serialises")
    }

    pub fn parse(line: &str) -> Result<TraceLine, TraceError> {
        Ok(serde_json::from_str(line)?)
    }
}

impl Snapshot {
    /// The world now with its cost against `goal`: what a trace line holds.
    pub fn with_cost(world: &World, cost: f64) -> Snapshot {
        Snapshot { cost: Some(cost), ..Snapshot::of(world) }
    }

    /// The world now with its cost against `goal` and each term's share.
    pub fn with_goal(world: &World, goal: &Goal) -> Snapshot {
        let terms = goal.breakdown(world).into_iter().map(|(term, cost)| TermCost { term, cost }).collect();
        Snapshot { cost: Some(goal.cost(world)), terms, ..Snapshot::of(world) }
    }

    pub fn of(world: &World) -> Snapshot {
        Snapshot {
            tick: world.tick,
            size: world.lattice.size(),
            modules: world
                .modules
                .iter()
                .enumerate()
                .map(|(id, m)| ModuleSnapshot {
                    id: id as u32,
                    cell: m.cell,
                    arms: m.arms,
                    latches: m.latches,
                    registers: world.registers_of(id as u32).to_vec(),
                    gradient: world.gradients[id],
                })
                .collect(),
            objects: world
                .objects
                .iter()
                .map(|o| ObjectSnapshot { cell: o.cell, value: o.value, embedded: o.embedded })
                .collect(),
            walls: world.lattice.cells().filter(|(_, o)| *o == Occupant::Wall).map(|(c, _)| c).collect(),
            cost: None,
            terms: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Physics;

    #[test]
    fn trace_lines_round_trip_and_refuse_other_text() {
        let mut world = World::new([3, 2, 1], Physics::default()).unwrap();
        world.add_module([0, 0, 0], 1).unwrap();
        world.add_object([2, 1, 0], 0.25, false).unwrap();
        let line = TraceLine { trial: 3, state: Snapshot::with_cost(&world, 1.5) };
        let text = line.to_line();
        assert!(text.starts_with(r#"{"trial":3,"state":{"tick":0,"#), "{text}");
        assert_eq!(TraceLine::parse(&text).unwrap(), line);
        assert!(TraceLine::parse(r#"{"trial":-1,"state":{}}"#).is_err());
        assert!(TraceLine::parse("").is_err());
    }
}
