//! The world's live view without ROS: a Foxglove WebSocket server
//! (`foxglove_port`; the `foxglove` crate, protocol `foxglove.sdk.v1`) that
//! serves what the world publishes over DDS (state, markers, cost, `/clock`)
//! under the same topic names, with their ROS 2 schemas (`ros2msg`) and the
//! same CDR bytes. Foxglove or Lichtblick opened on `ws://HOST:PORT` shows the
//! swarm moving; nothing is encoded for a topic no viewer subscribed to.

use anyhow::{Context as _, Result};
use foxglove::websocket::Capability;
use foxglove::{Context, PartialMetadata, RawChannel, Schema as ChannelSchema, WebSocketServerHandle};
use std::collections::HashMap;
use std::sync::Arc;
use telecube_msgs::schema::Schema;

/// Messages kept for a client that does not keep up (foxglove's default is 1,024).
const MESSAGE_BACKLOG: usize = 16;

/// A running server and its channels, by topic.
pub struct LiveView {
    /// Channels and the server hold the context weakly: it lives here.
    _context: Arc<Context>,
    server: WebSocketServerHandle,
    channels: HashMap<String, Arc<RawChannel>>,
}

/// A topic the view serves: its full name and message type.
pub struct ViewTopic {
    pub name: String,
    type_name: String,
    definition: String,
}

impl ViewTopic {
    pub fn of<M: Schema>(name: &str) -> ViewTopic {
        ViewTopic { name: name.to_string(), type_name: M::type_name(), definition: M::definition() }
    }
}

impl LiveView {
    /// Starts the server on `address:port` (on the running tokio runtime),
    /// advertising `topics`; `name` is what a viewer shows as the server's.
    pub async fn start(name: &str, address: &str, port: u16, topics: Vec<ViewTopic>) -> Result<LiveView> {
        let context = Context::new();
        let mut channels = HashMap::new();
        for t in topics {
            let channel = context
                .channel_builder(t.name.as_str())
                .message_encoding("cdr")
                .schema(ChannelSchema::new(t.type_name, "ros2msg", t.definition.into_bytes()))
                .build_raw()
                .with_context(|| format!("foxglove channel {}", t.name))?;
            channels.insert(t.name, channel);
        }
        let server = context
            .websocket_server()
            .name(name)
            .bind(address, port)
            // Viewers follow the world's simulated time on their timeline.
            .capabilities([Capability::Time])
            // A client that stops reading holds this many messages at most
            // (the oldest go first): a big world's states are megabytes.
            .message_backlog_size(MESSAGE_BACKLOG)
            .start()
            .await
            .with_context(|| format!("foxglove_port {port}: cannot listen on {address}:{port}"))?;
        Ok(LiveView { _context: context, server, channels })
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.server.port()
    }

    /// Whether a viewer subscribed to `topic` (so its message is worth building).
    pub fn wants(&self, topic: &str) -> bool {
        self.channels.get(topic).is_some_and(|c| c.has_sinks())
    }

    /// Sends `msg` on `topic` to the viewers subscribed to it, stamped `time_ns`.
    pub fn log<M: Schema>(&self, topic: &str, time_ns: u64, msg: &M) {
        let Some(channel) = self.channels.get(topic).filter(|c| c.has_sinks()) else { return };
        match telecube_msgs::encode(msg) {
            Ok(bytes) => channel.log_with_meta(&bytes, PartialMetadata::with_log_time(time_ns)),
            Err(e) => log::warn!("foxglove {topic}: {e}"),
        }
    }

    /// Tells the viewers the simulated time (their timeline's clock).
    pub fn time(&self, time_ns: u64) {
        self.server.broadcast_time(time_ns);
    }

    /// Closes every connection and stops listening.
    pub async fn stop(self) {
        self.server.stop().wait().await;
    }
}
