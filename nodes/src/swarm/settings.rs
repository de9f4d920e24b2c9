//! `module_swarm`'s parameters (its table) and the settings read from them.

use anyhow::{Context as _, Result};
use ros2_client::ParameterValue;
use std::time::Duration;
use telecube_program::{ParseLimits, PrimitiveSet, Program};
use telecube_ros::params::{param, Acts::*, Kind::*, ParamTable, Values};
use telecube_world::TaskSpec;

#[rustfmt::skip]
pub const PARAMS: ParamTable = ParamTable {
    node: "swarm",
    params: &[
        param("task", Text("params/tasks/tunnel.yaml"), AtStartup, "task file; only to count the modules when modules is empty"),
        telecube_ros::roots::FILE_ROOTS_PARAM,
        telecube_ros::report::REPORT_FILE_PARAM,
        param("modules", Text(""), AtStartup, "module ids this process runs (0-4,7); empty: every module of task, and of the world's task after a reset to a bigger one"),
        param("primitives", Text("params/primitives/all.yaml"), AtStartup, "primitive set programs are parsed against"),
        param("program", Text(""), Live, "program text; setting it swaps every module's program at the next tick"),
        param("program_file", Text(""), Live, "program file; read at start-up (over program) and when set"),
        param("program_source", Text(""), Reported, "where the running program came from: program_file FILE, parameter program, winner of generation N"),
        param("follow_winners", Flag(false), Live, "deploy each new winner from gp/winner (turned on: the latest one at once)"),
        param("wait_timeout", Number(0.5, 0.0..=3600.0), AtStartup, "seconds (below tick_deadline) to wait for neighbours' gradients and messages each tick"),
        param("module_topics", Flag(true), AtStartup, "publish mNNN/state for every module (each while a reader is matched)"),
        param("state_rate", Number(0.0, 0.0..=10_000.0), AtStartup, "mNNN/state samples a second at most per module, on average (a viewer needs ~30); 0: every tick"),
        param("queue_depth", Integer(64, 1..=1_000_000), AtStartup, "keep-last depth of the per-tick topics (one sample per swarm process and phase, and re-sends: more than 64 swarm processes need more)"),
    ],
    restart_hint: "restart the swarm to change it",
};

pub struct Settings {
    pub modules: Vec<u32>,
    /// `modules` was empty: the process runs every module of the world's
    /// task, the ones a reset to a bigger task adds included.
    pub follows_world: bool,
    pub set: PrimitiveSet,
    pub program: Program,
    /// Where the program came from, as `program_source` says it.
    pub program_source: String,
    pub follow_winners: bool,
    pub wait: Duration,
    pub module_topics: bool,
    /// States a second at most (0: every tick).
    pub state_rate: f64,
    pub queue_depth: usize,
    /// The JSON-lines file of its program swaps (empty: none).
    pub report_file: String,
}

/// Reads program text against the swarm's primitive set; the error is the parse report.
pub fn parse_program(text: &str, set: &PrimitiveSet) -> Result<Program, String> {
    telecube_program::parse(text, set, ParseLimits::default()).map_err(|e| e.to_string())
}

/// The program in `file`. The error names the file and each error's line:col
/// and kind, never the text: any peer may name a file, its contents are not
/// theirs to read.
pub fn parse_program_file(file: &str, set: &PrimitiveSet) -> Result<Program, String> {
    let text = telecube_ros::node::read_file(file).map_err(|e| format!("{e:#}"))?;
    telecube_program::parse(&text, set, ParseLimits::default())
        .map_err(|e| format!("{file}: {}", e.redacted()))
}

/// `0-8,12` -> [0..=8, 12].
pub fn module_list(spec: &str) -> Result<Vec<u32>> {
    let mut out = Vec::new();
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (a, b) = part.split_once('-').unwrap_or((part, part));
        let (a, b): (u32, u32) = (
            a.trim().parse().with_context(|| format!("modules: {part:?} is not a number or range"))?,
            b.trim().parse().with_context(|| format!("modules: {part:?} is not a number or range"))?,
        );
        anyhow::ensure!(a <= b && b - a < 1_000_000, "modules: bad range {part:?}");
        out.extend(a..=b);
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

impl Settings {
    pub fn from(v: &Values) -> Result<Settings> {
        let set_file = v.text("primitives")?;
        let set = PrimitiveSet::from_yaml(&telecube_ros::node::read_file(&set_file)?)
            .with_context(|| set_file.clone())?;
        let program_file = v.text("program_file")?;
        let mut program_text = v.text("program")?;
        let mut program_source = "parameter program".to_string();
        if program_text.trim().is_empty() {
            program_text = "0.0".to_string();
            program_source = "default (no program given)".to_string();
        }
        let given = parse_program(&program_text, &set).map_err(|e| anyhow::anyhow!("program: {e}"));
        let program = if program_file.is_empty() {
            given?
        } else {
            // A program given beside the file must still be a program: not ignored silently.
            given.context("program (given beside program_file, which wins)")?;
            program_source = format!("program_file {program_file}");
            parse_program_file(&program_file, &set).map_err(|e| anyhow::anyhow!("program_file: {e}"))?
        };
        let modules_spec = v.text("modules")?;
        let modules = if modules_spec.trim().is_empty() {
            let task_file = v.text("task")?;
            let text = telecube_ros::node::read_file(&task_file)?;
            let n = TaskSpec::from_yaml(&text).with_context(|| task_file.clone())?.modules() as u32;
            (0..n).collect()
        } else {
            module_list(&modules_spec)?
        };
        anyhow::ensure!(!modules.is_empty(), "no modules to run");
        Ok(Settings {
            modules,
            follows_world: modules_spec.trim().is_empty(),
            set,
            program,
            program_source,
            follow_winners: v.flag("follow_winners")?,
            wait: v.seconds("wait_timeout")?,
            module_topics: v.flag("module_topics")?,
            state_rate: v.number("state_rate")?,
            queue_depth: v.count("queue_depth")?,
            report_file: v.text("report_file")?,
        })
    }

    /// The module list as `ros2 param get` shows it: what this process runs.
    pub fn modules_text(&self) -> ParameterValue {
        ParameterValue::String(self.modules.iter().map(|m| m.to_string()).collect::<Vec<_>>().join(","))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn module_lists_read_ranges_and_refuse_nonsense() {
        assert_eq!(module_list("0-2, 5,4").unwrap(), vec![0, 1, 2, 4, 5]);
        assert!(module_list("3-1").is_err());
        assert!(module_list("a").is_err());
        assert!(module_list("").unwrap().is_empty());
    }
}
