//! lattice_world and module_swarm over real DDS: lockstep with the in-process
//! simulation for every task (the tunnel with its swarm split over two
//! processes), hot swap of the program by a real rclpy node through the
//! parameter services, a bad program refused, a module process killed while the
//! world goes on, and a restarted swarm rejoining.

use crate::common::{in_netns, rclpy, rclpy_peer, root, scratch, summaries, EpisodeSummary, Proc};
use std::time::Duration;
use telecube_program::{parse, PrimitiveSet};
use telecube_world::seeds::trial_seed;
use telecube_world::{Snapshot, TaskSpec, TraceLine};

const WORLD: &str = env!("CARGO_BIN_EXE_lattice_world");
const SWARM: &str = env!("CARGO_BIN_EXE_module_swarm");

fn read(path: &str) -> String {
    std::fs::read_to_string(root().join(path)).unwrap()
}

/// What `telecube run --trace` writes: every tick of trials 0..trials, in process.
pub fn simulated_trace(task: &str, program: &str, set: &str, seed: u64, trials: u32) -> Vec<String> {
    let spec = TaskSpec::from_yaml(&read(task)).unwrap();
    let set = PrimitiveSet::from_yaml(&read(set)).unwrap();
    let program = parse(&read(program), &set, Default::default()).unwrap();
    let mut interp = telecube_program::Interpreter::new(telecube_program::DEFAULT_BUDGET);
    let mut lines = Vec::new();
    for k in 0..trials {
        let mut trial = spec.trial(k, trial_seed(seed, k)).unwrap();
        for t in 0..=spec.ticks {
            if t > 0 {
                trial.world.step(&program, &mut interp);
            }
            let state = Snapshot::with_goal(&trial.world, &trial.goal);
            lines.push(TraceLine { trial: k, state }.to_line());
        }
    }
    lines
}

/// The environment and `--enclave` arguments that secure a node by `enclave` of `keystore`.
pub fn secured(keystore: &std::path::Path, enclave: &str) -> (Vec<(String, String)>, Vec<String>) {
    let env = [
        ("ROS_SECURITY_ENABLE", "true".to_string()),
        ("ROS_SECURITY_STRATEGY", "Enforce".to_string()),
        ("ROS_SECURITY_KEYSTORE", keystore.display().to_string()),
    ];
    (env.map(|(k, v)| (k.to_string(), v)).to_vec(), vec!["--enclave".into(), enclave.into()])
}

/// Runs the world for `episodes` episodes against swarms of the given module
/// ranges, every node secured by its enclave of `keystore` when given
/// (SROS2); returns the world's trace and its episode summaries.
#[allow(clippy::too_many_arguments)]
pub fn dds_trace_secured(
    domain: u16,
    task: &str,
    program: &str,
    set: &str,
    seed: u64,
    episodes: u32,
    swarms: &[&str],
    keystore: Option<&std::path::Path>,
) -> (Vec<String>, Vec<EpisodeSummary>) {
    let security = |enclave: &str| keystore.map(|k| secured(k, enclave)).unwrap_or_default();
    let trace = scratch("lockstep").join(format!("domain{domain}.jsonl"));
    // The world refuses to replace an existing trace (unless overwrite:=true).
    let _ = std::fs::remove_file(&trace);
    let _swarms: Vec<Proc> = swarms
        .iter()
        .enumerate()
        .map(|(i, modules)| {
            let (env, enclave) = security("/telecube/swarm");
            let node = format!("__node:=swarm{i}");
            let (task, modules) = (format!("task:={task}"), format!("modules:={modules}"));
            let (program, set) = (format!("program_file:={program}"), format!("primitives:={set}"));
            let mut args = vec!["-r", &node, "-p", &task, "-p", &modules, "-p", &program, "-p", &set];
            // Generous: the two cores here run several tests at once.
            args.extend(["-p", "wait_timeout:=30.0"]);
            args.extend(enclave.iter().map(String::as_str));
            Proc::node_with(SWARM, domain, &root(), &env, &args)
        })
        .collect();
    let (env, enclave) = security("/telecube/lattice_world");
    let (task, seed) = (format!("task:={task}"), format!("seed:={seed}"));
    let (episodes, trace_arg) = (format!("episodes:={episodes}"), format!("trace:={}", trace.display()));
    let mut args =
        vec!["-p", &task, "-p", &seed, "-p", &episodes, "-p", &trace_arg, "-p", "tick_deadline:=60.0"];
    args.extend(enclave.iter().map(String::as_str));
    let world = Proc::node_with(WORLD, domain, &root(), &env, &args);
    let (out, status) = world.finish(Duration::from_secs(240));
    assert!(status.success(), "lattice_world: {status}; {out:?}");
    let summaries = summaries(&out);
    let lines = std::fs::read_to_string(&trace).unwrap().lines().map(String::from).collect();
    (lines, summaries)
}

