//! GP evaluation spread over `evaluator` nodes, over real DDS: on another host,
//! with evaluators killed, stopped and cut off, and with evaluators that serve
//! another task. Every run must give the local run's result, program for
//! program and cost for cost (compared exactly, as f64 bits through CDR), and
//! the evaluators must really have done work (their own counts, said when they
//! stop). Real Jazzy rclpy listens to gp_node and drives the action itself.

use crate::common::{in_netns, rclpy, rclpy_peer, root, scratch, KillOnDrop, Proc};
use crate::hosts::{two_hosts_or_skip, Host};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use telecube_evolve::{Batch, Driver, Flow, GenerationStats, GpConfig, Run, RunError, Spec, State, Winner};
use telecube_farm::{Farm, FarmSettings};
use telecube_program::{parse, PrimitiveSet};
use telecube_world::TaskSpec;

const TASK: &str = "params/tasks/tunnel.yaml";
const SET: &str = "params/primitives/tunnel-gradient.yaml";

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap()
}

fn fixture(population: usize, generations: u32) -> (TaskSpec, PrimitiveSet, GpConfig) {
    let task = TaskSpec::from_yaml(&read(TASK)).unwrap();
    let set = PrimitiveSet::from_yaml(&read(SET)).unwrap();
    let gp =
        GpConfig { population, generations, ..GpConfig::from_yaml(&read("params/gp/default.yaml")).unwrap() };
    (task, set, gp)
}

/// What a run comes to, exactly: every generation's best, mean, median and
/// worst cost, the final population and the winner with its validation cost.
#[derive(Debug, PartialEq)]
struct Outcome {
    costs: Vec<[u64; 4]>,
    population: Vec<String>,
    winner: (String, u64, u64),
    /// The evaluations the generations need: their distinct programs.
    evaluations: u64,
}

fn bits(xs: [f64; 4]) -> [u64; 4] {
    xs.map(f64::to_bits)
}

fn outcome(run: &Run<'_>) -> Outcome {
    /// Selects and validates the winner, as gp_node and the CLI do: costs
    /// withdrawn meanwhile start the run again.
    struct Finish;
    impl Driver for Finish {
        type Output = (Winner, f64);
        type Error = RunError;
        fn generation(&mut self, _: &State, _: &GenerationStats) -> Result<Flow, RunError> {
            Ok(Flow::Continue)
        }
        fn finish(&mut self, run: &Run<'_>, state: &State) -> Result<(Winner, f64), RunError> {
            run.select_and_validate(state, run.config.validation_trials, run.validation_seed())
        }
    }
    let mut state = run.initial();
    let (w, validation) = run.drive(&mut state, &mut Finish).unwrap().unwrap();
    Outcome {
        costs: state.history.iter().map(|s| bits([s.best, s.mean, s.median, s.worst])).collect(),
        population: state.population.iter().map(|p| p.to_string()).collect(),
        winner: (w.program.to_string(), w.generation_cost.to_bits(), validation.to_bits()),
        evaluations: state.history.iter().map(|s| run.config.population as u64 - s.cache_hits).sum(),
    }
}

/// An honest evaluator outside the farm's namespace, for a rogue to ask the truth of.
fn hidden_evaluator(domain: u16) -> Proc {
    evaluator(domain, &["-r", "__ns:=/hidden", "-r", "__node:=behind"])
}

/// The rogue evaluator (`tests/interop/rclpy_rogue.py`, real rclpy) at
/// `/telecube/rogue/evaluate`, answering as `mode` says, once it is ready.
fn rogue(python: &str, domain: u16, mode: &str) -> KillOnDrop {
    let mut child = Command::new(python)
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["tests/interop/rclpy_rogue.py", ROGUE, "/hidden/behind/evaluate", mode])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut ready = String::new();
    let stdout = child.stdout.take().unwrap();
    std::io::BufRead::read_line(&mut std::io::BufReader::new(stdout), &mut ready).unwrap();
    assert!(ready.starts_with("rogue ready"), "the rogue did not start: {ready:?}");
    KillOnDrop(child)
}

const ROGUE: &str = "/telecube/rogue/evaluate";

/// The local run gp_node would make with these sizes and seed.
fn local_outcome(population: usize, generations: u32, seed: u64) -> Outcome {
    let (task, set, gp) = fixture(population, generations);
    outcome(&Run::new(&task, &set, &gp, seed))
}

fn evaluator(domain: u16, args: &[&str]) -> Proc {
    let p = Proc::node(env!("CARGO_BIN_EXE_evaluator"), domain, args);
    p.expect_line("evaluating on", Duration::from_secs(20));
    p
}

