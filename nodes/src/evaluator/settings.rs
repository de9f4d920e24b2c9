//! The evaluator's parameters ([`PARAMS`]) and the settings read from them.

use anyhow::{Context as _, Result};
use std::time::Duration;
use telecube_evolve::Spec;
use telecube_program::PrimitiveSet;
use telecube_ros::params::{param, Acts::*, Kind::*, ParamTable, Values};
use telecube_world::limits::DEFAULT_MAX_GOAL_SECONDS;
use telecube_world::TaskSpec;

use super::goals::Pinned;

#[rustfmt::skip]
pub const PARAMS: ParamTable = ParamTable {
    node: "evaluator",
    params: &[
        param("task", Text(""), AtStartup, "task file this evaluator serves only (with primitives); empty: any task a goal carries"),
        param("primitives", Text(""), AtStartup, "primitive set this evaluator serves only (with task); empty: any set a goal carries"),
        param("budget", Integer(telecube_program::DEFAULT_BUDGET as i64, 1..=u32::MAX as i64), AtStartup, "interpreter budget served, with task and primitives (the GP settings' budget)"),
        param("threads", Integer(0, 0..=telecube_world::limits::MAX_THREADS as i64), AtStartup, "threads to evaluate on; 0: every core"),
        param("max_goal_seconds", Number(DEFAULT_MAX_GOAL_SECONDS, 1.0..=86_400.0), AtStartup, "longest one goal is worked on; then it is aborted with the reason"),
        telecube_ros::roots::FILE_ROOTS_PARAM,
        telecube_ros::report::REPORT_FILE_PARAM,
    ],
    restart_hint: "restart the evaluator",
};

/// What an evaluator serves and how.
pub struct Settings {
    /// The one task and set it serves, if pinned.
    pub pinned: Option<Pinned>,
    /// Threads to evaluate on (0: every core).
    pub threads: usize,
    /// The longest one goal is worked on.
    pub limit: Duration,
    /// The JSON-lines file of what it served (empty: none).
    pub report_file: String,
}

impl Settings {
    pub fn from(values: &Values) -> Result<Settings> {
        Ok(Settings {
            pinned: pinned(values)?,
            threads: values.count("threads")?,
            limit: Duration::from_secs_f64(values.number("max_goal_seconds")?),
            report_file: values.text("report_file")?,
        })
    }
}

/// A name no other evaluator on the domain has: `evaluator_<host>_<pid>`.
pub fn default_name() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    let host: String = host
        .trim()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' })
        .collect();
    let host = host.trim_matches('_');
    let host = if host.is_empty() || host.starts_with(|c: char| c.is_ascii_digit()) { "host" } else { host };
    format!("evaluator_{host}_{}", std::process::id())
}

/// The task and set `task` and `primitives` pin, if given (both or neither).
fn pinned(values: &Values) -> Result<Option<Pinned>> {
    let (task_file, set_file) = (values.text("task")?, values.text("primitives")?);
    match (task_file.is_empty(), set_file.is_empty()) {
        (true, true) => Ok(None),
        (false, false) => {
            let read = telecube_ros::node::read_file;
            let task = TaskSpec::from_yaml(&read(&task_file)?).with_context(|| task_file.clone())?;
            let set = PrimitiveSet::from_yaml(&read(&set_file)?).with_context(|| set_file.clone())?;
            let budget: u32 = values.count("budget")?;
            Ok(Some(Pinned {
                digest: Spec::digest(&task, &set, budget),
                trials: task.trials,
                what: format!("task \"{}\" with primitives \"{}\", budget {budget}", task.name, set.name),
            }))
        }
        _ => anyhow::bail!(
            "task and primitives are given together (an evaluator serves one pair) or not at all"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_names_are_ros_names() {
        let n = default_name();
        assert!(
            n.starts_with("evaluator_") && n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'),
            "{n}"
        );
        assert!(ros2_client::NodeName::new("/telecube", &n).is_ok());
    }
}