/// Returns the neighbour messages the world counted, over all trials.
fn lockstep(domain: u16, task: &str, program: &str, set: &str, swarms: &[&str]) -> u64 {
    lockstep_secured(domain, task, program, set, swarms, None)
}

/// [`lockstep`], every node secured by its enclave of `keystore` when given.
pub fn lockstep_secured(
    domain: u16,
    task: &str,
    program: &str,
    set: &str,
    swarms: &[&str],
    keystore: Option<&std::path::Path>,
) -> u64 {
    if !in_netns() {
        return 0;
    }
    let (seed, episodes) = (5, 2);
    let expected = simulated_trace(task, program, set, seed, episodes);
    let (got, summaries) = dds_trace_secured(domain, task, program, set, seed, episodes, swarms, keystore);
    assert_eq!(summaries.len(), episodes as usize, "{summaries:?}");
    for s in &summaries {
        assert_eq!((s.missed, s.mismatches), (0, 0), "{s}");
    }
    assert_eq!(got.len(), expected.len(), "trace lengths differ");
    for (i, (g, e)) in got.iter().zip(&expected).enumerate() {
        assert_eq!(g, e, "line {i} of the trace differs");
    }
    // The run must have done something worth comparing.
    let cells = |line: &str| {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        v["state"]["modules"].as_array().unwrap().iter().map(|m| m["cell"].clone()).collect::<Vec<_>>()
    };
    assert_ne!(cells(&got[0]), cells(&got[got.len() / 2 - 1]), "no module moved in the first trial");
    summaries.iter().map(|s| s.messages).sum()
}

#[test]
fn lockstep_tunnel_with_neighbour_messages_across_three_processes() {
    let messages = lockstep(
        19,
        "params/tasks/tunnel.yaml",
        "params/programs/tunnel-messaging.sexp",
        "params/primitives/tunnel-messaging.yaml",
        &["0-2", "3-5", "6-8"],
    );
    assert!(messages > 0 || !in_netns(), "no neighbour message was sent: the test proves little");
}

/// A dense block of 1,000 modules (gradients reach 5 cells, so every module
/// hears hundreds), split over three processes, sending a neighbour message
/// every tick and following gradients.
#[test]
fn lockstep_a_thousand_module_block_across_three_processes() {
    let program = scratch("lockstep").join("chatty.sexp");
    std::fs::write(
        &program,
        "(ProgN (SendMessage 0.8 0.0 (ReadReg 0.0)) (If (LT 0.5 (GetMessage 1.0 0.0)) (SendPositiveGradient) \
         (If (HandleGradient) 1.0 (If (NormalizeDensity) 1.0 \
         (ProgN (Move (RandDir)) (SetReg 0.0 (Sub 1.0 (ReadReg 0.0))))))))",
    )
    .unwrap();
    let task = scratch("lockstep").join("block-1000.yaml");
    std::fs::write(
        &task,
        "name: block-1000\ndescription: a dense block of 1,000 modules\nticks: 15\ntrials: 2\n\
         physics: { registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1, gradient_range: 5 }\n\
         scene: {size: [40, 20, 12], bodies: [{block: {at: [0, 0, 0], size: [10, 10, 10]}}], objects: [{start: {in_wall: {axis: y}}}]}\ncost: [{term: module_distance_to_object}]\n",
    )
    .unwrap();
    let messages = lockstep(
        54,
        task.to_str().unwrap(),
        program.to_str().unwrap(),
        "params/primitives/all.yaml",
        &["0-332", "333-665", "666-999"],
    );
    assert!(messages > 0 || !in_netns(), "no neighbour message was sent: the test proves little");
}

#[test]
fn lockstep_tunnel_with_the_swarm_split_over_two_processes() {
    lockstep(
        11,
        "params/tasks/tunnel.yaml",
        "params/programs/tunnel-gradient.sexp",
        "params/primitives/tunnel-gradient.yaml",
        &["0-4", "5-8"],
    );
}

