//! World throughput: module-ticks per second on one core for the tunnel (a
//! reference controller and random 50-node programs), and the cost per
//! module-tick of membranes of 10^2, 10^4 and 10^6 modules.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::SeedableRng;
use telecube_program::{parse_any, Generator, Interpreter, Method, PrimitiveSet, Program};
use telecube_world::{Membrane, TaskKind, TaskSpec};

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
    g.finish();
}

fn membranes(c: &mut Criterion) {
    let program = parse_any(&params("programs/filter-shouldpass.sexp")).expect("program");
    let mut g = c.benchmark_group("membrane_tick");
    g.sample_size(10);
    // Side lengths and layers giving about 10^2, 10^4 and 10^6 modules (2/3 of cells).
    for (side, layers) in [(6, 4), (50, 6), (250, 24)] {
        let spec = TaskSpec {
            name: "bench".into(),
            description: String::new(),
            ticks: 1,
            trials: 1,
            physics: Default::default(),
            task: TaskKind::Filter(Membrane {
                width: side,
                depth: side,
                layers,
                gap: 2,
                headroom: 2,
                hole_period: 3,
                break_penalty: 5.0,
            }),
        };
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

criterion_group!(benches, tunnel, membranes);
criterion_main!(benches);
