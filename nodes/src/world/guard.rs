//! One world a namespace: a world that finds another writing its
//! namespace's bodies refuses to start, and a running one says so if another
//! appears.

use anyhow::Result;
use ros2_client::{ros2, Node};
use std::time::{Duration, Instant};
use telecube_ros::say;

/// How long a starting world looks for another on its namespace before its
/// first tick (DDS discovery on one host takes well under this).
const DISCOVERY_SETTLE: Duration = Duration::from_secs(1);

/// A second world on a namespace would send the same swarm views of another
/// episode, and each module would start afresh for every view of the other:
/// both episodes silently diverge. The world that starts second refuses to
/// run (the first keeps running, and says so if it sees the second). `bodies`
/// is the full name of `world/bodies`, which carries the views.
pub(super) async fn one_world_per_namespace(node: &Node, bodies: &str) -> Result<()> {
    let until = Instant::now() + DISCOVERY_SETTLE;
    loop {
        if other_bodies_writers(node, bodies) > 0 {
            anyhow::bail!(
                "another lattice_world already publishes {bodies}: two worlds on one namespace would each \
                 corrupt the other's episode; stop it, or start this one elsewhere (-r __ns:=/other)"
            );
        }
        if Instant::now() >= until {
            return Ok(());
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Writers of `bodies` other than ours (ours counts among the discovered ones).
fn other_bodies_writers(node: &Node, bodies: &str) -> usize {
    node.publisher_count(bodies).saturating_sub(1)
}

/// Every two seconds, whether another world writes this namespace's bodies
/// (said once, while it lasts).
pub(super) struct OtherWorlds {
    checked: Instant,
    told: bool,
}

impl OtherWorlds {
    pub(super) fn new() -> OtherWorlds {
        OtherWorlds { checked: Instant::now(), told: false }
    }

    pub(super) fn check(&mut self, node: &Node, bodies_topic: &str) {
        if self.checked.elapsed() < Duration::from_secs(2) {
            return;
        }
        self.checked = Instant::now();
        let others = other_bodies_writers(node, bodies_topic);
        if others > 0 && !self.told {
            say(
                node,
                ros2::LogLevel::Warn,
                &format!(
                    "{others} other writer(s) of {bodies_topic}: another lattice_world on this namespace?"
                ),
            );
        }
        self.told = others > 0;
    }
}