#[test]
fn lockstep_filter_membrane() {
    lockstep(
        12,
        "params/tasks/filter.yaml",
        "params/programs/paper-filter.sexp",
        "params/primitives/membrane-shouldpass.yaml",
        &[""],
    );
}

#[test]
fn lockstep_sort_membrane() {
    lockstep(
        13,
        "params/tasks/sort.yaml",
        "params/programs/sort-push.sexp",
        "params/primitives/sort.yaml",
        &[""],
    );
}

#[test]
fn rclpy_watches_a_module_and_swaps_the_program_by_parameter() {
    let Some(python) = rclpy() else { return };
    let domain = 14;
    let _world =
        Proc::node(WORLD, domain, &["-p", "episodes:=0", "-p", "tick_rate:=30.0", "-p", "ticks:=100000"]);
    let swarm = Proc::node(SWARM, domain, &["-p", "program:=0.0"]);
    let got = rclpy_peer(&python, domain, "rclpy_swarm_operator.py", &["/telecube", "7"]);
    // Watching one module's own topic.
    let before = got["before"].as_array().unwrap();
    assert!(before.len() >= 5, "module 7's state topic was silent: {got}");
    assert!(before.iter().all(|s| s["id"] == 7));
    assert!(before.windows(2).all(|w| w[0]["cell"] == w[1]["cell"]), "program 0.0 moved: {got}");
    // A program that does not parse is refused with the parse error.
    assert_eq!(got["refused"]["successful"], false, "{got}");
    let reason = got["refused"]["reason"].as_str().unwrap();
    assert!(reason.contains("1:1: unbalanced parentheses"), "{reason}");
    // A good one is accepted, reported by get_parameters, and runs.
    assert_eq!(got["accepted"]["successful"], true, "{got}");
    assert_eq!(got["program"], "(Move 0.8)");
    // A parameter read at start-up only is refused, with the reason.
    assert_eq!(got["startup_only"]["successful"], false, "{got}");
    assert!(got["startup_only"]["reason"].as_str().unwrap().contains("read at start-up"), "{got}");
    // The parameters read back what runs, whichever way it came.
    let read_back = |when: &str| {
        let r = &got["read_back"][when];
        (
            r["program"].as_str().unwrap(),
            r["program_file"].as_str().unwrap(),
            r["program_source"].as_str().unwrap(),
        )
    };
    assert_eq!(read_back("start"), ("0.0", "", "parameter program"));
    assert_eq!(read_back("parameter"), ("(Move 0.5)", "", "parameter program"), "canonical text");
    assert_eq!(
        read_back("file"),
        ("0.0", "params/programs/nothing.sexp", "program_file params/programs/nothing.sexp")
    );
    assert_eq!(read_back("winner"), ("(Move 0.25)", "", "winner of generation 29 (cost 1.500)"));
    assert_eq!(got["read_only"]["successful"], false, "{got}");
    assert!(got["read_only"]["reason"].as_str().unwrap().contains("read-only"), "{got}");
    let after = got["after"].as_array().unwrap();
    assert!(!after.is_empty(), "module 7's state topic went silent: {got}");
    let (first, last) = (&before[before.len() - 1]["cell"], &after[after.len() - 1]["cell"]);
    assert_ne!(first, last, "module 7 did not move after the swap: {got}");
    // The swap is said, and so is each refusal, with its reason (stderr and /rosout),
    // in whatever order the swarm's tasks get to them.
    let wanted = [
        "new program from parameter program: (Move 0.8)",
        "parameter program refused: 1:1: unbalanced parentheses",
        "parameter wait_timeout refused: wait_timeout is read at start-up only",
    ];
    let mut seen = [false; 3];
    let end = std::time::Instant::now() + Duration::from_secs(10);
    while !seen.iter().all(|&s| s) {
        let left = end.saturating_duration_since(std::time::Instant::now());
        let Ok(line) = swarm.lines.recv_timeout(left) else {
            panic!("the swarm said only {seen:?} of {wanted:?}")
        };
        for (i, w) in wanted.iter().enumerate() {
            seen[i] |= line.contains(w);
        }
    }
}

