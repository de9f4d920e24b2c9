//! `telecube run`: run a program on a task's trials and print each trial's cost
//! and the mean; `--trace` writes the world at every tick as JSON lines, and
//! `--mcap` records the topics `lattice_world` would publish for the same run
//! (world state, cost, markers, `/clock`) in a rosbag2 MCAP file.

use super::ProgramOptions;
use crate::input;
use anyhow::{Context, Result};
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use telecube_msgs::markers::world_markers;
use telecube_msgs::protocol::world_state_message;
use telecube_msgs::recording::{world_qos, Recorder};
use telecube_msgs::standard::{Clock, Time};
use telecube_msgs::Float64;
use telecube_program::Interpreter;
use telecube_world::{Snapshot, TaskSpec, TraceLine};

#[derive(clap::Args)]
pub struct Args {
    /// Task YAML file (params/tasks/*.yaml).
    #[arg(long, value_name = "FILE")]
    task: PathBuf,
    /// Program file (`-` reads standard input).
    #[arg(long, value_name = "FILE")]
    program: String,
    /// Evaluation seed; trial seeds derive from it.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Ticks per trial (default: the task's).
    #[arg(long)]
    ticks: Option<u32>,
    /// Trials (default: the task's).
    #[arg(long)]
    trials: Option<u32>,
    /// Node evaluations allowed per module per tick.
    #[arg(long, default_value_t = telecube_program::DEFAULT_BUDGET)]
    budget: u32,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Write every tick of every trial as JSON lines (one Snapshot per line).
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    /// Record the run as lattice_world publishes it, in a rosbag2 MCAP file
    /// (Foxglove, ros2 bag play, telecube render).
    #[arg(long, value_name = "FILE")]
    mcap: Option<PathBuf>,
    /// The namespace of the recorded topics, as the nodes' (`<ns>/world/state`).
    #[arg(long, default_value = "/telecube", requires = "mcap")]
    namespace: String,
    /// Simulated seconds per tick, the recording's time (lattice_world's `tick_period`).
    #[arg(long, default_value_t = 0.1, requires = "mcap")]
    tick_period: f64,
    #[command(flatten)]
    opts: ProgramOptions,
}

/// Reads and checks a task file.
pub fn task(path: &std::path::Path) -> Result<TaskSpec> {
    let text = input::read_file(path)?;
    TaskSpec::from_yaml(&text).with_context(|| path.display().to_string())
}

pub fn run(a: Args) -> Result<ExitCode> {
    let mut spec = task(&a.task)?;
    if let Some(t) = a.ticks {
        spec.ticks = t;
    }
    if let Some(k) = a.trials {
        let most = telecube_world::limits::MAX_TRIALS;
        anyhow::ensure!((1..=most).contains(&k), "--trials must be 1 to {most}");
        spec.trials = k;
    }
    let set = input::primitive_set(a.opts.primitives.as_deref())?;
    let program = input::program(&a.program, &set, a.opts.limits())?;
    let mut trace = match &a.trace {
        Some(p) => {
            Some(crate::outputs::NamedStream::create(p).with_context(|| format!("--trace {}", p.display()))?)
        }
        None => None,
    };
    let mut recording = match &a.mcap {
        Some(p) => Some(Recording::create(p, &a.namespace, a.tick_period, &spec.name)?),
        None => None,
    };
    let mut interp = Interpreter::new(a.budget);
    let mut costs = Vec::new();
    let mut trace_error = None;
    let mut record_error = None;
    for k in 0..spec.trials {
        let cost = spec.run_trial(&program, k, a.seed, &mut interp, |trial, _| {
            if trace.is_none() && recording.is_none() {
                return;
            }
            let state = Snapshot::with_goal(&trial.world, &trial.goal);
            if let Some(r) = recording.as_mut() {
                if let Err(e) = r.tick(&state) {
                    record_error.get_or_insert(e);
                }
            }
            if let Some(t) = trace.as_mut() {
                if let Err(e) = writeln!(t.out, "{}", TraceLine { trial: k, state }.to_line()) {
                    trace_error.get_or_insert(e);
                }
            }
        })?;
        if !a.json {
            println!("trial {k}: cost {cost:.3}");
        }
        costs.push(cost);
    }
    if let Some(e) = trace_error {
        return Err(e).context("writing the trace");
    }
    if let Some(t) = trace {
        t.finish().context("writing the trace")?;
    }
    if let Some(e) = record_error {
        return Err(e).context("recording");
    }
    if let Some(r) = recording {
        r.finish()?;
    }
    let mean = costs.iter().sum::<f64>() / costs.len() as f64;
    if a.json {
        println!(
            "{}",
            serde_json::json!({ "task": spec.name, "seed": a.seed, "costs": costs, "mean": mean })
        );
    } else {
        println!("mean cost {mean:.3} over {} trials ({} ticks each)", costs.len(), spec.ticks);
    }
    Ok(ExitCode::SUCCESS)
}

