//! Twins of the standard ROS 2 interfaces the nodes publish and serve:
//! `std_msgs/Float64`, `std_srvs/Trigger` and `visualization_msgs/MarkerArray`
//! (with the builtin, std and geometry types inside it), field for field as in
//! ROS 2 Jazzy. The DDS tests read them with real rclpy.

use crate::Interface;
use serde::{Deserialize, Serialize};

macro_rules! interface {
    ($($name:ident => $package:literal / $ty:literal),* $(,)?) => {
        $(impl Interface for $name {
            const PACKAGE: &'static str = $package;
            const TYPE: &'static str = $ty;
        })*
    };
}

macro_rules! standard {
    ($(#[$doc:meta])* $name:ident { $($field:ident : $ty:ty),* $(,)? }) => {
        $(#[$doc])*
        #[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
        pub struct $name {
            $(pub $field: $ty,)*
        }

        #[cfg(feature = "ros2")]
        impl ros2_client::Message for $name {}
    };
}

standard!(
    /// `std_msgs/msg/Float64`: what plotting tools (rqt_plot, PlotJuggler) read.
    Float64 { data: f64 }
);

standard!(
    /// `std_srvs/srv/Trigger` request (an empty message is one placeholder byte in CDR).
    TriggerRequest { structure_needs_at_least_one_member: u8 }
);

standard!(
    /// `std_srvs/srv/Trigger` response.
    TriggerResponse { success: bool, message: String }
);

standard!(
    /// `builtin_interfaces/msg/Time` (also the layout of `Duration`).
    Time { sec: i32, nanosec: u32 }
);

standard!(
    /// `rosgraph_msgs/msg/Clock`: simulated time on `/clock`.
    Clock { clock: Time }
);

impl Time {
    /// `nanos` as sec and nanosec (non-negative, saturating at i32::MAX s).
    pub fn from_nanos(nanos: i64) -> Time {
        let nanos = nanos.max(0);
        let sec = (nanos / 1_000_000_000).min(i32::MAX as i64);
        Time { sec: sec as i32, nanosec: (nanos % 1_000_000_000) as u32 }
    }

    /// `seconds` as sec and nanosec, to the nearest nanosecond.
    pub fn from_seconds(seconds: f64) -> Time {
        Time::from_nanos((seconds * 1e9).round() as i64)
    }
}

standard!(
    /// `std_msgs/msg/Header`.
    Header { stamp: Time, frame_id: String }
);

standard!(
    /// `geometry_msgs/msg/Point` (and `Vector3`).
    Point { x: f64, y: f64, z: f64 }
);

standard!(
    /// `geometry_msgs/msg/Quaternion`.
    Quaternion { x: f64, y: f64, z: f64, w: f64 }
);

standard!(
    /// `geometry_msgs/msg/Pose`.
    Pose { position: Point, orientation: Quaternion }
);

standard!(
    /// `std_msgs/msg/ColorRGBA`.
    ColorRgba { r: f32, g: f32, b: f32, a: f32 }
);

standard!(
    /// `sensor_msgs/msg/CompressedImage`.
    CompressedImage { header: Header, format: String, data: Vec<u8> }
);

standard!(
    /// `visualization_msgs/msg/UVCoordinate`.
    UvCoordinate { u: f32, v: f32 }
);

standard!(
    /// `visualization_msgs/msg/MeshFile`.
    MeshFile { filename: String, data: Vec<u8> }
);

standard!(
    /// `visualization_msgs/msg/Marker` (Jazzy: with texture, UV coordinates and mesh file).
    Marker {
        header: Header,
        ns: String,
        id: i32,
        r#type: i32,
        action: i32,
        pose: Pose,
        scale: Point,
        color: ColorRgba,
        lifetime: Time,
        frame_locked: bool,
        points: Vec<Point>,
        colors: Vec<ColorRgba>,
        texture_resource: String,
        texture: CompressedImage,
        uv_coordinates: Vec<UvCoordinate>,
        text: String,
        mesh_resource: String,
        mesh_file: MeshFile,
        mesh_use_embedded_materials: bool,
    }
);

standard!(
    /// `visualization_msgs/msg/MarkerArray`.
    MarkerArray { markers: Vec<Marker> }
);

/// Marker types and actions used here (visualization_msgs/Marker constants).
pub mod marker {
    pub const LINE_LIST: i32 = 5;
    pub const CUBE_LIST: i32 = 6;
    pub const SPHERE_LIST: i32 = 7;
    pub const ADD: i32 = 0;
}

interface!(
    Float64 => "std_msgs" / "Float64",
    MarkerArray => "visualization_msgs" / "MarkerArray",
    TriggerRequest => "std_srvs" / "Trigger",
    TriggerResponse => "std_srvs" / "Trigger",
    Time => "builtin_interfaces" / "Time",
    Clock => "rosgraph_msgs" / "Clock",
);
