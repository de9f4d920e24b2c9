//! The world–module protocol: [`LocalView`] and [`Decision`] of the pure world
//! crate to and from their messages, checking everything that arrives (a
//! message from outside never panics the receiver).

use crate::{
    ModuleDecision, ModuleView, NeighborMessage, BODY_EMBEDDED_OBJECT, BODY_MODULE, BODY_OBJECT, BODY_WALL,
};
use telecube_program::Dir;
use telecube_world::{Decision, Envelope, LocalView, Message, Occupant, Physics};

/// Why a protocol message was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProtocolError {
    #[error("view of module {0}: body lists of different lengths")]
    Bodies(u32),
    #[error("view of module {0}: unknown body kind {1}")]
    BodyKind(u32, u8),
    #[error("view of module {0}: physics out of range")]
    Physics(u32),
    #[error("view of module {0}: world size, cell or a body outside the world or the view")]
    Geometry(u32),
    #[error("decision of module {0}: no face {1}")]
    Face(u32, i8),
}

/// The view message for `view` (its `gradients` are not sent: modules exchange them).
pub fn view_message(
    view: &LocalView,
    episode: u32,
    seed: u64,
    physics: &Physics,
    expected_messages: u32,
    silent: Vec<u32>,
) -> ModuleView {
    let mut m = ModuleView {
        episode,
        seed,
        tick: view.tick,
        module_id: view.id,
        size: view.size,
        cell: view.cell,
        arms: view.arms,
        latches: view.latches,
        registers: physics.registers as u32,
        message_types: physics.message_types as u32,
        sensor_range: physics.sensor_range,
        gradient_range: physics.gradient_range,
        gradient_decay: physics.gradient_decay,
        expected_messages,
        silent,
        ..ModuleView::default()
    };
    let value = |o: u32| view.object_values.iter().find(|(id, _)| *id == o).map_or(0.0, |v| v.1);
    let mut push = |c: [i32; 3], kind: u8, id: u32, v: f64| {
        m.body_cells.extend_from_slice(&c);
        m.body_kinds.push(kind);
        m.body_ids.push(id);
        m.body_values.push(v);
    };
    for &(c, o) in &view.bodies {
        match o {
            Occupant::Wall => push(c, BODY_WALL, 0, 0.0),
            Occupant::Module(id) => push(c, BODY_MODULE, id, 0.0),
            Occupant::Object(id) => push(c, BODY_OBJECT, id, value(id)),
            Occupant::Empty => {}
        }
    }
    for &(c, id) in &view.embedded {
        push(c, BODY_EMBEDDED_OBJECT, id, value(id));
    }
    m
}