#[test]
fn a_killed_module_process_leaves_the_world_running_and_a_restart_rejoins() {
    if !in_netns() {
        return;
    }
    let domain = 15;
    let swarm = |modules: &str| {
        Proc::node(
            SWARM,
            domain,
            &[
                "-r",
                &format!("__node:=swarm_{}", modules.replace('-', "_")),
                "-p",
                &format!("modules:={modules}"),
                "-p",
                "program_file:=params/programs/tunnel-gradient.sexp",
                "-p",
                "primitives:=params/primitives/tunnel-gradient.yaml",
                "-p",
                "wait_timeout:=0.1",
            ],
        )
    };
    let _a = swarm("0-4");
    let b = swarm("5-8");
    let world = Proc::node(
        WORLD,
        domain,
        &["-p", "episodes:=0", "-p", "ticks:=100000", "-p", "tick_deadline:=0.5", "-p", "tick_rate:=50.0"],
    );
    std::thread::sleep(Duration::from_secs(3));
    // Liveness lines name the modules of a tick together: `modules 5-8 missed ...`.
    let of_b = |l: &str, what: &str| {
        l.contains(what)
            && (l.starts_with("modules 5-8 ") || (5..=8).any(|m| l.starts_with(&format!("module {m} "))))
    };
    drop(b); // SIGKILL: no goodbye.
    world.expect_matching(|l| of_b(l, "missed the deadline"), "modules 5-8 missing", Duration::from_secs(20));
    // The world keeps ticking without them...
    std::thread::sleep(Duration::from_secs(2));
    while world.lines.try_recv().is_ok() {}
    // ... and a new process for the same modules rejoins.
    let _b = swarm("5-8");
    world.expect_matching(|l| of_b(l, "answers again"), "modules 5-8 back", Duration::from_secs(30));
    world.signal("TERM");
    let (_, status) = world.finish(Duration::from_secs(10));
    assert!(status.success(), "lattice_world after SIGTERM: {status}");
}

#[test]
fn rclpy_reads_cost_state_and_markers_and_drives_the_world_services() {
    let Some(python) = rclpy() else { return };
    let domain = 16;
    let world =
        Proc::node(WORLD, domain, &["-p", "episodes:=0", "-p", "tick_rate:=20.0", "-p", "ticks:=100000"]);
    let _swarm = Proc::node(SWARM, domain, &["-p", "program_file:=params/programs/tunnel-nocomm.sexp"]);
    let got = rclpy_peer(&python, domain, "rclpy_world_operator.py", &["/telecube"]);
    assert!(!got["costs"].as_array().unwrap().is_empty(), "no cost arrived: {got}");
    // RViz2's view: modules (9 cubes, one colour each), arms, the object, walls, bounds.
    let markers = got["markers"].as_array().unwrap_or_else(|| panic!("no markers: {got}"));
    let names: Vec<&str> = markers.iter().map(|m| m["ns"].as_str().unwrap()).collect();
    assert_eq!(names, ["modules", "arms", "objects", "walls", "bounds"]);
    assert_eq!(markers[0]["points"], 9);
    assert_eq!(markers[0]["colors"], 9);
    assert_eq!(markers[0]["type"], 6);
    assert_eq!(markers[2]["points"], 1);
    assert_eq!(markers[4]["points"], 24);
    assert!(markers.iter().all(|m| m["frame"] == "map" && m["w"] == 1.0));
    // Pause, then step exactly 5 ticks and 1 more.
    assert_eq!(got["pause"]["success"], true, "{got}");
    let paused_at: u64 =
        got["pause"]["message"].as_str().unwrap().rsplit(' ').next().unwrap().parse().unwrap();
    assert_eq!(got["step"]["success"], true, "{got}");
    assert_eq!(got["step"]["tick"].as_u64().unwrap(), paused_at + 5, "{got}");
    assert_eq!(got["step_again"]["tick"].as_u64().unwrap(), paused_at + 6, "{got}");
    assert_eq!(got["resume"]["success"], true, "{got}");
    // Reset starts again from tick 0 with the new seed; a bad task file is refused.
    assert_eq!(got["reset"]["success"], true, "{got}");
    assert!(got["reset"]["message"].as_str().unwrap().contains("seed 9"));
    assert_eq!(got["bad_reset"]["success"], false);
    assert!(got["bad_reset"]["message"].as_str().unwrap().contains("cannot read no/such.yaml"), "{got}");
    let ticks = got["ticks_after_reset"].as_array().unwrap();
    // (A state sent just before the reset may still arrive first.)
    assert!(ticks.iter().any(|t| t.as_u64().unwrap() <= 5), "no tick after the reset: {got}");
    world.signal("INT");
    let (out, status) = world.finish(Duration::from_secs(10));
    assert!(status.success(), "lattice_world after SIGINT: {status}");
    // The refusal is also said, once, with its reason (stderr and /rosout).
    let said: Vec<&String> = out.iter().filter(|l| l.starts_with("reset refused: ")).collect();
    assert_eq!(said.len(), 1, "{out:?}");
    assert!(said[0].contains("cannot read no/such.yaml"), "{}", said[0]);
}

