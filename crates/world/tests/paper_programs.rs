//! The paper's programs and our reference controllers do what they are for, on
//! the tasks as they are (params/tasks), against doing nothing.
//!
//! - The paper's section 5.4 filter (`paper-filter.sexp`), "a relatively efficient
//!   filtering program", costs at most 0.8 of doing nothing over 200 trials and
//!   passes accepted objects in at least 80% of accept trials. It only does so
//!   when direction 0 is up (the contract's table); with the old table (0:+Y) it
//!   scored worse than doing nothing.
//! - Each task's reference controller costs at most 0.5 of doing nothing over
//!   200 trials at each of two seeds (1 and 11, chosen before any tuning: one
//!   draw of 40 trials at one seed let a controller pass that failed at another).
//! - The baselines of the tunnel's other two Figure 4 conditions (no
//!   communication, messages) beat doing nothing by a quarter at both seeds;
//!   they cannot halve it (docs/MODEL.md says why).
//! - The paper's section 5.2 disconnect subtree, "the movement subtree involved
//!   in disconnecting from the perpendicular neighbours" of a slide along X,
//!   does exactly that: the latches and arms on the X faces stay.

use telecube_program::{parse_any, Interpreter, Program, DEFAULT_BUDGET};
use telecube_world::{Physics, Shape, TaskSpec, World};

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
                    // Below the membrane: under the slab's bottom layer.
                    let bottom_z = match &task.scene.bodies[0] {
                        Shape::Slab { at, .. } | Shape::Block { at, .. } => at[2],
                        _ => 0,
                    };
                    if let Some(o) = trial.world.objects.first() {
                        below = o.cell[2] < bottom_z;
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

/// The trials and seeds a reference controller is held to, fixed before tuning.
const REFERENCE_TRIALS: u32 = 200;
const REFERENCE_SEEDS: [u64; 2] = [1, 11];

/// `program` on `task_name` costs at most `ratio` of doing nothing at every reference seed.
fn holds_to(task_name: &str, reference: &str, ratio: f64) {
    let t = task(task_name);
    for seed in REFERENCE_SEEDS {
        let nothing = mean(&run(&t, &program("nothing"), REFERENCE_TRIALS, seed));
        let cost = mean(&run(&t, &program(reference), REFERENCE_TRIALS, seed));
        eprintln!(
            "{task_name} seed {seed}: {reference} {cost:.3} vs doing nothing {nothing:.3} ({:.2})",
            cost / nothing
        );
        assert!(
            cost <= ratio * nothing,
            "{reference} costs {cost:.3} on {task_name} at seed {seed}, doing nothing {nothing:.3}"
        );
    }
}

#[test]
fn reference_controllers_halve_the_cost_of_doing_nothing() {
    for (task_name, reference) in [
        ("tunnel", "tunnel-gradient"),
        ("filter", "filter-shouldpass"),
        ("sort", "sort-push"),
        // Tasks written as files only (no Rust of their own).
        ("locomotion", "locomotion-march"),
        ("tower", "tower-stack"),
    ] {
        holds_to(task_name, reference, 0.5);
    }
}

#[test]
fn tunnel_baselines_beat_doing_nothing() {
    for reference in ["tunnel-nocomm", "tunnel-messaging"] {
        holds_to("tunnel", reference, 0.75);
    }
}

#[test]
fn the_paper_disconnect_subtree_lets_go_of_everything_but_the_x_axis() {
    // A 3 x 3 x 3 block: the centre module (id 13) has a neighbour on every face.
    let mut world = World::new([3, 3, 3], Physics::default()).unwrap();
    for z in 0..3 {
        for y in 0..3 {
            for x in 0..3 {
                world.add_module([x, y, z], 1).unwrap();
            }
        }
    }
    let mut interp = Interpreter::new(DEFAULT_BUDGET);
    let latch_all = parse_any(
        "(ProgN (ExtendArm 0.0) (ExtendArm 0.2) (ExtendArm 0.4) (ExtendArm 0.6) (ExtendArm 0.8) (ExtendArm 1.0) \
         (Connect 0.0) (Connect 0.2) (Connect 0.4) (Connect 0.6) (Connect 0.8) (Connect 1.0))",
    )
    .unwrap();
    world.step(&latch_all, &mut interp);
    let centre = |w: &World| (w.modules[13].arms, w.modules[13].latches);
    assert_eq!(centre(&world), (0b11_1111, 0b11_1111), "latched on all six faces, nothing moved");
    world.step(&program("paper-disconnect"), &mut interp);
    // Faces 4 and 5 are +X and -X.
    assert_eq!(centre(&world), (0b11_0000, 0b11_0000), "only the X faces stay extended and latched");
}
