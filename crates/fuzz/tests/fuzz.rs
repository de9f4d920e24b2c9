//! Fuzz targets for everything Telecube reads from outside: program text,
//! every YAML and JSON loader, every CDR sample the nodes decode (and the
//! conversions behind them), and recordings. Each must return an error, never
//! panic, hang or allocate without bound; what parses must round-trip.
//!
//! bolero on stable: `cargo test -p telecube-fuzz` replays each target's
//! corpus (`tests/__fuzz__/<target>/corpus/`, in the repo) and then feeds it
//! random inputs for `BOLERO_RANDOM_TEST_TIME_MS` (default 1 s) per target;
//! `.ci/run` runs them so. Longer runs: `BOLERO_RANDOM_TEST_TIME_MS=600000
//! cargo test --release -p telecube-fuzz`, or `cargo bolero test` with a
//! coverage-guided engine. `cargo test -p telecube-fuzz -- --ignored
//! write_corpus` rewrites the seed corpus from `params/` and sample messages.

use bolero::check;
use telecube_msgs::{
    decode, encode, Float64, GpStats, Gradient, Gradients, MarkerArray, ModuleDecision, ModuleDecisions,
    ModuleState, ModuleView, NeighborMessage, NeighborMessages, ResetRequest, StepRequest, Winner,
    WorldBodies, WorldState,
};
use telecube_program::{parse, ParseLimits, PrimitiveSet};

fn text(bytes: &[u8]) -> Option<&str> {
    std::str::from_utf8(bytes).ok()
}

#[test]
fn program_parser() {
    let set = PrimitiveSet::full();
    check!().for_each(|bytes: &[u8]| {
        let Some(src) = text(bytes) else { return };
        if let Ok(p) = parse(src, &set, ParseLimits::default()) {
            // What parses prints as text that parses to the same program.
            let again = parse(&p.to_string(), &set, ParseLimits::default()).expect("printed text parses");
            assert_eq!(again.to_string(), p.to_string());
        }
    });
}

#[test]
fn task_yaml() {
    check!().for_each(|bytes: &[u8]| {
        if let Some(src) = text(bytes) {
            // Validation checks the limits from the sizes before anything is laid out.
            let _ = telecube_world::TaskSpec::from_yaml(src);
        }
    });
}

#[test]
fn primitive_set_yaml() {
    check!().for_each(|bytes: &[u8]| {
        if let Some(src) = text(bytes) {
            let _ = PrimitiveSet::from_yaml(src);
        }
    });
}

#[test]
fn gp_and_experiment_yaml() {
    check!().for_each(|bytes: &[u8]| {
        if let Some(src) = text(bytes) {
            let _ = telecube_evolve::GpConfig::from_yaml(src);
            let _ = telecube_evolve::experiment::ExperimentSpec::from_yaml(src);
        }
    });
}

#[test]
fn trace_and_checkpoint_json() {
    check!().for_each(|bytes: &[u8]| {
        if let Some(src) = text(bytes) {
            let _ = telecube_world::TraceLine::parse(src);
            let _ = serde_json::from_str::<telecube_evolve::Checkpoint>(src);
        }
    });
}

/// Decodes `bytes` as `T`; what decodes re-encodes to what decodes the same.
fn cdr<T>(bytes: &[u8]) -> Option<T>
where
    T: serde::Serialize + serde::de::DeserializeOwned + PartialEq + std::fmt::Debug,
{
    let m = decode::<T>(bytes).ok()?;
    let again = decode::<T>(&encode(&m).expect("a decoded message encodes")).expect("re-encoded decodes");
    // NaN is not equal to itself: compare the encodings instead.
    assert_eq!(encode(&again).unwrap(), encode(&m).unwrap());
    Some(m)
}

#[test]
fn cdr_samples_and_their_conversions() {
    check!().for_each(|bytes: &[u8]| {
        every_decoder(bytes);
        // Random bytes seldom start with the CDR header: also try them behind one.
        every_decoder(&[&[0x00, 0x01, 0x00, 0x00], bytes].concat());
    });
}

/// A length prefix of 4 G elements is an error, not a 16 GB allocation
/// (serde caps what it reserves ahead of the elements).
#[test]
fn a_huge_length_prefix_is_refused_without_allocating_it() {
    let mut bytes = encode(&ModuleView::default()).unwrap();
    let len = bytes.len();
    bytes[len - 4..].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes()); // message_from's length
    assert!(decode::<ModuleView>(&bytes).is_err());
}