/// The programs an evaluator says it served when it stops (SIGINT).
fn served(p: Proc) -> u64 {
    p.signal("INT");
    let (out, status) = p.finish(Duration::from_secs(20));
    assert!(status.success(), "evaluator: {status}: {out:?}");
    let line =
        out.iter().find(|l| l.contains(": served ")).unwrap_or_else(|| panic!("no summary in {out:?}"));
    line.split(" batches, ").nth(1).and_then(|r| r.split(' ').next()).and_then(|n| n.parse().ok()).unwrap()
}

fn farm(domain: u16, local: bool, deadline: f64) -> Farm {
    farm_checking(domain, local, deadline, telecube_farm::schedule::CHECK_SHARE)
}

/// A farm that checks `check_share` of each evaluator's costs.
fn farm_checking(domain: u16, local: bool, deadline: f64, check_share: f64) -> Farm {
    // The farm joins the domain the test names, as the CLI's does from ROS_DOMAIN_ID.
    let context =
        ros2_client::Context::with_options(ros2_client::ContextOptions::new().domain_id(domain)).unwrap();
    let settings = FarmSettings {
        namespace: "/telecube".into(),
        local,
        deadline: Duration::from_secs_f64(deadline),
        batch_seconds: 0.25,
        check_share,
        wait_for: 0,
    };
    Farm::start(context, "test_farm", settings).unwrap()
}

