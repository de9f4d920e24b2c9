//! The world bench's random-program workload as a plain program, for
//! instruction counts (`valgrind --tool=callgrind`): 20 random 50-node
//! programs from `tunnel-gradient.yaml`, one tunnel trial each, `ROUNDS` times.

use rand::SeedableRng;
use telecube_program::{Generator, Interpreter, Method, PrimitiveSet};
use telecube_world::TaskSpec;

fn params(path: &str) -> String {
    std::fs::read_to_string(format!("{}/../../params/{path}", env!("CARGO_MANIFEST_DIR")))
        .expect("params file")
}

fn main() {
    let rounds: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(3);
    let spec = TaskSpec::from_yaml(&params("tasks/tunnel.yaml")).expect("task");
    let set = PrimitiveSet::from_yaml(&params("primitives/tunnel-gradient.yaml")).expect("set");
    let g = Generator::new(&set);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(50);
    let mut programs = Vec::new();
    while programs.len() < 20 {
        let p = g.tree(&mut rng, 7, Method::Grow);
        if p.len().abs_diff(50) <= 5 {
            programs.push(p);
        }
    }
    let mut interp = Interpreter::default();
    let mut total = 0.0;
    for _ in 0..rounds {
        for p in &programs {
            total += spec.run_trial(p, 0, 1, &mut interp, |_, _| {}).expect("runs");
        }
    }
    println!("{total}");
}
