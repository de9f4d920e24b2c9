//! A run is a pure function of its settings and seed: the same on any number of
//! threads, and the same when resumed from any generation's checkpoint.

use telecube_evolve::{Batch, Driver, Flow, GenerationStats, GpConfig, Run, RunError, Spec, State};
use telecube_program::PrimitiveSet;
use telecube_world::TaskSpec;

fn params(path: &str) -> String {
    std::fs::read_to_string(format!("{}/../../params/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn fixture() -> (TaskSpec, PrimitiveSet, GpConfig) {
    let mut task = TaskSpec::from_yaml(&params("tasks/tunnel.yaml")).unwrap();
    task.ticks = 40;
    let set = PrimitiveSet::from_yaml(&params("primitives/tunnel-gradient.yaml")).unwrap();
    let config = GpConfig { population: 24, generations: 6, trials: Some(2), ..GpConfig::default() };
    (task, set, config)
}

/// The parts of the statistics that do not depend on timing.
fn costs(h: &[GenerationStats]) -> Vec<(u32, f64, f64, f64, usize)> {
    h.iter().map(|s| (s.generation, s.best, s.mean, s.median, s.best_size)).collect()
}

fn run_with_threads(threads: usize) -> State {
    let (task, set, config) = fixture();
    let run = Run::new(&task, &set, &config, 42);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut state = run.initial();
        run.run_to_end(&mut state, |_, _| {}).unwrap();
        state
    })
}

#[test]
fn the_result_does_not_depend_on_the_number_of_threads() {
    let one = run_with_threads(1);
    let three = run_with_threads(3);
    assert_eq!(one.population, three.population);
    assert_eq!(costs(&one.history), costs(&three.history));
    assert_eq!(one.best, three.best);
}

/// Answers a batch as a farm of unreliable hosts would: in pieces of random
/// sizes, evaluated in random order through the travelling text form (the
/// task and set read back from YAML, the programs from their text), some
/// pieces twice with the later answer kept.
struct Scrambled {
    seed: u64,
}