fn wait_for_evaluators(farm: &Farm, n: usize) {
    let end = Instant::now() + Duration::from_secs(20);
    while farm.evaluators().len() < n {
        assert!(Instant::now() < end, "found {:?}, wanted {n} evaluators", farm.evaluators());
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// `exe` run on `host`, or in the test's own namespace.
fn command_on(host: Option<&Host>, exe: &str) -> Command {
    host.map_or_else(|| Command::new(exe), |h| h.command(exe))
}

fn spawn_on(host: Option<&Host>, domain: u16, exe: &str, args: &[&str]) -> Proc {
    let child = command_on(host, exe)
        .arg("--ros-args")
        .args(args)
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the node starts");
    Proc::from_child(child)
}

/// An evaluator on `host`, once it serves.
fn evaluator_on(host: &Host, domain: u16, args: &[&str]) -> Proc {
    let p = spawn_on(Some(host), domain, env!("CARGO_BIN_EXE_evaluator"), args);
    p.expect_line("evaluating on", Duration::from_secs(20));
    p
}

/// An rclpy listener of gp/stats and gp/winner on `host`.
fn listener_on(host: Option<&Host>, python: &str, domain: u16, out: &std::path::Path) -> KillOnDrop {
    let mut c = command_on(host, python);
    c.current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["tests/interop/rclpy_gp_listener.py", "/telecube", "120"])
        .arg(out)
        .stdout(Stdio::null());
    KillOnDrop(c.spawn().expect("the rclpy listener starts"))
}

/// What an rclpy listener heard, as an [`Outcome`] (population aside: the
/// topics do not carry it): from the last generation 0 on, as a run that
/// starts again (costs withdrawn) publishes its generations again.
fn heard(out: &std::path::Path) -> (Vec<[u64; 4]>, (String, u64, u64)) {
    let got: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
    let all = got["costs"].as_array().unwrap();
    let last_start = all.iter().rposition(|c| c[0].as_u64() == Some(0)).unwrap_or(0);
    let costs = all[last_start..]
        .iter()
        .map(|c| {
            let f = |i: usize| c[i].as_f64().unwrap();
            bits([f(1), f(2), f(3), f(4)])
        })
        .collect();
    let w =
        got["winners"].as_array().unwrap().iter().rev().find(|w| !w["validation_cost"].is_null()).unwrap();
    let winner = (
        w["program"].as_str().unwrap().to_string(),
        w["cost"].as_f64().unwrap().to_bits(),
        w["validation_cost"].as_f64().unwrap().to_bits(),
    );
    (costs, winner)
}

fn gp_node_args(population: usize, generations: u32, seed: u64, extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> =
        ["--params-file", "params/nodes/gp_node.yaml"].iter().map(|s| s.to_string()).collect();
    for p in [
        format!("population:={population}"),
        format!("generations:={generations}"),
        format!("seed:={seed}"),
        "linger:=false".into(),
        "wait_for_subscribers:=30.0".into(),
    ] {
        args.extend(["-p".to_string(), p]);
    }
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

/// Runs gp_node (`population`, `generations`, `seed`, `extra` parameters) on
/// `host` (none: here) with an rclpy listener beside it, calling `during` while it breeds;
/// checks that what rclpy heard is exactly the local run; returns gp_node's lines.
fn gp_node_heard_as_local(
    host: Option<&Host>,
    python: &str,
    domain: u16,
    name: &str,
    (population, generations, seed): (usize, u32, u64),
    extra: &[&str],
    during: impl FnOnce(&Proc),
) -> Vec<String> {
    let out = scratch(name).join("heard.json");
    let mut listener = listener_on(host, python, domain, &out);
    let args = gp_node_args(population, generations, seed, extra);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let gp = spawn_on(host, domain, env!("CARGO_BIN_EXE_gp_node"), &args);
    during(&gp);
    let (lines, status) = gp.finish(Duration::from_secs(180));
    assert!(status.success(), "gp_node: {status}: {lines:?}");
    assert!(listener.0.wait().unwrap().success());
    let (costs, winner) = heard(&out);
    let local = local_outcome(population, generations, seed);
    assert_eq!(costs, local.costs, "the generations' costs differ from the local run's");
    assert_eq!(winner, local.winner, "the winner differs from the local run's");
    lines
}

/// (a) gp_node on one host, two evaluators on another: the run is the local run.
#[test]
fn gp_node_on_one_host_and_evaluators_on_another_give_the_local_result() {
    let Some(python) = rclpy() else { return };
    let Some((host_a, host_b)) = two_hosts_or_skip() else { return };
    let domain = 48;
    let (population, generations, seed) = (40, 5, 11);
    let e1 = evaluator_on(&host_b, domain, &[]);
    let e2 = evaluator_on(&host_b, domain, &["-p", "threads:=1"]);
    let run = (population, generations, seed);
    let extra = ["-p", "evaluators_only:=true"];
    let lines =
        gp_node_heard_as_local(Some(&host_a), &python, domain, "evaluators_hosts", run, &extra, |_| {});
    let report =
        lines.iter().find(|l| l.starts_with("evaluations: ")).expect("gp_node reports its evaluations");
    assert!(report.contains("evaluated here: 0 programs"), "{report}");
    // Every evaluation was done on host B, by both evaluators.
    let (n1, n2) = (served(e1), served(e2));
    assert!(n1 > 0 && n2 > 0, "evaluators served {n1} and {n2}");
    let evaluations = local_outcome(population, generations, seed).evaluations;
    assert!(n1 + n2 >= evaluations, "{n1} + {n2} programs served, the generations alone need {evaluations}");
}

/// (b) One evaluator killed mid-generation, another stopped for longer than the
/// deadline (then continued, so its late answer arrives): the local result.
#[test]
fn killed_and_stopped_evaluators_leave_the_result_as_it_was() {
    if !in_netns() {
        return;
    }
    let domain = 49;
    let (population, generations, seed) = (300, 30, 12);
    let killed = evaluator(domain, &["-p", "threads:=1"]);
    let stopped = evaluator(domain, &["-p", "threads:=1"]);
    let farm = farm(domain, true, 1.0);
    wait_for_evaluators(&farm, 2);
    let (task, set, gp) = fixture(population, generations);
    let done = AtomicBool::new(false);
    let farmed = std::thread::scope(|s| {
        let run = s.spawn(|| {
            let o = outcome(&Run::new(&task, &set, &gp, seed).evaluated_by(&farm));
            done.store(true, Ordering::Relaxed);
            o
        });
        // Mid-run, once both have answered: one killed, one stopped for 3 s.
        let end = Instant::now() + Duration::from_secs(60);
        while farm.report().remote.values().filter(|t| t.pieces > 0).count() < 2 {
            assert!(Instant::now() < end && !done.load(Ordering::Relaxed), "{}", farm.report());
            std::thread::sleep(Duration::from_millis(20));
        }
        killed.signal("KILL");
        stopped.signal("STOP");
        std::thread::sleep(Duration::from_secs(3));
        stopped.signal("CONT");
        assert!(!done.load(Ordering::Relaxed), "the run ended before the faults were over: make it longer");
        run.join().unwrap()
    });
    let report = farm.report();
    eprintln!("{report}");
    assert_eq!(farmed, local_outcome(population, generations, seed));
    assert!(report.resent >= 2, "the lost pieces were not sent again: {report}");
    assert!(served(stopped) > 0);
}

/// (c) The link to the evaluators' host cut mid-generation and restored: with no
/// evaluation on gp_node's host, the run waits and then goes on over the link.
#[test]
fn a_link_cut_mid_generation_and_restored_leaves_the_result_as_it_was() {
    let Some(python) = rclpy() else { return };
    let Some((host_a, host_b)) = two_hosts_or_skip() else { return };
    let domain = 50;
    let (population, generations, seed) = (60, 8, 13);
    let e = evaluator_on(&host_b, domain, &[]);
    let link = |state: &str| {
        let ok = host_a.command("ip").args(["link", "set", "tc-veth-a", state]).status().unwrap().success();
        assert!(ok, "ip link set {state}");
    };
    let extra = ["-p", "evaluators_only:=true", "-p", "evaluator_deadline:=1.0", "-p", "batch_seconds:=0.2"];
    let run = (population, generations, seed);
    let lines = gp_node_heard_as_local(Some(&host_a), &python, domain, "evaluators_cut", run, &extra, |gp| {
        gp.expect_line("generation 1 ", Duration::from_secs(60));
        link("down");
        std::thread::sleep(Duration::from_secs(4));
        link("up");
    });
    assert!(lines.iter().any(|l| l.contains("sent again")), "no piece was sent again: {lines:?}");
    assert!(served(e) > 0);
}

/// (d) Evaluators pinned to another task, or to this one: the other is refused
/// and never used; the same one does every evaluation; the result is the local run's.
#[test]
fn an_evaluator_for_another_task_is_refused_and_never_used() {
    if !in_netns() {
        return;
    }
    let domain = 51;
    let (population, generations, seed) = (60, 4, 14);
    let other = evaluator(
        domain,
        &["-p", "task:=params/tasks/sort.yaml", "-p", "primitives:=params/primitives/all.yaml"],
    );
    let same = evaluator(domain, &["-p", &format!("task:={TASK}"), "-p", &format!("primitives:={SET}")]);
    // Evaluators only: the one that serves this task must do everything.
    let farm = farm(domain, false, 2.0);
    wait_for_evaluators(&farm, 2);
    let (task, set, gp) = fixture(population, generations);
    let farmed = outcome(&Run::new(&task, &set, &gp, seed).evaluated_by(&farm));
    assert_eq!(farmed, local_outcome(population, generations, seed));
    let report = farm.report();
    eprintln!("{report}");
    assert_eq!(report.refused.len(), 1, "{report}");
    let refused_name = report.refused.keys().next().unwrap();
    assert!(!report.remote.contains_key(refused_name), "a refusing evaluator was used: {report}");
    let (other_out, _) = {
        other.signal("INT");
        other.finish(Duration::from_secs(20))
    };
    assert!(
        other_out.iter().any(|l| l.contains("refused a batch") && l.contains("serves only task \"sort\"")),
        "{other_out:?}"
    );
    assert!(other_out.iter().any(|l| l.contains("served 0 batches")), "{other_out:?}");
    assert!(served(same) > 0, "the evaluator pinned to this very task was not used: {report}");
}

/// rclpy calls the action: accepted goals answer exactly the costs this host
/// computes, with feedback that first says the cores; a goal with a wrong
/// digest is rejected.
#[test]
fn rclpy_calls_the_evaluate_action() {
    let Some(python) = rclpy() else { return };
    let domain = 52;
    let e = evaluator(domain, &["-r", "__node:=eval_py"]);
    let (mut task, set, _) = fixture(1, 1);
    let programs =
        ["(Move 4)", "(If (HasNeighbor 2) (Move 5) (Move 4))", "(ProgN (Move (RandDir)) (SetReg 0 0.2))"];
    let spec = Spec::of(&task, &set, 1000);
    let digest_at = |trials: u32| {
        let mut task = task.clone();
        task.trials = trials;
        Spec::digest(&task, &set, 1000)
    };
    let goal = |digest: &str, programs: &[&str], trials: u32| {
        serde_json::json!({"task": spec.task_yaml, "primitives": spec.set_yaml, "budget": 1000, "trials": trials,
            "seed": 77, "programs": programs, "digest": digest})
    };
    // A result of 20,000 costs (160 KB) is fragmented over several datagrams
    // (it never arrived before rustdds patch 0004).
    let many: Vec<String> = (1..=20_000).map(|i| format!("{}", i as f64 / 1000.0)).collect();
    let many: Vec<&str> = many.iter().map(String::as_str).collect();
    let dir = scratch("evaluators_rclpy");
    let (goals, out) = (dir.join("goals.json"), dir.join("answers.json"));
    let goals_json = [
        goal(&digest_at(3), &programs, 3),
        goal(&"0".repeat(64), &programs, 3),
        goal(&digest_at(1), &many, 1),
    ];
    std::fs::write(&goals, serde_json::to_string(&goals_json).unwrap()).unwrap();
    let status = Command::new(&python)
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .arg("tests/interop/rclpy_evaluate.py")
        .arg("/telecube/eval_py/evaluate")
        .arg(&goals)
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let answers: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let first = &answers[0];
    assert_eq!(first["accepted"], true, "{answers}");
    assert_eq!(first["status"], 4, "SUCCEEDED: {answers}");
    task.trials = 3;
    let parsed: Vec<_> = programs.iter().map(|p| parse(p, &set, Default::default()).unwrap()).collect();
    let batch = Batch { task: &task, set: &set, budget: 1000, seed: 77, programs: &parsed, confirm: 0 };
    let here = telecube_evolve::evaluate::costs_here(&batch, None).unwrap();
    let theirs: Vec<u64> =
        first["costs"].as_array().unwrap().iter().map(|c| c.as_f64().unwrap().to_bits()).collect();
    assert_eq!(theirs, here.iter().map(|c| c.to_bits()).collect::<Vec<_>>());
    assert_eq!(first["module_ticks"].as_u64().unwrap(), batch.task.module_ticks() * 3);
    let feedback = first["feedback"].as_array().unwrap();
    // rclpy may miss the very first feedback if it matched late; any it got counts up to 3 of 3 and names the cores.
    assert!(feedback.iter().all(|f| f["total"] == 3 && f["cores"].as_u64().unwrap() >= 1), "{feedback:?}");
    assert!(first["cores"].as_u64().unwrap() >= 1);
    assert_eq!(answers[1]["accepted"], false, "a wrong digest must be refused: {answers}");
    assert_eq!(answers[2]["status"], 4, "the large goal SUCCEEDED");
    task.trials = 1;
    let parsed: Vec<_> = many.iter().map(|p| parse(p, &set, Default::default()).unwrap()).collect();
    let batch = Batch { task: &task, set: &set, budget: 1000, seed: 77, programs: &parsed, confirm: 0 };
    let here = telecube_evolve::evaluate::costs_here(&batch, None).unwrap();
    let theirs: Vec<u64> =
        answers[2]["costs"].as_array().unwrap().iter().map(|c| c.as_f64().unwrap().to_bits()).collect();
    assert_eq!(theirs, here.iter().map(|c| c.to_bits()).collect::<Vec<_>>(), "all 20,000 costs, exactly");
    let (lines, _) = {
        e.signal("INT");
        e.finish(Duration::from_secs(20))
    };
    assert!(
        lines.iter().any(|l| l.contains("refused a batch of 3 programs") && l.contains("digest")),
        "{lines:?}"
    );
}

/// `telecube experiment --evaluators` writes the same summary as without.
#[test]
fn an_experiment_over_evaluators_gives_the_same_summary() {
    if !in_netns() {
        return;
    }
    let domain = 53;
    let telecube = std::path::Path::new(env!("CARGO_BIN_EXE_gp_node")).with_file_name("telecube");
    assert!(telecube.exists(), "{} is not built: cargo build --release -p telecube", telecube.display());
    let e = evaluator(domain, &[]);
    let _ = std::fs::remove_dir_all(scratch("evaluators_experiment"));
    let dir = scratch("evaluators_experiment");
    let experiment = |out: &str, extra: &[&str]| {
        let status = Command::new(&telecube)
            .current_dir(root())
            .env("ROS_DOMAIN_ID", domain.to_string())
            .args(["experiment", "params/experiments/fig4-tunnel.yaml", "--runs", "2", "--generations", "3"])
            .args(["--population", "30", "--out"])
            .arg(dir.join(out))
            .args(extra)
            .stdout(Stdio::null())
            .status()
            .unwrap();
        assert!(status.success(), "telecube experiment {extra:?}");
        let mut summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(out).join("summary.json")).unwrap())
                .unwrap();
        // Wall-clock fields: the time, and the throughput (with the ticks simulated on this host).
        summary.as_object_mut().unwrap().remove("seconds");
        summary.as_object_mut().unwrap().remove("throughput");
        (summary, std::fs::read_to_string(dir.join(out).join("curves.csv")).unwrap())
    };
    let here = experiment("here", &[]);
    let farmed = experiment("farmed", &["--evaluators", "--evaluators-only", "--deadline", "5"]);
    assert_eq!(farmed, here);
    assert!(served(e) > 0);
}

