//! A second DDS vendor: Eclipse Cyclone DDS (`cyclonedds` from PyPI, the DDS
//! behind rmw_cyclonedds_cpp, no ROS libraries at all) decodes a module's
//! state and the world's cost as our nodes publish them, by the names and type
//! names ROS 2 puts on the wire (`rt/telecube/m004/state`,
//! `telecube_msgs::msg::dds_::ModuleState_`).

use crate::common::{in_netns, rclpy, root, scratch, Proc};
use std::time::Duration;

#[test]
fn cyclone_dds_reads_a_module_state_and_the_cost() {
    // The venv with rclpy is the one with cyclonedds (tests/interop/requirements.txt).
    let Some(python) = rclpy() else { return };
    if !in_netns() {
        return;
    }
    let domain = 37;
    let trace = scratch("vendors").join("trace.jsonl");
    // The world refuses to replace an existing trace (unless overwrite:=true).
    let _ = std::fs::remove_file(&trace);
    let _swarm = Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, &["-p", "program:=(Move 0.8)"]);
    let _world = Proc::node(
        env!("CARGO_BIN_EXE_lattice_world"),
        domain,
        &[
            "-p",
            "episodes:=0",
            "-p",
            "ticks:=100000",
            "-p",
            "tick_rate:=20.0",
            "-p",
            &format!("trace:={}", trace.display()),
        ],
    );
    let out = scratch("vendors").join("cyclone.json");
    let status = std::process::Command::new(&python)
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["tests/interop/cyclone_reader.py", "/telecube", "4"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success(), "cyclone_reader.py failed");
    let got: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let states = got["states"].as_array().unwrap();
    let costs = got["costs"].as_array().unwrap();
    assert!(states.len() >= 5 && costs.len() >= 5, "{got}");
    assert!(states.iter().all(|s| s["id"] == 4 && s["registers"].as_array().unwrap().len() == 4), "{got}");
    let ticks: Vec<u64> = states.iter().map(|s| s["tick"].as_u64().unwrap()).collect();
    assert!(ticks.windows(2).all(|w| w[1] > w[0]), "{ticks:?}");
    // What Cyclone decoded is what the world traced: module 4's state of tick t
    // has the cell of the world's state at tick t (before that tick's moves),
    // and every cost is one of the trace's.
    std::thread::sleep(Duration::from_millis(300));
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    for s in states {
        let t = s["tick"].as_u64().unwrap();
        let at =
            lines.iter().find(|l| l["state"]["tick"] == t).unwrap_or_else(|| panic!("tick {t} not traced"));
        assert_eq!(&s["cell"], &at["state"]["modules"][4]["cell"], "module 4 at tick {t}");
    }
    let traced: Vec<f64> = lines.iter().filter_map(|l| l["state"]["cost"].as_f64()).collect();
    for c in costs {
        let c = c.as_f64().unwrap();
        assert!(traced.iter().any(|t| (t - c).abs() < 1e-9), "cost {c} is not one the world traced");
    }
}