impl telecube_evolve::Evaluator for Scrambled {
    fn costs(&self, batch: &Batch<'_>) -> Result<Vec<f64>, telecube_evolve::EvaluationError> {
        use rand::{seq::SliceRandom, Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(self.seed ^ batch.seed);
        let spec = Spec::of(batch.task, batch.set, batch.budget);
        let mut task = TaskSpec::from_yaml(&spec.task_yaml).unwrap();
        task.trials = batch.task.trials;
        let set = PrimitiveSet::from_yaml(&spec.set_yaml).unwrap();
        assert_eq!(
            Spec::digest(&task, &set, batch.budget),
            Spec::digest(batch.task, batch.set, batch.budget)
        );
        let programs: Vec<_> = batch
            .programs
            .iter()
            .map(|p| {
                telecube_program::parse(&p.to_string(), &set, telecube_program::ParseLimits::default())
                    .unwrap()
            })
            .collect();
        let mut pieces = Vec::new();
        let mut start = 0;
        while start < programs.len() {
            let end = (start + rng.random_range(1..=5)).min(programs.len());
            pieces.push(start..end);
            start = end;
        }
        let mut order: Vec<usize> =
            (0..pieces.len()).chain(0..pieces.len()).filter(|_| rng.random_bool(0.7)).collect();
        order.extend(0..pieces.len()); // every piece at least once
        order.shuffle(&mut rng);
        let mut costs = vec![f64::NAN; programs.len()];
        for i in order {
            let r = pieces[i].clone();
            let part = Batch { task: &task, set: &set, programs: &programs[r.clone()], ..*batch };
            costs[r].copy_from_slice(&telecube_evolve::evaluate::costs_here(&part, None)?);
        }
        Ok(costs)
    }
}

#[test]
fn the_result_does_not_depend_on_who_evaluates_in_what_pieces() {
    let (task, set, config) = fixture();
    let here = Run::new(&task, &set, &config, 42);
    let scrambled = Scrambled { seed: 3 };
    let farmed = Run::new(&task, &set, &config, 42).evaluated_by(&scrambled);
    let (mut a, mut b) = (here.initial(), farmed.initial());
    here.run_to_end(&mut a, |_, _| {}).unwrap();
    farmed.run_to_end(&mut b, |_, _| {}).unwrap();
    assert_eq!(a.population, b.population);
    assert_eq!(costs(&a.history), costs(&b.history));
    assert_eq!(a.finalists, b.finalists);
    assert_eq!(here.select_winner(&a).unwrap(), farmed.select_winner(&b).unwrap());
}

#[test]
fn resuming_from_a_checkpoint_gives_the_same_run() {
    let (task, set, config) = fixture();
    let run = Run::new(&task, &set, &config, 42);
    let mut straight = run.initial();
    run.run_to_end(&mut straight, |_, _| {}).unwrap();

    let mut first = run.initial();
    for _ in 0..3 {
        run.step(&mut first).unwrap();
    }
    let text = serde_json::to_string(&run.checkpoint(&first)).unwrap();
    let mut resumed = run.restore(&serde_json::from_str(&text).unwrap()).unwrap();
    run.run_to_end(&mut resumed, |_, _| {}).unwrap();
    assert_eq!(resumed.population, straight.population);
    assert_eq!(costs(&resumed.history), costs(&straight.history));
    assert_eq!(resumed.best, straight.best);
}

/// A checkpoint whose costs are not finite (what a faulty evaluator could
/// answer) is written so it reads back: JSON has no NaN, and a `null` would
/// not resume (issue: faults, round three).
#[test]
fn a_checkpoint_with_costs_that_are_not_finite_resumes() {
    let (task, set, config) = fixture();
    let run = Run::new(&task, &set, &config, 42);
    let mut state = run.initial();
    run.step(&mut state).unwrap();
    let p = state.finalists[0].0.clone();
    state.best = Some((p.clone(), f64::NAN));
    state.finalists = vec![(p.clone(), f64::INFINITY), (state.finalists[1].0.clone(), f64::NEG_INFINITY)];
    state.history[0].best = f64::NAN;
    state.history[0].worst = f64::INFINITY;
    let text = serde_json::to_string(&run.checkpoint(&state)).unwrap();
    assert!(!text.contains("null"), "{text}");
    let back = run.restore(&serde_json::from_str(&text).unwrap()).unwrap();
    assert!(back.best.as_ref().unwrap().1.is_nan() && back.history[0].best.is_nan());
    assert_eq!(back.finalists.iter().map(|f| f.1).collect::<Vec<_>>(), [f64::INFINITY, f64::NEG_INFINITY]);
    assert_eq!(back.history[0].worst, f64::INFINITY);
    assert_eq!(back.population, state.population);
}

#[test]
fn a_finished_run_extended_with_more_generations_equals_a_longer_run() {
    let (task, set, config) = fixture();
    let longer = GpConfig { generations: 8, ..config.clone() };
    let short = Run::new(&task, &set, &config, 5);
    let long = Run::new(&task, &set, &longer, 5);
    let mut straight = long.initial();
    long.run_to_end(&mut straight, |_, _| {}).unwrap();
    let mut first = short.initial();
    short.run_to_end(&mut first, |_, _| {}).unwrap();
    let mut extended = long.restore(&short.checkpoint(&first)).unwrap();
    long.run_to_end(&mut extended, |_, _| {}).unwrap();
    assert_eq!(costs(&extended.history), costs(&straight.history));
    assert_eq!(extended.best, straight.best);
}

#[test]
fn a_checkpoint_of_other_settings_is_refused() {
    let (task, set, config) = fixture();
    let run = Run::new(&task, &set, &config, 42);
    let cp = run.checkpoint(&run.initial());
    let other_config = GpConfig { tournament: 7, ..config.clone() };
    let other = Run::new(&task, &set, &other_config, 42);
    assert!(other.restore(&cp).unwrap_err().to_string().contains("changed"));
}

#[test]
fn evolution_improves_on_the_initial_population() {
    let (task, set, mut config) = fixture();
    config.generations = 8;
    config.population = 40;
    let run = Run::new(&task, &set, &config, 7);
    let mut state = run.initial();
    let initial = state.population.clone();
    run.run_to_end(&mut state, |_, _| {}).unwrap();
    // Compare both populations on the same unseen trials (generation 1000's seeds).
    let mean = |c: Vec<f64>| c.iter().sum::<f64>() / c.len() as f64;
    let before = mean(run.evaluate(&initial, 1000).unwrap());
    let after = mean(run.evaluate(&state.population, 1000).unwrap());
    assert!(after < before, "mean cost {before} -> {after}");
}

#[test]
fn a_checkpoint_from_another_run_is_refused() {
    let (task, set, config) = fixture();
    let run = Run::new(&task, &set, &config, 42);
    let other = Run::new(&task, &set, &config, 43);
    let cp = other.checkpoint(&other.initial());
    assert!(run.restore(&cp).unwrap_err().to_string().contains("seed 43"));
}

#[test]
fn the_winner_is_the_finalist_best_on_fresh_trials() {
    let (task, set, config) = fixture();
    let run = Run::new(&task, &set, &config, 42);
    let state = run_with_threads(2);
    // Finalists: distinct programs, best first by the generation's costs.
    assert!(!state.finalists.is_empty() && state.finalists.len() <= config.finalists);
    let texts: std::collections::HashSet<String> = state.finalists.iter().map(|f| f.0.to_string()).collect();
    assert_eq!(texts.len(), state.finalists.len(), "finalists are distinct");
    assert!(state.finalists.windows(2).all(|w| w[0].1 <= w[1].1));
    let winner = run.select_winner(&state).unwrap();
    assert_eq!(state.finalists[winner.rank].0, winner.program);
    // Its selection cost is its cost on the selection trials, and no finalist does better there.
    let on_selection = |p| run.validate(p, config.selection_trials, run.selection_seed()).unwrap();
    assert_eq!(on_selection(&winner.program), winner.selection_cost);
    assert!(state.finalists.iter().all(|(p, _)| on_selection(p) >= winner.selection_cost));
    assert_ne!(run.selection_seed(), run.validation_seed());
    // The same on one thread.
    let again =
        rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| run.select_winner(&state));
    assert_eq!(again.unwrap(), winner);
}

