//! What a ROS 2 user does with the nodes, done by real rclpy: a params file
//! `ros2 param dump` wrote starts each node again; params-file sections mean
//! what they mean in rcl; a set of the wrong type is refused aloud, on stderr
//! and on /rosout under rcl's logger name; a viewer that joins a paused world
//! sees where it stands; a reset to a bigger task keeps the tick rate.

use crate::common::{rclpy, rclpy_peer, scratch, Proc};
use std::time::Duration;

/// The three nodes of a demo, as `ros2 run` starts them with `extra` arguments.
fn demo_nodes(domain: u16, extra: [&[&str]; 3]) -> [Proc; 3] {
    [
        Proc::node(env!("CARGO_BIN_EXE_lattice_world"), domain, extra[0]),
        Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, extra[1]),
        Proc::node(env!("CARGO_BIN_EXE_gp_node"), domain, extra[2]),
    ]
}

const NODES: [&str; 3] = ["/telecube/lattice_world", "/telecube/swarm", "/telecube/gp_node"];

#[test]
fn a_dumped_params_file_starts_each_node_again_with_the_same_values() {
    let Some(python) = rclpy() else { return };
    let domain = 97;
    let dir = scratch("param_dump");
    std::fs::create_dir_all(&dir).unwrap();
    let folder = dir.to_str().unwrap();
    // Values other than the params files' defaults, so the restart shows it read them.
    let first = demo_nodes(
        domain,
        [
            &[
                "--params-file",
                "params/nodes/tunnel.yaml",
                "-p",
                "start_paused:=true",
                "-p",
                "tick_rate:=7.5",
            ],
            &["--params-file", "params/nodes/tunnel.yaml", "-p", "modules:=0-3", "-p", "program:=(Move 0.8)"],
            &["--params-file", "params/nodes/tunnel.yaml", "-p", "generations:=1", "-p", "population:=6"],
        ],
    );
    // A swarm that follows the world (no `modules` given) says so in its dump too.
    let follower = "/telecube/follower";
    let first_follower = Proc::node(
        env!("CARGO_BIN_EXE_module_swarm"),
        domain,
        &["-r", "__node:=follower", "-p", "program:=0.0"],
    );
    let dumped = rclpy_peer(
        &python,
        domain,
        "rclpy_user.py",
        &["dump", NODES[0], NODES[1], NODES[2], follower, folder],
    );
    drop((first, first_follower));
    let file = |node: &str| dir.join(format!("{}.yaml", node.trim_start_matches('/').replace('/', "_")));
    let text = std::fs::read_to_string(file(NODES[1])).unwrap();
    assert!(text.starts_with("/telecube/swarm:\n  ros__parameters:\n"), "{text}");
    assert!(text.contains("program_source:"), "the dump holds the node's own report too:\n{text}");
    // Started again from nothing but its dump.
    let files: Vec<String> = NODES.iter().map(|n| file(n).to_str().unwrap().to_string()).collect();
    let again = demo_nodes(
        domain,
        [&["--params-file", &files[0]], &["--params-file", &files[1]], &["--params-file", &files[2]]],
    );
    let follower_file = file(follower);
    let _follower_again = Proc::node(
        env!("CARGO_BIN_EXE_module_swarm"),
        domain,
        &["-r", "__node:=follower", "--params-file", follower_file.to_str().unwrap()],
    );
    let redumped = rclpy_peer(
        &python,
        domain,
        "rclpy_user.py",
        &["dump", NODES[0], NODES[1], NODES[2], follower, folder],
    );
    for node in NODES.into_iter().chain([follower]) {
        assert_eq!(redumped[node], dumped[node], "{node} started from its dump");
    }
    assert_eq!(dumped[follower]["modules"], "", "it follows the world, and so does its restart");
    assert_eq!(dumped["/telecube/lattice_world"]["tick_rate"], 7.5);
    assert_eq!(dumped["/telecube/swarm"]["modules"], "0,1,2,3");
    assert_eq!(dumped["/telecube/gp_node"]["population"], 6);
    for (node, mut proc) in NODES.iter().zip(again) {
        assert!(proc.child.try_wait().unwrap().is_none(), "{node} still runs");
    }
}

