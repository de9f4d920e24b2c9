//! A ROS 2 workspace, as a user would make one: `msgs/telecube_msgs` built by
//! colcon (from PyPI, with the Jazzy rosidl generators), the node suite
//! installed beside it by nodes/install-ament.sh, both found through the
//! workspace's setup script. Then the launch files, checked by running what
//! they describe: each one from the install is read as `ros2 launch` would
//! (tests/interop/launch_check.py, with the real ament_index_python resolving
//! the package), and the nodes it names are started with the parameters it
//! names, from a directory outside the repository, so every file they need
//! must come from the install. Only what makes a demo end is added: one
//! episode, a short GP run.

use crate::common::{rclpy, root, scratch, summaries, Proc};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::Duration;

/// The workspace (built once for all tests) and the environment its setup
/// scripts make.
fn workspace(python: &str) -> &'static (PathBuf, BTreeMap<String, String>) {
    static WS: OnceLock<(PathBuf, BTreeMap<String, String>)> = OnceLock::new();
    WS.get_or_init(|| {
        let ws = scratch("colcon_ws");
        let _ = std::fs::remove_dir_all(ws.join("src"));
        std::fs::create_dir_all(ws.join("src")).unwrap();
        let status =
            Command::new("cp").arg("-r").arg(root().join("msgs/telecube_msgs")).arg(ws.join("src")).status();
        assert!(status.unwrap().success());
        let venv = Path::new(python).parent().unwrap().parent().unwrap();
        let path = format!("{}:{}", venv.join("bin").display(), std::env::var("PATH").unwrap_or_default());
        let out = Command::new(venv.join("bin/colcon"))
            .current_dir(&ws)
            .env("AMENT_PREFIX_PATH", venv)
            .env("CMAKE_PREFIX_PATH", venv)
            .env("PATH", &path)
            .args(["build", "--packages-select", "telecube_msgs", "--cmake-args"])
            .arg(format!("-DPython3_EXECUTABLE={python}"))
            .arg("-DBUILD_TESTING=OFF")
            .output()
            .unwrap();
        assert!(out.status.success(), "colcon build: {}", String::from_utf8_lossy(&out.stdout));
        install(&ws.join("install/telecube_nodes"));
        // Only what the workspace's setup scripts (and the venv) provide.
        let out = Command::new("env")
            .arg("-i")
            .arg(format!("HOME={}", std::env::var("HOME").unwrap_or_default()))
            .arg(format!("PATH={path}"))
            .args([
                "bash",
                "-c",
                ". install/setup.sh && . install/telecube_nodes/share/telecube_nodes/local_setup.sh && env",
            ])
            .current_dir(&ws)
            .output()
            .unwrap();
        assert!(out.status.success(), "sourcing the workspace: {}", String::from_utf8_lossy(&out.stderr));
        let env = String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .filter_map(|l| l.split_once('=').map(|(k, v)| (k.to_string(), v.to_string())))
            .collect();
        (ws, env)
    })
}

#[test]
fn telecube_msgs_builds_with_colcon_and_both_packages_are_found() {
    let Some(python) = rclpy() else { return };
    let (ws, env) = workspace(&python);
    let out = Command::new(&python)
        .env_clear()
        .envs(env)
        .arg("-c")
        .arg(concat!(
            "import telecube_msgs.msg as m\n",
            "from ament_index_python.packages import get_package_prefix\n",
            "print(m.__file__)\n",
            "print(get_package_prefix('telecube_msgs'))\n",
            "print(get_package_prefix('telecube_nodes'))\n",
            "print(' '.join(m.ModuleView.get_fields_and_field_types()))\n",
        ))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let install = ws.join("install");
    assert!(lines[0].starts_with(install.join("telecube_msgs").to_str().unwrap()), "{text}");
    assert_eq!(lines[1], install.join("telecube_msgs").to_str().unwrap());
    assert_eq!(lines[2], install.join("telecube_nodes").to_str().unwrap());
    assert_eq!(lines[3], "episode tick module_id cell arms latches message_from", "{text}");
}

