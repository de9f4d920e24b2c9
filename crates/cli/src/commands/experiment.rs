//! `telecube experiment`: conditions x runs from an experiment file, all runs in
//! parallel, then a plot of the average best cost per generation for each
//! condition (with a 95% confidence band) and a summary table with Mann-Whitney
//! U tests between conditions on the winners' validation costs.
//!
//! Output, under `--out` (default `out/<experiment name>`):
//! `<condition>/run-NN/` (as `telecube evolve` writes), `curves.csv`,
//! `summary.md`, `summary.json`, `<name>.png`, `<name>.svg`.
//!
//! On a cluster: `--shard K/N` runs shard K of N (the (condition, run) pairs
//! whose index is K modulo N, `telecube_evolve::experiment::Shard`) into its
//! own folder (default `out/<name>/shard-K-of-N`), with `shard.json` saying
//! what it is; `telecube experiment merge SHARD...` checks that the shards are
//! of one experiment, each present once and finished, and writes the same
//! summary, curves and plots as the unsharded run.

use crate::outputs::write_in_run;
use crate::runs::{gp_config, Outcome, RunSetup};
use anyhow::{bail, ensure, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;
use telecube_evolve::claims::{decide, Verdict, WinnerMeasures};
use telecube_evolve::experiment::{ExperimentSpec, Shard};
use telecube_evolve::stats::{ci95, mann_whitney, mean_sd};
use telecube_evolve::{GenerationStats, GpConfig};
use telecube_render::plot::{line_plot, Series};

mod promote;

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    merge: Option<Merge>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(clap::Subcommand)]
enum Merge {
    /// Build the summary, curves, plots and tests of an experiment from its shards' folders.
    Merge(MergeArgs),
}

#[derive(clap::Args)]
struct MergeArgs {
    /// The shards' output folders (each holds a shard.json), every shard once.
    #[arg(value_name = "SHARD", required = true)]
    shards: Vec<PathBuf>,
    /// Output directory of the merged summary (default: out/<experiment name>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Experiment YAML file (params/experiments/*.yaml).
    #[arg(value_name = "FILE", required = true)]
    file: Option<PathBuf>,
    /// Output directory (default: out/<experiment name>, or out/<name>/shard-K-of-N with --shard).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue runs that have checkpoints; start the others.
    #[arg(long)]
    resume: bool,
    /// Run shard K of N only (K from 0): the pairs (condition, run) whose index is K modulo N.
    /// `telecube experiment merge` joins the shards' folders.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// Override the runs per condition (for a quick look).
    #[arg(long)]
    runs: Option<u32>,
    /// Override the generations.
    #[arg(long)]
    generations: Option<u32>,
    /// Override the population.
    #[arg(long)]
    population: Option<usize>,
    #[command(flatten)]
    evaluators: crate::evaluators::EvaluatorArgs,
}

/// One finished run of one condition.
struct Finished {
    condition: usize,
    outcome: Outcome,
    history: Vec<GenerationStats>,
    /// Whether the winner moves some module at least one cell net in a validation trial.
    moving: bool,
}

/// What a shard's folder holds, as `shard.json`: the experiment it is a share
/// of (its fingerprint covers everything the results depend on), which share,
/// and whether it finished.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct ShardManifest {
    format: u32,
    /// The experiment as run (overrides of runs applied).
    experiment: ExperimentSpec,
    generations: u32,
    population: usize,
    /// SHA-256 over the experiment, the GP settings, and each condition's task and primitive set.
    fingerprint: String,
    shard: Shard,
    pairs: Vec<(usize, u32)>,
    finished: bool,
    /// Wall-clock seconds of the shard's last (possibly resumed) process.
    #[serde(with = "telecube_evolve::stats::any_f64")]
    seconds: f64,
}

const SHARD_FORMAT: u32 = 1;
const MANIFEST: &str = "shard.json";

fn relative(base: &Path, p: &str) -> PathBuf {
    base.parent().unwrap_or(Path::new(".")).join(p)
}

pub fn run(a: Args) -> Result<ExitCode> {
    match a.merge {
        Some(Merge::Merge(m)) => merge(m),
        None => run_experiment(a.run),
    }
}

/// The run directory of pair (c, r) under an experiment's (or shard's) folder.
fn run_dir(out: &Path, spec: &ExperimentSpec, c: usize, r: u32) -> PathBuf {
    out.join(ExperimentSpec::slug(&spec.conditions[c].name)).join(format!("run-{r:02}"))
}