#[test]
fn params_file_sections_are_matched_as_rcl_matches_them() {
    let Some(python) = rclpy() else { return };
    let domain = 98;
    let dir = scratch("rcl_sections");
    std::fs::create_dir_all(&dir).unwrap();
    // As a user writes it for rclcpp: `swarm:` is the node /swarm (not ours),
    // `/telecube/swarm:` ours, `/**/lattice_world:` a world in any namespace,
    // `/**:` every node, `/lab/*:` every node of /lab (not ours).
    let mine = dir.join("mine.yaml");
    std::fs::write(
        &mine,
        "/**:\n  ros__parameters:\n    file_roots: \"\"\n\
         swarm:\n  ros__parameters:\n    modules: \"0-0\"\n\
         /lab/*:\n  ros__parameters:\n    queue_depth: 3\n\
         /telecube/swarm:\n  ros__parameters:\n    modules: \"0-2\"\n\
         /**/lattice_world:\n  ros__parameters:\n    start_paused: true\n    tick_rate: 3.5\n",
    )
    .unwrap();
    let mine = mine.to_str().unwrap();
    let _world = Proc::node(env!("CARGO_BIN_EXE_lattice_world"), domain, &["--params-file", mine]);
    let _swarm = Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, &["--params-file", mine]);
    let folder = dir.to_str().unwrap();
    let got = rclpy_peer(&python, domain, "rclpy_user.py", &["dump", NODES[0], NODES[1], folder]);
    assert_eq!(got[NODES[1]]["modules"], "0,1,2", "/telecube/swarm: applies, swarm: does not: {got}");
    assert_eq!(got[NODES[1]]["queue_depth"], 64, "/lab/* does not apply");
    assert_eq!(got[NODES[0]]["tick_rate"], 3.5, "/**/lattice_world applies");
    assert_eq!(got[NODES[0]]["start_paused"], true);
}

#[test]
fn a_set_of_the_wrong_type_is_refused_aloud_under_rcls_logger_name() {
    let Some(python) = rclpy() else { return };
    let domain = 99;
    let world = Proc::node(env!("CARGO_BIN_EXE_lattice_world"), domain, &["-p", "start_paused:=true"]);
    let got = rclpy_peer(&python, domain, "rclpy_user.py", &["mistype", NODES[0], "tick_rate", "\"fast\""]);
    assert_eq!(got["result"]["successful"], false, "{got}");
    let reason = got["result"]["reason"].as_str().unwrap();
    assert!(reason.contains("tick_rate is of type double, setting it to string is not allowed"), "{reason}");
    let line = world.expect_line("parameter tick_rate refused: ", Duration::from_secs(10));
    assert!(line.contains("is of type double"), "{line}");
    let records = got["rosout"].as_array().unwrap();
    let said = records.iter().find(|r| r["msg"].as_str().unwrap().contains("parameter tick_rate refused"));
    let said = said.unwrap_or_else(|| panic!("no /rosout record of the refusal: {records:?}"));
    assert_eq!(said["name"], "telecube.lattice_world", "rcl's logger name: namespace dots, node name");
    assert_eq!(said["level"], 30, "WARN");
}

#[test]
fn a_viewer_that_joins_a_paused_world_sees_where_it_stands() {
    let Some(python) = rclpy() else { return };
    let domain = 101;
    // Paused from the start, nobody watching: nothing asked for the state.
    let _world = Proc::node(env!("CARGO_BIN_EXE_lattice_world"), domain, &["-p", "start_paused:=true"]);
    let _swarm = Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, &["-p", "program:=(Move 0.8)"]);
    std::thread::sleep(Duration::from_secs(2));
    let got = rclpy_peer(&python, domain, "rclpy_user.py", &["latched", NODES[0], "3"]);
    assert_eq!(got["first"]["state"], 0, "the layout, tick 0: {got}");
    assert!(got["first"]["markers"].as_u64().unwrap() > 0, "{got}");
    assert_eq!(got["stepped_to"], 3);
    assert_eq!(got["after_step"]["state"], 3, "the tick it stands at after a step: {got}");
}

/// A reset to the filter task (many more modules) while the swarm runs the tunnel's 9: a
/// swarm that runs every module of the task follows, and one that runs 0-8
/// leaves the rest silent; either way the world keeps its tick rate (before,
/// every tick waited the whole deadline for modules nobody runs: ~1 tick/s).
#[test]
fn a_reset_to_a_bigger_task_keeps_the_tick_rate() {
    let Some(python) = rclpy() else { return };
    for (domain, modules) in [(102, ""), (103, "0-8")] {
        let _world = Proc::node(
            env!("CARGO_BIN_EXE_lattice_world"),
            domain,
            &["-p", "tick_rate:=20.0", "-p", "ticks:=100000", "-p", "wait_for_swarm:=3.0"],
        );
        let swarm = Proc::node(
            env!("CARGO_BIN_EXE_module_swarm"),
            domain,
            &["-p", &format!("modules:={modules}"), "-p", "program:=(Move 0.8)"],
        );
        std::thread::sleep(Duration::from_secs(3));
        let got = rclpy_peer(
            &python,
            domain,
            "rclpy_user.py",
            &["reset", NODES[0], "params/tasks/filter.yaml", "6"],
        );
        assert_eq!(got["reset"]["success"], true, "{got}");
        let rate = got["ticks_per_second"].as_f64().unwrap();
        assert!(
            rate >= 10.0,
            "modules {modules:?}: {rate} ticks/s after the reset (20 asked; before: about 1)"
        );
        if modules.is_empty() {
            let said = swarm.expect_line("following the world's task: ", Duration::from_secs(5));
            assert!(!said.contains(" 9 modules now"), "{said}");
        }
    }
}
