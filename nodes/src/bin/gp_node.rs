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
//! Parameters: `task`, `primitives`, `gp` (settings file; empty = built-in),
//! `seed`, `generations` and `population` (0 = the settings file's), `linger`,
//! `wait_for_subscribers` (seconds to wait for a statistics subscriber first).
//! Honours ROS_DOMAIN_ID, `--ros-args` (see ros_args.rs) and logs to /rosout.

use anyhow::{Context as _, Result};
use ros2_client::{ros2, rosout, MessageTypeName, NodeOptions, ParameterValue};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use telecube_evolve::{GpConfig, Run};
use telecube_msgs::{GpStats, Winner};
use telecube_nodes::{data_qos, latched_qos, run_main, shutdown_signal, NodeShell, Params, StartupParams};
use telecube_program::PrimitiveSet;
use telecube_world::TaskSpec;
use tokio::sync::mpsc;

const NODE: &str = "gp_node";

/// What the GP thread reports to the publishing side.
enum Event {
    Generation(GpStats, Option<Winner>),
    Finished(Winner),
    Failed(String),
}

struct Settings {
    task_file: String,
    set_file: String,
    gp_file: String,
    task: TaskSpec,
    set: PrimitiveSet,
    gp: GpConfig,
    seed: u64,
    linger: bool,
    /// Seconds to wait for a statistics subscriber before breeding (0: none).
    wait_for_subscribers: f64,
}

fn settings(p: &Params) -> Result<Settings> {
    let task_file = p.text("task", "params/tasks/tunnel.yaml")?;
    let set_file = p.text("primitives", "params/primitives/tunnel-gradient.yaml")?;
    let gp_file = p.text("gp", "")?;
    let read = telecube_nodes::read_file;
    let task = TaskSpec::from_yaml(&read(&task_file)?).with_context(|| task_file.clone())?;
    let set = PrimitiveSet::from_yaml(&read(&set_file)?).with_context(|| set_file.clone())?;
    let mut gp = if gp_file.is_empty() {
        GpConfig::default()
    } else {
        GpConfig::from_yaml(&read(&gp_file)?).with_context(|| gp_file.clone())?
    };
    let generations: u32 = p.count("generations", 0)?;
    let population: usize = p.count("population", 0)?;
    if generations > 0 {
        gp.generations = generations;
    }
    if population > 0 {
        gp.population = population;
    }
    gp.validate()?;
    let seed = p.count("seed", 1u64)?;
    let linger = p.flag("linger", true)?;
    let wait_for_subscribers = p.number("wait_for_subscribers", 0.0, 0.0..=3600.0)?;
    Ok(Settings { task_file, set_file, gp_file, task, set, gp, seed, linger, wait_for_subscribers })
}

fn stats_message(s: &telecube_evolve::GenerationStats) -> GpStats {
    GpStats {
        generation: s.generation,
        best: s.best,
        mean: s.mean,
        median: s.median,
        worst: s.worst,
        best_size: s.best_size as u32,
        best_depth: s.best_depth as u32,
        mean_size: s.mean_size,
        diversity: s.diversity,
        evaluations_per_second: s.evaluations_per_second,
        module_ticks_per_second: s.module_ticks_per_second,
    }
}

/// Runs the GP to the end on this (blocking) thread, reporting every generation.
fn breed(s: &Settings, events: mpsc::UnboundedSender<Event>, stop: &AtomicBool) -> Result<()> {
    let run = Run { task: &s.task, set: &s.set, config: &s.gp, seed: s.seed };
    let winner = |program: String, cost: f64, validation_cost: f64, generation: u32| Winner {
        program,
        cost,
        validation_cost,
        generation,
        primitive_set: s.set.name.clone(),
        task: s.task.name.clone(),
        seed: s.seed,
    };
    let mut state = run.initial();
    let mut best_so_far = f64::INFINITY;
    while !run.finished(&state) && !stop.load(Ordering::Relaxed) {
        let stats = run.step(&mut state)?;
        let (program, cost) = state.best.clone().expect("a generation was evaluated");
        // A new best: lower than any generation's best so far (NaN never counts).
        let new_best = (cost < best_so_far).then(|| {
            best_so_far = cost;
            winner(program.to_string(), cost, f64::NAN, stats.generation)
        });
        if events.send(Event::Generation(stats_message(&stats), new_best)).is_err() {
            return Ok(());
        }
    }
    if stop.load(Ordering::Relaxed) {
        return Ok(()); // Shutting down: no validation run.
    }
    // The final winner: the finalist that does best on fresh selection trials.
    let pick = run.select_winner(&state)?;
    let validation = run.validate(&pick.program, s.gp.validation_trials, run.validation_seed())?;
    let _ = events.send(Event::Finished(winner(
        pick.program.to_string(),
        pick.generation_cost,
        validation,
        state.generation - 1,
    )));
    Ok(())
}

