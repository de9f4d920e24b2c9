//! The launch files, checked by running what they describe: the node suite is
//! installed into an ament-style prefix (nodes/install-ament.sh), each launch
//! file from that prefix is read as `ros2 launch` would (tests/interop/
//! launch_check.py, with the real ament_index_python resolving the package),
//! and the nodes it names are started with the parameters it names, from a
//! directory outside the repository, so every file they need must come from the
//! install. Only what makes a demo end is added: one episode, a short GP run.

use crate::common::{rclpy, root, scratch, Proc};
use std::process::Command;
use std::time::Duration;

fn install(prefix: &std::path::Path) {
    let bin_dir = std::path::Path::new(env!("CARGO_BIN_EXE_lattice_world")).parent().unwrap().to_path_buf();
    let status = Command::new(root().join("nodes/install-ament.sh"))
        .arg(prefix)
        .args(["--no-build", "--bin-dir"])
        .arg(&bin_dir)
        .status()
        .unwrap();
    assert!(status.success(), "install-ament.sh failed");
}

/// (executable, args) per node of a launch file.
fn described(python: &str, prefix: &std::path::Path, launch: &str) -> Vec<(String, String, Vec<String>)> {
    let ament = match std::env::var("AMENT_PREFIX_PATH") {
        Ok(p) if !p.is_empty() => format!("{}:{p}", prefix.display()),
        _ => prefix.display().to_string(),
    };
    let out = Command::new(python)
        .env("AMENT_PREFIX_PATH", ament)
        .arg(root().join("tests/interop/launch_check.py"))
        .arg(prefix.join("share/telecube_nodes/launch").join(launch))
        .output()
        .unwrap();
    assert!(out.status.success(), "{launch}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            let args =
                v["args"].as_array().unwrap().iter().map(|a| a.as_str().unwrap().to_string()).collect();
            (v["name"].as_str().unwrap().to_string(), v["executable"].as_str().unwrap().to_string(), args)
        })
        .collect()
}

#[test]
fn every_launch_file_runs_its_nodes_from_an_ament_install() {
    let Some(python) = rclpy() else { return };
    let prefix = scratch("ament").join("install");
    install(&prefix);
    assert!(prefix.join("share/ament_index/resource_index/packages/telecube_nodes").exists());
    let elsewhere = scratch("ament").join("cwd");
    std::fs::create_dir_all(&elsewhere).unwrap();
    for (domain, task) in [(21u16, "tunnel"), (22, "filter"), (23, "sort")] {
        let nodes = described(&python, &prefix, &format!("{task}.launch.py"));
        let names: Vec<&str> = nodes.iter().map(|n| n.0.as_str()).collect();
        assert_eq!(names, ["lattice_world", "swarm", "gp_node"], "{task}");
        let mut procs = Vec::new();
        let mut world = None;
        for (name, exe, args) in &nodes {
            assert!(exe.starts_with(prefix.to_str().unwrap()), "{exe} is not from the install");
            assert!(args.iter().any(|a| a.ends_with(&format!("params/nodes/{task}.yaml"))), "{args:?}");
            let mut args: Vec<String> =
                args.iter().skip_while(|a| *a != "--ros-args").skip(1).cloned().collect();
            let extra: &[&str] = match name.as_str() {
                "lattice_world" => &["episodes:=1", "tick_rate:=0.0", "tick_deadline:=30.0"],
                "gp_node" => &["generations:=2", "population:=12", "linger:=false"],
                _ => &["wait_timeout:=30.0"],
            };
            args.extend(extra.iter().flat_map(|e| ["-p".to_string(), e.to_string()]));
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let p = Proc::node_in(exe, domain, &elsewhere, &args);
            if name == "lattice_world" {
                world = Some(p);
            } else {
                procs.push(p);
            }
        }
        let (out, status) = world.unwrap().finish(Duration::from_secs(240));
        assert!(status.success(), "{task}: lattice_world {status}: {out:?}");
        let summary = out.iter().find(|l| l.starts_with("episode 0")).unwrap_or_else(|| panic!("{out:?}"));
        assert!(summary.contains("0 missed decisions, 0 gradient mismatches"), "{task}: {summary}");
    }
}
