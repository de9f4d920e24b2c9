//! How a farm works, each setting defined once: [`SETTINGS`] is gp_node's
//! parameters for its farm (`telecube_nodes::gp::PARAMS` lists them) and the
//! flags of `telecube evolve/experiment --evaluators` (the CLI builds its
//! arguments from it): one name (`evaluator_deadline` as a parameter,
//! `--evaluator-deadline` as a flag), one range, one default, one text.
//!
//! Left out, as they are not the same setting in both: whether to use
//! evaluators at all (gp_node's `evaluators`, on by default; the CLI's
//! `--evaluators`, asked for) and where they are looked for (gp_node's own
//! namespace; the CLI's `--namespace`).

use crate::FarmSettings;
use ros2_client::ParameterValue;
use std::time::Duration;
use telecube_ros::params::{param, Acts::AtStartup, Kind::*, ParamSpec};

/// One farm setting: its parameter (name, type, default, range, text) and
/// the flag names it had before it was defined here, kept as aliases.
pub struct Setting {
    pub spec: ParamSpec,
    /// Its name as a flag: the parameter's, with `-` for `_` (a test holds them so).
    pub flag: &'static str,
    pub aliases: &'static [&'static str],
}

#[rustfmt::skip]
mod table {
    use super::*;
    pub const EVALUATORS_ONLY: Setting = Setting { spec: param("evaluators_only", Flag(false), AtStartup, "evaluate on the evaluators only, not on this host's cores"), flag: "evaluators-only", aliases: &[] };
    pub const EVALUATOR_DEADLINE: Setting = Setting { spec: param("evaluator_deadline", Number(10.0, 0.1..=3600.0), AtStartup, "seconds a batch is given (plus 3x the evaluator's expected time) before it is sent again elsewhere"), flag: "evaluator-deadline", aliases: &["deadline"] };
    pub const BATCH_SECONDS: Setting = Setting { spec: param("batch_seconds", Number(1.0, 0.01..=600.0), AtStartup, "most work (at the taker's measured rate) one batch holds"), flag: "batch-seconds", aliases: &[] };
    pub const WAIT_FOR_EVALUATORS: Setting = Setting { spec: param("wait_for_evaluators", Integer(0, 0..=10_000), AtStartup, "evaluators to wait for (up to a minute) before the first generation"), flag: "wait-for-evaluators", aliases: &["wait-for"] };
    pub const EVALUATOR_CHECK_SHARE: Setting = Setting { spec: param("evaluator_check_share", Number(crate::schedule::CHECK_SHARE, 0.0..=1.0), AtStartup, "chance each cost an evaluator answers (after its first piece, checked whole) is evaluated again by another taker and compared bit for bit; 1: every cost, the result shown exact"), flag: "evaluator-check-share", aliases: &["check-share"] };
}
pub use table::*;

/// Every farm setting, in the order gp_node lists them.
pub const SETTINGS: [Setting; 5] =
    [EVALUATORS_ONLY, EVALUATOR_DEADLINE, BATCH_SECONDS, WAIT_FOR_EVALUATORS, EVALUATOR_CHECK_SHARE];

impl FarmSettings {
    /// The settings `given` says, for evaluators in `namespace`: each of
    /// [`SETTINGS`] as given (checked against its type and range) or its
    /// default. `Err` names the setting and what it takes.
    pub fn read(
        namespace: &str,
        given: impl Fn(&str) -> Option<ParameterValue>,
    ) -> Result<FarmSettings, String> {
        let value = |name: &str| -> Result<ParameterValue, String> {
            let setting = SETTINGS
                .iter()
                .find(|s| s.spec.name == name)
                .ok_or_else(|| format!("{name}: no such farm setting"))?;
            given(name).map_or_else(|| Ok(setting.spec.default_value()), |v| setting.spec.accept(&v))
        };
        let number = |name: &str| match value(name)? {
            ParameterValue::Double(x) => Ok(x),
            ParameterValue::Integer(i) => Ok(i as f64),
            _ => Err(format!("{name} must be a number")),
        };
        let ParameterValue::Boolean(only) = value("evaluators_only")? else {
            return Err("evaluators_only must be true or false".into());
        };
        let ParameterValue::Integer(wait_for) = value("wait_for_evaluators")? else {
            return Err("wait_for_evaluators must be an integer".into());
        };
        Ok(FarmSettings {
            namespace: namespace.to_string(),
            local: !only,
            deadline: Duration::from_secs_f64(number("evaluator_deadline")?),
            batch_seconds: number("batch_seconds")?,
            check_share: number("evaluator_check_share")?,
            wait_for: usize::try_from(wait_for).unwrap_or(0),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_the_farms_and_ranges_are_checked() {
        let defaults = FarmSettings::read("/telecube", |_| None).unwrap();
        let farm = FarmSettings::default();
        assert_eq!(
            (
                defaults.local,
                defaults.deadline,
                defaults.batch_seconds,
                defaults.check_share,
                defaults.wait_for
            ),
            (farm.local, farm.deadline, farm.batch_seconds, farm.check_share, farm.wait_for)
        );
        let given = |name: &str| match name {
            "evaluators_only" => Some(ParameterValue::Boolean(true)),
            "evaluator_deadline" => Some(ParameterValue::Integer(2)),
            "wait_for_evaluators" => Some(ParameterValue::Integer(3)),
            _ => None,
        };
        let s = FarmSettings::read("/lab", given).unwrap();
        assert_eq!(
            (s.namespace.as_str(), s.local, s.deadline, s.wait_for),
            ("/lab", false, Duration::from_secs(2), 3)
        );
        let e =
            FarmSettings::read("/", |n| (n == "evaluator_deadline").then_some(ParameterValue::Double(0.01)))
                .unwrap_err();
        assert!(e.contains("evaluator_deadline must be a number from 0.1 to 3600"), "{e}");
        let e = FarmSettings::read("/", |n| {
            (n == "evaluator_check_share").then_some(ParameterValue::Double(1.5))
        })
        .unwrap_err();
        assert!(e.contains("from 0 to 1"), "{e}");
    }

    #[test]
    fn flags_are_the_parameters_names() {
        for s in &SETTINGS {
            assert_eq!(s.flag, s.spec.name.replace('_', "-"));
        }
    }
}
