//! Recordings: rosbag2-compatible MCAP files (profile `ros2`, `ros2msg`
//! schemas, CDR messages), what `ros2 bag record -s mcap` writes and what
//! `ros2 bag play`, Foxglove and rosbags read.
//!
//! [`Recorder`] writes messages under the topic names a live run publishes
//! (a channel per topic, made on first use); [`world_states`] reads back the
//! world states of a recording, for `telecube render`.

use crate::schema::Schema;
use crate::{CodecError, WorldState};
use std::collections::{BTreeMap, HashMap};
use std::io::{Seek, Write};

/// Why a recording could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("encoding a {type_name}: {source}")]
    Encode { type_name: String, source: CodecError },
    #[error("topic {topic} was recorded as {recorded}, not {offered}")]
    TypeChanged { topic: String, recorded: String, offered: String },
    #[error("{topic}, message {index}: {source}")]
    Decode { topic: String, index: usize, source: CodecError },
}

/// What a topic's writer offers (reliable always, here): rosbag2 writes it in
/// the channel's `offered_qos_profiles`, and `ros2 bag play` offers it so
/// (a latched topic replayed volatile would miss its late subscribers).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OfferedQos {
    /// Keep-last depth.
    pub depth: u32,
    /// Transient local (latched) rather than volatile.
    pub transient_local: bool,
}

impl OfferedQos {
    /// Reliable, transient local, keep-last 1: what a late subscriber must
    /// still get (winners, the world's state and markers), as `/map` is.
    pub const LATCHED: OfferedQos = OfferedQos { depth: 1, transient_local: true };

    /// Reliable, volatile, keep-last `depth`: data that flows.
    pub const fn volatile(depth: u32) -> OfferedQos {
        OfferedQos { depth, transient_local: false }
    }

    /// rosbag2's YAML for it (rmw's enums: history 1 keep-last, reliability 1
    /// reliable, durability 1 transient local or 2 volatile; no deadline,
    /// lifespan or lease).
    fn rosbag2_yaml(&self) -> String {
        let infinite = "\n    sec: 2147483647\n    nsec: 4294967295";
        format!(
            "- history: 1\n  depth: {}\n  reliability: 1\n  durability: {}\n  deadline:{infinite}\n  lifespan:{infinite}\n  liveliness: 1\n  liveliness_lease_duration:{infinite}\n  avoid_ros_namespace_conventions: false\n",
            self.depth,
            if self.transient_local { 1 } else { 2 }
        )
    }
}

/// The world's topics as `lattice_world` offers them, which `telecube run
/// --mcap` records too: state and markers latched, the cost flowing, `/clock`
/// the latest only.
pub mod world_qos {
    use super::OfferedQos;
    pub const STATE: OfferedQos = OfferedQos::LATCHED;
    pub const MARKERS: OfferedQos = OfferedQos::LATCHED;
    pub const COST: OfferedQos = OfferedQos::volatile(10);
    pub const CLOCK: OfferedQos = OfferedQos::volatile(1);
}

/// Writes one MCAP file. Messages go to disk through a buffer; [`finish`]
/// writes the summary and index that readers use to seek (a recording cut
/// short by a crash is still readable by a linear reader up to its last chunk).
///
/// [`finish`]: Recorder::finish
pub struct Recorder<W: Write + Seek> {
    out: mcap::Writer<W>,
    /// topic -> (channel id, type name, messages written).
    channels: HashMap<String, (u16, String, u32)>,
    schemas: HashMap<String, u16>,
}

