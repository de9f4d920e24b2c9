//! Rust twins of the `telecube_msgs` ROS 2 interfaces (`msgs/telecube_msgs/`).
//!
//! CDR is positional, so each struct lists its fields in the `.msg` file's order
//! with the same types. Every struct also describes itself ([`RosMessage::fields`],
//! derived from the Rust field types through [`RosType`]); a test compares that
//! description with the `.msg` text, and the interop tests check our CDR bytes
//! against rosbags and against real ROS 2 Jazzy rclpy (`tests/interop/`).
//!
//! [`standard`] holds the standard interfaces the nodes use (std_msgs/Float64,
//! std_srvs/Trigger, visualization_msgs/MarkerArray). [`protocol`] converts the world-module messages to and from the pure world
//! crate's types.
//!
//! [`encode`] and [`decode`] produce and read the serialized form ROS 2 puts on
//! the wire and in bags: a 4-byte CDR little-endian encapsulation header, then
//! the CDR body.

use serde::{de::DeserializeOwned, Deserialize, Serialize};

pub mod markers;
pub mod protocol;
pub mod recording;
pub mod schema;
pub mod standard;

pub use standard::{Float64, MarkerArray, TriggerRequest, TriggerResponse};

/// The ROS 2 interface type a Rust type stands for.
pub trait RosType {
    /// As written in a `.msg` file: `uint32`, `float64[]`, `int32[3]`, `ModuleState[]`.
    fn ros_type() -> String;
}

macro_rules! primitive {
    ($($t:ty => $name:literal),* $(,)?) => {
        $(impl RosType for $t {
            fn ros_type() -> String {
                $name.to_string()
            }
        })*
    };
}

primitive!(bool => "bool", u8 => "uint8", i8 => "int8", u16 => "uint16", i16 => "int16", u32 => "uint32",
    i32 => "int32", u64 => "uint64", i64 => "int64", f32 => "float32", f64 => "float64", String => "string");

impl<T: RosType> RosType for Vec<T> {
    fn ros_type() -> String {
        format!("{}[]", T::ros_type())
    }
}

impl<T: RosType, const N: usize> RosType for [T; N] {
    fn ros_type() -> String {
        format!("{}[{N}]", T::ros_type())
    }
}

/// The ROS 2 interface a Rust type is on the wire: package and type name
/// (`telecube_msgs`, `ModuleState`). The nodes create topics from it, so a
/// topic's type is written once, by the message type itself.
pub trait Interface {
    const PACKAGE: &'static str;
    const TYPE: &'static str;
}