/// A goal for the tunnel with `programs` (each repeated `copies` times) on
/// `trials` trials, its digest right for those trials.
fn tunnel_goal(programs: &[&str], copies: usize, trials: u32) -> serde_json::Value {
    let (mut task, set, _) = fixture(1, 1);
    task.trials = trials;
    let spec = Spec::of(&task, &set, 1000);
    let programs: Vec<&str> = programs.iter().flat_map(|p| std::iter::repeat_n(*p, copies)).collect();
    serde_json::json!({"task": spec.task_yaml, "primitives": spec.set_yaml, "budget": 1000, "trials": trials,
        "seed": 5, "programs": programs, "digest": Spec::digest(&task, &set, 1000)})
}

/// What rclpy_lockout.py did in `mode` with `goals`.
fn lockout(python: &str, domain: u16, mode: &str, goals: &[serde_json::Value]) -> Vec<serde_json::Value> {
    let file = scratch("evaluators_lockout").join(format!("{mode}-{domain}.json"));
    std::fs::write(&file, serde_json::to_string(goals).unwrap()).unwrap();
    let action = "/telecube/eval_lockout/evaluate";
    let got = rclpy_peer(python, domain, "rclpy_lockout.py", &[mode, action, file.to_str().unwrap()]);
    got.as_array().unwrap().clone()
}