/// `--mcap`: what lattice_world publishes for the same run, in its order
/// (each tick: markers and state, cost, `/clock`; a trial's start: markers,
/// state and cost), stamped with simulated time.
struct Recording {
    out: Recorder<BufWriter<std::fs::File>>,
    file: crate::outputs::Pending,
    path: PathBuf,
    topics: [String; 3],
    period: f64,
    task: String,
    /// Ticks applied since the start, across trials (the node's clock).
    ticks: u64,
}

impl Recording {
    fn create(path: &std::path::Path, namespace: &str, period: f64, task: &str) -> Result<Recording> {
        anyhow::ensure!(
            period > 0.0 && period.is_finite(),
            "--tick-period must be a positive number of seconds"
        );
        let ns = namespace.trim_end_matches('/');
        anyhow::ensure!(
            ns.is_empty() || ns.starts_with('/'),
            "--namespace must start with / (e.g. /telecube)"
        );
        let file = crate::outputs::named(path).with_context(|| format!("--mcap {}", path.display()))?;
        let mut out = Recorder::new(BufWriter::new(file.reopen()?))?;
        out.write("/clock", world_qos::CLOCK, 0, &Clock::default())?;
        Ok(Recording {
            out,
            file,
            path: path.to_path_buf(),
            topics: ["world/markers", "world/state", "world/cost"].map(|t| format!("{ns}/{t}")),
            period,
            task: task.to_string(),
            ticks: 0,
        })
    }

    fn tick(&mut self, snap: &Snapshot) -> Result<()> {
        if snap.tick > 0 {
            self.ticks += 1;
        }
        let time = Time::from_seconds(self.ticks as f64 * self.period);
        let ns = self.ticks as f64 * self.period * 1e9;
        let ns = ns.round() as u64;
        let [markers, state, cost] = &self.topics;
        self.out.write(markers, world_qos::MARKERS, ns, &world_markers(snap, "map", time.clone()))?;
        self.out.write(state, world_qos::STATE, ns, &world_state_message(snap, &self.task))?;
        self.out.write(cost, world_qos::COST, ns, &Float64 { data: snap.cost.unwrap_or(f64::NAN) })?;
        // Each term of the cost beside it, so a viewer sees which dominates.
        for t in &snap.terms {
            self.out.write(&format!("{cost}/{}", t.term), world_qos::COST, ns, &Float64 { data: t.cost })?;
        }
        if snap.tick > 0 {
            self.out.write("/clock", world_qos::CLOCK, ns, &Clock { clock: time })?;
        }
        Ok(())
    }

    fn finish(self) -> Result<()> {
        let messages = self.out.messages();
        self.out.finish()?.flush()?;
        self.file.commit()?;
        eprintln!("recorded {messages} messages in {}", self.path.display());
        Ok(())
    }
}
