//! Invariants under random programs, and determinism across runs and threads.

use proptest::prelude::*;
use rand::SeedableRng;
use rayon::prelude::*;
use telecube_program::{Generator, Interpreter, Method, PrimitiveSet, Program};
use telecube_world::{Occupant, Snapshot, TaskSpec, World};

fn task(name: &str) -> TaskSpec {
    let path = format!("{}/../../params/tasks/{name}.yaml", env!("CARGO_MANIFEST_DIR"));
    TaskSpec::from_yaml(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn random_program(seed: u64) -> Program {
    let g = Generator::new(&PrimitiveSet::full());
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    g.tree(
        &mut rng,
        2 + (seed % 5) as usize,
        if seed.is_multiple_of(2) { Method::Grow } else { Method::Full },
    )
}

/// Every module's cell holds it, every free object's cell holds it, nothing else is a body.
fn check_consistent(w: &World, modules: usize) -> Result<(), TestCaseError> {
    prop_assert_eq!(w.modules.len(), modules);
    for (id, m) in w.modules.iter().enumerate() {
        prop_assert!(w.lattice.contains(m.cell), "module {} left the world: {:?}", id, m.cell);
        prop_assert_eq!(w.lattice.get(m.cell), Occupant::Module(id as u32));
    }
    for (id, o) in w.objects.iter().enumerate().filter(|(_, o)| !o.embedded) {
        prop_assert!(w.lattice.contains(o.cell));
        prop_assert_eq!(w.lattice.get(o.cell), Occupant::Object(id as u32));
    }
    let bodies =
        w.lattice.cells().filter(|(_, o)| matches!(o, Occupant::Module(_) | Occupant::Object(_))).count();
    prop_assert_eq!(bodies, modules + w.objects.iter().filter(|o| !o.embedded).count());
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn bodies_are_conserved_and_never_share_a_cell(seed in any::<u64>(), which in 0usize..3) {
        let spec = task(["tunnel", "filter", "sort"][which]);
        let program = random_program(seed);
        let mut trial = spec.trial(0, seed).unwrap();
        let n = trial.world.modules.len();
        let mut interp = Interpreter::default();
        for _ in 0..40 {
            let before: Vec<_> = trial.world.modules.iter().map(|m| m.cell).collect();
            let report = trial.world.step(&program, &mut interp);
            check_consistent(&trial.world, n)?;
            // Only granted moves change cells, each by exactly one step.
            let moved = trial.world.modules.iter().zip(&before).filter(|(m, b)| m.cell != **b).count();
            prop_assert_eq!(moved as u32, report.moves);
            for (m, b) in trial.world.modules.iter().zip(&before) {
                let d: i32 = (0..3).map(|i| (m.cell[i] - b[i]).abs()).sum();
                prop_assert!(d <= 1);
            }
        }
    }

    /// The tasks' contract an evaluator's answer is checked against: every
    /// cost finite and at least 0, whatever the program does.
    #[test]
    fn every_cost_is_finite_and_at_least_0(seed in any::<u64>(), which in 0usize..3) {
        let mut spec = task(["tunnel", "filter", "sort"][which]);
        spec.ticks = spec.ticks.min(60);
        spec.trials = 2;
        let e = spec.evaluate(&random_program(seed), seed, &mut Interpreter::new(500)).unwrap();
        for c in e.costs.iter().chain([&e.mean]) {
            prop_assert!(telecube_world::task::is_valid_cost(*c), "cost {}", c);
        }
    }

    #[test]
    fn a_refused_move_changes_nothing(seed in any::<u64>()) {
        // Moves into other modules (the whole block pushes inward) are all refused.
        let spec = task("tunnel");
        let mut trial = spec.trial(0, seed).unwrap();
        let before = Snapshot::of(&trial.world);
        // Every module tries to move toward the block's centre cell (1, 1, 0).
        let p = telecube_program::parse_any(
            "(If (LT (GetX) 0.5) (Move 0.8) (If (LT 1.5 (GetX)) (Move 1.0) (If (LT (GetY) 0.5) (Move 0.4) (If (LT 1.5 (GetY)) (Move 0.6) 0.0))))",
        ).unwrap();
        trial.world.step(&p, &mut Interpreter::default());
        let mut after = Snapshot::of(&trial.world);
        after.tick = before.tick;
        prop_assert_eq!(after, before);
    }
}

#[test]
fn the_same_seed_gives_the_same_trace() {
    let spec = task("tunnel");
    let program = random_program(11);
    let run = || {
        let mut trace = Vec::new();
        spec.run_trial(&program, 0, 5, &mut Interpreter::default(), |t, _| {
            trace.push(Snapshot::of(&t.world))
        })
        .unwrap();
        trace
    };
    assert_eq!(run(), run());
}

#[test]
fn worlds_stepped_on_different_threads_agree() {
    let spec = task("filter");
    let programs: Vec<Program> = (0..16).map(random_program).collect();
    let sequential: Vec<f64> =
        programs.iter().map(|p| spec.evaluate(p, 3, &mut Interpreter::default()).unwrap().mean).collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(4).build().unwrap();
    let parallel: Vec<f64> = pool.install(|| {
        programs.par_iter().map(|p| spec.evaluate(p, 3, &mut Interpreter::default()).unwrap().mean).collect()
    });
    assert_eq!(sequential, parallel);
}

#[test]
fn reference_controllers_beat_doing_nothing() {
    let nothing = telecube_program::parse_any("0.0").unwrap();
    for (task_name, program) in [
        ("tunnel", "tunnel-gradient"),
        ("tunnel", "tunnel-nocomm"),
        ("filter", "filter-shouldpass"),
        ("sort", "sort-push"),
    ] {
        let mut spec = task(task_name);
        spec.trials = 16;
        let path = format!("{}/../../params/programs/{program}.sexp", env!("CARGO_MANIFEST_DIR"));
        let p = telecube_program::parse_any(&std::fs::read_to_string(path).unwrap()).unwrap();
        let mut interp = Interpreter::default();
        let ours = spec.evaluate(&p, 1, &mut interp).unwrap().mean;
        let idle = spec.evaluate(&nothing, 1, &mut interp).unwrap().mean;
        assert!(ours < 0.8 * idle, "{program}: {ours} vs doing nothing {idle}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A swarm process's index of the world's bodies answers as the world
    /// does, whatever the world: every cell's occupant (outside is wall),
    /// embedded objects and values, and the modules near any cell (walls,
    /// modules, objects free and embedded, anywhere, edges and corners included).
    #[test]
    fn the_shared_start_answers_as_the_world(
        size in prop::array::uniform3(1i32..12),
        fill in prop::collection::vec((0i32..12, 0i32..12, 0i32..12, 0u8..4), 1..80),
        gradient_range in 1i32..6,
    ) {
        let physics = telecube_world::Physics { gradient_range, ..Default::default() };
        let mut w = World::new(size, physics).unwrap();
        for (x, y, z, kind) in fill {
            let c = [x % size[0], y % size[1], z % size[2]];
            // Refusals (an occupied cell) are fine: the world stays valid.
            let _ = match kind {
                0 => w.add_wall(c).map(|_| 0),
                1 => w.add_object(c, 0.25, false),
                2 => w.add_object([c[0], -1, c[2]], 0.75, true),
                _ => w.add_module(c, 1),
            };
        }
        let bodies = w.bodies();
        let start = std::sync::Arc::new(telecube_world::SharedStart::new(&bodies, w.physics));
        let now = telecube_world::Levelled::new(start, &[]);
        use telecube_world::Surroundings;
        for z in -1..=size[2] {
            for y in -1..=size[1] {
                for x in -1..=size[0] {
                    let c = [x, y, z];
                    prop_assert_eq!(now.occupant(c), w.lattice.get(c), "cell {:?}", c);
                    let embedded = w.objects.iter().position(|o| o.embedded && o.cell == c).map(|i| i as u32);
                    prop_assert_eq!(now.embedded_object(c), embedded);
                    let mut near = Vec::new();
                    now.for_each_module_near(c, gradient_range, |m, at| near.push((m, at)));
                    near.sort_unstable();
                    let mut expected: Vec<_> = w.modules.iter().enumerate()
                        .filter(|(_, m)| (0..3).all(|i| (m.cell[i] - c[i]).abs() <= gradient_range))
                        .map(|(id, m)| (id as u32, m.cell))
                        .collect();
                    expected.sort_unstable();
                    prop_assert_eq!(near, expected);
                }
            }
        }
        for (id, o) in w.objects.iter().enumerate() {
            prop_assert_eq!(now.object_value(id as u32), o.value);
        }
    }
}

/// Full simulation of every tick of every trial: the cost without stopping at rest.
fn cost_of_every_tick(spec: &TaskSpec, program: &Program, seed: u64) -> f64 {
    let mut interp = Interpreter::default();
    let costs: Vec<f64> =
        (0..spec.trials).map(|k| spec.run_trial(program, k, seed, &mut interp, |_, _| {}).unwrap()).collect();
    costs.iter().sum::<f64>() / costs.len() as f64
}

/// A world that a tick left unchanged (`World::rests_as`) stays unchanged for
/// every later tick, and an evaluation that stops there costs what the whole
/// run costs, bit for bit: over random programs on every task, of which many
/// come to rest (the test fails if too few do to say anything).
#[test]
fn worlds_at_rest_stay_at_rest_and_stopping_there_is_exact() {
    let mut rested = 0;
    for seed in 0..240u64 {
        let spec = {
            let mut s = task(["tunnel", "filter", "sort"][seed as usize % 3]);
            s.trials = 2;
            s.ticks = s.ticks.min(120);
            s
        };
        let program = random_program(seed);
        let mut interp = Interpreter::default();
        let evaluation = spec.evaluate(&program, seed, &mut interp).unwrap();
        let full = cost_of_every_tick(&spec, &program, seed);
        assert_eq!(evaluation.mean.to_bits(), full.to_bits(), "seed {seed}: {program}");
        if evaluation.ticks < u64::from(spec.trials * spec.ticks) {
            rested += 1;
            // Step a resting world on: it stays exactly where it is.
            let mut trial = spec.trial(0, telecube_world::seeds::trial_seed(seed, 0)).unwrap();
            let mut rest = telecube_world::RestState::default();
            let mut at_rest = None;
            for t in 0..spec.ticks {
                trial.world.capture(&mut rest);
                trial.world.step(&program, &mut interp);
                if at_rest.is_none() && trial.world.rests_as(&rest) {
                    at_rest = Some((t, Snapshot::of(&trial.world)));
                }
                if let Some((_, snap)) = &at_rest {
                    assert!(trial.world.rests_as(&rest), "seed {seed}: left rest at tick {t}");
                    let mut now = Snapshot::of(&trial.world);
                    now.tick = snap.tick;
                    assert_eq!(&now, snap, "seed {seed}");
                }
            }
        }
    }
    assert!(rested >= 120, "only {rested} of 240 programs came to rest: the test says little");
}

/// State a still world changes without moving anything keeps it from
/// resting: a register that counts ticks, a random stream that decides,
/// messages that grow as they pass back and forth. Each program holds every
/// body still for a few ticks, then moves: stopping at the first still tick
/// would cost what doing nothing costs.
#[test]
fn state_that_changes_while_bodies_stand_still_keeps_a_world_from_resting() {
    let mut spec = task("tunnel");
    spec.trials = 3;
    spec.ticks = 40;
    let nothing = cost_of_every_tick(&spec, &telecube_program::parse_any("0.0").unwrap(), 4);
    for (what, text) in [
        ("registers", "(If (LT (ReadReg 0.0) 3.5) (SetReg 0.0 (Add (ReadReg 0.0) 1.0)) (Move 0.8))"),
        ("random stream", "(If (LT (RandDir) 0.1) (Move 0.8) 0.0)"),
        (
            "inbox",
            "(If (LT (Add (GetMessage 0.8 0.0) (GetMessage 1.0 0.0)) 0.45) \
             (ProgN (SendMessage 0.8 0.0 (Add (GetMessage 0.8 0.0) 0.1)) (SendMessage 1.0 0.0 (Add (GetMessage 1.0 0.0) 0.1))) \
             (Move 0.4))",
        ),
    ] {
        let program = telecube_program::parse_any(text).unwrap();
        let full = cost_of_every_tick(&spec, &program, 4);
        let evaluation = spec.evaluate(&program, 4, &mut Interpreter::default()).unwrap();
        assert_eq!(evaluation.mean.to_bits(), full.to_bits(), "{what}: {text}");
        assert_ne!(full, nothing, "{what}: the program never moves, so the test says nothing");
    }
}
