//! Message definitions as recordings carry them: the `ros2msg` schema text of
//! rosbag2's MCAP files (what `ros2 bag record`, Foxglove and rosbags read).
//!
//! A schema is the type's own `.msg` text, then the text of every type it
//! uses, each after a line of 80 `=` and a `MSG: package/Type` line. Our own
//! types' text is the `.msg` file of `msgs/telecube_msgs` (included at build
//! time, so it cannot drift); the standard types' text is written here as in
//! ROS 2 Jazzy (the interop test compares it with rosbags' Jazzy type store).

use crate::standard::{Clock, MarkerArray, Time};
use crate::{
    Float64, GpStats, Gradient, Gradients, Interface, ModuleState, NeighborMessage, NeighborMessages, Winner,
    WorldState,
};

/// A message type a recording can hold.
pub trait Schema: Interface + serde::Serialize {
    /// `package/msg/Type`, the schema and type name rosbag2 writes.
    fn type_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::TYPE)
    }

    /// The `ros2msg` schema text: the type's definition and its dependencies'.
    fn definition() -> String {
        definition_of(&Self::type_name()).unwrap_or_default()
    }
}

impl Schema for WorldState {}
impl Schema for ModuleState {}
impl Schema for Gradient {}
impl Schema for NeighborMessage {}
impl Schema for Gradients {}
impl Schema for NeighborMessages {}
impl Schema for GpStats {}
impl Schema for Winner {}
impl Schema for Float64 {}
impl Schema for MarkerArray {}
impl Schema for Clock {}
impl Schema for Time {}

/// Each type's own text and the types its fields name (`package/msg/Type`).
const DEFINITIONS: &[(&str, &str, &[&str])] = &[
    (
        "telecube_msgs/msg/WorldState",
        include_str!("../../../msgs/telecube_msgs/msg/WorldState.msg"),
        &["telecube_msgs/msg/ModuleState", "telecube_msgs/msg/ObjectState"],
    ),
    ("telecube_msgs/msg/ModuleState", include_str!("../../../msgs/telecube_msgs/msg/ModuleState.msg"), &[]),
    ("telecube_msgs/msg/ObjectState", include_str!("../../../msgs/telecube_msgs/msg/ObjectState.msg"), &[]),
    ("telecube_msgs/msg/Gradient", include_str!("../../../msgs/telecube_msgs/msg/Gradient.msg"), &[]),
    (
        "telecube_msgs/msg/Gradients",
        include_str!("../../../msgs/telecube_msgs/msg/Gradients.msg"),
        &["telecube_msgs/msg/Gradient"],
    ),
    (
        "telecube_msgs/msg/NeighborMessages",
        include_str!("../../../msgs/telecube_msgs/msg/NeighborMessages.msg"),
        &["telecube_msgs/msg/NeighborMessage"],
    ),
    (
        "telecube_msgs/msg/NeighborMessage",
        include_str!("../../../msgs/telecube_msgs/msg/NeighborMessage.msg"),
        &[],
    ),
    ("telecube_msgs/msg/GpStats", include_str!("../../../msgs/telecube_msgs/msg/GpStats.msg"), &[]),
    ("telecube_msgs/msg/Winner", include_str!("../../../msgs/telecube_msgs/msg/Winner.msg"), &[]),
    ("std_msgs/msg/Float64", "float64 data\n", &[]),
    ("builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n", &[]),
    ("builtin_interfaces/msg/Duration", "int32 sec\nuint32 nanosec\n", &[]),
    ("rosgraph_msgs/msg/Clock", "builtin_interfaces/Time clock\n", &["builtin_interfaces/msg/Time"]),
    (
        "std_msgs/msg/Header",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
        &["builtin_interfaces/msg/Time"],
    ),
    ("std_msgs/msg/ColorRGBA", "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n", &[]),
    ("geometry_msgs/msg/Point", "float64 x\nfloat64 y\nfloat64 z\n", &[]),
    ("geometry_msgs/msg/Vector3", "float64 x\nfloat64 y\nfloat64 z\n", &[]),
    ("geometry_msgs/msg/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n", &[]),
    (
        "geometry_msgs/msg/Pose",
        "Point position\nQuaternion orientation\n",
        &["geometry_msgs/msg/Point", "geometry_msgs/msg/Quaternion"],
    ),
    (
        "sensor_msgs/msg/CompressedImage",
        "std_msgs/Header header\nstring format\nuint8[] data\n",
        &["std_msgs/msg/Header"],
    ),
    ("visualization_msgs/msg/UVCoordinate", "float32 u\nfloat32 v\n", &[]),
    ("visualization_msgs/msg/MeshFile", "string filename\nuint8[] data\n", &[]),
    ("visualization_msgs/msg/MarkerArray", "Marker[] markers\n", &["visualization_msgs/msg/Marker"]),
    (
        "visualization_msgs/msg/Marker",
        MARKER,
        &[
            "std_msgs/msg/Header",
            "geometry_msgs/msg/Pose",
            "geometry_msgs/msg/Vector3",
            "std_msgs/msg/ColorRGBA",
            "builtin_interfaces/msg/Duration",
            "geometry_msgs/msg/Point",
            "sensor_msgs/msg/CompressedImage",
            "visualization_msgs/msg/UVCoordinate",
            "visualization_msgs/msg/MeshFile",
        ],
    ),
];