impl<W: Write + Seek> Recorder<W> {
    pub fn new(w: W) -> Result<Self, RecordingError> {
        let out = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("telecube ", env!("CARGO_PKG_VERSION")))
            .compression(None)
            .create(w)?;
        Ok(Recorder { out, channels: HashMap::new(), schemas: HashMap::new() })
    }

    /// Writes `msg` on `topic` at `time_ns` (nanoseconds since the Unix epoch,
    /// or simulated time: the recording's log and publish time). `qos` is what
    /// the topic's writer offers; the channel, made on the topic's first
    /// message, records it.
    pub fn write<M: Schema>(
        &mut self,
        topic: &str,
        qos: OfferedQos,
        time_ns: u64,
        msg: &M,
    ) -> Result<(), RecordingError> {
        let type_name = M::type_name();
        let bytes = crate::encode(msg)
            .map_err(|source| RecordingError::Encode { type_name: type_name.clone(), source })?;
        let channel = match self.channels.get(topic) {
            Some((id, recorded, _)) if *recorded == type_name => *id,
            Some((_, recorded, _)) => {
                return Err(RecordingError::TypeChanged {
                    topic: topic.to_string(),
                    recorded: recorded.clone(),
                    offered: type_name,
                })
            }
            None => self.add_channel::<M>(topic, qos)?,
        };
        let entry = self.channels.get_mut(topic).expect("channel just made");
        let sequence = entry.2;
        entry.2 = entry.2.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.out.write_to_known_channel(&header, &bytes)?;
        Ok(())
    }

    fn add_channel<M: Schema>(&mut self, topic: &str, qos: OfferedQos) -> Result<u16, RecordingError> {
        let type_name = M::type_name();
        let schema = match self.schemas.get(&type_name) {
            Some(id) => *id,
            None => {
                let id = self.out.add_schema(&type_name, "ros2msg", M::definition().as_bytes())?;
                self.schemas.insert(type_name.clone(), id);
                id
            }
        };
        let metadata = BTreeMap::from([("offered_qos_profiles".to_string(), qos.rosbag2_yaml())]);
        let id = self.out.add_channel(schema, topic, "cdr", &metadata)?;
        self.channels.insert(topic.to_string(), (id, type_name, 0));
        Ok(id)
    }

    /// Messages written so far.
    pub fn messages(&self) -> u64 {
        self.channels.values().map(|(_, _, n)| u64::from(*n)).sum()
    }

    /// Writes the summary and flushes; the recording is complete.
    pub fn finish(mut self) -> Result<W, RecordingError> {
        self.out.finish()?;
        Ok(self.out.into_inner())
    }
}

/// How many messages a recording holds (every one read, as a linear reader would).
pub fn message_count(mcap_bytes: &[u8]) -> Result<u64, RecordingError> {
    let mut n = 0;
    for message in mcap::MessageStream::new(mcap_bytes)? {
        message?;
        n += 1;
    }
    Ok(n)
}

/// The world states recorded on topics ending in `world/state`, in the order
/// they were written, with their topic.
pub fn world_states(mcap_bytes: &[u8]) -> Result<Vec<(String, WorldState)>, RecordingError> {
    let mut states = Vec::new();
    for message in mcap::MessageStream::new(mcap_bytes)? {
        let message = message?;
        let topic = &message.channel.topic;
        let is_state = message.channel.schema.as_ref().is_some_and(|s| s.name == WorldState::type_name());
        if is_state && topic.ends_with("world/state") {
            let state = crate::decode::<WorldState>(&message.data).map_err(|source| {
                RecordingError::Decode { topic: topic.clone(), index: states.len(), source }
            })?;
            states.push((topic.clone(), state));
        }
    }
    Ok(states)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Float64, ModuleState};

    #[test]
    fn a_recording_reads_back_and_keeps_topic_types() {
        let mut r = Recorder::new(std::io::Cursor::new(Vec::new())).unwrap();
        let state = WorldState {
            tick: 3,
            task: "tunnel".into(),
            size: [4, 2, 1],
            walls: vec![1, 0, 0],
            ..Default::default()
        };
        r.write("/telecube/world/cost", world_qos::COST, 10, &Float64 { data: 1.5 }).unwrap();
        r.write("/telecube/world/state", world_qos::STATE, 11, &state).unwrap();
        r.write("/telecube/world/state", world_qos::STATE, 12, &WorldState { tick: 4, ..state.clone() })
            .unwrap();
        let refused = r.write("/telecube/world/state", world_qos::STATE, 13, &ModuleState::default());
        assert!(matches!(refused, Err(RecordingError::TypeChanged { .. })), "{refused:?}");
        assert_eq!(r.messages(), 3);
        let bytes = r.finish().unwrap().into_inner();
        let states = world_states(&bytes).unwrap();
        assert_eq!(states.len(), 2);
        assert_eq!(states[0], ("/telecube/world/state".to_string(), state));
        assert_eq!(states[1].1.tick, 4);
        assert!(world_states(b"not an mcap").is_err());
        // Each channel says what its writer offers.
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let offered = |topic: &str| {
            let channel = summary.channels.values().find(|c| c.topic == topic).unwrap();
            channel.metadata["offered_qos_profiles"].clone()
        };
        assert!(offered("/telecube/world/state").contains("depth: 1\n  reliability: 1\n  durability: 1\n"));
        assert!(offered("/telecube/world/cost").contains("depth: 10\n  reliability: 1\n  durability: 2\n"));
    }
}
