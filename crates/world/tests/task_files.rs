//! Task files from a generator (2,000 a run, about 8% of them valid): every
//! one the reader accepts lays out every
//! trial, and every cost a random program earns on it keeps the evaluator
//! contract (finite, at least 0); the reader never panics on what it refuses,
//! nor on the text of an accepted file cut short anywhere.

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use rand::SeedableRng;
use telecube_program::{Generator, Interpreter, Method, PrimitiveSet};
use telecube_world::task::is_valid_cost;
use telecube_world::TaskSpec;

fn cell(size: [i32; 3]) -> impl Strategy<Value = String> {
    // Mostly inside the world; sometimes just outside, so layouts are refused too.
    let axis = |s: i32| prop_oneof![9 => 0..s, 1 => -1..=s];
    (axis(size[0]), axis(size[1]), axis(size[2])).prop_map(|(x, y, z)| format!("[{x}, {y}, {z}]"))
}

fn shape(size: [i32; 3]) -> impl Strategy<Value = String> {
    prop_oneof![
        (cell(size), 0..3i32, 0..3i32, 0..2i32)
            .prop_map(|(at, a, b, c)| format!("{{block: {{at: {at}, size: [{a}, {b}, {c}]}}}}")),
        (cell(size), 1..4i32, 1..4i32, 1..3i32, 0..4i32).prop_map(|(at, a, b, c, p)| format!(
            "{{slab: {{at: {at}, size: [{a}, {b}, {c}], hole_period: {p}}}}}"
        )),
        prop::collection::vec(cell(size), 0..3).prop_map(|cs| format!("{{cells: [{}]}}", cs.join(", "))),
        (cell(size), prop::collection::vec("[#.]{1,4}", 1..4)).prop_map(|(at, rows)| format!(
            "{{picture: {{at: {at}, rows: [{}]}}}}",
            rows.iter().map(|r| format!("\"{r}\"")).collect::<Vec<_>>().join(", ")
        )),
    ]
}

fn region() -> impl Strategy<Value = String> {
    let bound = prop_oneof![Just("null".to_string()), (-2..8i32).prop_map(|v| v.to_string())];
    (prop::sample::select(vec!["x", "y", "z"]), bound.clone(), bound)
        .prop_map(|(axis, lo, hi)| format!("{{{axis}: [{lo}, {hi}]}}"))
}

fn term(size: [i32; 3]) -> impl Strategy<Value = String> {
    let weight = prop_oneof![4 => Just(1.0f64), 4 => 0.0..10.0f64, 1 => Just(-1.0)];
    (
        0..7usize,
        prop_oneof![4 => Just(0usize), 1 => Just(1usize)],
        region(),
        region(),
        shape(size),
        weight,
        prop::sample::select(vec!["x", "y", "z"]),
        -5.0..40.0f64,
    )
        .prop_map(|(kind, object, r1, r2, target, w, axis, at)| {
            let body = match kind {
                0 => format!("term: module_distance_to_object, object: {object}"),
                1 => format!("term: object_outside, object: {object}, region: {{even: {r1}, odd: {r2}}}"),
                2 => format!("term: object_in_region, object: {object}, region: {r1}"),
                3 => "term: extra_pieces".to_string(),
                4 => format!("term: empty_target_cells, target: {target}"),
                5 => format!("term: modules_outside_target, target: {target}"),
                _ => format!("term: centroid_short_of, axis: {axis}, at: {at}"),
            };
            format!("{{{body}, weight: {w}}}")
        })
}

fn object(size: [i32; 3]) -> impl Strategy<Value = String> {
    let start = prop_oneof![
        3 => cell(size).prop_map(|c| format!("{{at: {c}}}")),
        2 => prop::collection::vec(cell(size), 1..3).prop_map(|cs| format!("{{among: [{}]}}", cs.join(", "))),
        2 => prop::sample::select(vec!["x", "y", "z"]).prop_map(|a| format!("{{in_wall: {{axis: {a}}}}}")),
        2 => prop_oneof![4 => Just(0usize), 1 => Just(1usize)].prop_map(|b| format!("{{on_top_of: {{body: {b}}}}}")),
    ];
    let value = prop_oneof![
        Just("1.0".to_string()),
        Just("\"(0.5, 1.0]\"".to_string()),
        Just("{even: \"(0.5, 1.0]\", odd: \"[0.0, 0.5)\"}".to_string()),
    ];
    (start, value).prop_map(|(s, v)| format!("{{start: {s}, value: {v}}}"))
}

fn task_file() -> impl Strategy<Value = String> {
    (2..8i32, 2..6i32, 2..5i32).prop_flat_map(|(x, y, z)| {
        let size = [x, y, z];
        (
            prop::collection::vec(shape(size), 0..2),
            prop::collection::vec(shape(size), 1..3),
            prop::collection::vec(object(size), 0..3),
            prop::collection::vec(term(size), 0..3),
        )
            .prop_map(move |(walls, bodies, objects, cost)| {
                format!(
                    "name: random\nticks: 6\ntrials: 3\nscene:\n  size: [{x}, {y}, {z}]\n  walls: [{}]\n  bodies: [{}]\n  objects: [{}]\ncost: [{}]\n",
                    walls.join(", "),
                    bodies.join(", "),
                    objects.join(", "),
                    cost.join(", ")
                )
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn accepted_task_files_keep_the_cost_contract(text in task_file(), seed in 0u64..1000) {
        let Ok(task) = TaskSpec::from_yaml(&text) else { return Ok(()) };
        let generator = Generator::new(&PrimitiveSet::full());
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let program = generator.tree(&mut rng, 4, Method::Grow);
        let e = task.evaluate(&program, seed, &mut Interpreter::default());
        let e = e.map_err(|err| TestCaseError::fail(format!("an accepted task failed to lay out: {err}\n{text}")))?;
        for c in e.costs {
            prop_assert!(is_valid_cost(c), "cost {} of {} on\n{}", c, program, text);
        }
        // The trace's terms sum to the cost, in the file's order.
        let trial = task.trial(1, seed).unwrap();
        let terms: f64 = trial.goal.breakdown(&trial.world).iter().map(|t| t.1).sum();
        prop_assert!((terms - trial.goal.cost(&trial.world)).abs() <= 1e-9 * terms.abs().max(1.0));
    }

    #[test]
    fn the_reader_never_panics_on_a_file_cut_short(text in task_file(), cut in 0usize..400) {
        let cut = cut.min(text.len());
        let _ = TaskSpec::from_yaml(&text[..cut]);
    }
}

#[test]
fn the_generator_makes_accepted_and_refused_files() {
    // The property above would hold vacuously if every file were refused.
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut ok, mut refused) = (0, 0);
    for _ in 0..300 {
        let text = task_file().new_tree(&mut runner).unwrap().current();
        match TaskSpec::from_yaml(&text) {
            Ok(_) => ok += 1,
            Err(_) => refused += 1,
        }
    }
    eprintln!("accepted {ok}, refused {refused}");
    assert!(ok >= 20 && refused >= 20, "accepted {ok}, refused {refused}");
}
