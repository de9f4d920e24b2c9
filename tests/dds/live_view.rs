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

/// What tests/interop/foxglove_abuse.py did in `mode` against `port`.
fn abuse(python: &str, mode: &str, port: &str, args: &[&str]) -> serde_json::Value {
    let out = scratch("live_view_abuse").join(format!("{mode}-{port}.json"));
    let status = Command::new(python)
        .current_dir(root())
        .arg("tests/interop/foxglove_abuse.py")
        .args([mode, &format!("ws://127.0.0.1:{port}")])
        .args(args)
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success(), "foxglove_abuse.py {mode} failed");
    read_json(&out)
}

fn rss_mb(pid: u32) -> f64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let kb: f64 = status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))
        .unwrap()
        .split_whitespace()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    kb / 1024.0
}

/// Ticks a second four viewers saw the world make (first to last state, over
/// `seconds`), and whether the server closed any of them.
fn watched(python: &str, port: &str, seconds: f64) -> (f64, u64) {
    let w = abuse(python, "watch", port, &["4", &seconds.to_string()]);
    let viewers = w["viewers"].as_array().unwrap();
    let closed = viewers.iter().filter(|v| v["closed"] == true).count() as u64;
    let rate = viewers
        .iter()
        .filter_map(|v| {
            let t = v["ticks"].as_array()?;
            Some((t.last()?.as_f64()? - t.first()?.as_f64()?) / seconds)
        })
        .fold(0.0, f64::max);
    (rate, closed)
}

/// The live view under abuse, the world at full speed (tick_rate 0) with at
/// most 256 file descriptors: viewers are never closed for the per-tick time
/// messages; 300 connections that never start a handshake neither exhaust
/// the descriptors nor stop the server accepting (64 at most are held, for
/// 10 s at most); 10 connections each sending 60 MB of an unfinished message
/// are closed at 1 MiB and the world's memory stays where it was; a
/// subscribe to 100,000 unknown channels is refused whole (over 1 MiB), and
/// one to 20,000 is one status and one line in the log. After each,
/// four viewers are served. Figures (ticks/s, memory) go to stderr.
#[test]
fn the_live_view_holds_under_abuse() {
    let Some(python) = rclpy() else { return };
    let domain = 115;
    let port = "18766";
    let _swarm = Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, &["-p", "program:=(Move (RandDir))"]);
    let world = Command::new("prlimit")
        .arg("--nofile=256:256")
        .arg(env!("CARGO_BIN_EXE_lattice_world"))
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args([
            "--ros-args",
            "-p",
            &format!("foxglove_port:={port}"),
            "-p",
            "ticks:=100000000",
            "-p",
            "tick_rate:=0.0",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let world = Proc::from_child(world);
    world.expect_line("live view on ws://127.0.0.1:", Duration::from_secs(20));
    let pid = world.child.id();
    std::thread::sleep(Duration::from_secs(2));
    let (alone, closed) = watched(&python, port, 3.0);
    let base_rss = rss_mb(pid);
    eprintln!("four viewers alone: {alone:.0} ticks/s, {base_rss:.1} MB");
    assert_eq!(closed, 0, "viewers closed at full speed (per-tick time messages)");
    assert!(alone > 0.0, "the viewers saw no tick");

    let half = abuse(&python, "halfopen", port, &["300", "3"]);
    eprintln!("300 half-open connections: {half}; {:.1} MB", rss_mb(pid));
    assert_eq!(half["opened"], 300, "{half}");
    assert!(half["closed_by_server"].as_u64().unwrap() >= 300 - 64, "{half}");
    let (rate, closed) = watched(&python, port, 3.0);
    eprintln!("after them: {rate:.0} ticks/s");
    assert!(closed == 0 && rate > 0.0, "after half-open connections: {closed} closed, {rate} ticks/s");

    let frag = abuse(&python, "fragments", port, &["10", "60"]);
    let rss = rss_mb(pid);
    eprintln!("10 unfinished 60 MB messages: {frag}; {rss:.1} MB (from {base_rss:.1})");
    assert_eq!(frag["closed_by_server"], 10, "{frag}");
    assert!(frag["sent_mb"].as_array().unwrap().iter().all(|m| m.as_u64().unwrap() < 60), "{frag}");
    assert!(rss < base_rss + 50.0, "memory under unfinished messages: {base_rss:.1} -> {rss:.1} MB");

    // 100,000 ids make a request over the 1 MiB a client message may be: it is
    // refused whole, the client closed; 20,000 are one status and one line.
    let unknown = abuse(&python, "unknown", port, &["100000"]);
    eprintln!("100,000 unknown channels: {unknown}");
    assert_eq!(unknown["closed"], true, "{unknown}");
    let unknown = abuse(&python, "unknown", port, &["20000"]);
    eprintln!("20,000 unknown channels: {unknown}");
    assert!(unknown["closed"] == false && unknown["statuses"] == 1, "{unknown}");
    let (rate, closed) = watched(&python, port, 3.0);
    eprintln!("after it all: {rate:.0} ticks/s, {:.1} MB", rss_mb(pid));
    assert!(closed == 0 && rate > 0.0, "{closed} closed, {rate} ticks/s");

    world.signal("INT");
    let (lines, _) = world.finish(Duration::from_secs(20));
    let said: Vec<&String> = lines.iter().filter(|l| l.contains("unknown channel")).collect();
    assert!(said.len() <= 1, "{} lines about unknown channels: {:?}", said.len(), &said[..said.len().min(3)]);
    let errors: Vec<&String> = lines.iter().filter(|l| l.contains("ERROR")).take(5).collect();
    assert!(errors.is_empty(), "{errors:?}");
}
