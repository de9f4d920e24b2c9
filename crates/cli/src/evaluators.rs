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

#[derive(clap::Args, Clone, Debug)]
pub struct EvaluatorArgs {
    /// Also evaluate on every `evaluator` node discovered on the ROS 2 domain (ROS_DOMAIN_ID).
    #[arg(long)]
    evaluators: bool,
    /// The namespace evaluators are looked for in.
    #[arg(long, value_name = "NS", default_value = "/telecube", requires = "evaluators")]
    namespace: String,
    /// Evaluate on the evaluators only, not on this host's cores.
    #[arg(long, requires = "evaluators")]
    evaluators_only: bool,
    /// Seconds a batch is given (plus 3x the evaluator's expected time) before it is sent again elsewhere.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0, requires = "evaluators")]
    deadline: f64,
    /// The chance each cost an evaluator answers (after its first piece, checked whole) is
    /// evaluated again here or by another evaluator and compared. 1 (every cost) shows the
    /// result to be this host's whatever an evaluator answers; below 1 is faster and not shown exact.
    #[arg(long, value_name = "SHARE", default_value_t = 1.0, requires = "evaluators")]
    check_share: f64,
    /// Wait (up to a minute) until this many evaluators are found before the first generation.
    #[arg(long, value_name = "N", default_value_t = 0, requires = "evaluators")]
    wait_for: usize,
}

impl EvaluatorArgs {
    /// The farm these arguments ask for, if any.
    #[cfg(not(feature = "evaluators"))]
    pub fn farm(&self) -> Result<Option<Arc<Farm>>> {
        anyhow::ensure!(
            !self.evaluators,
            "this telecube was built without the `evaluators` feature (no DDS): \
             build it with `cargo build --release -p telecube --features evaluators`"
        );
        Ok(None)
    }

    /// The farm these arguments ask for, if any.
    #[cfg(feature = "evaluators")]
    pub fn farm(&self) -> Result<Option<Arc<Farm>>> {
        if !self.evaluators {
            return Ok(None);
        }
        anyhow::ensure!(
            self.deadline.is_finite() && (0.1..=3600.0).contains(&self.deadline),
            "--deadline is 0.1 to 3600 seconds"
        );
        anyhow::ensure!((0.0..=1.0).contains(&self.check_share), "--check-share is 0 to 1");
        let settings = FarmSettings {
            namespace: self.namespace.clone(),
            local: !self.evaluators_only,
            deadline: std::time::Duration::from_secs_f64(self.deadline),
            check_share: self.check_share,
            ..FarmSettings::default()
        };
        let domain = telecube_ros::domain_id()?;
        let security = telecube_ros::security::Security::from_env(None)?;
        if let Some(how) = security.describe() {
            eprintln!("--evaluators: {how}");
        }
        let context = telecube_ros::conventions::context(&security)?;
        let farm = Farm::start(context, &format!("telecube_{}", std::process::id()), settings)?;
        eprintln!(
            "evaluating on {}every evaluator in {} (ROS_DOMAIN_ID {domain})",
            if self.evaluators_only { "" } else { "this host's cores and " },
            self.namespace,
        );
        anyhow::Context::context(
            farm.wait_for(self.wait_for, std::time::Duration::from_secs(60)),
            "--wait-for",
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

    #[derive(Parser)]
    struct Args {
        #[command(flatten)]
        evaluators: EvaluatorArgs,
    }

    /// The CLI states the farm's default check share (a literal, so a build without the farm has it too).
    #[test]
    fn the_default_check_share_is_the_farms() {
        let args = Args::parse_from(["telecube", "--evaluators"]);
        assert_eq!(args.evaluators.check_share, telecube_farm::schedule::CHECK_SHARE);
    }
}
