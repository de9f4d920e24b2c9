//! `lattice_world`'s recording (`record` parameter): a rosbag2-compatible MCAP
//! of the live run, as `ros2 bag record -s mcap` of the same topics would make.
//!
//! What the world publishes (state, cost, markers, `/clock`) is written as it
//! is published, the same message. What other nodes publish (the swarm's
//! gradients, neighbour messages and `mNNN/state`, the GP node's statistics
//! and winners) is read from DDS, as any recorder would, and written as it
//! arrives. Times are the wall clock (rosbag2's receive time); `/clock` in the
//! recording carries the simulated time.

use anyhow::{Context as _, Result};
use ros2_client::{Node, Subscription};
use std::collections::HashSet;
use std::io::BufWriter;
use std::sync::{Arc, Mutex};
use telecube_files::Pending;
use telecube_msgs::recording::{OfferedQos, Recorder};
use telecube_msgs::schema::Schema;
use telecube_msgs::{GpStats, Gradients, ModuleState, NeighborMessages, Winner};
use telecube_ros::{offered, subscription, NodeShell};

type Sink = Arc<Mutex<Option<Recorder<BufWriter<std::fs::File>>>>>;

/// A live recording: written to by the tick loop and by one reader task per
/// recorded topic of other nodes.
pub struct LiveRecording {
    sink: Sink,
    /// The file the recording becomes when finished.
    file: Pending,
    path: String,
    /// Modules whose `mNNN/state` is followed.
    modules: HashSet<u32>,
}

fn now_ns() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
}

/// Writes into the sink; the first failure is said and ends the recording
/// (a full disk must not stop the world).
fn write<M: Schema>(sink: &Sink, topic: &str, qos: OfferedQos, msg: &M) {
    let mut guard = sink.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some(rec) = guard.as_mut() {
        if let Err(e) = rec.write(topic, qos, now_ns(), msg) {
            log::error!("recording stopped: {e}");
            *guard = None;
        }
    }
}

/// Copies every sample of `sub` into the recording, under its topic name
/// and with the QoS its writers offer.
fn follow<M>(sink: &Sink, topic: String, qos: OfferedQos, sub: Subscription<M>)
where
    M: Schema + ros2_client::Message + Send + Sync + 'static,
{
    let sink = sink.clone();
    tokio::spawn(async move {
        loop {
            match sub.async_take().await {
                Ok((msg, _)) => write(&sink, &topic, qos, &msg),
                Err(e) => log::debug!("recording {topic}: {e:?}"),
            }
        }
    });
}

impl LiveRecording {
    /// Starts recording into `file` (checked and begun by
    /// [`telecube_ros::roots::output`]; renamed to `path` when finished) and follows
    /// the topics of other nodes, `mNNN/state` for modules `0..modules`.
    pub fn start(
        node: &mut Node,
        shell: &NodeShell,
        path: &str,
        file: Pending,
        modules: u32,
        depth: usize,
    ) -> Result<Self> {
        let out = file.reopen().with_context(|| format!("record {path}"))?;
        let rec = Recorder::new(BufWriter::new(out)).with_context(|| format!("record {path}"))?;
        let mut live = LiveRecording {
            sink: Arc::new(Mutex::new(Some(rec))),
            file,
            path: path.to_string(),
            modules: HashSet::new(),
        };
        // As the swarm (at the world's queue_depth) and gp_node offer them.
        let per_tick = OfferedQos::volatile(u32::try_from(depth).unwrap_or(u32::MAX));
        live.follow::<Gradients>(node, shell, "swarm/gradients", per_tick)?;
        live.follow::<NeighborMessages>(node, shell, "swarm/messages", per_tick)?;
        live.follow::<GpStats>(node, shell, "gp/stats", OfferedQos::volatile(10))?;
        live.follow::<Winner>(node, shell, "gp/winner", OfferedQos::LATCHED)?;
        live.follow_modules(node, shell, modules)?;
        Ok(live)
    }

    fn follow<M>(&self, node: &mut Node, shell: &NodeShell, relative: &str, qos: OfferedQos) -> Result<()>
    where
        M: Schema + ros2_client::Message + Send + Sync + 'static,
    {
        // Read deeper than offered: two winners back to back (a generation's
        // and the final one) must both reach the file.
        let reader = OfferedQos { depth: qos.depth.max(16), ..qos };
        let sub = subscription::<M>(node, shell, relative, offered(reader))?;
        follow(&self.sink, shell.topic(relative)?.to_string(), qos, sub);
        Ok(())
    }

    /// Also follows `mNNN/state` of modules `0..modules` not followed yet (a
    /// reset to a bigger task).
    pub fn follow_modules(&mut self, node: &mut Node, shell: &NodeShell, modules: u32) -> Result<()> {
        for id in 0..modules {
            if self.modules.insert(id) {
                self.follow::<ModuleState>(
                    node,
                    shell,
                    &format!("m{id:03}/state"),
                    OfferedQos::volatile(10), // as the swarm offers them
                )?;
            }
        }
        Ok(())
    }

    /// Records a message the world publishes on `topic` (its full name) with `qos`.
    pub fn write<M: Schema>(&self, topic: &str, qos: OfferedQos, msg: &M) {
        write(&self.sink, topic, qos, msg);
    }

    /// Completes the file (summary and index); says how many messages it holds.
    pub fn finish(self) -> Result<String> {
        let mut guard = self.sink.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        let Some(rec) = guard.take() else {
            anyhow::bail!("recording {} stopped early (see the error above)", self.path);
        };
        let messages = rec.messages();
        let mut out = rec.finish().with_context(|| format!("completing {}", self.path))?;
        std::io::Write::flush(&mut out).with_context(|| format!("completing {}", self.path))?;
        drop(guard);
        self.file.commit().with_context(|| format!("completing {}", self.path))?;
        Ok(format!("recorded {messages} messages in {}", self.path))
    }
}
