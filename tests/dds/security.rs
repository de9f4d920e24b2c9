//! SROS2 over real processes: a keystore made by `nodes/keystore.sh` from the
//! suite's policy (`params/security/telecube.policy`), every node started with
//! `ROS_SECURITY_ENABLE=true`, `ROS_SECURITY_STRATEGY=Enforce` and its enclave.
//! The secured world and swarm stay in lockstep; a participant without
//! credentials (real rclpy) sees none of the suite and changes nothing; an
//! enclave without the permission cannot publish decisions; a secured gp_node
//! uses secured evaluators only; another vendor's DDS Security (Cyclone DDS)
//! reads a secured topic with the same keystore; a secured swarm comes back
//! from a pause and serves a secured world started again; certificates and
//! permissions outside their validity are refused, each case named.

use crate::common::{in_netns, rclpy, root, scratch, summaries, Proc};
use crate::swarm::{lockstep_secured, secured, simulated_trace};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

const WORLD: &str = env!("CARGO_BIN_EXE_lattice_world");
const SWARM: &str = env!("CARGO_BIN_EXE_module_swarm");

/// A keystore for every ROS domain with the suite's enclaves, and
/// `/telecube/intruder`: authenticated, allowed all a swarm does but to
/// publish `swarm/decisions`.
fn keystore(name: &str) -> PathBuf {
    let dir = scratch(name);
    let policy = dir.join("policy");
    let suite = std::fs::read_to_string(root().join("params/security/telecube.policy")).unwrap();
    let intruder = "enclave /telecube/intruder
  publish rt/telecube/swarm/gradients rt/telecube/swarm/messages rt/telecube/m[0-9]*/state rr/telecube/swarm*
  subscribe rt/telecube/world/bodies rt/telecube/swarm/gradients rt/telecube/swarm/messages
  subscribe rt/telecube/gp/winner rq/telecube/swarm*";
    std::fs::write(&policy, format!("{suite}\n{intruder}\n")).unwrap();
    let ks = dir.join("keystore");
    let _ = std::fs::remove_dir_all(&ks);
    let out = Command::new(root().join("nodes/keystore.sh"))
        .arg(&ks)
        .arg(&policy)
        .env("SROS2_DOMAINS", "0-230")
        .output()
        .expect("keystore.sh runs");
    assert!(out.status.success(), "keystore.sh: {}", String::from_utf8_lossy(&out.stderr));
    for enclave in ["lattice_world", "swarm", "gp_node", "evaluator", "viewer", "intruder"] {
        for file in telecube_ros::security::ENCLAVE_FILES {
            assert!(ks.join("enclaves/telecube").join(enclave).join(file).is_file(), "{enclave}/{file}");
        }
    }
    ks
}

/// [`keystore`] for a test that runs in a private network namespace only
/// (None outside: DDS must not leave the machine).
fn netns_keystore(name: &str) -> Option<PathBuf> {
    in_netns().then(|| keystore(name))
}

/// A node secured by `enclave` of `ks`.
fn secured_node(exe: &str, domain: u16, ks: &Path, enclave: &str, args: &[&str]) -> Proc {
    let (env, enclave_args) = secured(ks, enclave);
    let mut all: Vec<&str> = args.to_vec();
    all.extend(enclave_args.iter().map(String::as_str));
    Proc::node_with(exe, domain, &root(), &env, &all)
}

/// The lockstep check, world and swarm secured (two participants): the trace
/// is the simulation's, line for line.
#[test]
fn a_secured_world_and_swarm_stay_in_lockstep() {
    let Some(ks) = netns_keystore("security_lockstep") else { return };
    let messages = lockstep_secured(
        106,
        "params/tasks/tunnel.yaml",
        "params/programs/tunnel-messaging.sexp",
        "params/primitives/tunnel-messaging.yaml",
        &["0-8"],
        Some(&ks),
    );
    assert!(messages > 0, "no neighbour message was sent");
}

/// The same with the swarm split over two processes (three participants).
#[test]
fn a_secured_world_and_a_swarm_split_over_two_processes_stay_in_lockstep() {
    let Some(ks) = netns_keystore("security_lockstep_split") else { return };
    let messages = lockstep_secured(
        110,
        "params/tasks/tunnel.yaml",
        "params/programs/tunnel-messaging.sexp",
        "params/primitives/tunnel-messaging.yaml",
        &["0-3", "4-8"],
        Some(&ks),
    );
    assert!(messages > 0, "no neighbour message crossed between the secured processes");
}

