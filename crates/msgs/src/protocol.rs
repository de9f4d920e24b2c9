//! The world–module protocol: [`Bodies`], views and [`Decision`]s of the pure world
//! crate to and from their messages, checking everything that arrives (a
//! message from outside never panics the receiver); and the observers' side:
//! world and module states ([`Snapshot`]) and GP statistics
//! ([`GenerationStats`]) to and from the messages tools echo. Every conversion
//! lives here, tested both ways, so the nodes hold none.

use crate::{
    GpStats, ModuleDecision, ModuleState, ModuleView, NeighborMessage, ObjectState, WorldBodies, WorldState,
    BODY_EMBEDDED_OBJECT, BODY_MODULE, BODY_OBJECT, BODY_WALL,
};
use telecube_evolve::GenerationStats;
use telecube_program::Dir;
use telecube_world::trace::{ModuleSnapshot, ObjectSnapshot};
use telecube_world::{
    Bodies, Cell, Decision, Envelope, Message, Occupant, Physics, SharedStart, Snapshot, World,
};

/// Why a protocol message was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProtocolError {
    #[error("bodies: lists of different lengths")]
    Bodies,
    #[error("bodies: unknown body kind {0}")]
    BodyKind(u8),
    #[error("bodies: physics out of range")]
    Physics,
    #[error("bodies: world size out of range, or a body outside the world")]
    Geometry,
    #[error("view of module {0}: for another tick than its bodies, or a cell outside the world")]
    View(u32),
    #[error("decision of module {0}: no face {1}")]
    Face(u32, i8),
    #[error("decision of module {0}: {1} messages, more than the limit of {limit} a tick", limit = telecube_world::limits::MAX_MESSAGES_PER_TICK)]
    Messages(u32, usize),
    #[error("bodies: {0} bodies, more than the world's cells (and wall cells around) hold")]
    TooManyBodies(usize),
}

/// The bodies message for the world's `bodies` this tick.
pub fn bodies_message(
    b: &Bodies,
    episode: u32,
    seed: u64,
    physics: &Physics,
    silent: Vec<u32>,
) -> WorldBodies {
    let mut m = WorldBodies {
        episode,
        seed,
        tick: b.tick,
        size: b.size,
        registers: physics.registers as u32,
        message_types: physics.message_types as u32,
        sensor_range: physics.sensor_range,
        gradient_range: physics.gradient_range,
        gradient_decay: physics.gradient_decay,
        silent,
        ..WorldBodies::default()
    };
    let mut push = |c: [i32; 3], kind: u8, id: u32, v: f64| {
        m.body_cells.extend_from_slice(&c);
        m.body_kinds.push(kind);
        m.body_ids.push(id);
        m.body_values.push(v);
    };
    for &(c, o) in &b.cells {
        match o {
            Occupant::Wall => push(c, BODY_WALL, 0, 0.0),
            Occupant::Module(id) => push(c, BODY_MODULE, id, 0.0),
            Occupant::Object(id) => push(c, BODY_OBJECT, id, b.value_of(id)),
            Occupant::Empty => {}
        }
    }
    for &(c, id) in &b.embedded {
        push(c, BODY_EMBEDDED_OBJECT, id, b.value_of(id));
    }
    m
}

/// The bodies and physics a bodies message describes, checked: physics in
/// range, world sides as the world's own limit, every body inside the world
/// (embedded objects in the wall just outside).
pub fn bodies_from_message(m: &WorldBodies) -> Result<(Bodies, Physics), ProtocolError> {
    let n = m.body_kinds.len();
    if n as i64 > telecube_world::limits::MAX_CELLS {
        return Err(ProtocolError::TooManyBodies(n));
    }
    if m.body_cells.len() != 3 * n || m.body_ids.len() != n || m.body_values.len() != n {
        return Err(ProtocolError::Bodies);
    }
    let physics = Physics {
        registers: m.registers as usize,
        message_types: m.message_types as usize,
        sensor_range: m.sensor_range,
        gradient_decay: m.gradient_decay,
        gradient_range: m.gradient_range,
    };
    if !physics.is_valid() {
        return Err(ProtocolError::Physics);
    }
    let cells = m.size.iter().map(|&s| i64::from(s)).product::<i64>();
    if m.size.iter().any(|&s| !(1..=telecube_world::world::MAX_SIDE).contains(&s))
        || cells > telecube_world::limits::MAX_CELLS
    {
        return Err(ProtocolError::Geometry);
    }
    // At most one body a cell, and objects embedded in the walls around.
    let around = 2
        * (i64::from(m.size[0]) * i64::from(m.size[1])
            + i64::from(m.size[1]) * i64::from(m.size[2])
            + i64::from(m.size[0]) * i64::from(m.size[2]));
    if n as i64 > cells + around {
        return Err(ProtocolError::TooManyBodies(n));
    }
    let mut bodies = Bodies { tick: m.tick, size: m.size, ..Bodies::default() };
    for i in 0..n {
        let c = [m.body_cells[3 * i], m.body_cells[3 * i + 1], m.body_cells[3 * i + 2]];
        let id = m.body_ids[i];
        let margin = i32::from(m.body_kinds[i] == BODY_EMBEDDED_OBJECT);
        if !(0..3).all(|k| (-margin..m.size[k] + margin).contains(&c[k])) {
            return Err(ProtocolError::Geometry);
        }
        match m.body_kinds[i] {
            BODY_WALL => bodies.cells.push((c, Occupant::Wall)),
            BODY_MODULE => bodies.cells.push((c, Occupant::Module(id))),
            BODY_OBJECT => {
                bodies.cells.push((c, Occupant::Object(id)));
                bodies.object_values.push((id, m.body_values[i]));
            }
            BODY_EMBEDDED_OBJECT => {
                bodies.embedded.push((c, id));
                bodies.object_values.push((id, m.body_values[i]));
            }
            k => return Err(ProtocolError::BodyKind(k)),
        }
    }
    bodies.sort();
    Ok((bodies, physics))
}

