//! `--evaluators`: `telecube evolve` and `telecube experiment` spread their
//! evaluations over every `evaluator` node on the ROS 2 domain
//! (`ROS_DOMAIN_ID`), besides this host's cores (`telecube_farm`). The
//! result is the same as without, program for program and cost for cost.
//!
//! Behind the `evaluators` feature (on by default): a build without it links
//! no DDS, and `--evaluators` then says how to get it.

use anyhow::Result;
use std::sync::Arc;
#[cfg(feature = "evaluators")]
use telecube_farm::{Farm, FarmSettings};

/// A build without the `evaluators` feature has no farm: this type has no value.
#[cfg(not(feature = "evaluators"))]
pub enum Farm {}

#[cfg(not(feature = "evaluators"))]
impl telecube_evolve::Evaluator for Farm {
    fn costs(
        &self,
        _: &telecube_evolve::Batch<'_>,
    ) -> std::result::Result<Vec<f64>, telecube_evolve::EvaluationError> {
        match *self {}
    }
}

/// `--evaluators` in a build without the farm: the flag, which says how to get it.
#[cfg(not(feature = "evaluators"))]
#[derive(clap::Args, Clone, Debug)]
pub struct EvaluatorArgs {
    /// Also evaluate on every `evaluator` node discovered on the ROS 2 domain (ROS_DOMAIN_ID).
    #[arg(long)]
    evaluators: bool,
}

#[cfg(not(feature = "evaluators"))]
impl EvaluatorArgs {
    /// The farm these arguments ask for, if any.
    pub fn farm(&self) -> Result<Option<Arc<Farm>>> {
        anyhow::ensure!(
            !self.evaluators,
            "this telecube was built without the `evaluators` feature (no DDS): \
             build it with `cargo build --release -p telecube --features evaluators`"
        );
        Ok(None)
    }
}

/// `--evaluators`, `--namespace`, and a flag for each of the farm's settings
/// (`telecube_farm::settings::SETTINGS`: gp_node's parameters of the same
/// names, with `-` for `_`; their earlier names kept as aliases).
#[cfg(feature = "evaluators")]
#[derive(Clone, Debug)]
pub struct EvaluatorArgs {
    evaluators: bool,
    namespace: String,
    /// The farm settings given, by parameter name (checked when read).
    given: std::collections::BTreeMap<&'static str, ros2_client::ParameterValue>,
}

#[cfg(feature = "evaluators")]
impl clap::Args for EvaluatorArgs {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        use clap::{Arg, ArgAction};
        use telecube_ros::params::Kind;
        let mut cmd = cmd
            .arg(Arg::new("evaluators").long("evaluators").action(ArgAction::SetTrue).help(
                "Also evaluate on every `evaluator` node discovered on the ROS 2 domain (ROS_DOMAIN_ID)",
            ))
            .arg(
                Arg::new("namespace")
                    .long("namespace")
                    .value_name("NS")
                    .default_value("/telecube")
                    .requires("evaluators")
                    .help("The namespace evaluators are looked for in"),
            );
        for s in &telecube_farm::settings::SETTINGS {
            let spec = &s.spec;
            let arg = Arg::new(spec.name).long(s.flag).aliases(s.aliases).requires("evaluators");
            let arg = match &spec.kind {
                Kind::Flag(_) => arg.action(ArgAction::SetTrue).help(spec.description.to_string()),
                Kind::Number(default, range) => {
                    arg.value_name("NUMBER").value_parser(clap::value_parser!(f64)).help(format!(
                        "{} [{}..={}, default {default}]",
                        spec.description,
                        range.start(),
                        range.end()
                    ))
                }
                Kind::Integer(default, range) => {
                    arg.value_name("N").value_parser(clap::value_parser!(i64)).help(format!(
                        "{} [{}..={}, default {default}]",
                        spec.description,
                        range.start(),
                        range.end()
                    ))
                }
                Kind::Text(default) => {
                    arg.value_name("TEXT").help(format!("{} [default {default:?}]", spec.description))
                }
            };
            cmd = cmd.arg(arg);
        }
        cmd
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

#[cfg(feature = "evaluators")]
impl clap::FromArgMatches for EvaluatorArgs {
    fn from_arg_matches(m: &clap::ArgMatches) -> std::result::Result<Self, clap::Error> {
        use ros2_client::ParameterValue;
        use telecube_ros::params::Kind;
        let mut given = std::collections::BTreeMap::new();
        for s in &telecube_farm::settings::SETTINGS {
            let name = s.spec.name;
            let value = match &s.spec.kind {
                Kind::Flag(_) => m.get_flag(name).then_some(ParameterValue::Boolean(true)),
                Kind::Number(..) => m.get_one::<f64>(name).map(|x| ParameterValue::Double(*x)),
                Kind::Integer(..) => m.get_one::<i64>(name).map(|i| ParameterValue::Integer(*i)),
                Kind::Text(_) => m.get_one::<String>(name).map(|t| ParameterValue::String(t.clone())),
            };
            if let Some(v) = value {
                given.insert(name, v);
            }
        }
        let namespace = m.get_one::<String>("namespace").cloned().unwrap_or_else(|| "/telecube".into());
        Ok(EvaluatorArgs { evaluators: m.get_flag("evaluators"), namespace, given })
    }

    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> std::result::Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

#[cfg(feature = "evaluators")]
impl EvaluatorArgs {
    /// The farm's settings these arguments give, each checked against its range.
    pub fn settings(&self) -> Result<FarmSettings> {
        FarmSettings::read(&self.namespace, |name| self.given.get(name).cloned()).map_err(|e| {
            let flag =
                telecube_farm::settings::SETTINGS.iter().find(|s| e.starts_with(s.spec.name)).map(|s| s.flag);
            match flag {
                Some(flag) => anyhow::anyhow!("--{flag}: {e}"),
                None => anyhow::anyhow!("{e}"),
            }
        })
    }

