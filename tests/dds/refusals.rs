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

/// Files a peer names: outside `file_roots`, not regular, too big or not what
/// they should be, each refused at once, and no answer repeats a byte of the
/// file (a parse error gives its line:col only).
#[test]
fn files_a_peer_names_are_confined_bounded_and_never_repeated() {
    let Some(python) = rclpy() else { return };
    let domain = 44;
    let dir = crate::common::scratch("hostile_files");
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("fifo.yaml");
    let _ = std::fs::remove_file(&fifo);
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let big = dir.join("big.sexp");
    std::fs::write(&big, vec![b' '; 2 << 20]).unwrap();
    let huge = dir.join("huge.yaml");
    std::fs::write(
        &huge,
        "name: huge\nticks: 5\ntrials: 1\nscene: {size: [65536, 1024, 1], bodies: [{block: {at: [0, 0, 0], size: [65536, 1024, 1]}}], objects: [{start: {in_wall: {axis: y}}}]}\ncost: [{term: module_distance_to_object}]\n",
    )
    .unwrap();
    // A task that reads but cannot be laid out: its name must not come back.
    let unfit = dir.join("unfit.yaml");
    std::fs::write(&unfit, "name: secret-name-xyz\nticks: 5\ntrials: 0\nscene: {size: [4, 4, 1], bodies: [{block: {at: [0, 0, 0], size: [1, 1, 1]}}], objects: [{start: {in_wall: {axis: y}}}]}\ncost: [{term: module_distance_to_object}]\n")
        .unwrap();
    // A hard link inside a root: it could be any file of the file system.
    let (mine, linked) = (dir.join("mine.sexp"), dir.join("linked.sexp"));
    let _ = (std::fs::remove_file(&mine), std::fs::remove_file(&linked));
    std::fs::write(&mine, "(Move 0.8)").unwrap();
    std::fs::hard_link(&mine, &linked).unwrap();
    // A path of 100 KB: answered with a line, and the answers after it too.
    let long = format!("{}/{}", dir.display(), "x/".repeat(50_000));
    let swarm = Proc::node(env!("CARGO_BIN_EXE_module_swarm"), domain, &["-p", "program:=0.0"]);
    let _world = Proc::node(env!("CARGO_BIN_EXE_lattice_world"), domain, &["-p", "start_paused:=true"]);
    let (fifo, big, huge) = (fifo.to_str().unwrap(), big.to_str().unwrap(), huge.to_str().unwrap());
    let (unfit, linked) = (unfit.to_str().unwrap(), linked.to_str().unwrap());
    let paths = [
        "/etc/passwd",
        "/etc/no-such-file-here",
        "/proc/self/environ",
        "/dev/zero",
        fifo,
        big,
        huge,
        unfit,
        linked,
        &long,
        "params/nodes/tunnel.yaml",
        "params/programs/nothing.sexp",
    ];
    let mut args = vec!["/telecube"];
    args.extend(paths);
    let got = rclpy_peer(&python, domain, "rclpy_files.py", &args);
    let secrets = [
        std::fs::read_to_string("/etc/passwd").unwrap().lines().next().unwrap().to_string(),
        "lattice_world".to_string(),
        "ros__parameters".to_string(),
        "Does nothing".to_string(),
        "secret-name-xyz".to_string(),
    ];
    for (path, wanted_program, wanted_task) in [
        ("/etc/passwd", "outside file_roots", "outside file_roots"),
        // The same answer as for a file that exists: no oracle of what is outside.
        ("/etc/no-such-file-here", "outside file_roots", "outside file_roots"),
        ("/proc/self/environ", "outside file_roots", "outside file_roots"),
        ("/dev/zero", "outside file_roots", "outside file_roots"),
        (fifo, "is not a regular file", "is not a regular file"),
        (big, "larger than the limit of 1048576 bytes", "larger than the limit"),
        (huge, "1:1: unknown primitive", "larger than the limit of 16777216"),
        (unfit, "unknown primitive", "trials must be at least 1"),
        (linked, "has other hard links", "has other hard links"),
        (&long, "characters)", "characters)"),
        ("params/nodes/tunnel.yaml", "unknown primitive", "not a valid task file at"),
        ("params/programs/nothing.sexp", "", "not a valid task file"),
    ] {
        for (what, wanted) in [("program_file", wanted_program), ("task_file", wanted_task)] {
            let answer = &got[path][what];
            let reason = answer["reason"].as_str().unwrap_or_else(|| panic!("{path} {what}: {got}"));
            if wanted.is_empty() {
                continue; // nothing.sexp is a fine program
            }
            assert_eq!(answer["successful"], false, "{path} {what}: {answer}");
            assert!(reason.contains(wanted), "{path} {what}: {reason}");
            assert!(answer["seconds"].as_f64().unwrap() < 2.0, "{path} {what} took {answer}");
            assert!(reason.len() < 1000, "{what}: a reason of {} bytes", reason.len());
            for secret in &secrets {
                assert!(!reason.contains(secret.as_str()), "{path} {what} repeats {secret:?}: {reason}");
            }
        }
    }
    assert_eq!(got["params/programs/nothing.sexp"]["program_file"]["successful"], true, "{got}");
    // The log says refusals at most once a second, each line short.
    swarm.signal("INT");
    let (lines, _) = swarm.finish(Duration::from_secs(10));
    let refused: Vec<&String> =
        lines.iter().filter(|l| l.contains("parameter program_file refused")).collect();
    assert!(!refused.is_empty() && refused.len() < paths.len(), "{refused:?}");
    assert!(lines.iter().all(|l| l.len() < 2000), "a long line in the swarm's log");
}

/// A bad start-up `program` beside a `program_file` is refused, not ignored.
#[test]
fn a_bad_program_beside_a_program_file_is_refused_at_start() {
    let (out, status) = Proc::node(
        env!("CARGO_BIN_EXE_module_swarm"),
        47,
        &["-p", "program:=(Move 0.8", "-p", "program_file:=params/programs/nothing.sexp"],
    )
    .finish(Duration::from_secs(10));
    assert_eq!(status.code(), Some(1), "{out:#?}");
    let text = out.join("\n");
    assert!(
        text.contains("program (given beside program_file, which wins)") && text.contains("unbalanced"),
        "{text}"
    );
}
