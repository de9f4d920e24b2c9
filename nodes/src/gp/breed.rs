//! The GP run on gp_node's blocking thread: [`breed`] drives the run and
//! reports each generation, the winner or a failure as an [`Event`].

use super::settings::Settings;
use anyhow::{Context as _, Result};
use std::sync::atomic::{AtomicBool, Ordering};
use telecube_evolve::{Driver, Flow, GenerationStats, Run, State};
use telecube_farm::Farm;
use telecube_msgs::protocol::gp_stats_message;
use telecube_msgs::{GpStats, Winner};
use tokio::sync::mpsc;

/// What the GP thread reports to the publishing side.
pub enum Event {
    Generation(GpStats, Option<Winner>),
    Finished(Winner),
    /// Costs the run used were withdrawn: it starts again (the text says so).
    StartedAgain(String),
    Failed(String),
}

/// Runs the GP to the end on this (blocking) thread, reporting every
/// generation; starts again when costs it used are withdrawn (an evaluator
/// was found to answer wrong ones), its other costs remembered by the farm.
pub fn breed(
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
        let wait_for = s.farm.as_ref().map_or(0, |f| f.wait_for);
        f.wait_for(wait_for, std::time::Duration::from_secs(60)).context("wait_for_evaluators")?;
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
