//! gp_node's parameters ([`PARAMS`]; the farm's from `telecube_farm::settings`)
//! and the settings read from them.

use anyhow::{Context as _, Result};
use telecube_evolve::GpConfig;
use telecube_farm::settings as farm;
use telecube_farm::FarmSettings;
use telecube_msgs::Winner;
use telecube_program::PrimitiveSet;
use telecube_ros::params::{param, Acts::*, Kind::*, ParamTable, Values};
use telecube_world::TaskSpec;

#[rustfmt::skip]
pub const PARAMS: ParamTable = ParamTable {
    node: "gp_node",
    params: &[
        param("task", Text("params/tasks/tunnel.yaml"), AtStartup, "task file (params/tasks/*.yaml)"),
        telecube_ros::roots::FILE_ROOTS_PARAM,
        telecube_ros::report::REPORT_FILE_PARAM,
        param("primitives", Text("params/primitives/tunnel-gradient.yaml"), AtStartup, "primitive set the GP breeds from"),
        param("gp", Text(""), AtStartup, "GP settings file (params/gp/*.yaml); empty: the built-in defaults"),
        param("seed", Integer(1, 0..=i64::MAX), AtStartup, "run seed"),
        param("generations", Integer(0, 0..=u32::MAX as i64), AtStartup, "generations; 0: the GP settings file's"),
        param("population", Integer(0, 0..=1_000_000), AtStartup, "programs per generation; 0: the GP settings file's"),
        param("linger", Flag(true), AtStartup, "keep serving the winner (transient-local) after the run"),
        param("wait_for_subscribers", Number(0.0, 0.0..=3600.0), AtStartup, "seconds to wait for a gp/stats subscriber before breeding"),
        param("evaluators", Flag(true), AtStartup, "send batches to every evaluator discovered in the namespace (telecube_msgs/action/Evaluate)"),
        // How the farm works: defined once, with the CLI's --evaluators flags (telecube_farm::settings).
        farm::EVALUATORS_ONLY.spec, farm::EVALUATOR_DEADLINE.spec, farm::BATCH_SECONDS.spec,
        farm::WAIT_FOR_EVALUATORS.spec, farm::EVALUATOR_CHECK_SHARE.spec,
    ],
    restart_hint: "restart the node",
};

pub struct Settings {
    pub task: TaskSpec,
    pub set: PrimitiveSet,
    pub gp: GpConfig,
    pub seed: u64,
    pub linger: bool,
    /// Seconds to wait for a statistics subscriber before breeding (0: none).
    pub wait_for_subscribers: f64,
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
            farm: v
                .flag("evaluators")?
                .then(|| FarmSettings::read(namespace, |name| v.value(name).cloned()))
                .transpose()
                .map_err(anyhow::Error::msg)?,
        })
    }

    pub fn winner(&self, program: String, cost: f64, validation_cost: f64, generation: u32) -> Winner {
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

#[cfg(test)]
mod tests {
    use super::*;
    use telecube_farm::settings::SETTINGS as FARM;

    #[test]
    fn every_farm_setting_is_a_parameter() {
        for s in &FARM {
            assert_eq!(PARAMS.spec(s.spec.name), Some(&s.spec), "{}", s.spec.name);
        }
    }
}
