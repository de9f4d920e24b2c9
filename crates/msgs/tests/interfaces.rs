//! Each Rust type against its `.msg` / `.srv` text, and our CDR bytes against two
//! independent implementations: rosbags (pure Python) and real ROS 2 Jazzy rclpy
//! with telecube_msgs built by rosidl (both set up by tests/interop/setup.sh).

use serde::Serialize;
use std::path::PathBuf;
use telecube_msgs::*;

fn package() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../msgs/telecube_msgs")
}

/// Fields of a `.msg` text (or one half of a `.srv`) as (name, type). Comments
/// are dropped; a constant (`type NAME=value`) is skipped; a default value
/// (`type name value`) is ignored. Bounds stay part of the type (`string<=10`).
fn parse_fields(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (ty, rest) =
            line.split_once(char::is_whitespace).unwrap_or_else(|| panic!("no field name in {line:?}"));
        let rest = rest.trim();
        if let Some((name, _)) = rest.split_once('=') {
            let name = name.trim();
            if !name.is_empty()
                && name.chars().all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
            {
                continue; // NAME=value: a constant
            }
        }
        let name = rest.split_whitespace().next().expect("field name");
        out.push((name.to_string(), ty.trim_start_matches("telecube_msgs/").to_string()));
    }
    out
}

fn rust_fields<T: RosMessage>() -> Vec<(String, String)> {
    T::fields().into_iter().map(|(n, t)| (n.to_string(), t)).collect()
}

fn msg<T: RosMessage>() {
    let text = std::fs::read_to_string(package().join(format!("msg/{}.msg", T::NAME))).unwrap();
    assert_eq!(rust_fields::<T>(), parse_fields(&text), "{} differs from its .msg", T::NAME);
}

fn srv<Req: RosMessage, Resp: RosMessage>(name: &str) {
    let text = std::fs::read_to_string(package().join(format!("srv/{name}.srv"))).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let split = lines.iter().position(|l| l.trim() == "---").expect("a .srv has a --- line");
    let (req, resp) = (lines[..split].join("\n"), lines[split + 1..].join("\n"));
    assert_eq!(rust_fields::<Req>(), parse_fields(&req), "{name} request");
    assert_eq!(rust_fields::<Resp>(), parse_fields(&resp), "{name} response");
}

/// An `.action` file: goal, result and feedback, split by `---` lines.
fn action<Goal: RosMessage, Res: RosMessage, Feedback: RosMessage>(name: &str) {
    let text = std::fs::read_to_string(package().join(format!("action/{name}.action"))).unwrap();
    let parts: Vec<String> = text.split("\n---\n").map(str::to_string).collect();
    assert_eq!(parts.len(), 3, "{name}.action has goal, result and feedback");
    assert_eq!(rust_fields::<Goal>(), parse_fields(&parts[0]), "{name} goal");
    assert_eq!(rust_fields::<Res>(), parse_fields(&parts[1]), "{name} result");
    assert_eq!(rust_fields::<Feedback>(), parse_fields(&parts[2]), "{name} feedback");
}

#[test]
fn the_msg_parser_handles_constants_defaults_and_bounds() {
    let text = "# c\nint32 FOO=3\nstring NAME = \"a=b\"\nint32 x 5 # default\nstring<=10 label\nint32[<=5] small\nfloat64[] v";
    let got: Vec<String> = parse_fields(text).into_iter().map(|(n, t)| format!("{t} {n}")).collect();
    assert_eq!(got, ["int32 x", "string<=10 label", "int32[<=5] small", "float64[] v"]);
}

#[test]
fn every_rust_type_matches_its_interface_file() {
    msg::<ModuleState>();
    msg::<ObjectState>();
    msg::<WorldState>();
    msg::<NeighborMessage>();
    msg::<Gradient>();
    msg::<Winner>();
    msg::<GpStats>();
    msg::<ModuleView>();
    msg::<WorldBodies>();
    msg::<ModuleDecision>();
    msg::<Gradients>();
    msg::<NeighborMessages>();
    msg::<ModuleDecisions>();
    srv::<ResetRequest, ResetResponse>("Reset");
    srv::<StepRequest, StepResponse>("Step");
    action::<EvaluateGoal, EvaluateResult, EvaluateFeedback>("Evaluate");
}