fn rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).unwrap();
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

/// A balanced tree of `Add`s over `HasNeighbor` leaves: 6,143 nodes at depth 11.
fn heavy_program(depth: u32) -> String {
    match depth {
        0 => "(HasNeighbor 0.2)".into(),
        d => format!("(Add {} {})", heavy_program(d - 1), heavy_program(d - 1)),
    }
}

/// Clients that vanish, floods, cancels and replays (real rclpy) lock nobody
/// out: after each, an honest goal is answered within a second of the time it
/// takes alone; a cancelled goal ends CANCELED at once; a replayed goal asking
/// for more work is refused; memory stays bounded under a flood. Goals of
/// hours (a 6,143-node program x 40 at 10,000 trials, within the work limit)
/// from a client that leaves are given up, one client holds at most its
/// share, a goal over `max_goal_seconds` is aborted with the reason, and
/// SIGTERM stops the evaluator within 2 s mid-goal.
#[test]
fn nobody_can_lock_an_evaluator_out() {
    let Some(python) = rclpy() else { return };
    let domain = 95;
    let e = evaluator(domain, &["-r", "__node:=eval_lockout", "-p", "max_goal_seconds:=3"]);
    let honest_goal = tunnel_goal(&["(Move 4)", "(If (HasNeighbor 2) (Move 5) (Move 4))"], 20, 2);
    // Sent twice by a new client, timed the second time: a new client's
    // first request can wait a heartbeat period for reliable delivery.
    let honest = |after: &str| {
        let got = lockout(&python, domain, "honest", &[honest_goal.clone(), honest_goal.clone()]);
        assert_eq!(got[1]["status"], 4, "the honest goal after {after} SUCCEEDED: {got:?}");
        assert_eq!(got[1]["costs"], 40);
        got[1]["seconds"].as_f64().unwrap()
    };
    let alone = honest("nothing");
    eprintln!("an honest goal alone: {alone:.3} s");

    // Five clients that vanish right after their goals were accepted.
    let small = tunnel_goal(&["(Move 4)"], 10, 1);
    let vanished = lockout(&python, domain, "vanish", &vec![small.clone(); 5]);
    assert!(vanished.iter().all(|v| v["accepted"] == true), "{vanished:?}");
    let t = honest("five vanished clients");
    assert!(t < alone + 1.0, "after five vanished clients: {t:.3} s against {alone:.3} s alone");

    // A flood of 2,000 goals from a client that asks for no result.
    let before = rss_kb(e.child.id());
    let flood = lockout(&python, domain, "flood", &vec![small.clone(); 2000]);
    let accepted = flood.iter().filter(|v| v["accepted"] == true).count();
    let t = honest("a flood");
    let after = rss_kb(e.child.id());
    eprintln!("flood: {accepted} of 2000 accepted; RSS {before} kB -> {after} kB; honest goal {t:.3} s");
    assert!(t < alone + 1.0, "after a flood: {t:.3} s against {alone:.3} s alone");
    assert!(after < before + 100_000, "memory under a flood: {before} kB -> {after} kB");

    // A cancel is answered and honoured: the goal stops.
    let long = tunnel_goal(&["(If (HasNeighbor 2) (Move 5) (Move 4))"], 2000, 50);
    let cancelled = lockout(&python, domain, "cancel", &[long]);
    let c = &cancelled[0];
    assert_eq!(c["cancel_answered"], true, "{c}");
    assert_eq!(c["canceling"], 1, "{c}");
    assert_eq!(c["status"], 5, "CANCELED: {c}");
    assert!(c["seconds_after_cancel"].as_f64().unwrap() < 3.0, "{c}");
    let t = honest("a cancel");
    assert!(t < alone + 1.0, "after a cancel: {t:.3} s against {alone:.3} s alone");

    // Replays: a captured goal with its trials raised keeps its old digest
    // (refused); with its digest made right it asks for more work than a goal
    // may (refused).
    let mut replay = honest_goal.clone();
    replay["trials"] = 10_000.into();
    let mut huge = tunnel_goal(&["(Move 4)"], 100_000, 10_000);
    huge["seed"] = 77.into();
    let refused = lockout(&python, domain, "honest", &[replay, huge]);
    assert!(refused.iter().all(|r| r["accepted"] == false), "{refused:?}");
    let t = honest("replays");
    assert!(t < alone + 1.0, "after replays: {t:.3} s against {alone:.3} s alone");

    // Nine goals of hours each from one client that then leaves: it holds at
    // most its share, and what it holds is given up once discovery has seen
    // it go (two looks a second apart) and stops within a tick.
    let program = heavy_program(11);
    assert_eq!(
        parse(&program, &fixture(1, 1).1, telecube_world::limits::PROGRAM_LIMITS).unwrap().len(),
        6143
    );
    let hours = tunnel_goal(&[program.as_str()], 40, 10_000);
    let left = lockout(&python, domain, "vanish", &vec![hours.clone(); 9]);
    let held = left.iter().filter(|v| v["accepted"] == true).count();
    assert_eq!(held, telecube_world::limits::MAX_GOALS_PER_CLIENT, "{left:?}");
    // Both goals timed: the first waits for the goal of hours to be given up.
    let got = lockout(&python, domain, "honest", &[honest_goal.clone(), honest_goal.clone()]);
    assert!(got.iter().all(|g| g["status"] == 4), "after a client that left: {got:?}");
    let first = got[0]["seconds"].as_f64().unwrap();
    eprintln!(
        "after a client that left {held} goals of hours: honest goals {first:.3} s, then {:.3} s",
        got[1]["seconds"]
    );
    assert!(first < alone + 5.0, "after a client that left: {first:.3} s against {alone:.3} s alone");

    // A client that stays with a goal of hours: aborted at max_goal_seconds (3), saying why.
    let over = lockout(&python, domain, "honest", std::slice::from_ref(&hours));
    assert_eq!(over[0]["status"], 6, "ABORTED: {over:?}");
    let s = over[0]["seconds"].as_f64().unwrap();
    assert!((3.0..8.0).contains(&s), "aborted after {s:.1} s");

    // SIGTERM while a goal of hours executes: the evaluator ends within 2 s.
    let file = scratch("evaluators_lockout").join("term.json");
    std::fs::write(&file, serde_json::to_string(&[hours]).unwrap()).unwrap();
    let out = scratch("evaluators_lockout").join("term-out.json");
    let _client = KillOnDrop(
        Command::new(&python)
            .current_dir(root())
            .env("ROS_DOMAIN_ID", domain.to_string())
            .arg("tests/interop/rclpy_lockout.py")
            .args(["honest", "/telecube/eval_lockout/evaluate"])
            .args([&file, &out])
            .spawn()
            .unwrap(),
    );
    std::thread::sleep(Duration::from_secs(2));
    let asked = Instant::now();
    e.signal("TERM");
    let (lines, status) = e.finish(Duration::from_secs(20));
    let took = asked.elapsed();
    eprintln!("SIGTERM mid-goal: ended in {:.3} s", took.as_secs_f64());
    assert!(status.success() && took < Duration::from_secs(2), "{status} after {took:?}: {lines:?}");
    // The reasons are checked beside check() (evaluator/mod.rs); its log is throttled.
    let summary = lines.iter().find(|l| l.contains(": served ")).unwrap_or_else(|| panic!("{lines:?}"));
    assert!(summary.contains("refused 2 (and") && summary.contains("cancelled 1,"), "{summary}");
    assert!(summary.contains(&format!("given up for clients that left {held}")), "{summary}");
    assert!(summary.ends_with("over time 1"), "{summary}");
    // Cancels, goals given up and the shutdown print no library error.
    let errors: Vec<&String> = lines.iter().filter(|l| l.contains("ERROR")).collect();
    assert!(errors.is_empty(), "{errors:?}");
}