async fn run_node(shell: NodeShell) -> Result<()> {
    let s = Arc::new(settings(&shell.params())?);
    let name = shell.name.clone();
    let context = shell.context()?;
    let startup = StartupParams::default()
        .with("task", ParameterValue::String(s.task_file.clone()))
        .with("primitives", ParameterValue::String(s.set_file.clone()))
        .with("gp", ParameterValue::String(s.gp_file.clone()))
        .with("seed", ParameterValue::Integer(s.seed as i64))
        .with("generations", ParameterValue::Integer(s.gp.generations as i64))
        .with("population", ParameterValue::Integer(s.gp.population as i64))
        .with("linger", ParameterValue::Boolean(s.linger))
        .with("wait_for_subscribers", ParameterValue::Double(s.wait_for_subscribers));
    let checker = startup.clone();
    let options = startup
        .declare(NodeOptions::new().enable_rosout(true))
        .parameter_validator(Box::new(move |name, value| checker.check(name, value, "restart the node")));
    let mut node = context.new_node(shell.node_name()?, options)?;
    tokio::spawn(node.spinner()?.spin());

    let (stats_name, winner_name) = (shell.topic("gp/stats")?, shell.topic("gp/winner")?);
    let stats_topic =
        node.create_topic(&stats_name, MessageTypeName::new("telecube_msgs", "GpStats"), &data_qos(10))?;
    let winner_topic =
        node.create_topic(&winner_name, MessageTypeName::new("telecube_msgs", "Winner"), &latched_qos())?;
    let stats_pub = node.create_publisher::<GpStats>(&stats_topic, None)?;
    let winner_pub = node.create_publisher::<Winner>(&winner_topic, None)?;

    rosout!(
        node,
        ros2::LogLevel::Info,
        "breeding for task {} with primitives {}: {} generations x {} programs, seed {}",
        s.task.name,
        s.set.name,
        s.gp.generations,
        s.gp.population,
        s.seed
    );
    println!("{name}: publishing on {stats_name} and {winner_name}");
    // Optionally let a statistics subscriber match first: volatile samples sent
    // before matching are never delivered.
    let waited = std::time::Instant::now();
    while s.wait_for_subscribers > 0.0
        && stats_pub.get_subscription_count(&node) == 0
        && waited.elapsed().as_secs_f64() < s.wait_for_subscribers
    {
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    }

    let (tx, mut rx) = mpsc::unbounded_channel();
    let stop = Arc::new(AtomicBool::new(false));
    let gp = {
        let (s, stop) = (s.clone(), stop.clone());
        tokio::task::spawn_blocking(move || {
            if let Err(e) = breed(&s, tx.clone(), &stop) {
                let _ = tx.send(Event::Failed(format!("{e:#}")));
            }
        })
    };
    let mut shutdown = Box::pin(shutdown_signal());
    let mut finished = false;
    // Whatever ends the loop (a signal, the end, an error), the GP thread is
    // told to stop before the runtime waits for it.
    let outcome: Result<()> = async {
    loop {
        tokio::select! {
            _ = &mut shutdown => {
                rosout!(node, ros2::LogLevel::Info, "shutting down");
                break;
            }
            event = rx.recv(), if !finished => match event {
                Some(Event::Generation(stats, new_best)) => {
                    println!("generation {} best {:.3} mean {:.3}", stats.generation, stats.best, stats.mean);
                    stats_pub.async_publish(stats).await.map_err(|e| anyhow::anyhow!("publishing stats: {e:?}"))?;
                    if let Some(w) = new_best {
                        winner_pub.async_publish(w).await.map_err(|e| anyhow::anyhow!("publishing a winner: {e:?}"))?;
                    }
                }
                Some(Event::Finished(w)) => {
                    println!("finished: winner {} cost {:.3} validation {:.3}", w.program, w.cost, w.validation_cost);
                    rosout!(node, ros2::LogLevel::Info, "winner {} (validation cost {:.3})", w.program, w.validation_cost);
                    winner_pub.async_publish(w).await.map_err(|e| anyhow::anyhow!("publishing the winner: {e:?}"))?;
                    finished = true;
                    if !s.linger {
                        // Give reliable delivery a moment before the writer goes away.
                        tokio::time::sleep(std::time::Duration::from_millis(500)).await;
                        break;
                    }
                }
                Some(Event::Failed(e)) => anyhow::bail!("the GP run failed: {e}"),
                None => finished = true,
            },
        }
    }
    Ok(())
    }
    .await;
    stop.store(true, Ordering::Relaxed);
    let _ = gp.await;
    outcome
}

fn main() -> ExitCode {
    run_main(NODE, run_node)
}
