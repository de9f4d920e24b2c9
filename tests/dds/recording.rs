//! Recording: `lattice_world` with `record` writes a rosbag2 MCAP of the live
//! run. Real Jazzy rclpy watches the live topics while rosbags, reading the
//! file on its own (its MCAP reader, types from the file's schemas), must find
//! the same messages: world states and costs, module 0's states, the swarm's
//! gradients, the GP node's statistics and winner; the standard types'
//! schemas must be Jazzy's; and Foxglove's own decoder (mcap-ros2-support)
//! must read every message too.

use crate::common::{rclpy, read_json, root, scratch, KillOnDrop, Proc};
use serde_json::Value;
use std::collections::HashSet;
use std::process::{Command, Stdio};
use std::time::Duration;

#[test]
fn a_recording_holds_what_rclpy_saw_live() {
    let Some(python) = rclpy() else { return };
    let domain = 40;
    let dir = scratch("recording");
    let (mcap, live_json, recorded_json) =
        (dir.join("live.mcap"), dir.join("live.json"), dir.join("recorded.json"));
    let _ = std::fs::remove_file(&mcap);
    let ticks = "60";
    let listener = Command::new(&python)
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["tests/interop/recording_check.py", "listen", "/telecube", ticks, "60"])
        .arg(&live_json)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let mut listener = KillOnDrop(listener);
    let _swarm = Proc::node(
        env!("CARGO_BIN_EXE_module_swarm"),
        domain,
        &["-p", "module_topics:=true", "-p", "program_file:=params/programs/tunnel-messaging.sexp"],
    );
    let record = format!("record:={}", mcap.display());
    let world = Proc::node(
        env!("CARGO_BIN_EXE_lattice_world"),
        domain,
        &["-p", &record, "-p", "episodes:=0", "-p", "ticks:=100000", "-p", "tick_rate:=30.0"],
    );
    let gp = Proc::node(
        env!("CARGO_BIN_EXE_gp_node"),
        domain,
        &[
            "--params-file",
            "params/nodes/gp_node.yaml",
            "-p",
            "population:=16",
            "-p",
            "generations:=2",
            "-p",
            "wait_for_subscribers:=20.0",
        ],
    );
    gp.expect_line("winner", Duration::from_secs(60));
    assert!(listener.0.wait().unwrap().success(), "the rclpy listener failed");
    world.signal("INT");
    let (out, status) = world.finish(Duration::from_secs(20));
    assert!(status.success(), "lattice_world: {status}");
    assert!(out.iter().any(|l| l.contains("recorded ") && l.contains("live.mcap")), "{out:#?}");

    let status = Command::new(&python)
        .current_dir(root())
        .args(["tests/interop/recording_check.py", "read"])
        .args([&mcap, &recorded_json])
        .status()
        .unwrap();
    assert!(status.success(), "rosbags could not read the recording");
    let (live, rec) = (read_json(&live_json), read_json(&recorded_json));
    // Foxglove's own reader and ROS 2 decoder (mcap-ros2-support) reads it the same.
    let foxglove_json = dir.join("foxglove.json");
    let status = Command::new(&python)
        .current_dir(root())
        .args(["tests/interop/recording_check.py", "foxglove"])
        .args([&mcap, &foxglove_json])
        .status()
        .unwrap();
    assert!(status.success(), "mcap-ros2-support could not decode the recording");
    let fox = read_json(&foxglove_json);
    assert_eq!(fox["counts"], rec["counts"], "messages per topic, Foxglove's decoder and rosbags");
    for (tick, state) in rec["state"].as_object().unwrap() {
        assert_eq!(fox["states"][tick], state["cost"], "tick {tick}'s cost");
    }
    // Each channel says what its writer offers, so `ros2 bag play` replays it so
    // (durability 1 transient local, 2 volatile; reliability 1 reliable).
    let latched = serde_json::json!([{"history": 1, "depth": 1, "reliability": 1, "durability": 1}]);
    for topic in ["/telecube/gp/winner", "/telecube/world/state", "/telecube/world/markers"] {
        assert_eq!(fox["qos"][topic], latched, "{topic}");
    }
    let flowing = serde_json::json!([{"history": 1, "depth": 10, "reliability": 1, "durability": 2}]);
    for topic in ["/telecube/world/cost", "/telecube/gp/stats", "/telecube/m000/state"] {
        assert_eq!(fox["qos"][topic], flowing, "{topic}");
    }

    // Every topic of the run, under its type.
    for (topic, ty) in [
        ("/telecube/world/state", "telecube_msgs/msg/WorldState"),
        ("/telecube/world/cost", "std_msgs/msg/Float64"),
        // The cost's one term (the tunnel's), recorded beside it.
        ("/telecube/world/cost/module_distance_to_object", "std_msgs/msg/Float64"),
        ("/telecube/world/markers", "visualization_msgs/msg/MarkerArray"),
        ("/clock", "rosgraph_msgs/msg/Clock"),
        ("/telecube/m000/state", "telecube_msgs/msg/ModuleState"),
        ("/telecube/m008/state", "telecube_msgs/msg/ModuleState"),
        ("/telecube/swarm/gradients", "telecube_msgs/msg/Gradients"),
        ("/telecube/swarm/messages", "telecube_msgs/msg/NeighborMessages"), // tunnel-messaging sends them
        ("/telecube/gp/stats", "telecube_msgs/msg/GpStats"),
        ("/telecube/gp/winner", "telecube_msgs/msg/Winner"),
    ] {
        assert_eq!(rec["types"][topic], ty, "{topic}: {}", rec["types"]);
    }
    assert_eq!(rec["differ_from_jazzy"], serde_json::json!([]), "schemas of standard types");
    assert!(rec["standard"].as_array().unwrap().iter().any(|t| t == "visualization_msgs/msg/Marker"));

    // The live messages, in the recording as they were.
    for key in ["state", "m000"] {
        let (l, r) = (live[key].as_object().unwrap(), rec[key].as_object().unwrap());
        assert!(l.len() >= 40, "rclpy saw {} {key} messages", l.len());
        for (tick, msg) in l {
            assert_eq!(r.get(tick), Some(msg), "{key} of tick {tick}");
        }
    }
    let recorded_ticks = rec["state"].as_object().unwrap();
    assert!((0..=60).all(|t| recorded_ticks.contains_key(&t.to_string())), "every tick's state recorded");
    let window = live["cost"].as_array().unwrap();
    let costs = rec["cost"].as_array().unwrap();
    assert!(costs.windows(window.len()).any(|w| w == window.as_slice()), "live costs in the recorded order");
    let recorded: HashSet<String> =
        rec["gradients"].as_array().unwrap().iter().map(Value::to_string).collect();
    let gradients = live["gradients"].as_array().unwrap();
    assert!(!gradients.is_empty());
    assert!(gradients.iter().all(|g| recorded.contains(&g.to_string())), "live gradients recorded");
    assert_eq!(rec["stats"].as_array().unwrap().len(), 2, "{}", rec["stats"]);
    // Every winner gp_node published: each generation whose best beat all
    // before it, then the final one (of the last generation).
    let mut record = f64::INFINITY;
    let mut expected = Vec::new();
    for s in rec["stats"].as_array().unwrap() {
        if s["best"].as_f64().is_some_and(|b| b < record) {
            record = s["best"].as_f64().unwrap();
            expected.push(s["generation"].clone());
        }
    }
    expected.push(serde_json::json!(1));
    let winners: Vec<Value> =
        rec["winners"].as_array().unwrap().iter().map(|w| w["generation"].clone()).collect();
    assert_eq!(winners, expected, "the recording holds every winner in order");
    for s in live["stats"].as_array().unwrap() {
        assert!(rec["stats"].as_array().unwrap().contains(s));
    }
}