#[test]
fn a_swarm_outlives_its_world_and_serves_the_next_one() {
    if !in_netns() {
        return;
    }
    let domain = 17;
    // The shorthand form of -p modules:=0-8.
    let _swarm = Proc::node(SWARM, domain, &["--", "--modules", "0-8", "--program", "(Move 0.8)"]);
    for run in 0..2 {
        let world = Proc::node(WORLD, domain, &["-p", "ticks:=30", "-p", "tick_deadline:=10.0"]);
        let (out, status) = world.finish(Duration::from_secs(60));
        assert!(status.success(), "world run {run}: {status}");
        let summary = summaries(&out).into_iter().next().unwrap_or_else(|| panic!("{out:?}"));
        assert_eq!(summary.missed, 0, "world run {run}: {summary}");
    }
}

#[test]
fn a_world_waiting_for_modules_nobody_runs_says_which_within_a_second() {
    if !in_netns() {
        return;
    }
    let domain = 34;
    // The swarm runs the tunnel's nine modules; the world lays out the filter's 128.
    let _swarm = Proc::node(SWARM, domain, &["-p", "modules:=0-8", "-p", "program:=0.0"]);
    let world =
        Proc::node(WORLD, domain, &["-p", "task:=params/tasks/filter.yaml", "-p", "wait_for_swarm:=30.0"]);
    let started = std::time::Instant::now();
    let line = world.expect_line("waiting up to 30 s for modules", Duration::from_secs(10));
    // Discovery and the first answers take a moment; the line itself comes a second after the tick starts.
    assert!(started.elapsed() < Duration::from_secs(8), "it took {:?}", started.elapsed());
    assert!(line.contains("modules 9-127 (119 of 128)"), "{line}");
}

/// A thousand `mNNN/state` writers in one swarm process under a limit of
/// 1,024 open files. rustdds made a socketpair (two files) for every
/// writer's status channel, so 1,000 writers needed 2,000 files and more; it
/// now makes one only for a channel that is polled (patches/rustdds/0003).
#[test]
fn a_thousand_module_topics_fit_in_a_thousand_open_files() {
    if !in_netns() {
        return;
    }
    let domain = 88;
    let task = scratch("files").join("block-1000.yaml");
    std::fs::write(
        &task,
        "name: block-1000\nticks: 5\ntrials: 1\n\
         physics: { registers: 4, message_types: 2, sensor_range: 2, gradient_decay: 0.1, gradient_range: 5 }\n\
         scene: {size: [40, 20, 12], bodies: [{block: {at: [0, 0, 0], size: [10, 10, 10]}}], objects: [{start: {in_wall: {axis: y}}}]}\ncost: [{term: module_distance_to_object}]\n",
    )
    .unwrap();
    let task = format!("task:={}", task.display());
    let swarm = std::process::Command::new("sh")
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["-c", "ulimit -n 1024 && exec \"$0\" \"$@\"", SWARM, "--ros-args", "-p", &task])
        .args(["-p", "modules:=0-999", "-p", "module_topics:=true", "-p", "state_rate:=0.0"])
        .args(["-p", "program_file:=params/programs/tunnel-gradient.sexp", "-p", "wait_timeout:=30.0"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let swarm = Proc::from_child(swarm);
    let world = Proc::node(WORLD, domain, &["-p", &task, "-p", "episodes:=1", "-p", "tick_deadline:=60.0"]);
    let (out, status) = world.finish(Duration::from_secs(120));
    assert!(status.success(), "lattice_world: {status}; {out:?}");
    let summary = summaries(&out).into_iter().next().unwrap_or_else(|| panic!("{out:?}"));
    assert_eq!(summary.missed, 0, "{summary}");
    let files = std::fs::read_dir(format!("/proc/{}/fd", swarm.child.id())).unwrap().count();
    assert!(files < 1024, "the swarm holds {files} files");
    eprintln!("a swarm of 1,000 module topics holds {files} open files");
}