/// A slow but honest evaluator (real rclpy, answering the true costs 1 s a
/// program later): its pieces at each batch's tail are run again on this
/// host, the first answer counts, and the run is the local run, exactly, in
/// well under the time that waiting for it would take.
#[test]
fn a_slow_evaluators_pieces_are_run_again_and_the_result_is_unchanged() {
    let Some(python) = rclpy() else { return };
    let domain = 96;
    let _behind = hidden_evaluator(domain);
    let _proxy = rogue(&python, domain, "slow:1.0");
    let farm = farm(domain, true, 5.0);
    wait_for_evaluators(&farm, 1);
    let (population, generations, seed) = (200, 60, 3);
    let (task, set, gp) = fixture(population, generations);
    let started = Instant::now();
    let farmed = outcome(&Run::new(&task, &set, &gp, seed).evaluated_by(&farm));
    let took = started.elapsed();
    let report = farm.report();
    eprintln!("{report}; {took:?}");
    let started = Instant::now();
    assert_eq!(farmed, local_outcome(population, generations, seed));
    let alone = started.elapsed();
    assert!(report.speculated > 0, "no piece was run again: {report}");
    // Waiting for its pieces, every generation would take a second more (in
    // fact its 5 s deadline: its pieces hold 10 to 40 programs). Under the
    // load of the tests beside it, a few of its pieces still reach the
    // deadline before the batch's tail does (41.7 s where this host alone
    // took 9.9 s, in one CI run): the bound leaves room for that and is still
    // well short of waiting.
    let waiting = Duration::from_secs(generations as u64);
    assert!(
        took < alone + waiting * 3 / 4,
        "{took:?}, where this host alone takes {alone:?} and waiting for the slow evaluator adds {waiting:?}"
    );
}