fn run_experiment(a: RunArgs) -> Result<ExitCode> {
    let file = a.file.expect("clap requires FILE without a subcommand");
    let text = crate::input::read_file(&file)?;
    let mut spec =
        ExperimentSpec::from_yaml(&text).map_err(anyhow::Error::msg).context(file.display().to_string())?;
    if let Some(r) = a.runs {
        let most = telecube_evolve::experiment::MAX_RUNS;
        ensure!((1..=most).contains(&r), "--runs must be 1 to {most}, got {r}");
        spec.runs = r;
    }
    // The experiment's GP settings, then each condition's (its own file, or the experiment's).
    let settings = |path: Option<&String>| -> Result<GpConfig> {
        let mut gp = gp_config(path.map(|g| relative(&file, g)).as_deref())?;
        if let Some(g) = a.generations.or(spec.generations) {
            gp.generations = g;
        }
        if let Some(p) = a.population {
            gp.population = p;
        }
        gp.validate()?;
        Ok(gp)
    };
    let gp = settings(spec.gp.as_ref())?;
    let gps: Vec<GpConfig> = spec
        .conditions
        .iter()
        .map(|c| match &c.gp {
            None => Ok(gp.clone()),
            Some(g) => settings(Some(g)).with_context(|| format!("condition \"{}\"", c.name)),
        })
        .collect::<Result<_>>()?;
    let promotes = spec.conditions.iter().any(|c| c.promote.is_some());
    ensure!(
        !(promotes && a.shard.is_some()),
        "experiment \"{}\" promotes primitives from one condition's winners to another's: its conditions run in stages, which --shard cannot split (run it whole)",
        spec.name
    );
    // Names become file names only through their slugs: `name: /elsewhere/x` stays under out/.
    let home = PathBuf::from("out").join(ExperimentSpec::slug(&spec.name));
    let out = a.out.clone().unwrap_or_else(|| match a.shard {
        Some(s) => home.join(s.folder()),
        None => home.clone(),
    });
    // One run of the command writes a folder at a time: a second is refused by name.
    let _lock = crate::outputs::lock_folder(&out)?;
    crate::outputs::refuse_other_kind(&out, crate::outputs::FolderKind::Experiment)?;
    // Load and check everything before starting any run.
    let mut tasks = Vec::new();
    let mut sets = Vec::new();
    let mut files = Vec::new();
    for cond in &spec.conditions {
        let task_file = relative(&file, cond.task.as_deref().unwrap_or(&spec.task));
        let set_file = relative(&file, &cond.primitives);
        tasks.push(super::run::task(&task_file)?);
        sets.push(crate::input::primitive_set(Some(&set_file))?);
        files.push((task_file.display().to_string(), set_file.display().to_string()));
    }
    let pairs = match a.shard {
        Some(s) => s.pairs(&spec),
        None => spec.pairs(),
    };
    let mut manifest = a.shard.map(|shard| ShardManifest {
        format: SHARD_FORMAT,
        experiment: spec.clone(),
        generations: gp.generations,
        population: gp.population,
        fingerprint: fingerprint(&spec, &gps, &tasks, &sets),
        shard,
        pairs: pairs.clone(),
        finished: false,
        seconds: 0.0,
    });
    if let Some(m) = &manifest {
        claim_shard_folder(&out, m, a.resume)?;
    }
    let farm = a.evaluators.farm()?;
    let evaluator = crate::evaluators::evaluator(&farm);
    let share = a.shard.map(|s| format!(", shard {s}: {} of its {} runs", pairs.len(), spec.pairs().len()));
    let own_gp =
        if gps.iter().any(|g| g != &gp) { ", some conditions with GP settings of their own" } else { "" };
    eprintln!(
        "experiment \"{}\": {} conditions x {} runs x {} generations (population {}){own_gp}{}, output in {}",
        spec.name,
        spec.conditions.len(),
        spec.runs,
        gp.generations,
        gp.population,
        share.unwrap_or_default(),
        out.display()
    );
    let total_generations: u64 = pairs.iter().map(|&(c, _)| gps[c].generations as u64).sum();
    let progress = Progress::new(pairs.len() as u64, total_generations);
    let validation_seed = spec.validation_seed();
    let started = Instant::now();
    let ticks_before = telecube_evolve::evaluate::ticks_here();
    let waves = spec.waves().expect("checked when the file was read");
    let mut finished: Vec<Finished> = Vec::new();
    for wave in &waves {
        // Conditions that promote take their set from an earlier wave's winners.
        for &c in wave {
            if let Some(promote) = &spec.conditions[c].promote {
                let (set, path) = promote::promote(&spec, c, promote, &out, &finished, &tasks, &sets, &gps)?;
                sets[c] = set;
                files[c].1 = path.display().to_string();
            }
        }
        let setups: Vec<(usize, RunSetup)> = pairs
            .iter()
            .filter(|(c, _)| wave.contains(c))
            .map(|&(c, r)| {
                let setup = RunSetup {
                    dir: run_dir(&out, &spec, c, r),
                    task: tasks[c].clone(),
                    set: sets[c].clone(),
                    gp: gps[c].clone(),
                    seed: spec.run_seed(c, r),
                    task_file: files[c].0.clone(),
                    primitives_file: files[c].1.clone(),
                    evaluator: evaluator.clone(),
                };
                (c, setup)
            })
            .collect();
        let done: Vec<Finished> = setups
            .par_iter()
            .map(|(c, setup)| {
                let mut state = setup.start(a.resume)?;
                progress.resumed(state.generation as u64);
                // A run that starts again (withdrawn costs) is told of its
                // generations again: only those past the furthest count.
                let mut furthest = state.generation;
                let outcome = setup.run_to_end(&mut state, validation_seed, |state, _| {
                    if state.generation > furthest {
                        furthest = state.generation;
                        progress.generation();
                    }
                })?;
                let moving = winner_moves(&setup.task, &setup.set, &setup.gp, &outcome, validation_seed)?;
                progress.run_done();
                Ok(Finished { condition: *c, outcome, history: state.history, moving })
            })
            .collect::<Result<_>>()?;
        finished.extend(done);
    }
    // Condition-major, as the report and a merge of shards hold them.
    finished.sort_by_key(|f| f.condition);
    progress.finish();
    let seconds = started.elapsed().as_secs_f64();
    crate::evaluators::report(&farm, &out)?;
    let throughput = Throughput::of(&finished, &gps, seconds, ticks_before);
    eprintln!("{}", throughput.line());
    match &mut manifest {
        Some(m) => {
            m.finished = true;
            m.seconds = seconds;
            write_in_run(&out.join(MANIFEST), &telecube_files::to_json(m, MANIFEST)?)?;
            let shards = match a.out {
                None => format!("{}/shard-*-of-{}", home.display(), m.shard.count),
                Some(_) => "SHARD_FOLDER...".into(),
            };
            eprintln!(
                "shard {} done: {} runs in {}; when all {} are, `telecube experiment merge {shards}`",
                m.shard,
                finished.len(),
                out.display(),
                m.shard.count
            );
        }
        None => {
            let generations = gps.iter().map(|g| g.generations).max().unwrap_or(0);
            report(&spec, &out, &finished, generations, seconds, Some(&throughput))?
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Whether a run's winner moves some module at least one cell net in any of
/// the experiment's validation trials (from the run, not from the text).
fn winner_moves(
    task: &telecube_world::TaskSpec,
    set: &telecube_program::PrimitiveSet,
    gp: &GpConfig,
    outcome: &Outcome,
    validation_seed: u64,
) -> Result<bool> {
    Ok(telecube_evolve::analysis::moves_a_module(
        &outcome.winner(set)?,
        task,
        validation_seed,
        gp.validation_trials,
        gp.budget,
    )?)
}

/// SHA-256 (hex) over everything an experiment's results depend on.
fn fingerprint(
    spec: &ExperimentSpec,
    gps: &[GpConfig],
    tasks: &[telecube_world::TaskSpec],
    sets: &[telecube_program::PrimitiveSet],
) -> String {
    use sha2::Digest as _;
    let sets: Vec<_> = sets.iter().map(|s| s.to_file()).collect();
    // One GP settings entry when the conditions share them (as fingerprints before per-condition settings).
    let gp = match gps.iter().all(|g| g == &gps[0]) {
        true => serde_json::to_value(&gps[0]).unwrap_or_default(),
        false => serde_json::to_value(gps).unwrap_or_default(),
    };
    let canonical = serde_json::json!({ "experiment": spec, "gp": gp, "tasks": tasks, "sets": sets });
    let hash = sha2::Sha256::digest(canonical.to_string().as_bytes());
    hash.iter().map(|b| format!("{b:02x}")).collect()
}

/// Writes a shard's manifest before its first run, after checking that the
/// folder holds no other shard or experiment (a resumed shard finds its own).
fn claim_shard_folder(out: &Path, m: &ShardManifest, resume: bool) -> Result<()> {
    let path = out.join(MANIFEST);
    if path.exists() {
        let theirs = read_manifest(out)?;
        ensure!(
            theirs.fingerprint == m.fingerprint && theirs.shard == m.shard,
            "{} holds shard {} of experiment \"{}\" (fingerprint {}), not shard {} of this one ({}): choose another --out",
            out.display(),
            theirs.shard,
            theirs.experiment.name,
            &theirs.fingerprint[..12],
            m.shard,
            &m.fingerprint[..12]
        );
        ensure!(resume, "{} already holds shard {}: pass --resume to continue it", out.display(), m.shard);
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_in_run(&path, &telecube_files::to_json(m, MANIFEST)?)
}

fn read_manifest(dir: &Path) -> Result<ShardManifest> {
    let path = dir.join(MANIFEST);
    let text = crate::input::read_file(&path)
        .with_context(|| format!("{} is not a shard's folder (no readable {MANIFEST})", dir.display()))?;
    let m: ShardManifest =
        serde_json::from_str(&text).with_context(|| format!("{} is not a shard manifest", path.display()))?;
    ensure!(m.format == SHARD_FORMAT, "{}: format {} (expected {SHARD_FORMAT})", path.display(), m.format);
    Ok(m)
}

/// `telecube experiment merge`: the shards' runs read back, then the report
/// the unsharded experiment writes.
fn merge(a: MergeArgs) -> Result<ExitCode> {
    let manifests: Vec<ShardManifest> = a.shards.iter().map(|d| read_manifest(d)).collect::<Result<_>>()?;
    let first = &manifests[0];
    for (m, dir) in manifests.iter().zip(&a.shards) {
        ensure!(
            m.fingerprint == first.fingerprint,
            "{} is shard {} of experiment \"{}\" (fingerprint {}), {} one of \"{}\" ({}): shards of different experiments or settings",
            dir.display(),
            m.shard,
            m.experiment.name,
            &m.fingerprint[..12],
            a.shards[0].display(),
            first.experiment.name,
            &first.fingerprint[..12]
        );
        ensure!(
            m.shard.count == first.shard.count,
            "{} is shard {}, {} is shard {}: shards of different splits",
            dir.display(),
            m.shard,
            a.shards[0].display(),
            first.shard
        );
    }
    // Every shard's experiment as the first's: the fingerprint is made again from it below.
    let experiment = serde_json::to_string(&first.experiment)?;
    for (m, dir) in manifests.iter().zip(&a.shards) {
        ensure!(
            serde_json::to_string(&m.experiment)? == experiment,
            "{}: its shard.json holds another experiment than {}'s under the same fingerprint: a shard was edited",
            dir.display(),
            a.shards[0].display()
        );
    }
    let count = first.shard.count;
    let mut by_index: Vec<Option<&Path>> = vec![None; count as usize];
    for (m, dir) in manifests.iter().zip(&a.shards) {
        if let Some(other) = by_index[m.shard.index as usize] {
            bail!("shard {} is given twice: {} and {}", m.shard, other.display(), dir.display());
        }
        by_index[m.shard.index as usize] = Some(dir);
    }
    let missing: Vec<String> = (0..count)
        .filter(|&k| by_index[k as usize].is_none())
        .map(|index| Shard { index, count }.to_string())
        .collect();
    ensure!(
        missing.is_empty(),
        "shard {} missing (each of the {count} shards must be given once)",
        missing.join(", ")
    );
    for (m, dir) in manifests.iter().zip(&a.shards) {
        ensure!(
            m.finished,
            "shard {} in {} has not finished: run it again with --resume (`telecube experiment FILE --shard {} --out {} --resume`)",
            m.shard,
            dir.display(),
            m.shard,
            dir.display()
        );
        ensure!(
            m.pairs == m.shard.pairs(&m.experiment),
            "{}: its runs are not those of shard {}",
            dir.display(),
            m.shard
        );
    }
    let spec = &first.experiment;
    let validation_seed = spec.validation_seed();
    // Read back in the order the unsharded run holds them: condition-major.
    let mut runs: Vec<(usize, u32, Finished)> = Vec::new();
    // What each condition ran on, as its runs recorded it (run.json).
    let mut setups: Vec<Option<(String, crate::runs::RunInfo)>> = vec![None; spec.conditions.len()];
    for (m, dir) in manifests.iter().zip(&a.shards) {
        for &(c, r) in &m.pairs {
            let run = run_dir(dir, spec, c, r);
            let (finished, info) = load_finished(&run, c, validation_seed)?;
            ensure!(
                info.seed == spec.run_seed(c, r),
                "{}: run.json says seed {}, the experiment gives this run seed {}",
                run.display(),
                info.seed,
                spec.run_seed(c, r)
            );
            let what = serde_json::json!({"task": info.task, "gp": info.gp, "primitives": info.primitives})
                .to_string();
            match &setups[c] {
                Some((seen, _)) => ensure!(
                    *seen == what,
                    "{}: its task, primitive set or GP settings differ from the other runs of condition \"{}\"",
                    run.display(),
                    spec.conditions[c].name
                ),
                None => setups[c] = Some((what, info)),
            }
            runs.push((c, r, finished));
        }
    }
    // The fingerprint made again from what the runs hold: a shard.json whose
    // experiment was edited, or runs of other settings, do not merge.
    let mut tasks = Vec::new();
    let (mut sets, mut gps) = (Vec::new(), Vec::new());
    for (c, setup) in setups.into_iter().enumerate() {
        let (_, info) = setup
            .with_context(|| format!("no run of condition \"{}\" in any shard", spec.conditions[c].name))?;
        tasks.push(info.task);
        sets.push(telecube_program::PrimitiveSet::from_file(info.primitives)?);
        gps.push(info.gp);
    }
    let made = fingerprint(spec, &gps, &tasks, &sets);
    ensure!(
        made == first.fingerprint,
        "the shards say fingerprint {}, but what they hold (shard.json's experiment, each run's run.json) gives {}: a shard was edited or holds runs of other settings",
        &first.fingerprint[..12],
        &made[..12]
    );
    runs.sort_by_key(|(c, r, _)| (*c, *r));
    let finished: Vec<Finished> = runs.into_iter().map(|(_, _, f)| f).collect();
    let seconds = manifests.iter().map(|m| m.seconds).sum::<f64>();
    let out = a.out.unwrap_or_else(|| PathBuf::from("out").join(ExperimentSpec::slug(&spec.name)));
    let _lock = crate::outputs::lock_folder(&out)?;
    eprintln!(
        "experiment \"{}\": {count} shards, {} runs, {:.0} s of shard processes in all",
        spec.name,
        finished.len(),
        seconds
    );
    report(spec, &out, &finished, first.generations, seconds, None)?;
    Ok(ExitCode::SUCCESS)
}

/// A finished run as its folder holds it: outcome.json, stats.jsonl, and
/// run.json for what its winner does on the validation trials. The winner's
/// validation cost is evaluated again: an outcome.json whose winner or cost
/// was edited is refused.
fn load_finished(
    dir: &Path,
    condition: usize,
    validation_seed: u64,
) -> Result<(Finished, crate::runs::RunInfo)> {
    let read = |name: &str| {
        crate::input::read_file(&dir.join(name))
            .with_context(|| format!("{}: the run has not finished (no readable {name})", dir.display()))
    };
    let outcome: Outcome = serde_json::from_str(&read("outcome.json")?)
        .with_context(|| format!("{}/outcome.json", dir.display()))?;
    let history = read("stats.jsonl")?
        .lines()
        .map(|l| serde_json::from_str(l).with_context(|| format!("{}/stats.jsonl", dir.display())))
        .collect::<Result<Vec<GenerationStats>>>()?;
    ensure!(
        history.len() == outcome.generations as usize,
        "{}: {} generations of statistics, the outcome says {}",
        dir.display(),
        history.len(),
        outcome.generations
    );
    let info: crate::runs::RunInfo =
        serde_json::from_str(&read("run.json")?).with_context(|| format!("{}/run.json", dir.display()))?;
    let set = telecube_program::PrimitiveSet::from_file(info.primitives.clone())
        .with_context(|| format!("{}/run.json", dir.display()))?;
    let winner = outcome.winner(&set)?;
    let (trials, budget) = (info.gp.validation_trials, info.gp.budget);
    let moving =
        telecube_evolve::analysis::moves_a_module(&winner, &info.task, validation_seed, trials, budget)?;
    let run = telecube_evolve::Run::new(&info.task, &set, &info.gp, info.seed);
    let validation = run.validate(&winner, trials, validation_seed)?;
    ensure!(
        validation.to_bits() == outcome.validation.to_bits(),
        "{}/outcome.json says its winner costs {} on the validation trials, and it evaluates to {validation}: the file was edited or is another run's",
        dir.display(),
        outcome.validation
    );
    Ok((Finished { condition, outcome, history, moving }, info))
}

/// The progress of every run of an experiment: generations done of all, runs
/// done, and the time left; a bar on a terminal, a line each 5% elsewhere.
struct Progress {
    bar: ProgressBar,
    runs: u64,
    runs_done: AtomicU64,
    total: u64,
    done: AtomicU64,
    started: Instant,
}

impl Progress {
    /// `total`: the generations of all the runs together.
    fn new(runs: u64, total: u64) -> Progress {
        let bar = ProgressBar::new(total);
        if std::io::stderr().is_terminal() {
            bar.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:30}] {pos}/{len} generations, {msg}, eta {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
        } else {
            bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        }
        bar.set_message(format!("runs 0/{runs} done"));
        Progress {
            bar,
            runs,
            runs_done: AtomicU64::new(0),
            total,
            done: AtomicU64::new(0),
            started: Instant::now(),
        }
    }

    /// Generations a resumed run had done before.
    fn resumed(&self, generations: u64) {
        self.done.fetch_add(generations, Ordering::Relaxed);
        self.bar.inc(generations);
    }

    fn generation(&self) {
        self.bar.inc(1);
        let d = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if self.bar.is_hidden() && (d.is_multiple_of((self.total / 20).max(1)) || d == self.total) {
            let elapsed = self.started.elapsed().as_secs_f64();
            let eta = elapsed / d as f64 * (self.total - d) as f64;
            eprintln!(
                "{d}/{} generations, runs {}/{} done ({elapsed:.0} s, eta {eta:.0} s)",
                self.total,
                self.runs_done.load(Ordering::Relaxed),
                self.runs
            );
        }
    }

    fn run_done(&self) {
        let r = self.runs_done.fetch_add(1, Ordering::Relaxed) + 1;
        self.bar.set_message(format!("runs {r}/{} done", self.runs));
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// What an experiment's generations cost: evaluations (distinct programs),
/// cache hits (programs equal to another of their generation), module-ticks
/// of their trials, and the share of those ticks simulated on this host
/// (worlds that come to rest stop early). Winner selection and validation are
/// not counted.
#[derive(Clone, Debug, Serialize)]
struct Throughput {
    #[serde(with = "telecube_evolve::stats::any_f64")]
    seconds: f64,
    evaluations: u64,
    cache_hits: u64,
    #[serde(with = "telecube_evolve::stats::any_f64")]
    evaluations_per_second: f64,
    #[serde(with = "telecube_evolve::stats::any_f64")]
    module_ticks_per_second: f64,
    /// Ticks simulated on this host / ticks of the trials it evaluated (none
    /// when every evaluation was elsewhere).
    simulated: Option<f64>,
}

impl Throughput {
    fn of(runs: &[Finished], gps: &[GpConfig], seconds: f64, ticks_before: (u64, u64)) -> Throughput {
        let generations =
            runs.iter().flat_map(|r| r.history.iter().map(|s| (gps[r.condition].population, s)));
        let (mut evaluations, mut cache_hits, mut module_ticks) = (0u64, 0u64, 0.0f64);
        for (population, s) in generations {
            cache_hits += s.cache_hits;
            evaluations += (population as u64).saturating_sub(s.cache_hits);
            module_ticks += s.module_ticks_per_second * s.seconds;
        }
        let (simulated, nominal) = telecube_evolve::evaluate::ticks_here();
        let (simulated, nominal) = (simulated - ticks_before.0, nominal - ticks_before.1);
        let per_second = |x: f64| x / seconds.max(1e-9);
        Throughput {
            seconds,
            evaluations,
            cache_hits,
            evaluations_per_second: per_second(evaluations as f64),
            module_ticks_per_second: per_second(module_ticks),
            simulated: (nominal > 0).then(|| simulated as f64 / nominal as f64),
        }
    }

    fn line(&self) -> String {
        let simulated = match self.simulated {
            Some(share) => format!("{:.0}% simulated here: worlds at rest stop early", 100.0 * share),
            None => "none evaluated here".into(),
        };
        format!(
            "throughput: {} evaluations in {:.0} s, {:.0} evaluations/s, {:.2}M module-ticks/s of trials ({simulated}), {} cache hits ({:.1}%)",
            self.evaluations,
            self.seconds,
            self.evaluations_per_second,
            self.module_ticks_per_second / 1e6,
            self.cache_hits,
            100.0 * self.cache_hits as f64 / (self.evaluations + self.cache_hits).max(1) as f64
        )
    }
}

/// Per condition: how the re-evaluated winners compare with the generations' bests.
#[derive(serde::Serialize)]
struct SelectionRow {
    condition: String,
    #[serde(with = "telecube_evolve::stats::any_f64")]
    best_cost: f64,
    #[serde(with = "telecube_evolve::stats::any_f64")]
    best_validation: f64,
    #[serde(with = "telecube_evolve::stats::any_f64")]
    winner_selection: f64,
    #[serde(with = "telecube_evolve::stats::any_f64")]
    winner_validation: f64,
    changed: usize,
    runs: usize,
}

/// The experiment's curves, plots, summary.md and summary.json from its
/// finished runs (`seconds` and `throughput` are its only wall-clock parts).
fn report(
    spec: &ExperimentSpec,
    out: &Path,
    runs: &[Finished],
    generations: u32,
    seconds: f64,
    throughput: Option<&Throughput>,
) -> Result<()> {
    if runs.is_empty() {
        bail!("no run finished");
    }
    let mut series = Vec::new();
    let mut csv = String::from("condition,generation,mean_best,ci95,runs\n");
    let mut rows = Vec::new();
    let mut selection = Vec::new();
    let mut measures: Vec<WinnerMeasures> = Vec::new();
    for (c, cond) in spec.conditions.iter().enumerate() {
        let mine: Vec<&Finished> = runs.iter().filter(|r| r.condition == c).collect();
        let mut points = Vec::new();
        for g in 0..generations as usize {
            let bests: Vec<f64> = mine.iter().filter_map(|r| r.history.get(g).map(|s| s.best)).collect();
            if bests.is_empty() {
                continue;
            }
            let (m, _) = mean_sd(&bests);
            let ci = ci95(&bests);
            points.push((g as f64, m, ci));
            csv.push_str(&format!("{},{g},{m},{ci},{}\n", cond.name, bests.len()));
        }
        series.push(Series { name: cond.name.clone(), points });
        let finals: Vec<f64> = mine.iter().filter_map(|r| r.history.last().map(|s| s.best)).collect();
        let validations: Vec<f64> = mine.iter().map(|r| r.outcome.validation).collect();
        measures.push(WinnerMeasures {
            validations: validations.clone(),
            moving: mine.iter().map(|r| r.moving).collect(),
        });
        rows.push((cond.name.clone(), finals, validations));
        let o: Vec<&Outcome> = mine.iter().map(|r| &r.outcome).collect();
        let avg = |f: fn(&Outcome) -> f64| o.iter().map(|x| f(x)).sum::<f64>() / o.len().max(1) as f64;
        selection.push(SelectionRow {
            condition: cond.name.clone(),
            best_cost: avg(|x| x.generation_best_cost),
            best_validation: avg(|x| x.generation_best_validation),
            winner_selection: avg(|x| x.selection),
            winner_validation: avg(|x| x.validation),
            changed: o.iter().filter(|x| x.program != x.generation_best).count(),
            runs: o.len(),
        });
    }
    write_in_run(&out.join("curves.csv"), &csv)?;
    let title =
        format!("{}: mean best cost per generation ({} runs per condition, 95% CI)", spec.name, spec.runs);
    for ext in ["png", "svg"] {
        let file = format!("{}.{ext}", ExperimentSpec::slug(&spec.name));
        crate::outputs::picture(&out.join(file), true, |p| {
            Ok(line_plot(p, &title, "generation", "best cost", &series)?)
        })?;
    }
    let mut md = format!(
        "# {}\n\n{}\n\n{} conditions x {} runs x {generations} generations in {:.0} s.\n\n",
        spec.name,
        spec.description,
        spec.conditions.len(),
        spec.runs,
        seconds
    );
    md.push_str("| condition | final best (mean ± sd) | winners on validation trials (mean ± sd) | best winner | perfect winners | winners moving a module |\n|---|---|---|---|---|---|\n");
    let mut json_rows = Vec::new();
    for ((name, finals, validations), m) in rows.iter().zip(&measures) {
        let (fm, fsd) = mean_sd(finals);
        let (vm, vsd) = mean_sd(validations);
        let best = validations.iter().cloned().fold(f64::INFINITY, f64::min);
        let n = validations.len();
        let (perfect, moving) = (m.perfect(), m.moving());
        md.push_str(&format!(
            "| {name} | {fm:.2} ± {fsd:.2} | {vm:.2} ± {vsd:.2} | {best:.2} | {perfect} of {n} | {moving} of {n} |\n"
        ));
        // JSON has no NaN or infinity: such costs are written as text that reads back.
        let n = telecube_files::json_number;
        let all = |xs: &[f64]| xs.iter().map(|&x| n(x)).collect::<Vec<_>>();
        json_rows.push(
            serde_json::json!({"condition": name, "final_best_mean": n(fm), "final_best_sd": n(fsd),
            "validation_mean": n(vm), "validation_sd": n(vsd), "validation_best": n(best),
            "validations": all(validations), "finals": all(finals), "perfect": perfect, "moving": moving}),
        );
    }
    md.push_str("\nMann-Whitney U (two-sided, normal approximation) on the winners' validation costs:\n\n| A | B | U | z | p |\n|---|---|---|---|---|\n");
    let mut tests = Vec::new();
    for i in 0..rows.len() {
        for j in i + 1..rows.len() {
            // Costs of different tasks are not comparable.
            if spec.task_of(i) != spec.task_of(j) {
                continue;
            }
            let t = mann_whitney(&rows[i].2, &rows[j].2);
            md.push_str(&format!(
                "| {} | {} | {:.1} | {:.2} | {:.4} |\n",
                rows[i].0, rows[j].0, t.u, t.z, t.p
            ));
            let n = telecube_files::json_number;
            tests.push(
                serde_json::json!({"a": rows[i].0, "b": rows[j].0, "u": n(t.u), "z": n(t.z), "p": n(t.p)}),
            );
        }
    }
    md.push_str(
        "\nWinners re-evaluated (the last generation's best few on fresh selection trials) against \
         the generation's best, means over runs: the cost each reported, its validation cost, the gap:\n\n\
         | condition | generation's best: reported | validation | gap | winner: selection | validation | gap | runs where they differ |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for r in &selection {
        md.push_str(&format!(
            "| {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {}/{} |\n",
            r.condition,
            r.best_cost,
            r.best_validation,
            r.best_validation - r.best_cost,
            r.winner_selection,
            r.winner_validation,
            r.winner_validation - r.winner_selection,
            r.changed,
            r.runs
        ));
    }
    md.push_str(&format!(
        "\nPlot: {}.png (and .svg); per-generation means: curves.csv.\n",
        ExperimentSpec::slug(&spec.name)
    ));
    let index = |name: &str| spec.conditions.iter().position(|c| c.name == name).expect("checked on reading");
    let verdicts: Vec<Verdict> = spec
        .claims
        .iter()
        .map(|claim| {
            decide(claim, &measures[index(claim.subject())], claim.other().map(|o| &measures[index(o)]))
        })
        .collect();
    if !verdicts.is_empty() {
        md.push_str(
            "\n## Claims\n\n| claim | the paper says | result | p | verdict |\n|---|---|---|---|---|\n",
        );
        for v in &verdicts {
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} |\n",
                v.claim,
                v.says,
                v.figures(),
                if v.p.is_nan() { "(a count)".to_string() } else { format!("{:.4}", v.p) },
                v.verdict()
            ));
        }
    }
    write_in_run(&out.join("summary.md"), &md)?;
    let mut summary = serde_json::json!({"name": spec.name, "seconds": seconds, "conditions": json_rows,
        "tests": tests, "selection": selection});
    if !verdicts.is_empty() {
        summary["claims"] = serde_json::to_value(&verdicts)?;
    }
    if let Some(t) = throughput {
        summary["throughput"] = serde_json::to_value(t)?;
    }
    write_in_run(&out.join("summary.json"), &serde_json::to_string_pretty(&summary)?)?;
    println!("{md}");
    println!("wrote {}", out.display());
    for v in &verdicts {
        println!("{}", v.line());
    }
    Ok(())
}
