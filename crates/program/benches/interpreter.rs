//! Interpreter throughput: node evaluations per second on one core over 10,000
//! random programs of 20 to 200 nodes drawn from the pure primitives, beside a
//! naive recursive pointer-tree interpreter of the same programs as the baseline,
//! and the same programs compiled (`Compiled`: folded, flat code), counted in
//! the interpreter's node evaluations of the unfolded programs (so the
//! rates compare the time a tick takes).

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use rand::SeedableRng;
use telecube_program::decode::{boolean, direction, index, truth};
use telecube_program::{
    Compiled, Generator, Interpreter, LoneModule, Method, ModuleContext, Op, PrimitiveSet, Program,
};

const PURE: &str =
    "name: pure\nprimitives: [Add, Sub, If, ProgN, LT, And, Not, ReadReg, SetReg, OppDir, RandDir, GetX]\n";

fn programs() -> Vec<Program> {
    let set = PrimitiveSet::from_yaml(PURE).expect("valid set");
    let g = Generator::new(&set);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(2002);
    let mut out = Vec::new();
    while out.len() < 10_000 {
        let depth = 5 + out.len() % 4;
        let method = if out.len() % 2 == 0 { Method::Grow } else { Method::Full };
        let p = g.tree(&mut rng, depth, method);
        if (20..=200).contains(&p.len()) {
            out.push(p);
        }
    }
    out
}

/// The baseline: one heap node per tree node, children behind pointers.
enum Tree {
    Const(f64),
    Node(Op, Vec<Tree>),
}

fn to_tree(p: &Program, i: usize) -> Tree {
    let n = p.nodes()[i];
    match n.op {
        Op::Const => Tree::Const(n.value),
        op => Tree::Node(op, p.children(i).map(|c| to_tree(p, c)).collect()),
    }
}

fn naive(t: &Tree, ctx: &mut LoneModule, count: &mut u64) -> f64 {
    *count += 1;
    match t {
        Tree::Const(v) => *v,
        Tree::Node(op, c) => match op {
            Op::Add => naive(&c[0], ctx, count) + naive(&c[1], ctx, count),
            Op::Sub => naive(&c[0], ctx, count) - naive(&c[1], ctx, count),
            Op::If => {
                if truth(naive(&c[0], ctx, count)) {
                    naive(&c[1], ctx, count)
                } else {
                    naive(&c[2], ctx, count)
                }
            }
            Op::ProgN => c.iter().fold(0.0, |_, t| naive(t, ctx, count)),
            Op::LT => boolean(naive(&c[0], ctx, count) < naive(&c[1], ctx, count)),
            Op::And => boolean(truth(naive(&c[0], ctx, count)) && truth(naive(&c[1], ctx, count))),
            Op::Not => boolean(!truth(naive(&c[0], ctx, count))),
            Op::ReadReg => {
                let v = naive(&c[0], ctx, count);
                ctx.registers[index(v, ctx.registers.len())]
            }
            Op::SetReg => {
                let r = naive(&c[0], ctx, count);
                let v = naive(&c[1], ctx, count);
                let n = ctx.registers.len();
                ctx.registers[index(r, n)] = v;
                v
            }
            Op::OppDir => direction(naive(&c[0], ctx, count)).opposite().value(),
            Op::RandDir => ctx.random_direction().value(),
            Op::GetX => ctx.position()[0] as f64,
            _ => unreachable!("not in the pure set"),
        },
    }
}

fn bench(c: &mut Criterion) {
    let progs = programs();
    let trees: Vec<Tree> = progs.iter().map(|p| to_tree(p, 0)).collect();
    let mut ctx = LoneModule::new(vec![0.0; 4], [1, 2, 3], 7);
    let mut interp = Interpreter::new(u32::MAX);
    // Count the evaluations one pass makes (If and And skip branches).
    let evaluated: u64 = progs.iter().map(|p| interp.run(p, &mut ctx).evaluated as u64).sum();
    let mut g = c.benchmark_group("interpreter");
    g.throughput(Throughput::Elements(evaluated));
    g.bench_function("flat_prefix", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for p in &progs {
                s += interp.run(black_box(p), &mut ctx).value;
            }
            s
        })
    });
    // As in the simulator: one program runs tick after tick (here 20 ticks each).
    let warm: u64 = progs[..500].iter().map(|p| 20 * interp.run(p, &mut ctx).evaluated as u64).sum();
    g.throughput(Throughput::Elements(warm));
    g.bench_function("flat_prefix_20_ticks_each", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for p in &progs[..500] {
                for _ in 0..20 {
                    s += interp.run(black_box(p), &mut ctx).value;
                }
            }
            s
        })
    });
    let compiled: Vec<Compiled> =
        progs[..500].iter().map(|p| Compiled::within(p, u32::MAX).expect("shallow enough")).collect();
    g.bench_function("compiled_20_ticks_each", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for p in &compiled {
                for _ in 0..20 {
                    s += black_box(p).run(&mut ctx);
                }
            }
            s
        })
    });
    g.bench_function("naive_pointer_tree_20_ticks_each", |b| {
        b.iter(|| {
            let mut s = 0.0;
            let mut count = 0;
            for t in &trees[..500] {
                for _ in 0..20 {
                    s += naive(black_box(t), &mut ctx, &mut count);
                }
            }
            s
        })
    });
    g.throughput(Throughput::Elements(evaluated));
    g.bench_function("naive_pointer_tree", |b| {
        b.iter(|| {
            let mut s = 0.0;
            let mut count = 0;
            for t in &trees {
                s += naive(black_box(t), &mut ctx, &mut count);
            }
            s
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
