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

use crate::lifecycle::{Role, Stop};
use anyhow::{Context as _, Result};
use ros2_client::ros2;
use ros2_client::{Node, Publisher};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use telecube_evolve::{Driver, Flow, GenerationStats, GpConfig, Run, State};
use telecube_farm::{Farm, FarmSettings};
use telecube_msgs::protocol::gp_stats_message;
use telecube_msgs::{GpStats, Winner};
use telecube_program::PrimitiveSet;
use telecube_ros::params::{param, Acts::*, Kind::*, ParamTable, Values};
use telecube_ros::report::Report;
use telecube_ros::{data_qos, latched_qos, publisher, say, NodeShell};
use telecube_world::TaskSpec;
use tokio::sync::mpsc;

pub const NODE: &str = "gp_node";

#[rustfmt::skip]
pub const PARAMS: ParamTable = ParamTable {
    node: "gp_node",
    params: &[
        param("task", Text("params/tasks/tunnel.yaml"), AtStartup, "task file (params/tasks/*.yaml)"),
        param("file_roots", Text(""), AtStartup, "directories parameters and services may name files in, ':'-separated; empty: the working directory and the install's share/telecube_nodes"),
        telecube_ros::report::REPORT_FILE_PARAM,
        param("primitives", Text("params/primitives/tunnel-gradient.yaml"), AtStartup, "primitive set the GP breeds from"),
        param("gp", Text(""), AtStartup, "GP settings file (params/gp/*.yaml); empty: the built-in defaults"),
        param("seed", Integer(1, 0..=i64::MAX), AtStartup, "run seed"),
        param("generations", Integer(0, 0..=u32::MAX as i64), AtStartup, "generations; 0: the GP settings file's"),
        param("population", Integer(0, 0..=1_000_000), AtStartup, "programs per generation; 0: the GP settings file's"),
        param("linger", Flag(true), AtStartup, "keep serving the winner (transient-local) after the run"),
        param("wait_for_subscribers", Number(0.0, 0.0..=3600.0), AtStartup, "seconds to wait for a gp/stats subscriber before breeding"),
        param("evaluators", Flag(true), AtStartup, "send batches to every evaluator discovered in the namespace (telecube_msgs/action/Evaluate)"),
        param("evaluate_locally", Flag(true), AtStartup, "evaluate on this host's cores too (false: evaluators only; with evaluators)"),
        param("evaluator_deadline", Number(10.0, 0.1..=3600.0), AtStartup, "seconds a batch is given (plus 3x the evaluator's expected time) before it is sent again elsewhere"),
        param("batch_seconds", Number(1.0, 0.01..=600.0), AtStartup, "most work (at the taker's measured rate) one batch holds"),
        param("wait_for_evaluators", Integer(0, 0..=10_000), AtStartup, "evaluators to wait for (up to a minute) before the first generation"),
        param("evaluator_check_share", Number(telecube_farm::schedule::CHECK_SHARE, 0.0..=1.0), AtStartup, "chance each cost an evaluator answers (after its first piece, checked whole) is evaluated again by another taker and compared bit for bit; 1: every cost, the result shown exact"),
    ],
    restart_hint: "restart the node",
};

/// What the GP thread reports to the publishing side.
enum Event {
    Generation(GpStats, Option<Winner>),
    Finished(Winner),
    /// Costs the run used were withdrawn: it starts again (the text says so).
    StartedAgain(String),
    Failed(String),
}

pub struct Settings {
    pub task: TaskSpec,
    pub set: PrimitiveSet,
    pub gp: GpConfig,
    pub seed: u64,
    pub linger: bool,
    /// Seconds to wait for a statistics subscriber before breeding (0: none).
    pub wait_for_subscribers: f64,
    /// Evaluators to wait for before the first generation.
    pub wait_for_evaluators: usize,
    /// How batches spread over evaluators, if they do.
    pub farm: Option<FarmSettings>,
    /// The JSON-lines file of its generations and winner (empty: none).
    pub report_file: String,
}