/// Module `id`'s part of this tick's view in `world`; `message_from` names the
/// sender of each message of last tick the world accepted.
pub fn view_message(world: &World, id: u32, episode: u32, message_from: Vec<u32>) -> Option<ModuleView> {
    let m = world.modules.get(id as usize)?;
    Some(ModuleView {
        episode,
        tick: world.tick,
        module_id: id,
        cell: m.cell,
        arms: m.arms,
        latches: m.latches,
        message_from,
    })
}

/// Module `m.module_id`'s own part of the tick whose bodies `start` indexes:
/// its cell, arms and latches, checked (the same tick, a cell inside the world).
pub fn own_part(m: &ModuleView, start: &SharedStart) -> Result<(Cell, u8, u8), ProtocolError> {
    if m.tick != start.tick || !(0..3).all(|i| (0..start.size[i]).contains(&m.cell[i])) {
        return Err(ProtocolError::View(m.module_id));
    }
    Ok((m.cell, m.arms & 0x3f, m.latches & 0x3f))
}

/// The decision message; `message_to` lists the receivers of the messages it sent.
pub fn decision_message(d: &Decision, episode: u32, message_to: Vec<u32>) -> ModuleDecision {
    ModuleDecision {
        episode,
        tick: d.tick,
        module_id: d.id,
        arms: d.arms,
        latches: d.latches,
        moved_dir: d.moved.map_or(-1, |(dir, _)| dir.index() as i8),
        pushed_object: d.moved.and_then(|(_, p)| p).map_or(-1, i64::from),
        latches_before: d.latches_before,
        emit_positive: d.emit[0],
        emit_negative: d.emit[1],
        exhausted: d.exhausted,
        registers: d.registers.clone(),
        gradient_positive: d.level[0],
        gradient_negative: d.level[1],
        message_to,
    }
}

/// The decision a decision message describes.
pub fn decision_from_message(m: &ModuleDecision) -> Result<Decision, ProtocolError> {
    if m.message_to.len() > telecube_world::limits::MAX_MESSAGES_PER_TICK {
        return Err(ProtocolError::Messages(m.module_id, m.message_to.len()));
    }
    let moved = match m.moved_dir {
        -1 => None,
        f => {
            let dir = usize::try_from(f)
                .ok()
                .and_then(Dir::from_index)
                .ok_or(ProtocolError::Face(m.module_id, f))?;
            Some((dir, u32::try_from(m.pushed_object).ok()))
        }
    };
    Ok(Decision {
        tick: m.tick,
        id: m.module_id,
        arms: m.arms,
        latches: m.latches,
        moved,
        latches_before: m.latches_before,
        emit: [m.emit_positive, m.emit_negative],
        exhausted: m.exhausted,
        registers: m.registers.clone(),
        level: [m.gradient_positive, m.gradient_negative],
    })
}

pub fn envelope_message(e: &Envelope, episode: u32, tick: u64) -> NeighborMessage {
    NeighborMessage {
        episode,
        tick,
        from_module: e.from,
        to_module: e.message.to,
        seq: e.seq,
        face: e.message.face,
        kind: e.message.kind,
        value: e.message.value,
    }
}

pub fn envelope_from_message(m: &NeighborMessage) -> Envelope {
    Envelope {
        from: m.from_module,
        seq: m.seq,
        message: Message { to: m.to_module, face: m.face, kind: m.kind, value: m.value },
    }
}

/// One module's state at the end of `tick`, as `mNNN/state` and the world's state show it.
pub fn module_state_message(m: &ModuleSnapshot, tick: u64) -> ModuleState {
    ModuleState {
        tick,
        id: m.id,
        cell: m.cell,
        arms: m.arms,
        latches: m.latches,
        registers: m.registers.clone(),
        gradient_positive: m.gradient[0],
        gradient_negative: m.gradient[1],
    }
}