#[test]
fn every_interface_file_has_a_rust_type_and_is_built() {
    let cmake = std::fs::read_to_string(package().join("CMakeLists.txt")).unwrap();
    let mut files: Vec<String> = ["msg", "srv", "action"]
        .iter()
        .flat_map(|d| {
            std::fs::read_dir(package().join(d))
                .unwrap()
                .map(move |e| format!("{d}/{}", e.unwrap().file_name().to_string_lossy()))
        })
        .collect();
    files.sort();
    let known = [
        "action/Evaluate.action",
        "msg/GpStats.msg",
        "msg/Gradient.msg",
        "msg/Gradients.msg",
        "msg/ModuleDecision.msg",
        "msg/ModuleDecisions.msg",
        "msg/ModuleState.msg",
        "msg/ModuleView.msg",
        "msg/NeighborMessage.msg",
        "msg/NeighborMessages.msg",
        "msg/ObjectState.msg",
        "msg/Winner.msg",
        "msg/WorldBodies.msg",
        "msg/WorldState.msg",
        "srv/Reset.srv",
        "srv/Step.srv",
    ];
    assert_eq!(files, known);
    for f in known {
        assert!(cmake.contains(&format!("\"{f}\"")), "{f} is not in rosidl_generate_interfaces");
    }
}

/// One sample: the interface ("msg/Name" or "srv/Name_Request"), our bytes, the values.
struct Sample {
    interface: &'static str,
    bytes: Vec<u8>,
    value: serde_json::Value,
}

fn sample<T: Serialize>(interface: &'static str, v: &T) -> Sample {
    Sample { interface, bytes: encode(v).unwrap(), value: serde_json::to_value(v).unwrap() }
}