impl Settings {
    /// The settings `v` gives a node in `namespace` (where its evaluators are looked for).
    pub fn from(v: &Values, namespace: &str) -> Result<Settings> {
        let (task_file, set_file, gp_file) = (v.text("task")?, v.text("primitives")?, v.text("gp")?);
        let read = telecube_ros::node::read_file;
        let task = TaskSpec::from_yaml(&read(&task_file)?).with_context(|| task_file.clone())?;
        let set = PrimitiveSet::from_yaml(&read(&set_file)?).with_context(|| set_file.clone())?;
        let mut gp = if gp_file.is_empty() {
            GpConfig::default()
        } else {
            GpConfig::from_yaml(&read(&gp_file)?).with_context(|| gp_file.clone())?
        };
        let generations: u32 = v.count("generations")?;
        let population: usize = v.count("population")?;
        if generations > 0 {
            gp.generations = generations;
        }
        if population > 0 {
            gp.population = population;
        }
        gp.validate()?;
        Ok(Settings {
            task,
            set,
            gp,
            seed: v.count("seed")?,
            linger: v.flag("linger")?,
            report_file: v.text("report_file")?,
            wait_for_subscribers: v.number("wait_for_subscribers")?,
            wait_for_evaluators: v.count("wait_for_evaluators")?,
            farm: v
                .flag("evaluators")?
                .then(|| -> Result<FarmSettings> {
                    Ok(FarmSettings {
                        namespace: namespace.to_string(),
                        local: v.flag("evaluate_locally")?,
                        deadline: v.seconds("evaluator_deadline")?,
                        batch_seconds: v.number("batch_seconds")?,
                        check_share: v.number("evaluator_check_share")?,
                    })
                })
                .transpose()?,
        })
    }

    fn winner(&self, program: String, cost: f64, validation_cost: f64, generation: u32) -> Winner {
        Winner {
            program,
            cost,
            validation_cost,
            generation,
            primitive_set: self.set.name.clone(),
            task: self.task.name.clone(),
            seed: self.seed,
        }
    }
}

/// Runs the GP to the end on this (blocking) thread, reporting every
/// generation; starts again when costs it used are withdrawn (an evaluator
/// was found to answer wrong ones), its other costs remembered by the farm.
fn breed(
    s: &Settings,
    farm: Option<&Farm>,
    events: mpsc::UnboundedSender<Event>,
    stop: &AtomicBool,
) -> Result<()> {
    let run = Run::new(&s.task, &s.set, &s.gp, s.seed);
    let run = match farm {
        Some(f) => run.evaluated_by(f),
        None => run,
    };
    if let Some(f) = farm {
        f.wait_for(s.wait_for_evaluators, std::time::Duration::from_secs(60))
            .context("wait_for_evaluators")?;
    }
    let mut driver = Reporting { s, events: &events, stop, best_so_far: f64::INFINITY };
    if let Some(Some(w)) = run.drive(&mut run.initial(), &mut driver)? {
        let _ = events.send(Event::Finished(w));
    }
    Ok(())
}

/// Drives gp_node's run: each generation's statistics and each new best go
/// to the node's task; the finish is the validated winner (none when
/// shutting down). Stops when told to or when nobody listens any more.
struct Reporting<'a> {
    s: &'a Settings,
    events: &'a mpsc::UnboundedSender<Event>,
    stop: &'a AtomicBool,
    /// The lowest generation best of this pass of the run.
    best_so_far: f64,
}

impl Driver for Reporting<'_> {
    type Output = Option<Winner>;
    type Error = anyhow::Error;

    fn before_generation(&mut self) -> Flow {
        if self.stop.load(Ordering::Relaxed) {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    fn generation(&mut self, state: &State, stats: &GenerationStats) -> Result<Flow> {
        let Some((program, cost)) = state.best.clone() else { return Ok(Flow::Continue) };
        // A new best: lower than any generation's best so far (NaN never counts).
        let new_best = (cost < self.best_so_far).then(|| {
            self.best_so_far = cost;
            self.s.winner(program.to_string(), cost, f64::NAN, stats.generation)
        });
        Ok(match self.events.send(Event::Generation(gp_stats_message(stats), new_best)) {
            Ok(()) => Flow::Continue,
            Err(_) => Flow::Stop,
        })
    }

    fn started_again(&mut self, withdrawals: u64, from: &State) -> Result<Flow> {
        if self.before_generation() == Flow::Stop {
            return Ok(Flow::Stop); // Shutting down: no news of a run that will not come.
        }
        self.best_so_far = f64::INFINITY;
        let text = format!("costs an evaluator gave were withdrawn ({withdrawals} times so far): the run starts again from generation {}, every other cost remembered", from.generation);
        Ok(match self.events.send(Event::StartedAgain(text)) {
            Ok(()) => Flow::Continue,
            Err(_) => Flow::Stop,
        })
    }

    fn finish(&mut self, run: &Run<'_>, state: &State) -> Result<Option<Winner>> {
        if self.stop.load(Ordering::Relaxed) {
            return Ok(None); // Shutting down: no validation run.
        }
        // The final winner: the finalist that does best on fresh selection trials.
        let (pick, validation) =
            run.select_and_validate(state, self.s.gp.validation_trials, run.validation_seed())?;
        Ok(Some(self.s.winner(
            pick.program.to_string(),
            pick.generation_cost,
            validation,
            state.generation - 1,
        )))
    }
}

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

    fn default_name() -> String {
        NODE.to_string()
    }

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
