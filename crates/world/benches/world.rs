//! World throughput: module-ticks per second on one core for the tunnel (a
//! reference controller and random 50-node programs, interpreted and compiled), the cost per
//! module-tick of membranes of 10^2, 10^4 and 10^6 modules, and of dense
//! blocks of 10^3, 10^4 and 10^5 modules following gradients (the tunnel's
//! reference controller, gradients reaching 5 cells), compact (after 20
//! ticks) and spread over the tunnel (after 300). `benches/density.sh` runs
//! whole trials instead, from 10^2 to 10^6 modules.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::SeedableRng;
use telecube_program::{parse_any, Compiled, Generator, Interpreter, Method, PrimitiveSet, Program};
use telecube_world::seeds::trial_seed;
use telecube_world::TaskSpec;

fn params(path: &str) -> String {
    std::fs::read_to_string(format!("{}/../../params/{path}", env!("CARGO_MANIFEST_DIR")))
        .expect("params file")
}

fn random_programs(n: usize, size: usize) -> Vec<Program> {
    let set = PrimitiveSet::from_yaml(&params("primitives/tunnel-gradient.yaml")).expect("set");
    let g = Generator::new(&set);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(50);
    let mut out = Vec::new();
    while out.len() < n {
        let p = g.tree(&mut rng, 7, Method::Grow);
        if p.len().abs_diff(size) <= 5 {
            out.push(p);
        }
    }
    out
}

fn tunnel(c: &mut Criterion) {
    let spec = TaskSpec::from_yaml(&params("tasks/tunnel.yaml")).expect("task");
    let reference = parse_any(&params("programs/tunnel-gradient.sexp")).expect("program");
    let randoms = random_programs(20, 50);
    let module_ticks = (spec.modules() as u64) * spec.ticks as u64;
    let mut g = c.benchmark_group("tunnel");
    g.throughput(Throughput::Elements(module_ticks));
    let mut interp = Interpreter::default();
    g.bench_function("reference_trial", |b| {
        b.iter(|| spec.run_trial(&reference, 0, 1, &mut interp, |_, _| {}).expect("runs"))
    });
    g.throughput(Throughput::Elements(module_ticks * randoms.len() as u64));
    g.bench_function("random_50_node_trials", |b| {
        b.iter(|| {
            randoms
                .iter()
                .map(|p| spec.run_trial(p, 0, 1, &mut interp, |_, _| {}).expect("runs"))
                .sum::<f64>()
        })
    });
    // The same trials, every tick, with the programs compiled (as an evaluation runs them).
    let compiled: Vec<Compiled> =
        randoms.iter().map(|p| Compiled::within(p, 10_000).expect("compiles")).collect();
    g.bench_function("random_50_node_trials_compiled", |b| {
        b.iter(|| {
            compiled
                .iter()
                .map(|p| {
                    let mut trial = spec.trial(0, trial_seed(1, 0)).expect("lays out");
                    for _ in 0..spec.ticks {
                        trial.world.step_compiled(p);
                    }
                    trial.goal.cost(&trial.world)
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

fn membranes(c: &mut Criterion) {
    let program = parse_any(&params("programs/filter-shouldpass.sexp")).expect("program");
    let mut g = c.benchmark_group("membrane_tick");
    g.sample_size(10);
    // Side lengths and layers giving about 10^2, 10^4 and 10^6 modules (2/3 of cells).
    for (side, layers) in [(6, 4), (50, 6), (250, 24)] {
        let spec = TaskSpec::from_yaml(&format!(
            "name: bench\nticks: 1\ntrials: 1\n\
             scene: {{size: [{side}, {side}, {}], bodies: [{{slab: {{at: [0, 0, 2], size: [{side}, {side}, {layers}], hole_period: 3}}}}], \
             objects: [{{start: {{on_top_of: {{body: 0}}}}, value: {{even: \"(0.5, 1.0]\", odd: \"[0.0, 0.5)\"}}}}]}}\n\
             cost: [{{term: object_outside, region: {{even: {{z: [null, 1]}}, odd: {{z: [{}, null]}}}}}}, {{term: extra_pieces, weight: 5.0}}]\n",
            layers + 4,
            layers + 2
        ))
        .expect("task");
        let mut world = spec.trial(0, 1).expect("lays out").world;
        let n = world.modules.len() as u64;
        let mut interp = Interpreter::default();
        g.throughput(Throughput::Elements(n));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| world.step(&program, &mut interp))
        });
    }
    g.finish();
}

fn dense_blocks(c: &mut Criterion) {
    // Cubes of 10^3, 22^3 and 47^3 modules (1,000, 10,648 and 103,823), in a
    // tunnel four sides long, after 20 ticks (the gradient has spread; the
    // block is still compact).
    dense_blocks_after(c, "dense_block_tick", &[10, 22, 47], 20);
    // The same cubes after 300 ticks: spread over the tunnel, as a real run
    // is most of the time (compact blocks read 2-6x better).
    dense_blocks_after(c, "spread_block_tick", &[10, 22], 300);
}

fn dense_blocks_after(c: &mut Criterion, group: &str, sides: &[i32], ticks: u32) {
    let program = parse_any(&params("programs/tunnel-gradient.sexp")).expect("program");
    let mut g = c.benchmark_group(group);
    g.sample_size(10);
    for &side in sides {
        let spec = TaskSpec::from_yaml(&format!(
            "name: block\nticks: 1\ntrials: 1\n\
             physics: {{ registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1, gradient_range: 5 }}\n\
             scene: {{size: [{}, {}, {}], bodies: [{{block: {{at: [0, 0, 0], size: [{side}, {side}, {side}]}}}}], objects: [{{start: {{in_wall: {{axis: y}}}}}}]}}\ncost: [{{term: module_distance_to_object}}]\n",
            4 * side,
            2 * side,
            side + 2
        ))
        .expect("task");
        let mut world = spec.trial(0, 1).expect("lays out").world;
        let mut interp = Interpreter::default();
        for _ in 0..ticks {
            world.step(&program, &mut interp);
        }
        let n = world.modules.len() as u64;
        g.throughput(Throughput::Elements(n));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| world.step(&program, &mut interp))
        });
    }
    g.finish();
}

criterion_group!(benches, tunnel, membranes, dense_blocks);
criterion_main!(benches);