#[test]
fn a_checkpoint_from_before_finalists_is_refused_with_the_reason() {
    let (task, set, config) = fixture();
    let run = Run::new(&task, &set, &config, 42);
    let mut state = run.initial();
    run.step(&mut state).unwrap();
    let mut old = serde_json::to_value(run.checkpoint(&state)).unwrap();
    old["format"] = 2.into();
    old.as_object_mut().unwrap().remove("finalists");
    let cp: telecube_evolve::Checkpoint = serde_json::from_value(old).expect("an old checkpoint still reads");
    let e = run.restore(&cp).unwrap_err().to_string();
    assert!(e.contains("format 2 (expected 3)"), "{e}");
}

/// This host's costs, with a withdrawal announced once the `at`-th batch is
/// answered, as a farm that caught a forger announces it (the costs the run
/// got are the true ones, so its result must not change).
struct WithdrawsAt {
    at: usize,
    batches: std::sync::atomic::AtomicUsize,
}

impl telecube_evolve::Evaluator for WithdrawsAt {
    fn costs(&self, batch: &Batch<'_>) -> Result<Vec<f64>, telecube_evolve::EvaluationError> {
        self.batches.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        telecube_evolve::OnThisHost.costs(batch)
    }
    fn withdrawals(&self) -> u64 {
        u64::from(self.batches.load(std::sync::atomic::Ordering::Relaxed) >= self.at)
    }
}

/// Records what `Run::drive` tells it; the finish selects and validates.
#[derive(Default)]
struct Recording {
    generations: Vec<u32>,
    restarts: Vec<u64>,
    /// The generation each restart starts from.
    restarts_from: Vec<u32>,
    finishes: usize,
    /// Stop once this generation is told of.
    stop_after: Option<u32>,
    /// Stop before breeding once this many generations were told of.
    stop_before: Option<usize>,
    /// Stop when the run would start again.
    stop_on_restart: bool,
}

