//! The tasks' costs do not change when their form does: every trial of the
//! reference programs and of 1,000 random programs per task (every primitive,
//! ramped depths 2-6) costs, bit for bit, what it cost when the tasks were
//! Rust code (`TaskKind::{Tunnel, Filter, Sort}`, before they were data). The
//! recorded values are an FNV-1a digest of every cost's bits, in order, and
//! each reference program's mean cost's bits, taken from that code.

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use telecube_program::{parse_any, Generator, Interpreter, Method, PrimitiveSet, Program, DEFAULT_BUDGET};
use telecube_world::TaskSpec;

fn read(rel: &str) -> String {
    let path = format!("{}/../../params/{rel}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// FNV-1a over the bits of each cost.
fn digest(costs: impl IntoIterator<Item = f64>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for c in costs {
        for b in c.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn random_programs(n: usize) -> Vec<Program> {
    let generator = Generator::new(&PrimitiveSet::full());
    let mut rng = Pcg64Mcg::seed_from_u64(2002);
    (0..n)
        .map(|i| {
            let method = if i % 2 == 0 { Method::Grow } else { Method::Full };
            generator.tree_capped(&mut rng, 2 + i % 5, method, 200)
        })
        .collect()
}

/// Every trial's cost of each program (evaluation seed = its index), digested.
fn costs_digest(task: &TaskSpec, programs: &[Program]) -> u64 {
    let mut interp = Interpreter::new(DEFAULT_BUDGET);
    let mut all = Vec::new();
    for (i, p) in programs.iter().enumerate() {
        all.extend(task.evaluate(p, i as u64, &mut interp).expect("evaluates").costs);
    }
    digest(all)
}

/// (task, reference program, mean cost bits over 40 trials at seed 1)
const REFERENCES: [(&str, &str, u64); 6] = [
    ("tunnel", "tunnel-gradient", 0x40543c2e2714b6ea), // 80.94031693480397
    ("tunnel", "tunnel-nocomm", 0x405e65ad2b28f7e0),   // 121.58869437218482
    ("filter", "filter-shouldpass", 0x0),              // 0
    ("filter", "paper-filter", 0x3ff6cccccccccccd),    // 1.425
    ("sort", "sort-push", 0x3fea666666666666),         // 0.825
    ("sort", "nothing", 0x4011800000000000),           // 4.375
];

/// (task, digest of every trial of 1,000 random programs)
const RANDOM: [(&str, u64); 3] =
    [("tunnel", 0x6ed3e2fac3926a27), ("filter", 0xd4ac08616ccec29f), ("sort", 0x1853072ddcdd49f2)];

#[test]
fn the_tasks_cost_what_they_cost_as_rust_code() {
    let task = |name: &str| TaskSpec::from_yaml(&read(&format!("tasks/{name}.yaml"))).expect("task");
    let mut seen = Vec::new();
    for (name, program, bits) in REFERENCES {
        let mut t = task(name);
        t.trials = 40;
        let p = parse_any(&read(&format!("programs/{program}.sexp"))).expect("program");
        let mean = t.evaluate(&p, 1, &mut Interpreter::new(DEFAULT_BUDGET)).unwrap().mean;
        seen.push((
            format!("(\"{name}\", \"{program}\", {:#x}), // {mean}", mean.to_bits()),
            mean.to_bits() == bits,
        ));
    }
    let programs = random_programs(1000);
    for (name, expected) in RANDOM {
        let d = costs_digest(&task(name), &programs);
        seen.push((format!("(\"{name}\", {d:#x}),"), d == expected));
    }
    // Every figure is said, so a change shows which task it touched.
    let report: Vec<String> = seen
        .iter()
        .map(|(line, same)| format!("{} {line}", if *same { "same" } else { "CHANGED" }))
        .collect();
    assert!(seen.iter().all(|(_, same)| *same), "{}", report.join("\n"));
}