/// Every type, with awkward values (negative cells, empty and non-empty
/// sequences, strings of odd length, extreme integers) to exercise CDR alignment.
fn samples() -> Vec<Sample> {
    let module = ModuleState {
        tick: 42,
        id: 7,
        cell: [3, -1, 1],
        arms: 0b10_0001,
        latches: 4,
        registers: vec![0.25, -1.5, 1e300],
        gradient_positive: 0.9,
        gradient_negative: 0.0,
    };
    let object = ObjectState { cell: [12, -1, 0], value: 0.75, embedded: true };
    let world = WorldState {
        tick: 42,
        task: "tun".into(),
        size: [40, 10, 2],
        modules: vec![module.clone(), ModuleState { id: 8, ..Default::default() }],
        objects: vec![object.clone()],
        cost: 98.75,
        walls: vec![5, -1, 0, 6, -1, 0],
    };
    vec![
        sample("msg/ModuleState", &module),
        sample("msg/ObjectState", &object),
        sample("msg/WorldState", &world),
        sample(
            "msg/NeighborMessage",
            &NeighborMessage {
                episode: 2,
                tick: 3,
                from_module: 1,
                to_module: 2,
                seq: 1,
                face: 5,
                kind: 1,
                value: -0.5,
            },
        ),
        sample(
            "msg/Gradient",
            &Gradient {
                episode: 1,
                tick: 9,
                module_id: 4,
                cell: [0, 9, 1],
                positive: 0.7,
                negative: 0.1,
                emits_positive: true,
                emits_negative: false,
            },
        ),
        sample(
            "msg/ModuleView",
            &ModuleView {
                episode: 3,
                tick: 17,
                module_id: 5,
                cell: [2, 3, 4],
                arms: 1,
                latches: 0b11,
                message_from: vec![4, 4, 6],
            },
        ),
        sample(
            "msg/WorldBodies",
            &WorldBodies {
                episode: 3,
                seed: u64::MAX - 1,
                tick: 17,
                size: [8, 8, 7],
                registers: 4,
                message_types: 2,
                sensor_range: 2,
                gradient_range: 5,
                gradient_decay: 0.1,
                body_cells: vec![1, 3, 4, 2, -1, 4],
                body_kinds: vec![BODY_MODULE, BODY_EMBEDDED_OBJECT],
                body_ids: vec![4, 0],
                body_values: vec![0.0, 0.625],
                silent: vec![9],
                views: vec![
                    ModuleView { episode: 3, tick: 17, module_id: 4, cell: [1, 3, 4], ..Default::default() },
                    ModuleView { module_id: 5, arms: 0b11, message_from: vec![4], ..Default::default() },
                ],
            },
        ),
        sample(
            "msg/Gradients",
            &Gradients {
                levels: vec![
                    Gradient {
                        episode: 1,
                        tick: 9,
                        module_id: 4,
                        cell: [0, 9, 1],
                        positive: 0.7,
                        negative: 0.1,
                        emits_positive: false,
                        emits_negative: true,
                    },
                    Gradient { module_id: 5, cell: [-1, 0, 0], negative: 1.0, ..Default::default() },
                ],
            },
        ),
        sample(
            "msg/NeighborMessages",
            &NeighborMessages {
                messages: vec![
                    NeighborMessage {
                        episode: 2,
                        tick: 3,
                        from_module: 1,
                        to_module: 2,
                        seq: 0,
                        face: 5,
                        kind: 1,
                        value: -0.5,
                    },
                    NeighborMessage {
                        from_module: 1,
                        to_module: 0,
                        seq: 1,
                        value: 1.0,
                        ..Default::default()
                    },
                ],
            },
        ),
        sample(
            "msg/ModuleDecisions",
            &ModuleDecisions {
                decisions: vec![
                    ModuleDecision {
                        episode: 3,
                        tick: 17,
                        module_id: 5,
                        moved_dir: 2,
                        registers: vec![0.5],
                        ..Default::default()
                    },
                    ModuleDecision {
                        module_id: 6,
                        pushed_object: 7,
                        message_to: vec![5],
                        ..Default::default()
                    },
                ],
            },
        ),
        sample("msg/ModuleDecisions", &ModuleDecisions::default()),
        sample(
            "msg/ModuleDecision",
            &ModuleDecision {
                episode: 3,
                tick: 17,
                module_id: 5,
                arms: 0b100,
                latches: 0,
                moved_dir: -1,
                pushed_object: i64::MIN,
                latches_before: 1,
                emit_positive: true,
                emit_negative: false,
                exhausted: true,
                registers: vec![1.0, f64::MAX],
                gradient_positive: 0.5,
                gradient_negative: 0.25,
                message_to: vec![4, 6, 4],
            },
        ),
        sample(
            "msg/Winner",
            &Winner {
                program: "(If (ReadSensorShouldPass 0.0) (Move 1.0) (Move 0.4))".into(),
                cost: 1.5,
                validation_cost: 2.25,
                generation: 149,
                primitive_set: "membrane-shouldpass".into(),
                task: "filter".into(),
                seed: u64::MAX,
            },
        ),
        sample(
            "msg/GpStats",
            &GpStats {
                generation: 3,
                best: 12.5,
                mean: 80.25,
                median: 75.0,
                worst: 190.0,
                best_size: 31,
                best_depth: 9,
                mean_size: 27.5,
                diversity: 0.98,
                evaluations_per_second: 3500.0,
                module_ticks_per_second: 1.9e7,
            },
        ),
        sample("srv/Reset_Request", &ResetRequest { task_file: "params/tasks/sort.yaml".into(), seed: 11 }),
        sample("srv/Reset_Response", &ResetResponse { success: false, message: "no such file".into() }),
        sample("srv/Step_Request", &StepRequest { ticks: 5 }),
        sample("srv/Step_Response", &StepResponse { success: true, tick: 1 << 40, cost: 3.0 }),
        sample(
            "action/Evaluate_Goal",
            &EvaluateGoal {
                task: "name: tunnel\nticks: 200\n".into(),
                primitives: "name: p\n".into(),
                budget: 500,
                trials: 3,
                seed: u64::MAX - 7,
                programs: vec!["(Move 4)".into(), "(If (HasNeighbor 2) (Move 5) (Move 4))".into()],
                digest: "ab".repeat(32),
            },
        ),
        sample(
            "action/Evaluate_Result",
            &EvaluateResult {
                costs: vec![1.5, f64::MAX, 0.0],
                module_ticks: 1 << 33,
                cores: 2,
                error: String::new(),
            },
        ),
        sample("action/Evaluate_Feedback", &EvaluateFeedback { done: 7, total: 40, cores: 16 }),
    ]
}

