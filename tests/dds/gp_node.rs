//! gp_node over real DDS, with real ROS 2 Jazzy rclpy as the peer: a subscriber
//! present from the start gets statistics and the final winner; one that joins
//! after the run still gets the winner (transient-local); SIGTERM ends the node
//! cleanly.

use crate::common::{rclpy, root, scratch, KillOnDrop};
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn gp_node(extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_gp_node"))
        .current_dir(root())
        .args([
            "--ros-args",
            "--params-file",
            "params/nodes/gp_node.yaml",
            "-r",
            "__ns:=/lab",
            "-p",
            "population:=40",
        ])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("gp_node starts")
}

fn listener(python: &str, out: &PathBuf, timeout_s: u32) -> Child {
    Command::new(python)
        .current_dir(root())
        .arg("tests/interop/rclpy_gp_listener.py")
        .arg("/lab")
        .arg(timeout_s.to_string())
        .arg(out)
        .stdout(Stdio::null())
        .spawn()
        .expect("the rclpy listener starts")
}

fn read_json(p: &PathBuf) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn final_winner(got: &serde_json::Value) -> serde_json::Value {
    got["winners"]
        .as_array()
        .unwrap()
        .iter()
        .rev()
        .find(|w| !w["validation_cost"].is_null())
        .cloned()
        .unwrap_or_default()
}

#[test]
fn rclpy_receives_statistics_and_winners_early_and_late() {
    let Some(python) = rclpy() else { return };
    let dir = scratch("gp_node");
    let (early, late) = (dir.join("early.json"), dir.join("late.json"));

    // 1. A listener from the start; a run long enough for discovery to settle.
    let mut l = KillOnDrop(listener(&python, &early, 60));
    std::thread::sleep(Duration::from_secs(2));
    let mut node =
        KillOnDrop(gp_node(&["-p", "generations:=30", "-p", "seed:=4", "-p", "wait_for_subscribers:=20.0"]));
    let mut lines = BufReader::new(node.0.stdout.take().unwrap()).lines();
    let finished = lines
        .by_ref()
        .map_while(Result::ok)
        .find(|l| l.starts_with("finished: winner "))
        .expect("the run ends");
    assert!(l.0.wait().unwrap().success());
    let got = read_json(&early);
    let winner = final_winner(&got);
    assert!(finished.contains(winner["program"].as_str().unwrap()), "{finished} vs {winner}");
    assert_eq!(winner["generation"], 29);
    assert_eq!(winner["primitive_set"], "tunnel-gradient");
    assert_eq!(winner["seed"], 4);
    let stats = got["stats"].as_array().unwrap();
    assert!(!stats.is_empty(), "no statistics arrived");
    assert!(stats.windows(2).all(|w| w[0].as_u64() < w[1].as_u64()), "statistics out of order: {stats:?}");
    assert!(got["nodes"].as_array().unwrap().iter().any(|n| n == "/lab/gp_node"), "{:?}", got["nodes"]);

    // 2. The node lingers; a listener that joins now still gets the winner.
    let mut l = KillOnDrop(listener(&python, &late, 30));
    assert!(l.0.wait().unwrap().success());
    assert_eq!(final_winner(&read_json(&late))["program"], winner["program"]);

    // 3. SIGTERM ends it cleanly.
    let started = Instant::now();
    Command::new("kill").arg("-TERM").arg(node.0.id().to_string()).status().unwrap();
    let status = node.0.wait().unwrap();
    assert!(status.success(), "gp_node exited with {status}");
    assert!(started.elapsed() < Duration::from_secs(10));
}

#[test]
fn bad_parameters_are_refused_with_a_reason() {
    let out = Command::new(env!("CARGO_BIN_EXE_gp_node"))
        .current_dir(root())
        .args(["--ros-args", "-p", "task:=no/such/task.yaml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read no/such/task.yaml"));
    let out = Command::new(env!("CARGO_BIN_EXE_gp_node")).args(["--ros-args", "-p"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn waiting_for_a_subscriber_logs_no_library_error() {
    if !crate::common::in_netns() {
        return;
    }
    // Nobody subscribes: gp_node polls the subscription count for 1.5 s, then breeds.
    let args = "-p generations:=1 -p population:=4 -p linger:=false -p wait_for_subscribers:=1.5";
    let args: Vec<&str> = args.split(' ').collect();
    let node = crate::common::Proc::node(env!("CARGO_BIN_EXE_gp_node"), 31, &args);
    let (out, status) = node.finish(Duration::from_secs(60));
    assert!(status.success(), "{status}: {out:?}");
    assert!(out.iter().any(|l| l.starts_with("finished: winner")), "{out:?}");
    let errors: Vec<&String> = out.iter().filter(|l| l.contains("[ERROR")).collect();
    assert!(errors.is_empty(), "{} library error lines, the first: {:?}", errors.len(), errors.first());
}