/// Evaluators that answer wrongly, each way the issue names (real rclpy
/// asking an honest evaluator for the truth): an answer of the wrong length,
/// NaN, +-inf, negative costs, plausible forgeries 1% below the truth,
/// saboteurs honest for 3 goals that then raise, lower or both the costs of
/// good programs only, and silence. Each run is the local run, exactly, and
/// the rogue is named: dropped for the run (silence: sent again elsewhere).
/// Checking a share of the costs only, the run does not call itself exact.
#[test]
fn a_rogue_evaluator_is_named_and_the_run_is_the_local_run() {
    let Some(python) = rclpy() else { return };
    let domain = 94;
    let _behind = hidden_evaluator(domain);
    let (population, generations, seed) = (200, 8, 5);
    let local = local_outcome(population, generations, seed);
    let (task, set, gp) = fixture(population, generations);
    let modes = [
        "short",
        "nan",
        "inf",
        "-inf",
        "negative",
        "forged",
        "forged-after:2",
        "raise-after:3",
        "raise-lowest-after:3",
        "lower-after:3",
        "mixed-after:3",
        "silent",
    ];
    let run_checking = |mode: &str, share: f64| {
        let _rogue = rogue(&python, domain, mode);
        let farm = farm_checking(domain, true, 0.5, share);
        wait_for_evaluators(&farm, 1);
        // Ready for goals from the first generation on (matching takes a moment).
        std::thread::sleep(telecube_farm::schedule::READY_AFTER_DISCOVERY);
        let got = outcome(&Run::new(&task, &set, &gp, seed).evaluated_by(&farm));
        let report = farm.report();
        eprintln!("{mode} (check share {share}): {report}");
        (got, report)
    };
    let run = |mode: &str| {
        // The patient forger (honest for two generations) is checked at half
        // its costs: some of its honest ones pass unchecked into batches that
        // close, and are withdrawn when it is caught.
        let share = if mode.starts_with("forged-after") { 0.5 } else { telecube_farm::schedule::CHECK_SHARE };
        let (got, report) = run_checking(mode, share);
        assert_eq!(got, local, "{mode}: the run differs from the local run; {report}");
        if share == 1.0 {
            assert!(report.exactness().is_ok(), "{mode}: {:?}; {report}", report.exactness());
        }
        report
    };
    let (_, partial) = run_checking("raise-after:3", 0.05);
    let why = partial.exactness().expect_err("a run checking 5% is not shown exact");
    assert!(why.contains("check share 0.05") && why.contains("raises the costs"), "{why}");
    for mode in modes {
        let report = run(mode);
        if mode == "silent" {
            assert!(report.resent > 0, "{mode}: nothing was sent again: {report}");
            assert!(report.dropped.is_empty(), "{report}");
            continue;
        }
        let why = report
            .dropped
            .get(ROGUE)
            .unwrap_or_else(|| panic!("{mode}: the rogue was not dropped: {report}"));
        let expected = match mode {
            "short" => "costs for",
            m if m.contains("-after:") || m == "forged" => "this host evaluates to",
            "negative" => "cost -1000 for",
            "nan" => "cost NaN for",
            "inf" => "cost inf for",
            _ => "cost -inf for",
        };
        assert!(why.contains(expected), "{mode}: {why}");
        assert!(report.to_string().contains(&format!("dropped {ROGUE}")), "{report}");
        if mode.starts_with("forged-after") {
            // Which costs are checked is drawn at random, unpredictably: in a
            // run where the forger got few pieces of its honest generations,
            // all its honest costs may have been checked (nothing to
            // withdraw). Some run of three shows a withdrawal.
            let mut report = report;
            for _ in 0..2 {
                if report.withdrawn > 0 {
                    break;
                }
                report = run(mode);
                assert!(report.dropped.contains_key(ROGUE), "{mode}: the rogue was not dropped: {report}");
            }
            assert!(report.withdrawn > 0 && report.remote[ROGUE].checked > 0, "{mode}: {report}");
        }
    }
}