/// Decodes bytes as the Rust type of `interface`, back to JSON values.
fn decode_as(interface: &str, bytes: &[u8]) -> serde_json::Value {
    fn as_json<T: RosMessage>(bytes: &[u8]) -> serde_json::Value {
        serde_json::to_value(decode::<T>(bytes).unwrap()).unwrap()
    }
    match interface {
        "msg/ModuleState" => as_json::<ModuleState>(bytes),
        "msg/ObjectState" => as_json::<ObjectState>(bytes),
        "msg/WorldState" => as_json::<WorldState>(bytes),
        "msg/NeighborMessage" => as_json::<NeighborMessage>(bytes),
        "msg/Gradient" => as_json::<Gradient>(bytes),
        "msg/Winner" => as_json::<Winner>(bytes),
        "msg/GpStats" => as_json::<GpStats>(bytes),
        "msg/ModuleView" => as_json::<ModuleView>(bytes),
        "msg/WorldBodies" => as_json::<WorldBodies>(bytes),
        "msg/ModuleDecision" => as_json::<ModuleDecision>(bytes),
        "msg/Gradients" => as_json::<Gradients>(bytes),
        "msg/NeighborMessages" => as_json::<NeighborMessages>(bytes),
        "msg/ModuleDecisions" => as_json::<ModuleDecisions>(bytes),
        "srv/Reset_Request" => as_json::<ResetRequest>(bytes),
        "srv/Reset_Response" => as_json::<ResetResponse>(bytes),
        "srv/Step_Request" => as_json::<StepRequest>(bytes),
        "srv/Step_Response" => as_json::<StepResponse>(bytes),
        "action/Evaluate_Goal" => as_json::<EvaluateGoal>(bytes),
        "action/Evaluate_Result" => as_json::<EvaluateResult>(bytes),
        "action/Evaluate_Feedback" => as_json::<EvaluateFeedback>(bytes),
        other => panic!("no Rust type for {other}"),
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(text: &str) -> Vec<u8> {
    (0..text.len()).step_by(2).map(|i| u8::from_str_radix(&text[i..i + 2], 16).unwrap()).collect()
}

/// The interop peer's Python, or None (then the test is skipped, unless
/// TELECUBE_REQUIRE_INTEROP=1, as `./.ci/test` sets, makes that a failure).
fn peer(var: &str) -> Option<String> {
    let python = std::env::var("TELECUBE_PYTHON").ok().filter(|_| std::env::var(var).is_ok());
    if python.is_none() {
        let required = std::env::var("TELECUBE_REQUIRE_INTEROP").is_ok_and(|v| v == "1");
        assert!(!required, "{var} is not set but TELECUBE_REQUIRE_INTEROP=1: run tests/interop/setup.sh");
        eprintln!("skipped: {var} is not set (./.ci/test sets it up with tests/interop/setup.sh)");
    }
    python
}

/// Runs a peer script on our samples; returns the bytes the peer wrote for each.
fn run_peer(python: &str, script: &str, extra: &[PathBuf]) -> Vec<Vec<u8>> {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(script.trim_end_matches(".py"));
    std::fs::create_dir_all(&dir).unwrap();
    let cases: Vec<serde_json::Value> = samples()
        .iter()
        .map(|s| serde_json::json!({"interface": s.interface, "hex": hex(&s.bytes), "value": s.value}))
        .collect();
    let (input, output) = (dir.join("cases.json"), dir.join("theirs.json"));
    std::fs::write(&input, serde_json::to_string(&cases).unwrap()).unwrap();
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/interop").join(script);
    let out =
        std::process::Command::new(python).arg(&path).args(extra).arg(&input).arg(&output).output().unwrap();
    assert!(
        out.status.success(),
        "{script} disagrees:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains(&format!("{} messages agree", cases.len())));
    let theirs: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    assert_eq!(theirs.len(), cases.len());
    theirs.iter().map(|t| unhex(t["hex"].as_str().unwrap())).collect()
}

/// rosbags decodes our bytes to the same values, and its own encoding of the
/// values is byte for byte ours (rosbags zeroes padding, as we do).
#[test]
fn rosbags_agrees_with_our_cdr() {
    let Some(python) = peer("TELECUBE_PYTHON") else { return };
    let theirs = run_peer(&python, "rosbags_check.py", &[package()]);
    for (s, t) in samples().iter().zip(&theirs) {
        assert_eq!(&s.bytes, t, "{}: rosbags writes other bytes", s.interface);
    }
}

/// Real rclpy decodes our bytes to the same values, and we decode rclpy's bytes
/// to ours. (Bytes may differ in padding, which Fast CDR leaves unzeroed.)
#[test]
fn rclpy_agrees_with_our_cdr() {
    let Some(python) = peer("TELECUBE_ROS_PREFIX") else { return };
    let theirs = run_peer(&python, "rclpy_check.py", &[]);
    for (s, t) in samples().iter().zip(&theirs) {
        assert_eq!(decode_as(s.interface, t), s.value, "{} from rclpy", s.interface);
    }
}
