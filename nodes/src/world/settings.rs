//! `lattice_world`'s parameters (its table) and the settings read from them.

use anyhow::Result;
use std::time::Duration;
use telecube_ros::params::{param, Acts::*, Kind::*, ParamTable, Values};
use telecube_world::{TaskError, TaskSpec};

#[rustfmt::skip]
pub const PARAMS: ParamTable = ParamTable {
    node: "lattice_world",
    params: &[
        param("task", Text("params/tasks/tunnel.yaml"), AtStartup, "task file (params/tasks/*.yaml)"),
        telecube_ros::roots::FILE_ROOTS_PARAM,
        telecube_ros::report::REPORT_FILE_PARAM,
        param("seed", Integer(1, 0..=i64::MAX), AtStartup, "evaluation seed; episode e lays out trial e of it"),
        param("episodes", Integer(1, 0..=u32::MAX as i64), AtStartup, "episodes to run; 0: until shut down"),
        param("ticks", Integer(0, 0..=u32::MAX as i64), AtStartup, "ticks per episode; 0: the task's"),
        param("tick_rate", Number(0.0, 0.0..=10_000.0), AtStartup, "ticks per second; 0: as fast as the swarm answers (else at least 0.001)"),
        param("tick_deadline", Number(1.0, 0.001..=3600.0), AtStartup, "seconds a module has to answer; a late module does nothing that tick"),
        param("wait_for_swarm", Number(30.0, 0.0..=3600.0), AtStartup, "seconds the first tick (and the first after a reset) waits for answers; ticks wait this long until some module has answered"),
        param("resend_after", Number(0.25, 0.01..=60.0), AtStartup, "seconds before views are sent again while answers are missing (doubling, at most 2 s)"),
        param("start_paused", Flag(false), AtStartup, "wait for ~/resume or ~/step before the first tick"),
        param("publish_state", Flag(true), AtStartup, "publish world/state and world/markers (world/cost always, every tick)"),
        param("state_rate", Number(0.0, 0.0..=10_000.0), AtStartup, "world/state and world/markers a second at most, on average (a viewer needs ~30); 0: every tick"),
        param("trace", Text(""), AtStartup, "a file to write every tick to, as telecube run --trace does; empty: none"),
        param("frame_id", Text("map"), AtStartup, "frame of the RViz markers on world/markers"),
        param("queue_depth", Integer(64, 1..=1_000_000), AtStartup, "keep-last depth of the per-tick topics (one sample per swarm process and tick, and re-sends: more than 64 swarm processes need more)"),
        param("publish_clock", Flag(true), AtStartup, "publish simulated time on /clock (rosgraph_msgs/Clock) after every tick, for nodes with use_sim_time"),
        param("tick_period", Number(0.1, 0.000_001..=3600.0), AtStartup, "simulated seconds per tick on /clock"),
        param("record", Text(""), AtStartup, "a file to record the run to, a rosbag2 MCAP (world, swarm and GP topics; Foxglove, ros2 bag play); empty: none"),
        param("overwrite", Flag(false), AtStartup, "replace an existing record or trace file (else the world refuses to start, naming it)"),
        param("foxglove_port", Integer(0, 0..=65535), AtStartup, "a Foxglove WebSocket server on this port (Foxglove, Lichtblick: ws://HOST:PORT) showing the world state, markers, cost and clock; 0: none"),
        param("foxglove_address", Text("127.0.0.1"), AtStartup, "the address the Foxglove server listens on (0.0.0.0: every interface, for viewers on other hosts)"),
    ],
    restart_hint:
        "restart the node (~/reset lays out another task or seed, ~/pause and ~/resume stop and go)",
};

pub struct Settings {
    pub task: TaskSpec,
    pub seed: u64,
    /// Episodes to run (0: until shut down).
    pub episodes: u32,
    /// Ticks per episode (0: the task's).
    pub ticks: u32,
    /// Ticks per second (0: as fast as the swarm answers).
    pub tick_rate: f64,
    pub deadline: Duration,
    pub wait_for_swarm: Duration,
    pub resend_after: Duration,
    pub trace: Option<String>,
    pub paused: bool,
    pub publish_state: bool,
    /// States a second at most (0: every tick).
    pub state_rate: f64,
    pub queue_depth: usize,
    pub frame_id: String,
    pub publish_clock: bool,
    /// Simulated seconds per tick.
    pub tick_period: f64,
    /// The MCAP file to record to.
    pub record: Option<String>,
    /// Replace existing record and trace files.
    pub overwrite: bool,
    /// Where the Foxglove WebSocket server listens, if it runs.
    pub foxglove: Option<(String, u16)>,
    /// The JSON-lines file of its episode summaries (empty: none).
    pub report_file: String,
    /// `use_sim_time` at start: its stamps follow `/clock`.
    pub sim_time: bool,
}

/// Reads a task file parameter (or the reset service's `task_file`). A file
/// that is not YAML of a task is named with the place, never its text (any
/// peer may name a file; its contents are not theirs to read).
pub fn load_task(file: &str) -> Result<TaskSpec> {
    let text = telecube_ros::node::read_file(file)?;
    let shown = telecube_files::shown(file);
    let file = shown.as_str();
    TaskSpec::from_yaml(&text).map_err(|e| match e {
        TaskError::Yaml(y) => {
            let at = y.location().map(|l| format!(" at {}:{}", l.line(), l.column())).unwrap_or_default();
            anyhow::anyhow!("task file {file}: not a valid task file{at} (its text is not repeated)")
        }
        // The name is the file's text: not repeated either.
        TaskError::Invalid { problem, .. } => anyhow::anyhow!("task file {file}: {problem}"),
        other => anyhow::anyhow!("task file {file}: {other}"),
    })
}

impl Settings {
    pub fn from(v: &Values) -> Result<Settings> {
        let tick_rate = v.number("tick_rate")?;
        anyhow::ensure!(
            tick_rate == 0.0 || tick_rate >= 0.001,
            "tick_rate must be 0 (as fast as the swarm answers) or at least 0.001 Hz"
        );
        let trace = v.text("trace")?;
        let record = v.text("record")?;
        Ok(Settings {
            task: load_task(&v.text("task")?)?,
            seed: v.count("seed")?,
            episodes: v.count("episodes")?,
            ticks: v.count("ticks")?,
            tick_rate,
            deadline: v.seconds("tick_deadline")?,
            wait_for_swarm: v.seconds("wait_for_swarm")?,
            resend_after: v.seconds("resend_after")?,
            trace: (!trace.is_empty()).then_some(trace),
            paused: v.flag("start_paused")?,
            publish_state: v.flag("publish_state")?,
            state_rate: v.number("state_rate")?,
            queue_depth: v.count("queue_depth")?,
            frame_id: v.text("frame_id")?,
            publish_clock: v.flag("publish_clock")?,
            tick_period: v.number("tick_period")?,
            record: (!record.is_empty()).then_some(record),
            overwrite: v.flag("overwrite")?,
            report_file: v.text("report_file")?,
            sim_time: v.value(telecube_ros::params::USE_SIM_TIME)
                == Some(&ros2_client::ParameterValue::Boolean(true)),
            foxglove: match v.count::<u16>("foxglove_port")? {
                0 => None,
                port => Some((v.text("foxglove_address")?, port)),
            },
        })
    }
}