pub fn module_snapshot_from_message(m: &ModuleState) -> ModuleSnapshot {
    ModuleSnapshot {
        id: m.id,
        cell: m.cell,
        arms: m.arms,
        latches: m.latches,
        registers: m.registers.clone(),
        gradient: [m.gradient_positive, m.gradient_negative],
    }
}

/// The world's state message for a snapshot (its cost, or NaN when unknown).
/// Walls inside the bounds are not part of it (they never move; the markers draw them).
pub fn world_state_message(snap: &Snapshot, task: &str) -> WorldState {
    WorldState {
        tick: snap.tick,
        task: task.to_string(),
        size: snap.size,
        modules: snap.modules.iter().map(|m| module_state_message(m, snap.tick)).collect(),
        objects: snap
            .objects
            .iter()
            .map(|o| ObjectState { cell: o.cell, value: o.value, embedded: o.embedded })
            .collect(),
        cost: snap.cost.unwrap_or(f64::NAN),
        walls: snap.walls.iter().flat_map(|c| c.iter().copied()).collect(),
    }
}

/// A snapshot from a world state message (the inverse of [`world_state_message`]).
pub fn snapshot_from_world_state(m: &WorldState) -> Snapshot {
    Snapshot {
        // The message carries the cost, not its terms (world/cost/<term> does).
        terms: Vec::new(),
        tick: m.tick,
        size: m.size,
        modules: m.modules.iter().map(module_snapshot_from_message).collect(),
        objects: m
            .objects
            .iter()
            .map(|o| ObjectSnapshot { cell: o.cell, value: o.value, embedded: o.embedded })
            .collect(),
        walls: m.walls.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        cost: (!m.cost.is_nan()).then_some(m.cost),
    }
}