    /// The farm these arguments ask for, if any.
    pub fn farm(&self) -> Result<Option<Arc<Farm>>> {
        if !self.evaluators {
            return Ok(None);
        }
        let settings = self.settings()?;
        let (local, wait_for) = (settings.local, settings.wait_for);
        let domain = telecube_ros::domain_id()?;
        let security = telecube_ros::security::Security::from_env(None)?;
        if let Some(how) = security.describe() {
            eprintln!("--evaluators: {how}");
        }
        let context = telecube_ros::conventions::context(&security)?;
        let farm = Farm::start(context, &format!("telecube_{}", std::process::id()), settings)?;
        eprintln!(
            "evaluating on {}every evaluator in {} (ROS_DOMAIN_ID {domain})",
            if local { "this host's cores and " } else { "" },
            self.namespace,
        );
        anyhow::Context::context(
            farm.wait_for(wait_for, std::time::Duration::from_secs(60)),
            "--wait-for-evaluators",
        )?;
        Ok(Some(Arc::new(farm)))
    }
}

/// Who evaluates a run: the farm, or (none) this host's cores.
pub fn evaluator(farm: &Option<Arc<Farm>>) -> Option<Arc<dyn telecube_evolve::Evaluator + Send + Sync>> {
    farm.clone().map(|f| f as Arc<dyn telecube_evolve::Evaluator + Send + Sync>)
}

/// What the farm did, on stderr, with the bytes per evaluation sent to evaluators.
#[cfg(not(feature = "evaluators"))]
pub fn report(_: &Option<Arc<Farm>>, _: &std::path::Path) -> Result<()> {
    Ok(())
}

/// What the farm did, on stderr (with the bytes per evaluation sent to
/// evaluators) and for programs as `evaluators.json` in `out`.
#[cfg(feature = "evaluators")]
pub fn report(farm: &Option<Arc<Farm>>, out: &std::path::Path) -> Result<()> {
    if let Some(f) = farm {
        let r = f.report();
        let tally = |t: &telecube_farm::farm::Tally| serde_json::json!({"programs": t.programs, "pieces": t.pieces, "checked": t.checked});
        let json = serde_json::json!({
            "exact": r.exactness().is_ok(),
            "exactness": r.exactness().unwrap_or_else(|why| why),
            "check_share": r.check_share,
            "here": tally(&r.local),
            "evaluators": r.remote.iter().map(|(n, t)| (n.clone(), tally(t))).collect::<serde_json::Map<_, _>>(),
            "dropped": r.dropped,
            "withdrawn": r.withdrawn,
            "unchecked": r.unchecked,
            "sent_again": r.resent,
            "speculated": r.speculated,
            "late": r.late,
            "goal_bytes": r.goal_bytes,
            "result_bytes": r.result_bytes,
        });
        crate::outputs::write_in_run(&out.join("evaluators.json"), &serde_json::to_string_pretty(&json)?)?;
        let remote = r.remote_programs();
        eprintln!("{r}");
        match r.exactness() {
            Ok(how) => eprintln!("result: exact: {how}"),
            Err(why) => eprintln!("result: not shown exact: {why}"),
        }
        if remote > 0 {
            eprintln!(
                "to evaluators: {:.0} goal bytes and {:.1} result bytes per evaluation",
                r.goal_bytes as f64 / remote as f64,
                r.result_bytes as f64 / remote as f64
            );
        }
    }
    Ok(())
}

#[cfg(all(test, feature = "evaluators"))]
mod tests {
    use super::EvaluatorArgs;
    use clap::Parser;
    use std::time::Duration;

    #[derive(Parser)]
    struct Args {
        #[command(flatten)]
        evaluators: EvaluatorArgs,
    }

    fn settings(args: &[&str]) -> anyhow::Result<telecube_farm::FarmSettings> {
        let args = Args::try_parse_from(["telecube"].iter().chain(args))?;
        args.evaluators.settings()
    }

    #[test]
    fn the_flags_are_the_farms_settings() {
        let defaults = settings(&["--evaluators"]).unwrap();
        let farm = telecube_farm::FarmSettings::default();
        assert_eq!(
            (defaults.check_share, defaults.deadline, defaults.local),
            (farm.check_share, farm.deadline, true)
        );
        let s = settings(&[
            "--evaluators",
            "--evaluators-only",
            "--evaluator-deadline",
            "2",
            "--batch-seconds",
            "0.5",
        ])
        .unwrap();
        assert_eq!((s.local, s.deadline, s.batch_seconds), (false, Duration::from_secs(2), 0.5));
        // The names these flags had before are aliases.
        let s = settings(&["--evaluators", "--deadline", "3", "--check-share", "0.25", "--wait-for", "2"])
            .unwrap();
        assert_eq!((s.deadline, s.check_share, s.wait_for), (Duration::from_secs(3), 0.25, 2));
        // Ranges are the parameters' ranges, said with the flag.
        let e = settings(&["--evaluators", "--evaluator-check-share", "2"]).unwrap_err().to_string();
        assert!(
            e.starts_with("--evaluator-check-share: evaluator_check_share must be a number from 0 to 1"),
            "{e}"
        );
        assert!(settings(&["--evaluator-deadline", "2"]).is_err(), "a farm setting needs --evaluators");
    }
}