fn every_decoder(bytes: &[u8]) {
    use telecube_msgs::protocol::{bodies_from_message, decision_from_message, own_part};
    {
        if let Some(b) = cdr::<WorldBodies>(bytes) {
            if let Ok((bodies, physics)) = bodies_from_message(&b) {
                let start = std::sync::Arc::new(telecube_world::SharedStart::new(&bodies, physics));
                let levelled = telecube_world::Levelled::new(start.clone(), &[]);
                for v in &b.views {
                    if let Ok((cell, _, _)) = own_part(v, &start) {
                        let _ = telecube_world::Surroundings::strongest_near(&levelled, v.module_id, cell, 5);
                    }
                }
            }
        }
        if let Some(d) = cdr::<ModuleDecision>(bytes) {
            let _ = decision_from_message(&d);
        }
        if let Some(batch) = cdr::<ModuleDecisions>(bytes) {
            for d in &batch.decisions {
                let _ = decision_from_message(d);
            }
        }
        let _ = cdr::<Gradients>(bytes);
        let _ = cdr::<NeighborMessages>(bytes);
        let _ = cdr::<ModuleView>(bytes);
        let _ = cdr::<Gradient>(bytes);
        let _ = cdr::<NeighborMessage>(bytes);
        let _ = cdr::<ModuleState>(bytes);
        if let Some(w) = cdr::<WorldState>(bytes) {
            let _ = telecube_msgs::protocol::snapshot_from_world_state(&w);
        }
        let _ = cdr::<Winner>(bytes);
        let _ = cdr::<GpStats>(bytes);
        let _ = cdr::<ResetRequest>(bytes);
        let _ = cdr::<StepRequest>(bytes);
        let _ = cdr::<Float64>(bytes);
        let _ = cdr::<MarkerArray>(bytes);
    }
}

#[test]
fn recordings() {
    check!().for_each(|bytes: &[u8]| {
        let _ = telecube_msgs::recording::world_states(bytes);
        // Random bytes seldom start with the magic: also try them behind it.
        let _ = telecube_msgs::recording::world_states(&[b"\x89MCAP0\r\n".as_slice(), bytes].concat());
    });
}

/// Writes the seed corpus: the shipped programs and YAML files, and sample
/// messages, each in its target's corpus directory.
#[test]
#[ignore = "writes the corpus; run by hand"]
fn write_corpus() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/__fuzz__");
    let put = |target: &str, name: &str, bytes: &[u8]| {
        let dir = here.join(target).join("corpus");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(name), bytes).unwrap();
    };
    let copy_dir = |target: &str, dir: &str| {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            put(target, p.file_name().unwrap().to_str().unwrap(), &std::fs::read(&p).unwrap());
        }
    };
    copy_dir("program_parser", "params/programs");
    copy_dir("task_yaml", "params/tasks");
    copy_dir("primitive_set_yaml", "params/primitives");
    copy_dir("gp_and_experiment_yaml", "params/gp");
    copy_dir("gp_and_experiment_yaml", "params/experiments");
    let spec = telecube_world::TaskSpec::from_yaml(
        &std::fs::read_to_string(root.join("params/tasks/filter.yaml")).unwrap(),
    )
    .unwrap();
    let trial = spec.trial(0, 1).unwrap();
    let snap = telecube_world::Snapshot::with_cost(&trial.world, 1.5);
    let line = telecube_world::TraceLine { trial: 0, state: snap.clone() }.to_line();
    put("trace_and_checkpoint_json", "trace-line.json", line.as_bytes());
    let state = telecube_msgs::protocol::world_state_message(&snap, "filter");
    let bodies = WorldBodies {
        size: [4, 4, 4],
        registers: 4,
        message_types: 2,
        sensor_range: 2,
        gradient_range: 2,
        body_cells: vec![1, 1, 1],
        body_kinds: vec![telecube_msgs::BODY_MODULE],
        body_ids: vec![0],
        body_values: vec![0.0],
        views: vec![ModuleView { cell: [1, 1, 1], message_from: vec![0], ..Default::default() }],
        ..Default::default()
    };
    let samples: Vec<(&str, Vec<u8>)> = vec![
        ("bodies", encode(&bodies).unwrap()),
        (
            "view",
            encode(&ModuleView { cell: [1, 1, 1], message_from: vec![2, 3], ..Default::default() }).unwrap(),
        ),
        (
            "decision",
            encode(&ModuleDecision {
                moved_dir: 2,
                registers: vec![0.5; 4],
                message_to: vec![1],
                ..Default::default()
            })
            .unwrap(),
        ),
        ("gradient", encode(&Gradient { positive: 0.5, ..Default::default() }).unwrap()),
        ("message", encode(&NeighborMessage { value: 0.25, ..Default::default() }).unwrap()),
        (
            "gradients",
            encode(&Gradients { levels: vec![Gradient { positive: 0.5, ..Default::default() }; 2] }).unwrap(),
        ),
        (
            "messages",
            encode(&NeighborMessages {
                messages: vec![NeighborMessage { value: 0.25, ..Default::default() }],
            })
            .unwrap(),
        ),
        (
            "decisions",
            encode(&ModuleDecisions {
                decisions: vec![
                    ModuleDecision { moved_dir: 2, registers: vec![0.5; 4], ..Default::default() };
                    2
                ],
            })
            .unwrap(),
        ),
        ("state", encode(&state).unwrap()),
        ("winner", encode(&Winner { program: "(Move 0.8)".into(), ..Default::default() }).unwrap()),
        (
            "markers",
            encode(&telecube_msgs::markers::world_markers(&snap, "map", Default::default())).unwrap(),
        ),
    ];
    for (name, bytes) in samples {
        put("cdr_samples_and_their_conversions", &format!("{name}.cdr"), &bytes);
    }
    let mut rec = telecube_msgs::recording::Recorder::new(std::io::Cursor::new(Vec::new())).unwrap();
    use telecube_msgs::recording::world_qos;
    rec.write("/telecube/world/state", world_qos::STATE, 1, &state).unwrap();
    rec.write("/telecube/world/cost", world_qos::COST, 2, &Float64 { data: 1.5 }).unwrap();
    put("recordings", "small.mcap", &rec.finish().unwrap().into_inner());
}