/// The view and physics a view message describes (bodies sorted as [`LocalView`] needs).
pub fn view_from_message(m: &ModuleView) -> Result<(LocalView, Physics), ProtocolError> {
    let n = m.body_kinds.len();
    if m.body_cells.len() != 3 * n || m.body_ids.len() != n || m.body_values.len() != n {
        return Err(ProtocolError::Bodies(m.module_id));
    }
    let physics = Physics {
        registers: m.registers as usize,
        message_types: m.message_types as usize,
        sensor_range: m.sensor_range,
        gradient_decay: m.gradient_decay,
        gradient_range: m.gradient_range,
    };
    if !(1..=256).contains(&physics.registers)
        || !(1..=255).contains(&physics.message_types)
        || !(1..=8).contains(&physics.sensor_range)
        || !(1..=64).contains(&physics.gradient_range)
        || !physics.gradient_decay.is_finite()
    {
        return Err(ProtocolError::Physics(m.module_id));
    }
    // Everything the module will compute on is bounded: world sides as the
    // world's own limit, cells inside, bodies within the view's radius.
    let inside = |c: [i32; 3]| (0..3).all(|i| (0..m.size[i]).contains(&c[i]));
    let radius = LocalView::radius(&physics);
    let near = |c: [i32; 3], margin: i32| (0..3).all(|i| (c[i] - m.cell[i]).abs() <= radius + margin);
    if m.size.iter().any(|&s| !(1..=65_536).contains(&s)) || !inside(m.cell) {
        return Err(ProtocolError::Geometry(m.module_id));
    }
    let mut view = LocalView {
        tick: m.tick,
        id: m.module_id,
        size: m.size,
        cell: m.cell,
        arms: m.arms & 0x3f,
        latches: m.latches & 0x3f,
        ..LocalView::default()
    };
    for i in 0..n {
        let c = [m.body_cells[3 * i], m.body_cells[3 * i + 1], m.body_cells[3 * i + 2]];
        let id = m.body_ids[i];
        // Embedded objects sit in the wall cells just outside the bounds.
        let embedded = m.body_kinds[i] == BODY_EMBEDDED_OBJECT;
        let within = if embedded { (0..3).all(|k| (-1..=m.size[k]).contains(&c[k])) } else { inside(c) };
        if !within || !near(c, 0) {
            return Err(ProtocolError::Geometry(m.module_id));
        }
        match m.body_kinds[i] {
            BODY_WALL => view.bodies.push((c, Occupant::Wall)),
            BODY_MODULE => view.bodies.push((c, Occupant::Module(id))),
            BODY_OBJECT => {
                view.bodies.push((c, Occupant::Object(id)));
                view.object_values.push((id, m.body_values[i]));
            }
            BODY_EMBEDDED_OBJECT => {
                view.embedded.push((c, id));
                view.object_values.push((id, m.body_values[i]));
            }
            k => return Err(ProtocolError::BodyKind(m.module_id, k)),
        }
    }
    view.bodies.sort_by_key(|(c, _)| [c[2], c[1], c[0]]);
    view.bodies.dedup_by_key(|(c, _)| *c);
    Ok((view, physics))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_and_decisions_survive_the_trip() {
        let spec = telecube_world::TaskSpec::from_yaml(
            &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../params/tasks/tunnel.yaml"))
                .unwrap(),
        )
        .unwrap();
        let world = spec.trial(0, 4).unwrap().world;
        for id in 0..world.modules.len() as u32 {
            let view = world.local_view(id).unwrap();
            let m = view_message(&view, 1, 4, &world.physics, 0, vec![]);
            let (back, physics) =
                view_from_message(&crate::decode(&crate::encode(&m).unwrap()).unwrap()).unwrap();
            assert_eq!(physics, world.physics);
            let mut sorted = view.clone();
            sorted.object_values.sort_by_key(|v| v.0);
            let mut got = back;
            got.object_values.sort_by_key(|v| v.0);
            assert_eq!(got, sorted);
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
        let m = ModuleView {
            registers: 4,
            message_types: 2,
            sensor_range: 2,
            gradient_range: 2,
            size: [5, 5, 5],
            ..Default::default()
        };
        assert!(view_from_message(&m).is_ok());
        let bad = ModuleView { body_kinds: vec![1], ..m.clone() };
        assert_eq!(view_from_message(&bad), Err(ProtocolError::Bodies(0)));
        let bad = ModuleView {
            body_kinds: vec![9],
            body_cells: vec![0; 3],
            body_ids: vec![0],
            body_values: vec![0.0],
            ..m.clone()
        };
        assert_eq!(view_from_message(&bad), Err(ProtocolError::BodyKind(0, 9)));
        let bad = ModuleView { size: [0, 5, 5], ..m.clone() };
        assert_eq!(view_from_message(&bad), Err(ProtocolError::Geometry(0)));
        let bad = ModuleView { cell: [i32::MAX, 0, 0], ..m.clone() };
        assert_eq!(view_from_message(&bad), Err(ProtocolError::Geometry(0)));
        let far = ModuleView {
            size: [100, 5, 5],
            body_kinds: vec![BODY_MODULE],
            body_cells: vec![50, 0, 0],
            body_ids: vec![1],
            body_values: vec![0.0],
            ..m.clone()
        };
        assert_eq!(view_from_message(&far), Err(ProtocolError::Geometry(0)));
        let bad = ModuleView { registers: 0, ..m };
        assert_eq!(view_from_message(&bad), Err(ProtocolError::Physics(0)));
        let d = ModuleDecision { moved_dir: 6, ..Default::default() };
        assert_eq!(decision_from_message(&d), Err(ProtocolError::Face(0, 6)));
    }
}