fn install(prefix: &Path) {
    let bin_dir = std::path::Path::new(env!("CARGO_BIN_EXE_lattice_world")).parent().unwrap().to_path_buf();
    let status = Command::new(root().join("nodes/install-ament.sh"))
        .arg(prefix)
        .args(["--no-build", "--bin-dir"])
        .arg(&bin_dir)
        .status()
        .unwrap();
    assert!(status.success(), "install-ament.sh failed");
}

/// launch_check.py on an installed launch file with launch arguments `args`.
fn launch_check(
    python: &str,
    env: &BTreeMap<String, String>,
    prefix: &Path,
    launch: &str,
    args: &[&str],
) -> std::process::Output {
    Command::new(python)
        .env_clear()
        .envs(env)
        .arg(root().join("tests/interop/launch_check.py"))
        .arg(prefix.join("share/telecube_nodes/launch").join(launch))
        .args(args)
        .output()
        .unwrap()
}

/// (name, executable, args) per node of a launch file given launch arguments `args`.
fn described(
    python: &str,
    env: &BTreeMap<String, String>,
    prefix: &Path,
    launch: &str,
    args: &[&str],
) -> Vec<(String, String, Vec<String>)> {
    let out = launch_check(python, env, prefix, launch, args);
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
fn every_launch_file_runs_its_nodes_from_the_workspace() {
    let Some(python) = rclpy() else { return };
    let (ws, env) = workspace(&python);
    let prefix = ws.join("install/telecube_nodes");
    assert!(prefix.join("share/ament_index/resource_index/packages/telecube_nodes").exists());
    let elsewhere = scratch("ament").join("cwd");
    std::fs::create_dir_all(&elsewhere).unwrap();
    for (domain, task) in [(21u16, "tunnel"), (22, "filter"), (23, "sort")] {
        // What makes a demo end, through the launch arguments where there is one.
        let launch_args = ["generations:=2", "population:=12", "tick_rate:=0.0"];
        let nodes = described(&python, env, &prefix, &format!("{task}.launch.py"), &launch_args);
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
                "lattice_world" => &["episodes:=1", "tick_deadline:=30.0"],
                "gp_node" => &["linger:=false"],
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
        let summary = summaries(&out).into_iter().find(|s| s.trial == 0).unwrap_or_else(|| panic!("{out:?}"));
        assert_eq!((summary.missed, summary.mismatches), (0, 0), "{task}: {summary}");
    }
}

/// The evaluator's launch file: one evaluator from the install, its params file,
/// no node name (its own is unique), the arguments given passed; it serves.
#[test]
fn the_evaluator_launch_file_starts_an_evaluator_from_the_install() {
    let Some(python) = rclpy() else { return };
    let (ws, env) = workspace(&python);
    let prefix = ws.join("install/telecube_nodes");
    let out = launch_check(&python, env, &prefix, "evaluator.launch.py", &["--show-args"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let shown: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["name"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(shown, ["namespace", "params_file", "threads", "task", "primitives"]);
    let out = launch_check(&python, env, &prefix, "evaluator.launch.py", &["threads:=1", "namespace:=lab"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let nodes: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(nodes.len(), 1, "{text}");
    let node = &nodes[0];
    assert!(node["name"].is_null(), "the evaluator names itself: {node}");
    let exe = node["executable"].as_str().unwrap();
    assert!(exe.starts_with(prefix.to_str().unwrap()) && exe.ends_with("/evaluator"), "{exe}");
    let args: Vec<String> =
        node["args"].as_array().unwrap().iter().map(|a| a.as_str().unwrap().into()).collect();
    let joined = args.join(" ");
    assert!(joined.contains("-r __ns:=/lab"), "{joined}");
    assert!(joined.contains("params/nodes/evaluator.yaml") && joined.contains("-p threads:=1"), "{joined}");
    assert_eq!(joined.matches("-p ").count(), 1, "only what was given: {joined}");
    let args: Vec<&str> =
        args.iter().skip_while(|a| *a != "--ros-args").skip(1).map(String::as_str).collect();
    let evaluator = Proc::node_in(exe, 24, &scratch("ament"), &args);
    evaluator.expect_line("evaluating on 1 threads at /lab/evaluator_", Duration::from_secs(20));
}

#[test]
fn launch_files_declare_their_arguments_and_pass_them_to_the_nodes() {
    let Some(python) = rclpy() else { return };
    let (ws, env) = workspace(&python);
    let prefix = ws.join("install/telecube_nodes");
    // The launch folder holds launch files only (ros2 launch offers every file there).
    let mut files: Vec<String> = std::fs::read_dir(prefix.join("share/telecube_nodes/launch"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    assert_eq!(files, ["evaluator.launch.py", "filter.launch.py", "sort.launch.py", "tunnel.launch.py"]);

    // --show-args: each argument with a description.
    let out = launch_check(&python, env, &prefix, "tunnel.launch.py", &["--show-args"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let shown: Vec<serde_json::Value> =
        String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let names: Vec<&str> = shown.iter().map(|a| a["name"].as_str().unwrap()).collect();
    let wanted = [
        "namespace",
        "params_file",
        "seed",
        "generations",
        "population",
        "tick_rate",
        "follow_winners",
        "use_sim_time",
        "record",
        "overwrite",
        "foxglove_port",
        "enclaves",
    ];
    assert_eq!(names, wanted);
    assert!(shown.iter().all(|a| a["description"].as_str().unwrap().len() > 10), "{shown:?}");

    // Given, each reaches the nodes it concerns, typed; not given, none is passed.
    let given = [
        "namespace:=lab",
        "params_file:=/elsewhere/mine.yaml",
        "seed:=7",
        "generations:=5",
        "population:=30",
        "tick_rate:=50.0",
        "follow_winners:=false",
        "use_sim_time:=True",
        "record:=run.mcap",
        "overwrite:=true",
        "foxglove_port:=8765",
        "enclaves:=/telecube/",
    ];
    for task in ["tunnel", "filter", "sort"] {
        let nodes = described(&python, env, &prefix, &format!("{task}.launch.py"), &given);
        for (name, _, args) in &nodes {
            let args = args.join(" ");
            assert!(args.contains("-r __ns:=/lab"), "{name}: {args}");
            assert!(args.contains("--params-file /elsewhere/mine.yaml"), "{name}: {args}");
            assert!(args.contains("-p use_sim_time:=true"), "{name}: {args}");
            assert!(args.contains(&format!("--ros-args --enclave /telecube/{name} ")), "{name}: {args}");
            let expected: &[&str] = match name.as_str() {
                "lattice_world" => &[
                    "seed:=7",
                    "tick_rate:=50.0",
                    "record:=run.mcap",
                    "overwrite:=true",
                    "foxglove_port:=8765",
                ],
                "gp_node" => &["seed:=7", "generations:=5", "population:=30"],
                _ => &["follow_winners:=false"],
            };
            for e in expected {
                assert!(args.contains(&format!("-p {e}")), "{task} {name}: {e} in {args}");
            }
            assert_eq!(
                args.matches("-p ").count(),
                expected.len() + 1,
                "{task} {name}: only its own: {args}"
            );
        }
        for (name, _, args) in described(&python, env, &prefix, &format!("{task}.launch.py"), &[]) {
            assert!(
                !args.iter().any(|a| a == "-p" || a == "--enclave"),
                "{task} {name}: nothing given, nothing passed: {args:?}"
            );
        }
    }

    // What the real `ros2 launch` lets through silently, the check refuses.
    let out = launch_check(&python, env, &prefix, "tunnel.launch.py", &["generation:=5"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("not declared"), "{out:?}");
    let out = launch_check(&python, env, &prefix, "tunnel.launch.py", &["record:=a\nb.mcap"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("control characters"), "{out:?}");
    // `1_0` is text, as rcl reads it (Python's int() would make it 10): gp_node refuses it as not an integer.
    let nodes = described(&python, env, &prefix, "tunnel.launch.py", &["generations:=1_0"]);
    let gp = nodes.iter().find(|(name, ..)| name == "gp_node").unwrap();
    assert!(gp.2.join(" ").contains("-p generations:=1_0"), "{:?}", gp.2);
    let dir = scratch("launch_check");
    std::fs::create_dir_all(&dir).unwrap();
    let helper = dir.join("helper.py");
    std::fs::write(&helper, "def demo(task):\n    return None\n").unwrap();
    let out = launch_check(&python, env, &prefix, helper.to_str().unwrap(), &[]);
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("required function 'generate_launch_description()'")
    );
}