/// A generation's statistics as published on `gp/stats` (without the wall-clock seconds).
pub fn gp_stats_message(s: &GenerationStats) -> GpStats {
    GpStats {
        generation: s.generation,
        best: s.best,
        mean: s.mean,
        median: s.median,
        worst: s.worst,
        best_size: s.best_size as u32,
        best_depth: s.best_depth as u32,
        mean_size: s.mean_size,
        diversity: s.diversity,
        evaluations_per_second: s.evaluations_per_second,
        module_ticks_per_second: s.module_ticks_per_second,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Statistics from a `gp/stats` message (the inverse the trip is checked by: no
    /// node reads statistics back); `seconds` is derived from the rate
    /// and is 0 when the rate is not positive.
    fn gp_stats_from_message(m: &GpStats, population: usize) -> GenerationStats {
        let seconds =
            if m.evaluations_per_second > 0.0 { population as f64 / m.evaluations_per_second } else { 0.0 };
        GenerationStats {
            generation: m.generation,
            best: m.best,
            mean: m.mean,
            median: m.median,
            worst: m.worst,
            best_size: m.best_size as usize,
            best_depth: m.best_depth as usize,
            mean_size: m.mean_size,
            diversity: m.diversity,
            cache_hits: 0,
            evaluations_per_second: m.evaluations_per_second,
            module_ticks_per_second: m.module_ticks_per_second,
            seconds,
        }
    }

    #[test]
    fn states_and_statistics_survive_the_trip() {
        for task in ["tunnel", "sort", "filter"] {
            let w = world(task);
            let mut snap = Snapshot::with_cost(&w, 2.5);
            snap.walls = vec![[1, 0, 0], [2, 0, 1]]; // no task has walls inside its bounds yet
            let m = crate::decode::<WorldState>(&crate::encode(&world_state_message(&snap, task)).unwrap())
                .unwrap();
            assert_eq!(m.task, task);
            assert_eq!(snapshot_from_world_state(&m), snap);
            for module in &snap.modules {
                let back = module_snapshot_from_message(&module_state_message(module, snap.tick));
                assert_eq!(&back, module);
            }
        }
        let unknown = Snapshot { cost: None, ..Snapshot::of(&world("filter")) };
        assert_eq!(snapshot_from_world_state(&world_state_message(&unknown, "filter")).cost, None);
        let stats = GenerationStats {
            generation: 4,
            best: 1.5,
            mean: 2.0,
            median: 1.75,
            worst: 9.0,
            best_size: 7,
            best_depth: 3,
            mean_size: 11.5,
            diversity: 0.9,
            cache_hits: 0,
            evaluations_per_second: 50.0,
            module_ticks_per_second: 1e6,
            seconds: 2.0,
        };
        let m = crate::decode::<GpStats>(&crate::encode(&gp_stats_message(&stats)).unwrap()).unwrap();
        assert_eq!(gp_stats_from_message(&m, 100), stats);
    }

    fn world(task: &str) -> telecube_world::World {
        let path = format!("{}/../../params/tasks/{task}.yaml", env!("CARGO_MANIFEST_DIR"));
        let spec = telecube_world::TaskSpec::from_yaml(&std::fs::read_to_string(path).unwrap()).unwrap();
        spec.trial(0, 4).unwrap().world
    }

    #[test]
    fn views_and_decisions_survive_the_trip() {
        for task in ["tunnel", "filter"] {
            let world = world(task);
            let m = bodies_message(&world.bodies(), 1, 4, &world.physics, vec![2]);
            let (bodies, physics) =
                bodies_from_message(&crate::decode(&crate::encode(&m).unwrap()).unwrap()).unwrap();
            assert_eq!(physics, world.physics);
            assert_eq!(bodies, world.bodies());
            let start = SharedStart::new(&bodies, physics);
            for (id, m) in world.modules.iter().enumerate() {
                let v = view_message(&world, id as u32, 1, vec![]).unwrap();
                assert_eq!(own_part(&v, &start).unwrap(), (m.cell, m.arms, m.latches));
                assert_eq!(start.cell_of(id as u32), Some(m.cell));
            }
        }
        let d = Decision {
            tick: 3,
            id: 2,
            moved: Some((Dir::NX, Some(0))),
            registers: vec![1.0],
            ..Default::default()
        };
        assert_eq!(decision_from_message(&decision_message(&d, 1, vec![])).unwrap(), d);
    }

    #[test]
    fn malformed_messages_are_refused() {
        let m = WorldBodies {
            registers: 4,
            message_types: 2,
            sensor_range: 2,
            gradient_range: 2,
            size: [5, 5, 5],
            ..Default::default()
        };
        let (bodies, physics) = bodies_from_message(&m).unwrap();
        let one = |kind: u8, cell: [i32; 3]| WorldBodies {
            body_kinds: vec![kind],
            body_cells: cell.to_vec(),
            body_ids: vec![0],
            body_values: vec![0.0],
            ..m.clone()
        };
        assert_eq!(
            bodies_from_message(&WorldBodies { body_kinds: vec![1], ..m.clone() }),
            Err(ProtocolError::Bodies)
        );
        assert_eq!(bodies_from_message(&one(9, [0; 3])), Err(ProtocolError::BodyKind(9)));
        assert_eq!(bodies_from_message(&one(BODY_MODULE, [5, 0, 0])), Err(ProtocolError::Geometry));
        assert_eq!(bodies_from_message(&one(BODY_MODULE, [i32::MIN, 0, 0])), Err(ProtocolError::Geometry));
        assert!(bodies_from_message(&one(BODY_EMBEDDED_OBJECT, [2, -1, 0])).is_ok());
        assert_eq!(
            bodies_from_message(&WorldBodies { size: [0, 5, 5], ..m.clone() }),
            Err(ProtocolError::Geometry)
        );
        assert_eq!(
            bodies_from_message(&WorldBodies { registers: 0, ..m.clone() }),
            Err(ProtocolError::Physics)
        );
        let start = SharedStart::new(&bodies, physics);
        let view = ModuleView { cell: [i32::MAX, 0, 0], ..Default::default() };
        assert_eq!(own_part(&view, &start), Err(ProtocolError::View(0)));
        let view = ModuleView { tick: 1, ..Default::default() };
        assert_eq!(own_part(&view, &start), Err(ProtocolError::View(0)));
        let d = ModuleDecision { moved_dir: 6, ..Default::default() };
        assert_eq!(decision_from_message(&d), Err(ProtocolError::Face(0, 6)));
        // Sizes past the limits (a forged decision, a forged world).
        let flood = ModuleDecision { module_id: 3, message_to: vec![1; 250_000], ..Default::default() };
        assert_eq!(decision_from_message(&flood), Err(ProtocolError::Messages(3, 250_000)));
        let most = ModuleDecision { message_to: vec![1; telecube_world::limits::MAX_MESSAGES_PER_TICK], ..d };
        assert!(decision_from_message(&ModuleDecision { moved_dir: -1, ..most }).is_ok());
        let huge = WorldBodies { size: [65_536, 1024, 1], ..m.clone() };
        assert_eq!(bodies_from_message(&huge), Err(ProtocolError::Geometry));
        // A million bodies in a 5 x 5 x 5 world: refused before one is looked at.
        let crowd = WorldBodies {
            body_kinds: vec![BODY_MODULE; 1_000_000],
            body_cells: vec![0; 3_000_000],
            body_ids: vec![0; 1_000_000],
            body_values: vec![0.0; 1_000_000],
            ..m.clone()
        };
        assert_eq!(bodies_from_message(&crowd), Err(ProtocolError::TooManyBodies(1_000_000)));
    }
}