/// A saboteur beside gp_node and an honest evaluator (honest for 3 goals,
/// then raising or lowering the costs of good programs): gp_node names it
/// (stderr and /rosout), reports what it checked and that the result is
/// exact, and real rclpy hears the local run.
#[test]
fn gp_node_drops_a_saboteur_and_publishes_the_local_run() {
    let Some(python) = rclpy() else { return };
    let domain = 93;
    let _behind = hidden_evaluator(domain);
    let _rogue = rogue(&python, domain, "mixed-after:3");
    let _honest = evaluator(domain, &["-r", "__node:=honest"]);
    let extra = ["-p", "evaluator_deadline:=2.0", "-p", "wait_for_evaluators:=2"];
    let lines = gp_node_heard_as_local(None, &python, domain, "gp_forged", (200, 8, 7), &extra, |_| {});
    let said = lines.join("\n");
    assert!(said.contains(&format!("evaluator {ROGUE} is dropped for this run")), "{said}");
    let report =
        lines.iter().find(|l| l.starts_with("evaluations: ")).expect("gp_node reports its evaluations");
    assert!(report.contains(&format!("dropped {ROGUE}")) && report.contains("checked"), "{report}");
    assert!(!report.contains("dropped /telecube/honest"), "{report}");
    assert!(said.contains("result: exact: every cost an evaluator gave"), "{said}");
}
