//! Snapshots of the world, one per tick: what `--trace` writes as JSON lines and
//! what `telecube render` draws.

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
}

impl Snapshot {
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
        }
    }
}
