//! Each Rust type against its `.msg` / `.srv` text, and our CDR bytes against an
//! independent implementation (rosbags, a pure-Python ROS 2 CDR codec).

use std::path::PathBuf;
use telecube_msgs::*;

fn package() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../msgs/telecube_msgs")
}

/// Fields of a `.msg` text (or one half of a `.srv`): `type name`, comments and
/// constants (`type NAME=value`) skipped.
fn parse_fields(text: &str) -> Vec<(String, String)> {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty() && !l.contains('='))
        .map(|l| {
            let mut parts = l.split_whitespace();
            let ty = parts.next().unwrap().to_string();
            let name = parts.next().unwrap_or_else(|| panic!("no field name in {l:?}")).to_string();
            (name, ty.trim_start_matches("telecube_msgs/").to_string())
        })
        .collect()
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
    let (req, resp) = text.split_once("---").expect("a .srv has a --- line");
    assert_eq!(rust_fields::<Req>(), parse_fields(req), "{name} request");
    assert_eq!(rust_fields::<Resp>(), parse_fields(resp), "{name} response");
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
    srv::<ResetRequest, ResetResponse>("Reset");
    srv::<StepRequest, StepResponse>("Step");
}

#[test]
fn every_interface_file_has_a_rust_type_and_is_built() {
    let cmake = std::fs::read_to_string(package().join("CMakeLists.txt")).unwrap();
    let mut files: Vec<String> = ["msg", "srv"]
        .iter()
        .flat_map(|d| {
            std::fs::read_dir(package().join(d))
                .unwrap()
                .map(move |e| format!("{d}/{}", e.unwrap().file_name().to_string_lossy()))
        })
        .collect();
    files.sort();
    let known = [
        "msg/GpStats.msg",
        "msg/Gradient.msg",
        "msg/ModuleState.msg",
        "msg/NeighborMessage.msg",
        "msg/ObjectState.msg",
        "msg/Winner.msg",
        "msg/WorldState.msg",
        "srv/Reset.srv",
        "srv/Step.srv",
    ];
    assert_eq!(files, known);
    for f in known {
        assert!(cmake.contains(&format!("\"{f}\"")), "{f} is not in rosidl_generate_interfaces");
    }
}

/// The sample values again, as typed Rust values, keyed by type name: what
/// rclpy's bytes must decode to.
fn decode_as(name: &str, bytes: &[u8]) -> serde_json::Value {
    match name {
        "ModuleState" => serde_json::to_value(decode::<ModuleState>(bytes).unwrap()).unwrap(),
        "WorldState" => serde_json::to_value(decode::<WorldState>(bytes).unwrap()).unwrap(),
        "Winner" => serde_json::to_value(decode::<Winner>(bytes).unwrap()).unwrap(),
        "NeighborMessage" => serde_json::to_value(decode::<NeighborMessage>(bytes).unwrap()).unwrap(),
        other => panic!("no sample of {other}"),
    }
}

/// Sample messages with awkward values (negative cells, empty and non-empty
/// sequences, strings of odd length) to exercise CDR alignment.
fn samples() -> Vec<(&'static str, Vec<u8>, serde_json::Value)> {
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
    let world = WorldState {
        tick: 42,
        task: "tun".into(),
        size: [40, 10, 2],
        modules: vec![module.clone(), ModuleState { id: 8, ..Default::default() }],
        objects: vec![ObjectState { cell: [12, -1, 0], value: 1.0, embedded: true }],
        cost: 98.75,
    };
    let winner = Winner {
        program: "(If (ReadSensorShouldPass 0.0) (Move 1.0) (Move 0.4))".into(),
        cost: 1.5,
        validation_cost: 2.25,
        generation: 149,
        primitive_set: "membrane-shouldpass".into(),
        task: "filter".into(),
        seed: u64::MAX,
    };
    let message = NeighborMessage { tick: 3, from_module: 1, to_module: 2, face: 5, kind: 1, value: -0.5 };
    vec![
        ("ModuleState", encode(&module).unwrap(), serde_json::to_value(&module).unwrap()),
        ("WorldState", encode(&world).unwrap(), serde_json::to_value(&world).unwrap()),
        ("Winner", encode(&winner).unwrap(), serde_json::to_value(&winner).unwrap()),
        ("NeighborMessage", encode(&message).unwrap(), serde_json::to_value(&message).unwrap()),
    ]
}

/// rosbags reads our bytes back to the same values and writes the same bytes.
/// Runs when TELECUBE_PYTHON names a Python with rosbags (`./.ci/test` makes one).
#[test]
fn rosbags_agrees_with_our_cdr() {
    let Ok(python) = std::env::var("TELECUBE_PYTHON") else {
        eprintln!(
            "TELECUBE_PYTHON is not set: run ./.ci/test, which installs rosbags into .venv and sets it"
        );
        return;
    };
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/test-tmp/rosbags");
    std::fs::create_dir_all(&dir).unwrap();
    let cases: Vec<serde_json::Value> = samples()
        .into_iter()
        .map(|(name, bytes, value)| serde_json::json!({"type": name, "hex": bytes.iter().map(|b| format!("{b:02x}")).collect::<String>(), "value": value}))
        .collect();
    let input = dir.join("cases.json");
    std::fs::write(&input, serde_json::to_string(&cases).unwrap()).unwrap();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/interop/rosbags_check.py");
    let out = std::process::Command::new(&python).arg(&script).arg(package()).arg(&input).output().unwrap();
    assert!(
        out.status.success(),
        "rosbags disagrees:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("4 messages agree"));
}

/// Real ROS 2 Jazzy rclpy, with telecube_msgs built by rosidl, reads our bytes
/// back to the same values, and we read rclpy's bytes back to ours.
/// Runs when TELECUBE_ROS_PREFIX names that build (`./.ci/test` makes it).
#[test]
fn rclpy_agrees_with_our_cdr() {
    let (Ok(python), Ok(_)) = (std::env::var("TELECUBE_PYTHON"), std::env::var("TELECUBE_ROS_PREFIX")) else {
        eprintln!("TELECUBE_ROS_PREFIX is not set: run ./.ci/test, which builds telecube_msgs for rclpy");
        return;
    };
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/test-tmp/rclpy");
    std::fs::create_dir_all(&dir).unwrap();
    let samples = samples();
    let cases: Vec<serde_json::Value> = samples
        .iter()
        .map(|(name, bytes, value)| serde_json::json!({"type": name, "hex": bytes.iter().map(|b| format!("{b:02x}")).collect::<String>(), "value": value}))
        .collect();
    let (input, output) = (dir.join("cases.json"), dir.join("rclpy.json"));
    std::fs::write(&input, serde_json::to_string(&cases).unwrap()).unwrap();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/interop/rclpy_check.py");
    let out = std::process::Command::new(&python).arg(&script).arg(&input).arg(&output).output().unwrap();
    assert!(
        out.status.success(),
        "rclpy disagrees:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let theirs: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    assert_eq!(theirs.len(), samples.len());
    for ((name, _, value), t) in samples.iter().zip(&theirs) {
        let hex = t["hex"].as_str().unwrap();
        let bytes: Vec<u8> =
            (0..hex.len()).step_by(2).map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap()).collect();
        assert_eq!(&decode_as(name, &bytes), value, "{name} from rclpy");
    }
}