impl Driver for Recording {
    type Output = (String, u64);
    type Error = RunError;
    fn before_generation(&mut self) -> Flow {
        if self.stop_before == Some(self.generations.len()) {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
    fn generation(&mut self, _: &State, stats: &GenerationStats) -> Result<Flow, RunError> {
        self.generations.push(stats.generation);
        Ok(if self.stop_after == Some(stats.generation) { Flow::Stop } else { Flow::Continue })
    }
    fn started_again(&mut self, withdrawals: u64, from: &State) -> Result<Flow, RunError> {
        self.restarts.push(withdrawals);
        self.restarts_from.push(from.generation);
        Ok(if self.stop_on_restart { Flow::Stop } else { Flow::Continue })
    }
    fn finish(&mut self, run: &Run<'_>, state: &State) -> Result<(String, u64), RunError> {
        self.finishes += 1;
        let (w, validation) = run.select_and_validate(state, 2, run.validation_seed())?;
        Ok((w.program.to_string(), validation.to_bits()))
    }
}

fn drive(at: Option<usize>, stop_after: Option<u32>) -> (Option<(String, u64)>, Recording) {
    drive_with(at, Recording { stop_after, ..Recording::default() })
}

/// Drives a run with `driver`, a withdrawal announced after batch `at`.
fn drive_with(at: Option<usize>, mut driver: Recording) -> (Option<(String, u64)>, Recording) {
    let (task, set, config) = fixture();
    let evaluator = WithdrawsAt { at: at.unwrap_or(usize::MAX), batches: 0.into() };
    let run = Run::new(&task, &set, &config, 42).evaluated_by(&evaluator);
    let out = run.drive(&mut run.initial(), &mut driver).unwrap();
    (out, driver)
}

#[test]
fn a_withdrawal_mid_run_starts_it_again_and_changes_nothing() {
    let (straight, told) = drive(None, None);
    assert_eq!((told.generations, told.restarts, told.finishes), ((0..6).collect(), vec![], 1));
    // The third batch is generation 2's: generations 0 and 1 were told of,
    // generation 2 is not (its costs may be withdrawn), then all again from 0.
    let (again, told) = drive(Some(3), None);
    assert_eq!(told.restarts, vec![1]);
    assert_eq!(told.generations, [0, 1].into_iter().chain(0..6).collect::<Vec<_>>());
    assert_eq!((told.finishes, &again), (1, &straight));
}

#[test]
fn a_withdrawal_during_the_finish_runs_the_finish_again() {
    let (straight, _) = drive(None, None);
    // Batch 7 is the selection of the finalists, after the 6 generations.
    let (again, told) = drive(Some(7), None);
    assert_eq!((told.restarts, told.finishes), (vec![1], 2));
    assert_eq!(told.generations, (0..6).chain(0..6).collect::<Vec<_>>());
    assert_eq!(again, straight);
}

#[test]
fn a_driver_that_stops_the_run_gets_no_finish() {
    let (out, told) = drive(None, Some(2));
    assert_eq!((out, told.generations, told.finishes), (None, vec![0, 1, 2], 0));
}

#[test]
fn a_driver_that_stops_before_a_generation_gets_no_more() {
    let (out, told) = drive_with(None, Recording { stop_before: Some(3), ..Recording::default() });
    assert_eq!((out, told.generations, told.finishes), (None, vec![0, 1, 2], 0));
}

#[test]
fn a_driver_that_stops_when_the_run_would_start_again_gets_no_finish() {
    // A withdrawal mid-run: generation 2's costs are not told of, nor any after.
    let (out, told) = drive_with(Some(3), Recording { stop_on_restart: true, ..Recording::default() });
    assert_eq!((out, told.generations, told.restarts, told.finishes), (None, vec![0, 1], vec![1], 0));
    // A withdrawal during the finish: the finish's output is not handed on.
    let (out, told) = drive_with(Some(7), Recording { stop_on_restart: true, ..Recording::default() });
    assert_eq!((out, told.restarts, told.finishes), (None, vec![1], 1));
}

#[test]
fn a_resumed_run_starts_again_from_its_checkpoint_not_from_generation_0() {
    let (straight, _) = drive(None, None);
    let (task, set, config) = fixture();
    // Two generations in an earlier process, checkpointed.
    let earlier = Run::new(&task, &set, &config, 42);
    let mut state = earlier.initial();
    earlier.step(&mut state).unwrap();
    earlier.step(&mut state).unwrap();
    let checkpoint = serde_json::to_string(&earlier.checkpoint(&state)).unwrap();
    // Resumed with an evaluator that withdraws after its second batch
    // (generation 3's): the run goes back to generation 2, where it resumed.
    let evaluator = WithdrawsAt { at: 2, batches: 0.into() };
    let run = Run::new(&task, &set, &config, 42).evaluated_by(&evaluator);
    let mut resumed = run.restore(&serde_json::from_str(&checkpoint).unwrap()).unwrap();
    let mut told = Recording::default();
    let out = run.drive(&mut resumed, &mut told).unwrap();
    assert_eq!((told.restarts, told.restarts_from), (vec![1], vec![2]));
    assert_eq!(told.generations, [2].into_iter().chain(2..6).collect::<Vec<_>>());
    assert_eq!(out, straight);
}