/// A message or service part of the `telecube_msgs` package.
pub trait RosMessage: Serialize + DeserializeOwned {
    /// The interface name, e.g. `ModuleState` (`telecube_msgs/msg/ModuleState`).
    const NAME: &'static str;
    /// Field names and ROS types, in order.
    fn fields() -> Vec<(&'static str, String)>;
}

/// Defines a message struct and its self-description in one place.
macro_rules! message {
    ($(#[$doc:meta])* $name:ident { $($(#[$fdoc:meta])* $field:ident : $ty:ty),* $(,)? }) => {
        $(#[$doc])*
        #[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
        pub struct $name {
            $($(#[$fdoc])* pub $field: $ty,)*
        }

        impl RosType for $name {
            fn ros_type() -> String {
                stringify!($name).to_string()
            }
        }

        #[cfg(feature = "ros2")]
        impl ros2_client::Message for $name {}

        impl Interface for $name {
            const PACKAGE: &'static str = "telecube_msgs";
            const TYPE: &'static str = stringify!($name);
        }

        impl RosMessage for $name {
            const NAME: &'static str = stringify!($name);
            fn fields() -> Vec<(&'static str, String)> {
                vec![$((stringify!($field), <$ty as RosType>::ros_type()),)*]
            }
        }
    };
}

message!(
    /// One module (see the .msg: in WorldState after arbitration, on mNNN/state as decided).
    ModuleState {
        tick: u64,
        id: u32,
        cell: [i32; 3],
        /// Bit d: arm on face d extended (0:+Z 1:-Z 2:+Y 3:-Y 4:+X 5:-X).
        arms: u8,
        /// Bit d: latch on face d engaged.
        latches: u8,
        registers: Vec<f64>,
        gradient_positive: f64,
        gradient_negative: f64,
    }
);

message!(
    /// An object and its value.
    ObjectState {
        cell: [i32; 3],
        value: f64,
        embedded: bool,
    }
);

message!(
    /// The whole world at the end of a tick.
    WorldState {
        tick: u64,
        task: String,
        size: [i32; 3],
        modules: Vec<ModuleState>,
        objects: Vec<ObjectState>,
        cost: f64,
        /// Wall cells inside the bounds, x, y, z of each in turn.
        walls: Vec<i32>,
    }
);

message!(
    /// A message between face neighbours, read the tick after it was sent.
    NeighborMessage {
        episode: u32,
        tick: u64,
        from_module: u32,
        to_module: u32,
        seq: u32,
        face: u8,
        kind: u8,
        value: f64,
    }
);

message!(
    /// A module's gradient levels at the start of a tick.
    Gradient {
        episode: u32,
        tick: u64,
        module_id: u32,
        cell: [i32; 3],
        positive: f64,
        negative: f64,
        /// It emits during this tick (its level at the start of the next is 1.0).
        emits_positive: bool,
        emits_negative: bool,
    }
);

message!(
    /// What the world tells one module at the start of a tick (the bodies
    /// around it come in [`WorldBodies`]).
    ModuleView {
        episode: u32,
        tick: u64,
        module_id: u32,
        cell: [i32; 3],
        arms: u8,
        latches: u8,
        /// The sender of each accepted message of last tick.
        message_from: Vec<u32>,
    }
);

message!(
    /// Everything the swarm needs for a tick, once for all modules: every body
    /// of the world at its start and each module's part of its view.
    WorldBodies {
        episode: u32,
        seed: u64,
        tick: u64,
        size: [i32; 3],
        registers: u32,
        message_types: u32,
        sensor_range: i32,
        gradient_range: i32,
        gradient_decay: f64,
        /// x, y, z of each body in turn.
        body_cells: Vec<i32>,
        /// [`BODY_WALL`], [`BODY_MODULE`], [`BODY_OBJECT`] or [`BODY_EMBEDDED_OBJECT`].
        body_kinds: Vec<u8>,
        body_ids: Vec<u32>,
        body_values: Vec<f64>,
        silent: Vec<u32>,
        /// Each module's own part of its view, in module id order.
        views: Vec<ModuleView>,
    }
);

message!(
    /// A swarm process's modules' levels of one tick (one sample per process).
    Gradients {
        levels: Vec<Gradient>,
    }
);

message!(
    /// The neighbour messages a swarm process's modules sent in one tick.
    NeighborMessages {
        messages: Vec<NeighborMessage>,
    }
);

message!(
    /// A swarm process's modules' decisions of one tick (one sample per process).
    ModuleDecisions {
        decisions: Vec<ModuleDecision>,
    }
);

/// `WorldBodies` body kinds (the .msg file's constants).
pub const BODY_WALL: u8 = 1;
pub const BODY_MODULE: u8 = 2;
pub const BODY_OBJECT: u8 = 3;
pub const BODY_EMBEDDED_OBJECT: u8 = 4;

message!(
    /// A module's answer for one tick.
    ModuleDecision {
        episode: u32,
        tick: u64,
        module_id: u32,
        arms: u8,
        latches: u8,
        /// Face 0..5, or -1 for no slide.
        moved_dir: i8,
        /// Object id, or -1.
        pushed_object: i64,
        latches_before: u8,
        emit_positive: bool,
        emit_negative: bool,
        exhausted: bool,
        registers: Vec<f64>,
        gradient_positive: f64,
        gradient_negative: f64,
        message_to: Vec<u32>,
    }
);

message!(
    /// A GP winner, for deployment.
    Winner {
        program: String,
        cost: f64,
        validation_cost: f64,
        generation: u32,
        primitive_set: String,
        task: String,
        seed: u64,
    }
);

message!(
    /// Statistics of one GP generation.
    GpStats {
        generation: u32,
        best: f64,
        mean: f64,
        median: f64,
        worst: f64,
        best_size: u32,
        best_depth: u32,
        mean_size: f64,
        diversity: f64,
        evaluations_per_second: f64,
        module_ticks_per_second: f64,
    }
);

message!(
    /// `Reset` service request.
    ResetRequest {
        task_file: String,
        seed: u64,
    }
);

message!(
    /// `Reset` service response.
    ResetResponse {
        success: bool,
        message: String,
    }
);

message!(
    /// `Step` service request.
    StepRequest {
        ticks: u32,
    }
);

message!(
    /// `Step` service response.
    StepResponse {
        success: bool,
        tick: u64,
        cost: f64,
    }
);

/// The evaluator's action type, `telecube_msgs/action/Evaluate` (its goal,
/// result and feedback are [`EvaluateGoal`], [`EvaluateResult`], [`EvaluateFeedback`]).
#[cfg(feature = "ros2")]
pub fn evaluate_action_type() -> ros2_client::ActionTypeName {
    ros2_client::ActionTypeName::new("telecube_msgs", "Evaluate")
}

message!(
    /// `Evaluate` action goal: a batch of programs and what they are evaluated on.
    EvaluateGoal {
        task: String,
        primitives: String,
        budget: u32,
        trials: u32,
        seed: u64,
        programs: Vec<String>,
        digest: String,
    }
);

message!(
    /// `Evaluate` action result: one mean cost per program, in the goal's order.
    EvaluateResult {
        costs: Vec<f64>,
        module_ticks: u64,
        cores: u32,
        error: String,
    }
);

message!(
    /// `Evaluate` action feedback: programs done so far.
    EvaluateFeedback {
        done: u32,
        total: u32,
        cores: u32,
    }
);

/// Why bytes could not be read as a message.
#[derive(Debug, thiserror::Error)]
pub enum CodecError {
    #[error("serialized message shorter than its 4-byte header")]
    Short,
    #[error("unsupported CDR encapsulation {0:02x}{1:02x} (expected 0001, little-endian CDR)")]
    Encapsulation(u8, u8),
    #[error("CDR: {0}")]
    Cdr(String),
    #[error("{0} bytes after the end of the message")]
    Trailing(usize),
}

/// The serialized form: CDR little-endian encapsulation header, then the body.
pub fn encode<T: Serialize>(msg: &T) -> Result<Vec<u8>, CodecError> {
    let body = cdr_encoding::to_vec::<T, byteorder::LittleEndian>(msg)
        .map_err(|e| CodecError::Cdr(e.to_string()))?;
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&[0x00, 0x01, 0x00, 0x00]);
    out.extend_from_slice(&body);
    Ok(out)
}

/// Reads the serialized form [`encode`] writes.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CodecError> {
    if bytes.len() < 4 {
        return Err(CodecError::Short);
    }
    if bytes[..2] != [0x00, 0x01] {
        return Err(CodecError::Encapsulation(bytes[0], bytes[1]));
    }
    let (value, used) = cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(&bytes[4..])
        .map_err(|e| CodecError::Cdr(e.to_string()))?;
    // Writers may pad the end to a multiple of 4, never more.
    let trailing = bytes.len() - 4 - used;
    if trailing > 3 {
        return Err(CodecError::Trailing(trailing));
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn types_describe_themselves() {
        assert_eq!(
            ModuleState::fields()[..3],
            [("tick", "uint64".to_string()), ("id", "uint32".to_string()), ("cell", "int32[3]".to_string())]
        );
        assert_eq!(WorldState::fields()[3], ("modules", "ModuleState[]".to_string()));
    }

    #[test]
    fn encode_decode_round_trip_and_bad_bytes() {
        let w = WorldState {
            tick: 7,
            task: "tunnel".into(),
            size: [40, 10, 2],
            modules: vec![ModuleState { id: 3, registers: vec![0.5, 1.0], ..Default::default() }],
            objects: vec![ObjectState { cell: [4, -1, 0], value: 1.0, embedded: true }],
            cost: 12.5,
            walls: vec![1, 2, 3],
        };
        let bytes = encode(&w).unwrap();
        assert_eq!(decode::<WorldState>(&bytes).unwrap(), w);
        assert!(matches!(decode::<WorldState>(&bytes[..2]), Err(CodecError::Short)));
        assert!(decode::<WorldState>(&bytes[..20]).is_err());
        let mut long = bytes.clone();
        long.extend_from_slice(&[0; 8]);
        assert!(matches!(decode::<WorldState>(&long), Err(CodecError::Trailing(_))));
    }
}
