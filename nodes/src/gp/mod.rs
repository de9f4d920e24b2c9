//! `gp_node`: the GP engine as a ROS 2 node.
//!
//! It breeds programs against the in-process simulated swarm (crates/evolve),
//! publishes each generation's statistics on `<ns>/gp/stats`
//! (telecube_msgs/GpStats; reliable, volatile, keep-last 10, as rclpy's default)
//! and each new best program on `<ns>/gp/winner` (telecube_msgs/Winner;
//! reliable, transient-local, keep-last 1: a subscriber that joins late still
//! gets the latest). At the end it publishes the winner with its validation
//! cost and, unless `linger` is false, keeps serving it until SIGINT/SIGTERM.
//!
//! ```text
//! gp_node --ros-args -r __ns:=/telecube -p task:=params/tasks/tunnel.yaml \
//!     -p primitives:=params/primitives/tunnel-gradient.yaml -p generations:=20
//! ```
//!
//! The final winner is the last generation's finalist that does best on fresh
//! selection trials (`Run::select_winner`), with its validation cost.
//! Parameters: [`PARAMS`]. Honours ROS_DOMAIN_ID, `--ros-args` and logs to /rosout.

mod breed;
mod settings;

pub use settings::{Settings, PARAMS};

use crate::lifecycle::{Role, Stop};
use anyhow::Result;
use breed::{breed, Event};
use ros2_client::ros2;
use ros2_client::{Node, Publisher};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use telecube_farm::Farm;
use telecube_msgs::{GpStats, Winner};
use telecube_ros::params::{ParamTable, Values};
use telecube_ros::report::Report;
use telecube_ros::{data_qos, latched_qos, publisher, say, NodeShell};
use tokio::sync::mpsc;

pub const NODE: &str = "gp_node";

/// The GP node: the run breeds on a blocking thread; the node publishes what
/// it reports.
pub struct GpNode {
    s: Arc<Settings>,
    stats_pub: Publisher<GpStats>,
    winners: Publisher<Winner>,
    farm: Option<Arc<Farm>>,
    events: mpsc::UnboundedReceiver<Event>,
    /// Tells the GP thread to stop (it looks between generations).
    stop_gp: Arc<AtomicBool>,
    gp: Option<tokio::task::JoinHandle<()>>,
    /// Generations and the winner as JSON lines (`report_file`).
    report: Report,
}

/// The `"finished"` record: the winner, and whether the result is shown exact.
#[derive(serde::Serialize)]
struct Finished<'a> {
    winner: &'a Winner,
    /// With evaluators: whether every cost they answered was checked and
    /// agreed (`exactness` says how, or why not).
    exact: Option<bool>,
    exactness: Option<String>,
    /// With evaluators: what the farm did, as said on the console.
    evaluations: Option<String>,
}

impl Role for GpNode {
    type Settings = Settings;
    const PARAMS: ParamTable = PARAMS;

    const NAME: &'static str = NODE;

    fn settings(values: &Values, shell: &NodeShell) -> Result<Settings> {
        Settings::from(values, &shell.namespace)
    }

    async fn start(node: &mut Node, shell: &NodeShell, s: Settings) -> Result<GpNode> {
        let s = Arc::new(s);
        let name = &shell.name;
        let stats_pub = publisher::<GpStats>(node, shell, "gp/stats", data_qos(10))?;
        // One writer for the run: a reader that follows gets every winner in
        // order, one that joins late the latest only (rustdds patch 0005: a
        // keep-last writer owes a late reader its depth only).
        let winners = publisher::<Winner>(node, shell, "gp/winner", latched_qos())?;
        let (stats_name, winner_name) = (shell.topic("gp/stats")?, shell.topic("gp/winner")?);
        say(
            node,
            ros2::LogLevel::Info,
            &format!(
                "{name}: breeding for task {} with primitives {}: {} generations x {} programs, seed {}; publishing on {stats_name} and {winner_name}",
                s.task.name, s.set.name, s.gp.generations, s.gp.population, s.seed
            ),
        );
        // Optionally let a statistics subscriber match first: volatile samples
        // sent before matching are never delivered.
        let waited = std::time::Instant::now();
        while s.wait_for_subscribers > 0.0
            && stats_pub.get_subscription_count(node) == 0
            && waited.elapsed().as_secs_f64() < s.wait_for_subscribers
        {
            tokio::time::sleep(std::time::Duration::from_millis(50)).await;
        }
        let farm = match &s.farm {
            Some(settings) => {
                let local = if settings.local { "this host's cores and " } else { "" };
                let text = format!("{name}: evaluating on {local}every evaluator in {}", settings.namespace);
                say(node, ros2::LogLevel::Info, &text);
                Some(Arc::new(Farm::start(shell.context()?, &format!("{name}_farm"), settings.clone())?))
            }
            None => None,
        };
        let report = Report::open(&s.report_file, false)?;
        let (tx, events) = mpsc::unbounded_channel();
        let stop_gp = Arc::new(AtomicBool::new(false));
        let gp = {
            let (s, stop, farm) = (s.clone(), stop_gp.clone(), farm.clone());
            tokio::task::spawn_blocking(move || {
                if let Err(e) = breed(&s, farm.as_deref(), tx.clone(), &stop) {
                    let _ = tx.send(Event::Failed(format!("{e:#}")));
                }
            })
        };
        Ok(GpNode { s, stats_pub, winners, farm, events, stop_gp, gp: Some(gp), report })
    }

