//! The paper's programs and our reference controllers do what they are for, on
//! the tasks as they are (params/tasks), against doing nothing.
//!
//! - The paper's section 5.4 filter (`paper-filter.sexp`), "a relatively efficient
//!   filtering program", costs at most 0.8 of doing nothing over 200 trials and
//!   passes accepted objects in at least 80% of accept trials. It only does so
//!   when direction 0 is up (the contract's table); with the old table (0:+Y) it
//!   scored worse than doing nothing.
//! - Every reference controller costs at most 0.5 of doing nothing over 40 trials.
//! - The baselines of the tunnel's other two conditions beat doing nothing.

use telecube_program::{parse_any, Interpreter, Program, DEFAULT_BUDGET};
use telecube_world::{Goal, TaskSpec};

fn read(rel: &str) -> String {
    let path = format!("{}/../../params/{rel}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn task(name: &str) -> TaskSpec {
    TaskSpec::from_yaml(&read(&format!("tasks/{name}.yaml"))).expect("task")
}

fn program(name: &str) -> Program {
    parse_any(&read(&format!("programs/{name}.sexp"))).expect("program")
}

/// Per trial: the cost and, for membranes, whether the object ended below the membrane.
fn run(task: &TaskSpec, program: &Program, trials: u32, seed: u64) -> Vec<(f64, bool)> {
    let mut interp = Interpreter::new(DEFAULT_BUDGET);
    (0..trials)
        .map(|k| {
            let mut below = false;
            let cost = task
                .run_trial(program, k, seed, &mut interp, |trial, _| {
                    if let (Goal::Filter { bottom_z, .. }, Some(o)) =
                        (&trial.goal, trial.world.objects.first())
                    {
                        below = o.cell[2] < *bottom_z;
                    }
                })
                .expect("trial");
            (cost, below)
        })
        .collect()
}

fn mean(results: &[(f64, bool)]) -> f64 {
    results.iter().map(|r| r.0).sum::<f64>() / results.len() as f64
}

#[test]
fn the_paper_filter_filters() {
    let filter = task("filter");
    let nothing = mean(&run(&filter, &program("nothing"), 200, 5));
    let results = run(&filter, &program("paper-filter"), 200, 5);
    let cost = mean(&results);
    // Even trials are the accept trials (task.rs).
    let accepts: Vec<bool> = results.iter().step_by(2).map(|r| r.1).collect();
    let passed = accepts.iter().filter(|&&b| b).count() as f64 / accepts.len() as f64;
    eprintln!(
        "paper filter: {cost:.3} vs doing nothing {nothing:.3}; passed {:.0}% of accepts",
        passed * 100.0
    );
    assert!(cost <= 0.8 * nothing, "paper filter costs {cost:.3}, doing nothing {nothing:.3}");
    assert!(passed >= 0.8, "the paper filter passed only {:.0}% of accepted objects", passed * 100.0);
}

#[test]
fn reference_controllers_halve_the_cost_of_doing_nothing() {
    for (task_name, reference) in
        [("tunnel", "tunnel-gradient"), ("filter", "filter-shouldpass"), ("sort", "sort-push")]
    {
        let t = task(task_name);
        let nothing = mean(&run(&t, &program("nothing"), 40, 1));
        let cost = mean(&run(&t, &program(reference), 40, 1));
        eprintln!("{task_name}: {reference} {cost:.3} vs doing nothing {nothing:.3}");
        assert!(
            cost <= 0.5 * nothing,
            "{reference} costs {cost:.3} on {task_name}, doing nothing {nothing:.3}"
        );
    }
}

#[test]
fn tunnel_baselines_beat_doing_nothing() {
    let t = task("tunnel");
    let nothing = mean(&run(&t, &program("nothing"), 40, 1));
    for reference in ["tunnel-nocomm", "tunnel-messaging"] {
        let cost = mean(&run(&t, &program(reference), 40, 1));
        eprintln!("tunnel: {reference} {cost:.3} vs doing nothing {nothing:.3}");
        assert!(cost <= 0.75 * nothing, "{reference} costs {cost:.3}, doing nothing {nothing:.3}");
    }
}