/// `visualization_msgs/msg/Marker` of Jazzy, without its comments.
const MARKER: &str = "int32 ARROW=0
int32 CUBE=1
int32 SPHERE=2
int32 CYLINDER=3
int32 LINE_STRIP=4
int32 LINE_LIST=5
int32 CUBE_LIST=6
int32 SPHERE_LIST=7
int32 POINTS=8
int32 TEXT_VIEW_FACING=9
int32 MESH_RESOURCE=10
int32 TRIANGLE_LIST=11
int32 ARROW_STRIP=12
int32 ADD=0
int32 MODIFY=0
int32 DELETE=2
int32 DELETEALL=3
std_msgs/Header header
string ns
int32 id
int32 type
int32 action
geometry_msgs/Pose pose
geometry_msgs/Vector3 scale
std_msgs/ColorRGBA color
builtin_interfaces/Duration lifetime
bool frame_locked
geometry_msgs/Point[] points
std_msgs/ColorRGBA[] colors
string texture_resource
sensor_msgs/CompressedImage texture
UVCoordinate[] uv_coordinates
string text
string mesh_resource
MeshFile mesh_file
bool mesh_use_embedded_materials
";

/// The schema text of `name` (`package/msg/Type`), or None for a type not
/// defined here. Dependencies follow depth first, each once.
pub fn definition_of(name: &str) -> Option<String> {
    let (_, own, _) = DEFINITIONS.iter().find(|(n, _, _)| *n == name)?;
    let mut text = own.to_string();
    let mut done = vec![name.to_string()];
    let mut stack: Vec<&str> = dependencies(name).iter().rev().copied().collect();
    while let Some(dep) = stack.pop() {
        if done.iter().any(|d| d == dep) {
            continue;
        }
        done.push(dep.to_string());
        let (_, dep_text, _) = DEFINITIONS.iter().find(|(n, _, _)| *n == dep)?;
        if !text.ends_with('\n') {
            text.push('\n');
        }
        text.push_str(&"=".repeat(80));
        text.push_str(&format!("\nMSG: {}\n", dep.replace("/msg/", "/")));
        text.push_str(dep_text);
        stack.extend(dependencies(dep).iter().rev());
    }
    Some(text)
}

fn dependencies(name: &str) -> &'static [&'static str] {
    DEFINITIONS.iter().find(|(n, _, _)| *n == name).map_or(&[], |(_, _, deps)| deps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_dependency_is_defined_and_named_once() {
        for (name, _, deps) in DEFINITIONS {
            for dep in *deps {
                assert!(DEFINITIONS.iter().any(|(n, _, _)| n == dep), "{name} uses undefined {dep}");
            }
            let text = definition_of(name).unwrap();
            for dep in *deps {
                let header = format!("\nMSG: {}\n", dep.replace("/msg/", "/"));
                assert_eq!(text.matches(&header).count(), 1, "{name}: {dep} once");
            }
        }
        assert_eq!(WorldState::type_name(), "telecube_msgs/msg/WorldState");
        assert!(WorldState::definition().starts_with("# The whole world"));
        assert!(MarkerArray::definition().contains("MSG: builtin_interfaces/Duration\n"));
        assert_eq!(definition_of("nope/msg/Nothing"), None);
    }
}