    async fn run(&mut self, node: &mut Node, shell: &NodeShell, stop: &Stop) -> Result<()> {
        let mut finished = false;
        loop {
            tokio::select! {
                _ = stop.wait() => {
                    say(node, ros2::LogLevel::Info, &format!("{}: shutting down", shell.name));
                    return Ok(());
                }
                event = self.events.recv(), if !finished => match event {
                    Some(Event::Generation(stats, new_best)) => self.generation(node, stats, new_best).await?,
                    Some(Event::Finished(w)) => {
                        self.finished(node, w).await?;
                        finished = true;
                        if !self.s.linger {
                            // Give reliable delivery a moment before the writer goes away.
                            tokio::time::sleep(std::time::Duration::from_millis(500)).await;
                            return Ok(());
                        }
                    }
                    Some(Event::StartedAgain(text)) => say(node, ros2::LogLevel::Warn, &format!("{}: {text}", shell.name)),
                    Some(Event::Failed(e)) => anyhow::bail!("the GP run failed: {e}"),
                    None => finished = true,
                },
            }
        }
    }

    /// Whatever ended the loop (a signal, the end, an error), the GP thread is
    /// told to stop before the node waits for it.
    async fn finish(mut self, _node: &Node, _shell: &NodeShell) -> Result<()> {
        self.stop_gp.store(true, Ordering::Relaxed);
        if let Some(f) = &self.farm {
            f.stop();
        }
        if let Some(gp) = self.gp.take() {
            let _ = gp.await;
        }
        Ok(())
    }
}

impl GpNode {
    async fn generation(&self, node: &Node, stats: GpStats, new_best: Option<Winner>) -> Result<()> {
        let text = format!("generation {} best {:.3} mean {:.3}", stats.generation, stats.best, stats.mean);
        say(node, ros2::LogLevel::Info, &text);
        self.report.write("generation", &stats);
        self.stats_pub.async_publish(stats).await.map_err(|e| anyhow::anyhow!("publishing stats: {e:?}"))?;
        if let Some(w) = new_best {
            self.winners.async_publish(w).await.map_err(|e| anyhow::anyhow!("publishing a winner: {e:?}"))?;
        }
        Ok(())
    }

    /// The run's end: what the farm did and whether its result is exact, the winner.
    async fn finished(&self, node: &Node, w: Winner) -> Result<()> {
        let mut record = Finished { winner: &w, exact: None, exactness: None, evaluations: None };
        if let Some(f) = &self.farm {
            let report = f.report();
            say(node, ros2::LogLevel::Info, &format!("evaluations: {report}"));
            record.evaluations = Some(report.to_string());
            match report.exactness() {
                Ok(how) => {
                    say(node, ros2::LogLevel::Info, &format!("result: exact: {how}"));
                    (record.exact, record.exactness) = (Some(true), Some(how.to_string()));
                }
                Err(why) => {
                    say(node, ros2::LogLevel::Warn, &format!("result: not shown exact: {why}"));
                    (record.exact, record.exactness) = (Some(false), Some(why.to_string()));
                }
            }
        }
        self.report.write("finished", &record);
        let text =
            format!("finished: winner {} cost {:.3} validation {:.3}", w.program, w.cost, w.validation_cost);
        say(node, ros2::LogLevel::Info, &text);
        self.winners.async_publish(w).await.map_err(|e| anyhow::anyhow!("publishing the winner: {e:?}"))
    }
}
