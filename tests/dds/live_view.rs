//! The world's live view without ROS: with `foxglove_port`, a client of the
//! Foxglove WebSocket protocol (Python `websockets`, as Foxglove and
//! Lichtblick speak it) gets the server's info, the world's topics advertised
//! with their ROS 2 schemas, and, decoding each message with its advertised
//! schema (Foxglove's own decoder), the same world states real rclpy reads
//! over DDS at the same time.

use crate::common::{rclpy, read_json, root, scratch, KillOnDrop, Proc};
use std::process::{Command, Stdio};
use std::time::Duration;

/// What tests/interop/foxglove_view.py saw on `ws://127.0.0.1:PORT` in `seconds`.
fn foxglove_view(python: &str, port: &str, seconds: u32, out: &std::path::Path) -> serde_json::Value {
    let status = Command::new(python)
        .current_dir(root())
        .args(["tests/interop/foxglove_view.py", &format!("ws://127.0.0.1:{port}"), &seconds.to_string()])
        .arg(out)
        .status()
        .unwrap();
    assert!(status.success(), "the WebSocket client failed");
    read_json(out)
}

#[test]
fn a_foxglove_client_sees_what_dds_carries() {
    let Some(python) = rclpy() else { return };
    let domain = 104;
    let port = "18764";
    let dir = scratch("live_view");
    std::fs::create_dir_all(&dir).unwrap();
    let (dds_json, view_json) = (dir.join("dds.json"), dir.join("view.json"));
    let _swarm = Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, &["-p", "program:=(Move 0.8)"]);
    let world = Proc::node(
        env!("CARGO_BIN_EXE_lattice_world"),
        domain,
        &["-p", &format!("foxglove_port:={port}"), "-p", "ticks:=100000", "-p", "tick_rate:=20.0"],
    );
    let said = world.expect_line("live view on ws://127.0.0.1:", Duration::from_secs(20));
    assert!(said.contains(&format!(":{port} ")), "{said}");
    // rclpy over DDS and the WebSocket client, side by side for the same ticks.
    let listener = Command::new(&python)
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["tests/interop/recording_check.py", "listen", "/telecube", "100000", "8"])
        .arg(&dds_json)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let mut listener = KillOnDrop(listener);
    let view = foxglove_view(&python, port, 6, &view_json);
    assert!(listener.0.wait().unwrap().success(), "the rclpy listener failed");
    let dds = read_json(&dds_json);

    assert_eq!(view["subprotocol"], "foxglove.sdk.v1");
    assert_eq!(view["server"]["name"], "lattice_world", "{}", view["server"]);
    for (topic, ty) in [
        ("/telecube/world/state", "telecube_msgs/msg/WorldState"),
        ("/telecube/world/markers", "visualization_msgs/msg/MarkerArray"),
        ("/telecube/world/cost", "std_msgs/msg/Float64"),
        ("/clock", "rosgraph_msgs/msg/Clock"),
    ] {
        let c = &view["channels"][topic];
        assert_eq!(c["schemaName"], ty, "{topic}: {}", view["channels"]);
        assert_eq!((c["encoding"].as_str(), c["schemaEncoding"].as_str()), (Some("cdr"), Some("ros2msg")));
        assert!(view["counts"][topic].as_u64().unwrap_or(0) > 10, "{topic}: {}", view["counts"]);
    }
    assert!(view["times"].as_u64().unwrap() > 10, "the server tells the simulated time");
    // The same ticks' states, equal field by field.
    let (over_dds, over_ws) = (dds["state"].as_object().unwrap(), view["state"].as_object().unwrap());
    let both: Vec<&String> = over_ws.keys().filter(|t| over_dds.contains_key(*t)).collect();
    assert!(both.len() >= 20, "{} ticks seen by both", both.len());
    for tick in both {
        assert_eq!(over_ws[tick], over_dds[tick], "tick {tick}");
    }
}

/// A viewer that connects to a paused world sees where it stands (the
/// WebSocket server latches nothing: the world sends the state again to a
/// client that subscribes during the pause).
#[test]
fn a_foxglove_client_that_connects_during_a_pause_sees_the_world() {
    let Some(python) = rclpy() else { return };
    let domain = 105;
    let port = "18765";
    let view_json = scratch("live_view").join("paused.json");
    std::fs::create_dir_all(view_json.parent().unwrap()).unwrap();
    let world = Proc::node(
        env!("CARGO_BIN_EXE_lattice_world"),
        domain,
        &["-p", &format!("foxglove_port:={port}"), "-p", "start_paused:=true"],
    );
    world.expect_line("live view on ws://127.0.0.1:", Duration::from_secs(20));
    std::thread::sleep(Duration::from_secs(1));
    let view = foxglove_view(&python, port, 3, &view_json);
    assert!(view["state"]["0"].is_object(), "the layout, tick 0: {}", view["counts"]);
    assert!(view["counts"]["/telecube/world/markers"].as_u64().unwrap_or(0) >= 1, "{}", view["counts"]);
}