/// The secured world runs while real rclpy, with no credentials, looks at the
/// graph, listens, publishes decisions and calls the world's parameter
/// services: it sees no topic and no node of the suite, gets no sample, no
/// service answers, and the world's trace is the simulation's.
#[test]
fn an_unauthenticated_participant_sees_nothing_and_changes_nothing() {
    let Some(python) = rclpy() else { return };
    let ks = keystore("security_intruder");
    let domain = 107;
    let (task, program, set) = (
        "params/tasks/tunnel.yaml",
        "params/programs/tunnel-gradient.sexp",
        "params/primitives/tunnel-gradient.yaml",
    );
    let trace = scratch("security_intruder").join("trace.jsonl");
    let _ = std::fs::remove_file(&trace);
    let program_arg = format!("program_file:={program}");
    let _swarm = secured_node(
        SWARM,
        domain,
        &ks,
        "/telecube/swarm",
        &["-p", &program_arg, "-p", &format!("primitives:={set}")],
    );
    // Slow enough that the intruder is there for most of it: 2 episodes at 20 ticks/s.
    let trace_arg = format!("trace:={}", trace.display());
    let world = secured_node(
        WORLD,
        domain,
        &ks,
        "/telecube/lattice_world",
        &[
            "-p",
            &format!("task:={task}"),
            "-p",
            "seed:=5",
            "-p",
            "episodes:=2",
            "-p",
            "tick_rate:=20.0",
            "-p",
            &trace_arg,
        ],
    );
    world.expect_line("secured by enclave /telecube/lattice_world (Enforce)", Duration::from_secs(20));
    let out = scratch("security_intruder").join("intruder.json");
    let status = Command::new(&python)
        .current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .args(["tests/interop/rclpy_intruder.py", "/telecube", "8"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let got = crate::common::read_json(&out);
    assert_eq!(
        got["topics"],
        serde_json::json!(["/telecube/swarm/decisions", "/telecube/world/bodies", "/telecube/world/state"]),
        "{got}: only its own endpoints"
    );
    assert_eq!(got["nodes"], serde_json::json!(["/intruder"]), "{got}");
    assert_eq!((got["bodies"].as_u64(), got["states"].as_u64()), (Some(0), Some(0)), "{got}");
    assert_eq!(got["answered"], serde_json::json!({"list": false, "set": false}), "{got}");
    assert_eq!(got["decision_subscribers"], 0, "{got}");
    let (lines, status) = world.finish(Duration::from_secs(120));
    assert!(status.success(), "{lines:?}");
    assert!(summaries(&lines).iter().all(|s| s.missed == 0 && s.mismatches == 0), "{lines:?}");
    let got: Vec<String> = std::fs::read_to_string(&trace).unwrap().lines().map(String::from).collect();
    assert_eq!(got, simulated_trace(task, program, set, 5, 2), "the world's run was changed");
}

/// Another vendor's DDS Security: Cyclone DDS (Debian's 0.10, a C reader,
/// `tests/interop/cyclone_secure_reader.sh`) authenticated by the viewer
/// enclave of the same keystore reads the secured world's cost, and the
/// values it decoded are costs the world traced, in the world's order.
#[test]
fn a_cyclone_dds_reader_with_the_viewer_enclave_reads_the_secured_cost() {
    let Some(ks) = netns_keystore("security_cyclone") else { return };
    let domain = 111;
    let trace = scratch("security_cyclone").join("trace.jsonl");
    let _ = std::fs::remove_file(&trace);
    let _swarm = secured_node(SWARM, domain, &ks, "/telecube/swarm", &["-p", "program:=(Move 0.8)"]);
    let trace_arg = format!("trace:={}", trace.display());
    let world = secured_node(
        WORLD,
        domain,
        &ks,
        "/telecube/lattice_world",
        &["-p", "episodes:=0", "-p", "ticks:=100000", "-p", "tick_rate:=20.0", "-p", &trace_arg],
    );
    world.expect_line("secured by enclave /telecube/lattice_world (Enforce)", Duration::from_secs(20));
    let viewer = ks.join("enclaves/telecube/viewer");
    let out = Command::new(root().join("tests/interop/cyclone_secure_reader.sh"))
        .arg(domain.to_string())
        .arg("rt/telecube/world/cost")
        .arg(&viewer)
        .args(["5", "60"])
        .output()
        .expect("cyclone_secure_reader.sh runs");
    let said = String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(2) {
        let required = std::env::var("TELECUBE_REQUIRE_INTEROP").is_ok_and(|v| v == "1");
        assert!(!required, "no Cyclone DDS to test with: {said}");
        eprintln!("skipped: {said}");
        return;
    }
    assert!(out.status.success(), "the Cyclone DDS reader got no secured sample: {said}");
    let costs: Vec<f64> =
        String::from_utf8_lossy(&out.stdout).lines().map(|l| l.parse().expect("a cost a line")).collect();
    assert_eq!(costs.len(), 5, "{costs:?}");
    // A tick's trace line is written before its cost is published.
    let traced: Vec<f64> = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter_map(|l| l["state"]["cost"].as_f64())
        .collect();
    // In the world's order: each cost is one of a later tick than the one before.
    let mut from = 0;
    for c in costs {
        let at = traced[from..].iter().position(|t| *t == c);
        let at = at.unwrap_or_else(|| panic!("cost {c} is not one the world traced after tick {from}"));
        from += at + 1;
    }
}

/// An authenticated swarm whose enclave may do all a swarm does but publish
/// decisions: it cannot make that writer (rustdds checks its own
/// permissions, as every DDS Security implementation must), so it never
/// takes part.
#[test]
fn an_enclave_without_the_permission_cannot_publish_decisions() {
    let Some(ks) = netns_keystore("security_permission") else { return };
    let domain = 108;
    let intruder = secured_node(SWARM, domain, &ks, "/telecube/intruder", &["-r", "__node:=swarm_intruder"]);
    let (lines, status) = intruder.finish(Duration::from_secs(30));
    assert!(!status.success(), "the swarm ran without the permission: {lines:?}");
    let said = lines.join("\n");
    assert!(
        said.contains("not allowed by security") && said.contains("rt/telecube/swarm/decisions"),
        "{said}"
    );
}

/// A secured gp_node beside a secured evaluator and an unsecured one: only
/// the secured one is found and used.
#[test]
fn a_secured_gp_node_uses_only_secured_evaluators() {
    let Some(ks) = netns_keystore("security_evaluators") else { return };
    let domain = 109;
    let evaluator = env!("CARGO_BIN_EXE_evaluator");
    let open = Proc::node(evaluator, domain, &["-r", "__node:=evaluator_open"]);
    open.expect_line("evaluating on", Duration::from_secs(20));
    let closed =
        secured_node(evaluator, domain, &ks, "/telecube/evaluator", &["-r", "__node:=evaluator_closed"]);
    closed.expect_line("evaluating on", Duration::from_secs(20));
    let params = [
        "population:=60",
        "generations:=3",
        "linger:=false",
        "evaluators_only:=true",
        "wait_for_evaluators:=1",
    ];
    let mut args = vec!["--params-file", "params/nodes/gp_node.yaml"];
    for p in &params {
        args.extend(["-p", p]);
    }
    let gp = secured_node(env!("CARGO_BIN_EXE_gp_node"), domain, &ks, "/telecube/gp_node", &args);
    let (lines, status) = gp.finish(Duration::from_secs(180));
    assert!(status.success(), "gp_node: {lines:?}");
    let said = lines.join("\n");
    assert!(said.contains("found evaluator /telecube/evaluator_closed/evaluate"), "{said}");
    assert!(!said.contains("evaluator_open"), "the unsecured evaluator was found: {said}");
    let report =
        lines.iter().find(|l| l.starts_with("evaluations: ")).expect("gp_node reports its evaluations");
    assert!(
        report.contains("evaluated here: 0 programs")
            && report.contains("by /telecube/evaluator_closed/evaluate"),
        "{report}"
    );
    for (p, secured) in [(open, false), (closed, true)] {
        p.signal("INT");
        let (out, _) = p.finish(Duration::from_secs(20));
        let served_none = out.iter().any(|l| l.contains("served 0 batches"));
        assert_eq!(served_none, !secured, "{out:?}");
    }
}

/// Faults under SROS2, as `tests/dds/faults.rs` has them unsecured: a secured
/// swarm stopped for 2 s (SIGSTOP) answers again with the keys it had; the
/// secured world, killed, is started again as a new participant, which
/// authenticates with the swarm (still holding the dead one's state) and runs
/// its whole episode without a missed decision.
#[test]
fn a_secured_swarm_comes_back_from_a_pause_and_serves_a_world_started_again() {
    let Some(ks) = netns_keystore("security_faults") else { return };
    let domain = 152;
    let swarm = secured_node(SWARM, domain, &ks, "/telecube/swarm", &["-p", "program:=(Move 0.5)"]);
    let trace = scratch("security_faults").join("trace.jsonl");
    let _ = std::fs::remove_file(&trace);
    let world = |episodes: &str, trace: Option<&Path>| {
        let mut args = vec![format!("episodes:={episodes}"), "ticks:=300".into(), "tick_rate:=50.0".into()];
        args.push("tick_deadline:=0.2".into());
        args.extend(trace.map(|t| format!("trace:={}", t.display())));
        let args: Vec<&str> = args.iter().flat_map(|a| ["-p", a.as_str()]).collect();
        secured_node(WORLD, domain, &ks, "/telecube/lattice_world", &args)
    };
    let first = world("0", Some(&trace));
    // In lockstep once the world has traced some ticks (authentication first).
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&trace).map_or(0, |t| t.lines().count()) < 20 {
        assert!(started.elapsed() < Duration::from_secs(30), "the secured world ran no tick in 30 s");
        std::thread::sleep(Duration::from_millis(100));
    }
    swarm.signal("STOP");
    first.expect_line("missed the deadline", Duration::from_secs(5));
    std::thread::sleep(Duration::from_secs(2));
    swarm.signal("CONT");
    first.expect_line("answers again", Duration::from_secs(10));
    first.signal("KILL");
    drop(first);
    let (out, status) = world("1", None).finish(Duration::from_secs(60));
    assert!(status.success(), "lattice_world: {status}: {out:#?}");
    let summary = summaries(&out).pop().unwrap_or_else(|| panic!("no episode summary: {out:#?}"));
    assert_eq!((summary.ticks, summary.missed), (300, 0), "{summary}");
}

/// Runs `openssl` with `args` in `dir`, which must succeed.
fn openssl(dir: &Path, args: &[&str]) {
    let out = Command::new("openssl").current_dir(dir).args(args).output().expect("openssl runs");
    assert!(out.status.success(), "openssl {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// Signs `enclave`'s key again with the keystore's identity CA, valid only
/// from `start` to `end` (openssl's YYYYMMDDHHMMSSZ).
fn resign_certificate(ks: &Path, enclave: &str, start: &str, end: &str) {
    let dir = ks.join("enclaves").join(enclave.trim_start_matches('/'));
    let ca = scratch(&format!("resign{}", enclave.replace('/', "_")));
    std::fs::write(ca.join("index.txt"), "").unwrap();
    std::fs::write(ca.join("serial"), "1000\n").unwrap();
    let cnf = format!(
        "[ ca ]\ndefault_ca = here\n[ here ]\ndir = {}\ndatabase = $dir/index.txt\nnew_certs_dir = $dir\nserial = $dir/serial\ndefault_md = sha256\npolicy = any\nunique_subject = no\n[ any ]\ncommonName = supplied\n",
        ca.display()
    );
    std::fs::write(ca.join("ca.cnf"), cnf).unwrap();
    let key = dir.join("key.pem");
    let csr = ca.join("leaf.csr");
    let subject = format!("/CN={}", enclave.replace('/', "\\/"));
    openssl(
        &ca,
        &["req", "-new", "-key", key.to_str().unwrap(), "-subj", &subject, "-out", csr.to_str().unwrap()],
    );
    let (ca_cert, ca_key) = (ks.join("public/identity_ca.cert.pem"), ks.join("private/identity_ca.key.pem"));
    let cert = dir.join("cert.pem");
    openssl(
        &ca,
        &[
            "ca",
            "-batch",
            "-config",
            "ca.cnf",
            "-cert",
            ca_cert.to_str().unwrap(),
            "-keyfile",
            ca_key.to_str().unwrap(),
            "-in",
            csr.to_str().unwrap(),
            "-out",
            cert.to_str().unwrap(),
            "-notext",
            "-startdate",
            start,
            "-enddate",
            end,
        ],
    );
}

/// Rewrites `enclave`'s permissions grant to be valid only from `start` to
/// `end` (ISO 8601) and signs it again with the permissions CA.
fn resign_permissions(ks: &Path, enclave: &str, start: &str, end: &str) {
    let dir = ks.join("enclaves").join(enclave.trim_start_matches('/'));
    let xml = std::fs::read_to_string(dir.join("permissions.xml")).unwrap();
    let between = |s: &str, open: &str, close: &str, with: &str| {
        let a = s.find(open).unwrap() + open.len();
        let b = a + s[a..].find(close).unwrap();
        format!("{}{with}{}", &s[..a], &s[b..])
    };
    let xml = between(&xml, "<not_before>", "</not_before>", start);
    let xml = between(&xml, "<not_after>", "</not_after>", end);
    std::fs::write(dir.join("permissions.xml"), xml).unwrap();
    let (cert, key) = (ks.join("public/permissions_ca.cert.pem"), ks.join("private/permissions_ca.key.pem"));
    openssl(
        &dir,
        &[
            "smime",
            "-sign",
            "-text",
            "-md",
            "sha256",
            "-in",
            "permissions.xml",
            "-out",
            "permissions.p7s",
            "-signer",
            cert.to_str().unwrap(),
            "-inkey",
            key.to_str().unwrap(),
        ],
    );
}

/// A swarm whose certificate the keystore's CA signed but for 2020 only,
/// one whose certificate is valid only from 2035, and one whose permissions
/// grant expired in 2020: each refuses to start secured and says which
/// document is outside its validity, and when it is valid.
#[test]
fn certificates_and_permissions_outside_their_validity_are_refused() {
    let Some(ks) = netns_keystore("security_validity") else { return };
    let cases = [
        (
            "certificate",
            "20200101000000Z",
            "20201231000000Z",
            "valid from 2020-01-01T00:00:00+00:00 to 2020-12-31",
        ),
        (
            "certificate",
            "20350101000000Z",
            "20361231000000Z",
            "valid from 2035-01-01T00:00:00+00:00 to 2036-12-31",
        ),
        (
            "permissions",
            "2020-01-01T00:00:00",
            "2020-12-31T00:00:00",
            "valid from 2020-01-01T00:00:00+00:00 to 2020-12-31",
        ),
    ];
    let swarm_dir = ks.join("enclaves/telecube/swarm");
    let kept = scratch("security_validity_kept");
    const CHANGED: [&str; 3] = ["cert.pem", "permissions.xml", "permissions.p7s"];
    for file in CHANGED {
        std::fs::copy(swarm_dir.join(file), kept.join(file)).unwrap();
    }
    for (domain, (what, start, end, said)) in (112..).zip(cases) {
        match what {
            "certificate" => resign_certificate(&ks, "/telecube/swarm", start, end),
            _ => resign_permissions(&ks, "/telecube/swarm", start, end),
        }
        let swarm = secured_node(SWARM, domain, &ks, "/telecube/swarm", &["-r", "__node:=swarm_expired"]);
        let (lines, status) = swarm.finish(Duration::from_secs(30));
        let text = lines.join("\n");
        assert!(!status.success(), "{what} {start}..{end}: the swarm ran: {text}");
        let expected = if what == "certificate" {
            "identity certificate is outside its validity"
        } else {
            "permissions do not apply"
        };
        assert!(text.contains(expected) && text.contains(said), "{what} {start}..{end}: {text}");
        eprintln!("{what} {start}..{end}: {}", lines.iter().find(|l| l.contains(expected)).unwrap());
        // The enclave as it was, for the next case.
        for file in CHANGED {
            std::fs::copy(kept.join(file), swarm_dir.join(file)).unwrap();
        }
    }
}

/// A secured world and a swarm whose keystore has another CA: the
/// handshake fails, and whichever of the two checks the other's certificate
/// (the one that replies to the other's handshake request; the other waits
/// for a reply that never comes) says so once, naming the refused
/// participant, on stderr and /rosout, however often the other tries again.
#[test]
fn a_participant_of_a_foreign_ca_is_refused_and_named_once() {
    let Some(ks) = netns_keystore("security_home") else { return };
    let foreign = keystore("security_foreign");
    let domain = 116;
    let world_args = ["-p", "ticks:=100000", "-p", "tick_rate:=20.0"];
    let world = secured_node(WORLD, domain, &ks, "/telecube/lattice_world", &world_args);
    let swarm = secured_node(SWARM, domain, &foreign, "/telecube/swarm", &[]);
    // rustdds resends a handshake message 10 times, 1 s apart.
    std::thread::sleep(Duration::from_secs(15));
    world.signal("INT");
    swarm.signal("INT");
    let (world_lines, _) = world.finish(Duration::from_secs(20));
    let (swarm_lines, _) = swarm.finish(Duration::from_secs(20));
    let said = |lines: &[String]| -> Vec<String> {
        lines.iter().filter(|l| l.contains("DDS Security refused participant")).cloned().collect()
    };
    let (by_world, by_swarm) = (said(&world_lines), said(&swarm_lines));
    assert!(by_world.len() <= 1 && by_swarm.len() <= 1, "said more than once: {by_world:?} {by_swarm:?}");
    let all: Vec<&String> = by_world.iter().chain(&by_swarm).collect();
    assert!(!all.is_empty(), "neither said it refused the other: {world_lines:?}");
    assert!(all.iter().all(|l| l.contains("its authentication failed")), "{all:?}");
    let decided = world_lines.iter().any(|l| l.contains("answers again"));
    assert!(!decided, "a swarm of another CA took part: {world_lines:?}");
}
