//! What the nodes refuse is said, once, with the reason, on stderr and
//! /rosout: a program from a winner that does not parse (the swarm), and
//! malformed decisions (the world, at most once a second with a count).
//! Real rclpy is the sender.

use crate::common::{rclpy, rclpy_peer, Proc};
use std::time::Duration;

#[test]
fn a_bad_winner_and_malformed_decisions_are_refused_aloud() {
    let Some(python) = rclpy() else { return };
    let domain = 38;
    let swarm = Proc::node(
        env!("CARGO_BIN_EXE_module_swarm"),
        domain,
        &["-p", "modules:=1-8", "-p", "program:=0.0", "-p", "follow_winners:=true"],
    );
    // Module 0 has no process: the world waits for it, long enough for the attacker to answer in its place.
    let world = Proc::node(
        env!("CARGO_BIN_EXE_lattice_world"),
        domain,
        &["-p", "wait_for_swarm:=8.0", "-p", "tick_deadline:=8.0", "-p", "ticks:=3"],
    );
    let got = rclpy_peer(&python, domain, "rclpy_hostile.py", &["/telecube"]);
    assert_eq!(got["sent"], 5, "{got}");
    let refused = swarm
        .expect_line("program from winner of generation 7 (cost 1.000) refused: ", Duration::from_secs(10));
    assert!(refused.contains("1:1: unbalanced parentheses"), "{refused}");
    let line = world.expect_line("decision refused: ", Duration::from_secs(10));
    assert!(line.contains("decision of module 0: no face 9"), "{line}");
    // The other four were within the same second: not said one by one.
    std::thread::sleep(Duration::from_millis(500));
    let more: Vec<String> = world.lines.try_iter().filter(|l| l.starts_with("decision refused: ")).collect();
    assert!(more.is_empty(), "said again within a second: {more:?}");
}
