//! The world as RViz2 markers (`visualization_msgs/MarkerArray`): modules as
//! cubes coloured by their positive gradient level, extended arms as lines,
//! objects as spheres coloured by value, walls inside the bounds as grey cubes,
//! and the bounds as a wire box. One cell is one metre; cell (x, y, z) is
//! centred at (x, y, z).

use crate::standard::{marker, ColorRgba, Header, Marker, MarkerArray, Point, Pose, Quaternion, Time};
use telecube_program::Dir;
use telecube_world::Snapshot;

fn point(c: [f64; 3]) -> Point {
    Point { x: c[0], y: c[1], z: c[2] }
}

fn cell(c: [i32; 3]) -> Point {
    point(c.map(f64::from))
}

fn rgba(r: f32, g: f32, b: f32, a: f32) -> ColorRgba {
    ColorRgba { r, g, b, a }
}

fn base(frame: &str, ns: &str, id: i32, kind: i32, size: f64, color: ColorRgba) -> Marker {
    Marker {
        header: Header { frame_id: frame.to_string(), ..Default::default() },
        ns: ns.to_string(),
        id,
        r#type: kind,
        action: marker::ADD,
        pose: Pose { orientation: Quaternion { w: 1.0, ..Default::default() }, ..Default::default() },
        scale: Point { x: size, y: size, z: size },
        color,
        ..Default::default()
    }
}

/// Markers for one snapshot of the world, in frame `frame`, stamped `stamp`
/// (the node's time: simulated time when `use_sim_time` is true).
pub fn world_markers(snap: &Snapshot, frame: &str, stamp: Time) -> MarkerArray {
    let mut modules = base(frame, "modules", 0, marker::CUBE_LIST, 0.8, rgba(0.2, 0.4, 0.9, 1.0));
    let mut arms = base(frame, "arms", 1, marker::LINE_LIST, 0.12, rgba(0.9, 0.9, 0.9, 1.0));
    for m in &snap.modules {
        modules.points.push(cell(m.cell));
        // Blue at level 0 to red at level 1: the gradient is visible at a glance.
        let g = m.gradient[0].clamp(0.0, 1.0) as f32;
        modules.colors.push(rgba(0.2 + 0.7 * g, 0.4 * (1.0 - g), 0.9 * (1.0 - g), 1.0));
        for d in Dir::ALL {
            if m.arms & (1 << d.index()) != 0 {
                let o = d.offset();
                let c = m.cell.map(f64::from);
                arms.points.push(point(c));
                arms.points.push(point([
                    c[0] + 0.5 * o[0] as f64,
                    c[1] + 0.5 * o[1] as f64,
                    c[2] + 0.5 * o[2] as f64,
                ]));
            }
        }
    }
    let mut objects = base(frame, "objects", 2, marker::SPHERE_LIST, 0.7, rgba(1.0, 0.6, 0.1, 1.0));
    for o in &snap.objects {
        objects.points.push(cell(o.cell));
        let v = o.value.clamp(0.0, 1.0) as f32;
        objects.colors.push(rgba(1.0, 0.3 + 0.6 * v, 0.1, 1.0));
    }
    let mut walls = base(frame, "walls", 3, marker::CUBE_LIST, 1.0, rgba(0.5, 0.5, 0.5, 0.4));
    walls.points = snap.walls.iter().map(|&c| cell(c)).collect();
    let mut bounds = base(frame, "bounds", 4, marker::LINE_LIST, 0.05, rgba(0.6, 0.6, 0.6, 1.0));
    let hi = snap.size.map(|s| s as f64 - 0.5);
    let corner = |i: usize| {
        point([
            if i & 1 == 0 { -0.5 } else { hi[0] },
            if i & 2 == 0 { -0.5 } else { hi[1] },
            if i & 4 == 0 { -0.5 } else { hi[2] },
        ])
    };
    for i in 0..8usize {
        for bit in [1, 2, 4] {
            if i & bit == 0 {
                bounds.points.push(corner(i));
                bounds.points.push(corner(i | bit));
            }
        }
    }
    let mut markers = vec![modules, arms, objects, walls, bounds];
    for m in &mut markers {
        m.header.stamp = stamp.clone();
    }
    MarkerArray { markers }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_module_object_and_arm_is_drawn() {
        let spec = telecube_world::TaskSpec::from_yaml(
            &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../params/tasks/filter.yaml"))
                .unwrap(),
        )
        .unwrap();
        let mut snap = Snapshot::of(&spec.trial(0, 1).unwrap().world);
        snap.modules[0].arms = 0b11;
        let m = world_markers(&snap, "map", Time { sec: 7, nanosec: 5 });
        assert!(m.markers.iter().all(|k| k.header.stamp == Time { sec: 7, nanosec: 5 }));
        assert_eq!(m.markers.len(), 5);
        assert_eq!(m.markers[0].points.len(), snap.modules.len());
        assert_eq!(m.markers[0].colors.len(), snap.modules.len());
        assert_eq!(m.markers[1].points.len(), 4, "two arms, two points each");
        assert_eq!(m.markers[2].points.len(), snap.objects.len());
        assert_eq!(m.markers[4].points.len(), 24, "a box has 12 edges");
        assert!(m.markers.iter().all(|k| k.header.frame_id == "map" && k.pose.orientation.w == 1.0));
        let bytes = crate::encode(&m).unwrap();
        assert_eq!(crate::decode::<MarkerArray>(&bytes).unwrap(), m);
    }
}
