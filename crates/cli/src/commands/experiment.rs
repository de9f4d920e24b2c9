//! `telecube experiment`: conditions x runs from an experiment file, all runs in
//! parallel, then a plot of the average best cost per generation for each
//! condition (with a 95% confidence band) and a summary table with Mann-Whitney
//! U tests between conditions on the winners' validation costs.
//!
//! Output, under `--out` (default `out/<experiment name>`):
//! `<condition>/run-NN/` (as `telecube evolve` writes), `curves.csv`,
//! `summary.md`, `summary.json`, `<name>.png`, `<name>.svg`.

use crate::runs::{gp_config, write_atomic, Outcome, RunSetup};
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use telecube_evolve::experiment::ExperimentSpec;
use telecube_evolve::stats::{ci95, mann_whitney, mean_sd};
use telecube_evolve::GenerationStats;
use telecube_render::plot::{line_plot, Series};
use telecube_world::seeds::mix;

#[derive(clap::Args)]
pub struct Args {
    /// Experiment YAML file (params/experiments/*.yaml).
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Output directory (default: out/<experiment name>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue runs that have checkpoints; start the others.
    #[arg(long)]
    resume: bool,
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
}

fn relative(base: &Path, p: &str) -> PathBuf {
    base.parent().unwrap_or(Path::new(".")).join(p)
}

pub fn run(a: Args) -> Result<ExitCode> {
    let text = crate::input::read_file(&a.file)?;
    let mut spec =
        ExperimentSpec::from_yaml(&text).map_err(anyhow::Error::msg).context(a.file.display().to_string())?;
    if let Some(r) = a.runs {
        spec.runs = r.max(1);
    }
    // Names become file names only through their slugs: `name: /elsewhere/x` stays under out/.
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from("out").join(ExperimentSpec::slug(&spec.name)));
    let mut gp = gp_config(spec.gp.as_ref().map(|g| relative(&a.file, g)).as_deref())?;
    if let Some(g) = a.generations.or(spec.generations) {
        gp.generations = g;
    }
    if let Some(p) = a.population {
        gp.population = p;
    }
    gp.validate()?;
    let farm = a.evaluators.farm()?;
    let evaluator = crate::evaluators::evaluator(&farm);
    // Load and check everything before starting any run.
    let mut setups = Vec::new();
    for (c, cond) in spec.conditions.iter().enumerate() {
        let task_file = relative(&a.file, cond.task.as_deref().unwrap_or(&spec.task));
        let set_file = relative(&a.file, &cond.primitives);
        let task = super::run::task(&task_file)?;
        let set = crate::input::primitive_set(Some(&set_file))?;
        for r in 0..spec.runs {
            setups.push((
                c,
                RunSetup {
                    dir: out.join(ExperimentSpec::slug(&cond.name)).join(format!("run-{r:02}")),
                    task: task.clone(),
                    set: set.clone(),
                    gp: gp.clone(),
                    seed: spec.run_seed(c, r),
                    task_file: task_file.display().to_string(),
                    primitives_file: set_file.display().to_string(),
                    evaluator: evaluator.clone(),
                },
            ));
        }
    }
    let total = setups.len() as u64 * gp.generations as u64;
    eprintln!(
        "experiment \"{}\": {} conditions x {} runs x {} generations (population {}), output in {}",
        spec.name,
        spec.conditions.len(),
        spec.runs,
        gp.generations,
        gp.population,
        out.display()
    );
    let bar = ProgressBar::new(total);
    if std::io::stderr().is_terminal() {
        bar.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} generations, eta {eta}  {msg}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
    } else {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let validation_seed = mix(spec.seed, 0x7661_6c69_6461_7465);
    let done = Mutex::new(0u64);
    let started = std::time::Instant::now();
    let finished: Vec<Finished> = setups
        .par_iter()
        .map(|(c, setup)| {
            let run = setup.run();
            let mut state = setup.start(a.resume)?;
            *done.lock().expect("counter") += state.generation as u64;
            bar.inc(state.generation as u64);
            while !run.finished(&state) {
                run.step(&mut state)?;
                setup.save(&state)?;
                bar.inc(1);
                let mut d = done.lock().expect("counter");
                *d += 1;
                if bar.is_hidden() && ((*d).is_multiple_of((total / 20).max(1)) || *d == total) {
                    eprintln!("{}/{} generations done ({:.0} s)", *d, total, started.elapsed().as_secs_f64());
                }
            }
            let outcome = setup.finish(&state, validation_seed)?;
            Ok(Finished { condition: *c, outcome, history: state.history })
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    crate::evaluators::report(&farm);
    report(&spec, &out, &finished, gp.generations, started.elapsed().as_secs_f64())?;
    Ok(ExitCode::SUCCESS)
}

/// Per condition: how the re-evaluated winners compare with the generations' bests.
#[derive(serde::Serialize)]
struct SelectionRow {
    condition: String,
    best_cost: f64,
    best_validation: f64,
    winner_selection: f64,
    winner_validation: f64,
    changed: usize,
    runs: usize,
}

fn report(
    spec: &ExperimentSpec,
    out: &Path,
    runs: &[Finished],
    generations: u32,
    seconds: f64,
) -> Result<()> {
    if runs.is_empty() {
        bail!("no run finished");
    }
    let mut series = Vec::new();
    let mut csv = String::from("condition,generation,mean_best,ci95,runs\n");
    let mut rows = Vec::new();
    let mut selection = Vec::new();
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
    write_atomic(&out.join("curves.csv"), &csv)?;
    let title =
        format!("{}: mean best cost per generation ({} runs per condition, 95% CI)", spec.name, spec.runs);
    for ext in ["png", "svg"] {
        let file = format!("{}.{ext}", ExperimentSpec::slug(&spec.name));
        line_plot(&out.join(file), &title, "generation", "best cost", &series)?;
    }
    let mut md = format!(
        "# {}\n\n{}\n\n{} conditions x {} runs x {generations} generations in {:.0} s.\n\n",
        spec.name,
        spec.description,
        spec.conditions.len(),
        spec.runs,
        seconds
    );
    md.push_str("| condition | final best (mean ± sd) | winners on validation trials (mean ± sd) | best winner |\n|---|---|---|---|\n");
    let mut json_rows = Vec::new();
    for (name, finals, validations) in &rows {
        let (fm, fsd) = mean_sd(finals);
        let (vm, vsd) = mean_sd(validations);
        let best = validations.iter().cloned().fold(f64::INFINITY, f64::min);
        md.push_str(&format!("| {name} | {fm:.2} ± {fsd:.2} | {vm:.2} ± {vsd:.2} | {best:.2} |\n"));
        json_rows.push(serde_json::json!({"condition": name, "final_best_mean": fm, "final_best_sd": fsd,
            "validation_mean": vm, "validation_sd": vsd, "validation_best": best, "validations": validations, "finals": finals}));
    }
    md.push_str("\nMann-Whitney U (two-sided, normal approximation) on the winners' validation costs:\n\n| A | B | U | z | p |\n|---|---|---|---|---|\n");
    let mut tests = Vec::new();
    for i in 0..rows.len() {
        for j in i + 1..rows.len() {
            let t = mann_whitney(&rows[i].2, &rows[j].2);
            md.push_str(&format!(
                "| {} | {} | {:.1} | {:.2} | {:.4} |\n",
                rows[i].0, rows[j].0, t.u, t.z, t.p
            ));
            tests.push(serde_json::json!({"a": rows[i].0, "b": rows[j].0, "u": t.u, "z": t.z, "p": t.p}));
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
    write_atomic(&out.join("summary.md"), &md)?;
    let summary = serde_json::json!({"name": spec.name, "seconds": seconds, "conditions": json_rows,
        "tests": tests, "selection": selection});
    write_atomic(&out.join("summary.json"), &serde_json::to_string_pretty(&summary)?)?;
    println!("{md}");
    println!("wrote {}", out.display());
    Ok(())
}
